use super::*;

const RL_LOADED: f64 = 255.965; // spec §6/§7: Table 2, loaded, 55 mph
const V55: f64 = 24.587; // 55 mph in m/s

fn approx(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The default hitch with the controller in `mode`.
fn in_mode(mode: i32) -> HitchParams {
    HitchParams {
        mode,
        ..HitchParams::default()
    }
}

/// Inputs with the ball and the tongue on the x axis, both headings 0, ball ahead by `d`.
fn inline_inputs(d: f64) -> HitchInputs {
    HitchInputs {
        car_hitch_x: 100.0 + d,
        tongue_x: 100.0,
        tau_available: 855.0,
        tau_regen_available: 855.0,
        f_drive_max: 6000.0,
        ..Default::default()
    }
}

// ---------------------------------------------------------------- hitch (§7 "Hitch alone")

#[test]
fn static_stretch_is_force_over_k() {
    let p = HitchParams::default();
    // spec §7: trimmed towed cruise stretch 1.2798 mm ↔ RL 255.965 N
    let stretch = RL_LOADED / p.k;
    assert!(
        approx(stretch * 1e3, 1.2798, 5e-5),
        "stretch {} mm",
        stretch * 1e3
    );
    let u = inline_inputs(stretch);
    let y = outputs(&p, &HitchState::initial(&p), &u);
    assert!(approx(y.f_trailer_x, RL_LOADED, 1e-6), "{}", y.f_trailer_x);
    assert!(approx(y.f_car_x, -RL_LOADED, 1e-6));
    assert_eq!(y.f_trailer_y, 0.0);
    assert!(approx(y.f_axial, RL_LOADED, 1e-6));
    // 2-D, oblique: F = k·Δ component-wise, |F| = k·|Δ|
    let u = HitchInputs {
        car_hitch_x: 3.0 + 1e-3,
        car_hitch_y: -2.0 - 2e-3,
        tongue_x: 3.0,
        tongue_y: -2.0,
        ..Default::default()
    };
    let y = outputs(&p, &HitchState::initial(&p), &u);
    assert!(
        approx(y.f_trailer_x, 200.0, 1e-6) && approx(y.f_trailer_y, -400.0, 1e-6),
        "{y:?}"
    );
    assert_eq!((y.f_car_x, y.f_car_y), (-y.f_trailer_x, -y.f_trailer_y));
    // damper: c·Δv
    let u = HitchInputs {
        car_hitch_vx: 20.01,
        tongue_vx: 20.0,
        car_hitch_vy: 0.3,
        tongue_vy: 0.3,
        ..Default::default()
    };
    let y = outputs(&p, &HitchState::initial(&p), &u);
    assert!(
        approx(y.f_trailer_x, 100.0, 1e-6) && y.f_trailer_y == 0.0,
        "{y:?}"
    );
}

#[test]
fn zero_force_when_points_coincide_and_move_together() {
    let p = HitchParams::default();
    let u = HitchInputs {
        car_hitch_x: 1234.5,
        car_hitch_y: -77.25,
        car_hitch_vx: 24.587,
        car_hitch_vy: -3.5,
        tongue_x: 1234.5,
        tongue_y: -77.25,
        tongue_vx: 24.587,
        tongue_vy: -3.5,
        psi_car: 0.3,
        psi_trailer: 0.2,
        ..Default::default()
    };
    let y = outputs(&p, &HitchState::initial(&p), &u);
    assert_eq!(
        [
            y.f_car_x,
            y.f_car_y,
            y.f_trailer_x,
            y.f_trailer_y,
            y.f_axial
        ],
        [0.0; 5]
    );
}

#[test]
fn phi_wraps_at_pi() {
    let p = HitchParams::default();
    let u = HitchInputs {
        psi_car: 3.1,
        psi_trailer: -3.1,
        ..Default::default()
    };
    let y = outputs(&p, &HitchState::initial(&p), &u);
    assert!(
        approx(y.phi, 6.2 - TAU, 1e-12) && approx(y.phi, -0.0832, 1e-4),
        "{}",
        y.phi
    );
    assert_eq!(y.delta_t, y.phi);
    let u = HitchInputs {
        psi_car: -3.1,
        psi_trailer: 3.1,
        ..Default::default()
    };
    assert!(approx(
        outputs(&p, &HitchState::initial(&p), &u).phi,
        0.0832,
        1e-4
    ));
    // range (−π, π]
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!(approx(wrap_angle(3.0 * PI), PI, 1e-12));
    assert!(approx(wrap_angle(-3.0 * PI + 1e-9), -PI + 1e-9, 1e-9));
    assert!(approx(wrap_angle(0.1 + 100.0 * TAU), 0.1, 1e-10));
    assert!(approx(wrap_angle(-0.1 - 7.0 * TAU), -0.1, 1e-12));
    assert_eq!(wrap_angle(-1e-300), -1e-300);
    for i in -2000..2000 {
        let w = wrap_angle(i as f64 * 0.01);
        assert!(w > -PI && w <= PI, "{i}: {w}");
        assert!(approx(
            (i as f64 * 0.01 - w) / TAU,
            ((i as f64 * 0.01 - w) / TAU).round(),
            1e-12
        ));
    }
    assert!(wrap_angle(f64::NAN).is_nan());
}

#[test]
fn axial_force_sign_car_pulls_positive() {
    let p = HitchParams::default();
    let st = HitchState::initial(&p);
    // trailer heading north (ψ = π/2), the car 1 mm further north: pulls
    let u = HitchInputs {
        car_hitch_y: 5.001,
        tongue_y: 5.0,
        psi_car: PI / 2.0,
        psi_trailer: PI / 2.0,
        ..Default::default()
    };
    let y = outputs(&p, &st, &u);
    assert!(approx(y.f_axial, 200.0, 1e-6), "{}", y.f_axial);
    // pushing: ball behind the tongue
    let u = HitchInputs {
        car_hitch_y: 4.999,
        ..u
    };
    assert!(approx(outputs(&p, &st, &u).f_axial, -200.0, 1e-6));
    // lateral force only: no axial component
    let u = HitchInputs {
        car_hitch_x: 0.001,
        psi_trailer: 0.0,
        ..Default::default()
    };
    let y = outputs(
        &p,
        &st,
        &HitchInputs {
            psi_trailer: PI / 2.0,
            ..u
        },
    );
    assert!(y.f_axial.abs() < 1e-9 && approx(y.f_trailer_x, 200.0, 1e-9));
    // heading 30°: F_axial = F·(cos, sin)
    let (sn, cs) = (PI / 6.0).sin_cos();
    let u = HitchInputs {
        car_hitch_x: 1e-3 * cs,
        car_hitch_y: 1e-3 * sn,
        psi_trailer: PI / 6.0,
        ..Default::default()
    };
    assert!(approx(outputs(&p, &st, &u).f_axial, 200.0, 1e-9));
}

// ---------------------------------------------------------------- load cell

#[test]
fn load_cell_lag_reaches_63_percent_after_tau() {
    for &h in &[1e-4, 1e-3, 5e-3, 2.5e-3] {
        let p = in_mode(0);
        let u = inline_inputs(1000.0 / p.k); // F_axial = 1000 N
        let mut x = HitchState::initial(&p);
        let mut t = 0.0;
        let n = (p.tau_lc / h).round() as usize;
        for i in 0..n {
            x = step(&p, &x, &u, t, h).unwrap();
            t = (i + 1) as f64 * h;
        }
        let f = outputs(&p, &x, &u).f_load_cell;
        let want = 1000.0 * (1.0 - (-1.0f64).exp()); // 632.12 N
        assert!(approx(f, want, 1e-9), "h {h}: {f} vs {want}");
        assert!(approx(f / 1000.0, 0.632, 5e-4));
    }
    // starts at F_lc0, output adds the bias
    let p = HitchParams {
        f_lc0: 250.0,
        bias: 10.0,
        ..Default::default()
    };
    let x = HitchState::initial(&p);
    assert_eq!(outputs(&p, &x, &inline_inputs(0.0)).f_load_cell, 260.0);
}

#[test]
fn noise_statistics_and_determinism() {
    let p = HitchParams {
        sigma_lc: 50.0,
        mode: 0,
        ..Default::default()
    };
    let u = inline_inputs(0.0); // F_axial = 0
    let n = 200_000;
    let run = |p: &HitchParams| {
        let mut x = HitchState::initial(p);
        let mut v = Vec::with_capacity(n);
        for i in 0..n {
            x = step(p, &x, &u, i as f64 * 1e-3, 1e-3).unwrap();
            v.push(outputs(p, &x, &u).f_load_cell);
        }
        v
    };
    let a = run(&p);
    let mean = a.iter().sum::<f64>() / n as f64;
    let var = a.iter().map(|z| (z - mean) * (z - mean)).sum::<f64>() / (n - 1) as f64;
    let sd = var.sqrt();
    let kurt = a.iter().map(|z| ((z - mean) / sd).powi(4)).sum::<f64>() / n as f64;
    let within_1sd = a.iter().filter(|z| z.abs() < 50.0).count() as f64 / n as f64;
    println!("noise: mean {mean:.4} N, sd {sd:.4} N, kurtosis {kurt:.4}, P(|z|<σ) {within_1sd:.4}");
    // mean: 4.5 standard errors (σ/√n = 0.112 N); sd: its standard error is σ/√(2n) = 0.079 N
    assert!(mean.abs() < 4.5 * 50.0 / (n as f64).sqrt(), "mean {mean}");
    assert!((sd - 50.0).abs() < 0.5, "sd {sd}");
    assert!((kurt - 3.0).abs() < 0.1, "kurtosis {kurt}");
    assert!((within_1sd - 0.6827).abs() < 0.005, "{within_1sd}");
    // lag-1 autocorrelation ≈ 0 (one independent draw per sample)
    let ac = a
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (n - 1) as f64
        / var;
    assert!(ac.abs() < 0.01, "autocorrelation {ac}");
    // deterministic by seed, different seeds differ
    let b = run(&p);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = run(&HitchParams { seed: 2, ..p });
    assert!(a.iter().zip(&c).filter(|(x, y)| x != y).count() > n - 10);
    let d = run(&HitchParams { seed: -1, ..p });
    assert_ne!(a[..100], d[..100]);
    // σ = 0: no noise, generator untouched
    let q = HitchParams { sigma_lc: 0.0, ..p };
    let x = step(&q, &HitchState::initial(&q), &u, 0.0, 1e-3).unwrap();
    assert_eq!((x.noise, x.rng), (0.0, HitchState::initial(&q).rng));
}

#[test]
fn noise_is_held_between_samples() {
    let p = HitchParams {
        sigma_lc: 50.0,
        mode: 0,
        ..Default::default()
    };
    let u = inline_inputs(0.0);
    let mut x = HitchState::initial(&p);
    let mut last = f64::NAN;
    for i in 0..100 {
        x = step(&p, &x, &u, i as f64 * 1e-4, 1e-4).unwrap();
        if i % 10 == 0 {
            assert_ne!(x.noise, last, "new draw at sample {i}");
            last = x.noise;
        } else {
            assert_eq!(x.noise, last, "held at {i}");
        }
    }
    assert_eq!(x.samples, 10);
}

#[test]
fn prng_reference_vectors() {
    // SplitMix64, seed 1234567 (Rosetta Code / Vigna's reference)
    let mut s = 1234567u64;
    let got: Vec<u64> = (0..5).map(|_| splitmix64(&mut s)).collect();
    assert_eq!(
        got,
        [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821
        ]
    );
    // the state seeds from the parameter
    assert_eq!(
        HitchState::initial(&HitchParams {
            seed: 1234567,
            ..Default::default()
        })
        .rng,
        1234567
    );
    assert_eq!(
        HitchState::initial(&HitchParams {
            seed: -1,
            ..Default::default()
        })
        .rng,
        u64::MAX
    );
    // the state stays at 128 bytes (inline copies; see `splitmix64`)
    assert!(
        std::mem::size_of::<HitchState>() <= 128,
        "{}",
        std::mem::size_of::<HitchState>()
    );
}

#[test]
fn snapshot_reproduces_bit_for_bit() {
    let p = HitchParams {
        sigma_lc: 50.0,
        mode: 3,
        kd: 0.0032,
        kp: 1.6,
        ki: 20.0,
        ..Default::default()
    };
    let u = inline_inputs(300.0 / p.k);
    let mut x = HitchState::initial(&p);
    for i in 0..37 {
        x = step(&p, &x, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    let blob = postcard::to_allocvec(&x).unwrap();
    let mut y: HitchState = postcard::from_bytes(&blob).unwrap();
    assert_eq!(x, y);
    let mut x2 = x;
    for i in 37..500 {
        x2 = step(&p, &x2, &u, i as f64 * 1e-3, 1e-3).unwrap();
        y = step(&p, &y, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(
        postcard::to_allocvec(&x2).unwrap(),
        postcard::to_allocvec(&y).unwrap()
    );
    // pure: stepping the same state twice gives the same state, the input is untouched
    let before = x;
    let a = step(&p, &x, &u, 0.037, 1e-3).unwrap();
    let b = step(&p, &x, &u, 0.037, 1e-3).unwrap();
    assert_eq!(a, b);
    assert_eq!(x, before);
}

// ---------------------------------------------------------------- controller algebra

/// State whose lag already holds `f` (so F_meas = f), one step of 1 ms at t = 0.
fn one_sample(p: &HitchParams, f: f64, u: &HitchInputs) -> HitchState {
    let p0 = HitchParams { f_lc0: f, ..*p };
    let x = HitchState::initial(&p0);
    step(p, &x, u, 0.0, 1e-3).unwrap()
}

#[test]
fn controller_algebra_per_mode() {
    let f = 100.0;
    let u = HitchInputs {
        f_ref: 20.0,
        ..inline_inputs(f / 2e5)
    };
    // mode 1: Kp·e, ∫e untouched
    let p = HitchParams {
        mode: 1,
        int_e0: 3.0,
        ..Default::default()
    };
    let x = one_sample(&p, f, &u);
    assert!(
        approx(x.tau_cmd, 1.2 * 80.0, 1e-12) && outputs(&p, &x, &u).enable,
        "{x:?}"
    );
    assert_eq!(x.int_e, 3.0);
    // steady e: P output stays Kp·e
    let mut y = x;
    for i in 1..50 {
        y = step(&p, &y, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    assert!(approx(y.tau_cmd, 96.0, 1e-9), "{}", y.tau_cmd);
    // mode 2: Kp·e + Ki·∫e (∫e before the update), then ∫e += T_s·e
    let p = HitchParams {
        mode: 2,
        int_e0: 3.0,
        ..Default::default()
    };
    let x = one_sample(&p, f, &u);
    assert!(approx(x.tau_cmd, 96.0 + 30.0, 1e-12));
    assert!(approx(x.int_e, 3.0 + 1e-3 * 80.0, 1e-15));
    // mode 3: derivative of a ramp in e: ė_f → slope (filtered, τ_d)
    let p = HitchParams {
        mode: 3,
        kd: 0.01,
        ..Default::default()
    };
    let mut x = HitchState::initial(&p);
    let slope = 1000.0; // N/s on F_ref (e = −F_ref)
    for i in 0..200 {
        let t = i as f64 * 1e-3;
        let ui = HitchInputs {
            f_ref: slope * t,
            ..inline_inputs(0.0)
        };
        x = step(&p, &x, &ui, t, 1e-3).unwrap();
    }
    assert!(approx(x.e_f, -slope, 1e-6 * slope), "ė_f {}", x.e_f);
    let e = -slope * 0.199;
    assert!(
        approx(
            x.tau_cmd,
            1.2 * e + 10.0 * x.int_e_before_last(e, &p) - 0.01 * slope,
            1e-6
        ),
        "{x:?}"
    );
    // mode 4: feed-forward at 55 mph, e = 0 → the loaded road load times r_w
    let p = HitchParams::default();
    let u = HitchInputs {
        omega_wheel: V55 / 0.1905,
        ..inline_inputs(0.0)
    };
    let x = one_sample(&p, 0.0, &u);
    assert!(
        approx(x.tau_cmd / 0.1905, RL_LOADED, 0.01),
        "{}",
        x.tau_cmd / 0.1905
    );
    // ... and only mode 4 uses it
    let x = one_sample(&HitchParams { mode: 2, ..p }, 0.0, &u);
    assert_eq!(x.tau_cmd, 0.0);
    // mode 0: off
    let p = in_mode(0);
    assert!(!outputs(&p, &HitchState::initial(&p), &u).enable);
    let x = one_sample(&p, 500.0, &u);
    assert_eq!((x.tau_cmd, outputs(&p, &x, &u).enable), (0.0, false));
    // before any sample: zero torque, enable by mode
    let p = HitchParams::default();
    let x0 = HitchState::initial(&p);
    assert_eq!(
        (x0.tau_cmd, outputs(&p, &x0, &u).enable, x0.samples),
        (0.0, true, 0)
    );
}

impl HitchState {
    /// ∫e used at the last sample (undoes the last unsaturated update T_s·e).
    fn int_e_before_last(&self, e: f64, p: &HitchParams) -> f64 {
        self.int_e - p.t_s * e
    }
}

#[test]
fn limits_clamp_and_no_feedthrough() {
    let p = in_mode(1);
    let mut u = inline_inputs(0.0);
    u.tau_available = 300.0;
    u.f_drive_max = 1000.0; // tyre: 190.5 N·m
    assert!(approx(one_sample(&p, 1000.0, &u).tau_cmd, 190.5, 1e-12));
    u.f_drive_max = 6000.0;
    assert_eq!(one_sample(&p, 1000.0, &u).tau_cmd, 300.0);
    u.tau_regen_available = 50.0;
    assert_eq!(one_sample(&p, -1000.0, &u).tau_cmd, -50.0);
    // negative availabilities are treated as 0
    u.tau_available = -5.0;
    u.tau_regen_available = -5.0;
    assert_eq!(one_sample(&p, 1000.0, &u).tau_cmd, 0.0);
    assert_eq!(one_sample(&p, -1000.0, &u).tau_cmd, 0.0);
    // tau_cmd is that of the last sample: outputs() ignores the inputs for it
    let x = one_sample(&p, 100.0, &inline_inputs(0.0));
    let y1 = outputs(&p, &x, &inline_inputs(0.0));
    let y2 = outputs(
        &p,
        &x,
        &HitchInputs {
            f_ref: 1e4,
            tau_available: 0.0,
            omega_wheel: 99.0,
            ..inline_inputs(1.0)
        },
    );
    assert_eq!((y1.tau_cmd, y1.enable), (y2.tau_cmd, y2.enable));
    // and a step that contains no sample leaves it alone
    let x2 = step(
        &p,
        &x,
        &HitchInputs {
            f_ref: 1e4,
            ..inline_inputs(0.0)
        },
        1e-3 - 1e-4,
        1e-4,
    )
    .unwrap();
    assert_eq!(x2.tau_cmd, x.tau_cmd);
    assert_eq!(x2.samples, 1);
}

#[test]
fn service_brake_takes_what_the_drive_cannot_regenerate() {
    // spec §8.3: with `brake` on the actuator is drive + brake; the drive regenerates down to
    // −tau_regen_available, the brake the rest (up to F_brake_max), F_brake_cmd in N
    let off = in_mode(1);
    let on = HitchParams { brake: true, ..off };
    assert!(!off.brake, "default off: the paper's trailer has no brake");
    let u = HitchInputs {
        tau_regen_available: 50.0,
        ..inline_inputs(0.0)
    };
    let demand_at = |p: &HitchParams, f: f64, u: &HitchInputs| {
        let x = one_sample(p, f, u);
        let y = outputs(p, &x, u);
        (x.tau_cmd, y.tau_cmd, y.f_brake_cmd)
    };
    let demand = |p: &HitchParams, f: f64| demand_at(p, f, &u);
    // a braking demand the drive cannot take: off, the drive saturates and nothing brakes
    let e = -500.0;
    let (tau, tau_out, brake) = demand(&off, e);
    assert_eq!((tau, tau_out, brake), (-50.0, -50.0, 0.0));
    // on: the drive still regenerates all it can, the brake takes the rest of Kp·e
    let (tau, tau_out, brake) = demand(&on, e);
    assert_eq!((tau, tau_out), (-50.0, -50.0));
    assert!(
        approx(brake, (on.kp * -e - 50.0) / on.r_w, 1e-12),
        "{brake}"
    );
    // beyond the brake's torque the sum saturates at F_brake_max
    let (tau, _, brake) = demand(&on, -1e5);
    assert_eq!(tau, -50.0);
    assert!(approx(brake, on.f_brake_max, 1e-12), "{brake}");
    // what the drive can regenerate never goes to the brake
    let (tau, _, brake) = demand(&on, -20.0);
    assert_eq!((tau, brake), (on.kp * -20.0, 0.0));
    // no regeneration (declutched, faded): every braking torque goes to the brake
    let faded = HitchInputs {
        tau_regen_available: 0.0,
        ..u
    };
    let (tau, _, brake) = demand_at(&on, -20.0, &faded);
    assert_eq!(tau, 0.0);
    assert!(approx(brake, on.kp * 20.0 / on.r_w, 1e-12), "{brake}");
    // driving demands are the drive's; mode 0 commands nothing
    assert_eq!(demand(&on, 100.0).2, 0.0);
    assert_eq!(demand(&HitchParams { mode: 0, ..on }, e), (0.0, 0.0, 0.0));
    // F_brake_cmd is of the last sample, like tau_cmd: the current inputs do not move it
    let x = one_sample(&on, e, &u);
    let y = outputs(
        &on,
        &x,
        &HitchInputs {
            tau_regen_available: 855.0,
            omega_wheel: 99.0,
            ..u
        },
    );
    assert_eq!(y.f_brake_cmd, outputs(&on, &x, &u).f_brake_cmd);
}

#[test]
fn ki_zero_freezes_integral() {
    let p = HitchParams {
        mode: 2,
        ki: 0.0,
        int_e0: 7.0,
        ..Default::default()
    };
    let mut u = inline_inputs(500.0 / p.k);
    u.tau_available = 10.0; // saturate too
    let mut x = HitchState::initial(&HitchParams { f_lc0: 500.0, ..p });
    for i in 0..100 {
        x = step(&p, &x, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(x.int_e, 7.0);
    assert_eq!(x.tau_cmd, 10.0);
}

// ---------------------------------------------------------------- sampling

/// Piecewise-constant inputs, changing every 5 ms (so every h below holds the same values).
fn schedule(t: f64) -> HitchInputs {
    let j = (t / 5e-3 + 1e-6).floor();
    let tj = j * 5e-3;
    let f = 400.0 * (7.0 * tj).sin() + 150.0 * (31.0 * tj).cos();
    HitchInputs {
        car_hitch_x: 50.0 + f / 2e5,
        tongue_x: 50.0,
        omega_wheel: 100.0 + 20.0 * (3.0 * tj).sin(),
        tau_available: 120.0 + 100.0 * (2.0 * tj).sin(), // saturates at times
        tau_regen_available: 80.0,
        f_drive_max: 5000.0,
        f_ref: 20.0 * (5.0 * tj).sin(),
        ..Default::default()
    }
}

fn run_schedule(p: &HitchParams, h: f64, t_end: f64, summed_time: bool) -> Vec<HitchState> {
    let mut x = HitchState::initial(p);
    let n = (t_end / h).round() as usize;
    let per = (5e-3 / h).round().max(1.0) as usize;
    let mut t = 0.0;
    let mut rec = Vec::new();
    for i in 0..n {
        if !summed_time {
            t = i as f64 * h;
        }
        let ti = i as f64 * h; // the schedule is read at the nominal time
        x = step(p, &x, &schedule(ti), t, h).unwrap();
        if summed_time {
            t += h;
        }
        if (i + 1) % per == 0 {
            rec.push(x);
        }
    }
    rec
}

#[test]
fn sampling_is_independent_of_h() {
    for mode in [1, 2, 3, 4] {
        let p = HitchParams {
            mode,
            sigma_lc: 50.0,
            kp: 1.6,
            ki: 20.0,
            kd: 0.0032,
            ..Default::default()
        };
        let r1 = run_schedule(&p, 1e-3, 2.0, false);
        for (h, summed) in [
            (1e-4, false),
            (2.5e-4, false),
            (5e-3, false),
            (1e-4, true),
            (1e-3, true),
            (2.5e-4, true),
        ] {
            let mut worst = 0.0f64;
            // t = i·h: the same instants, differences are rounding only. A summed master time
            // drifts by ~1e-12 s; the lag then integrates over those (slightly different)
            // intervals, and with dF/dt ~ 1e5 N/s the states differ by ~1e-7 N.
            let tol = if summed { 1e-6 } else { 1e-11 };
            let r = run_schedule(&p, h, 2.0, summed);
            assert_eq!(r.len(), r1.len());
            for (a, b) in r1.iter().zip(&r) {
                assert_eq!(a.samples, b.samples, "h {h}");
                // the noise draws are bit-identical: one per sample whatever h
                assert_eq!(a.noise.to_bits(), b.noise.to_bits(), "h {h}");
                assert!(outputs(&p, a, &inline_inputs(0.0)).enable);
                assert!(outputs(&p, b, &inline_inputs(0.0)).enable);
                for (va, vb) in [
                    (a.tau_cmd, b.tau_cmd),
                    (a.f_lc, b.f_lc),
                    (a.int_e * 20.0, b.int_e * 20.0),
                    (a.e_f * 0.0032, b.e_f * 0.0032),
                ] {
                    let d = (va - vb).abs() / (1.0 + va.abs());
                    worst = worst.max(d);
                    assert!(d < tol, "mode {mode} h {h} summed {summed}: {va} vs {vb}");
                }
            }
            println!("mode {mode}, h {h}, summed time {summed}: worst relative difference to h = 1 ms {worst:.2e}");
        }
    }
}

#[test]
fn sample_instants_with_drifting_master_time() {
    // 10 s of h = 0.1 ms with a summed time: exactly one sample per 10 steps, at the step
    // that starts at k·T_s, none lost or doubled.
    let p = in_mode(0);
    let u = inline_inputs(0.0);
    let mut x = HitchState::initial(&p);
    let mut t = 0.0f64;
    for i in 0..100_000u64 {
        x = step(&p, &x, &u, t, 1e-4).unwrap();
        t += 1e-4;
        assert_eq!(x.samples, i / 10 + 1, "step {i}, t {t}");
    }
    assert!(
        (t - 10.0).abs() > 1e-13,
        "the sum drifted (the test exercises the tolerance)"
    );
    // start time ≠ 0, h = 5 T_s: five samples per step
    let mut x = HitchState::initial(&p);
    for i in 0..100u64 {
        x = step(&p, &x, &u, 1000.0 + i as f64 * 5e-3, 5e-3).unwrap();
        assert_eq!(x.samples, 5 * (i + 1));
    }
    assert_eq!(x.t_start, 1000.0);
    // h incommensurate with T_s (0.3 ms): samples at 0, 1, 2 ms within 3 ms
    let mut x = HitchState::initial(&p);
    for i in 0..10 {
        x = step(&p, &x, &u, i as f64 * 3e-4, 3e-4).unwrap();
    }
    assert_eq!(x.samples, 3);
    // h = 0 changes nothing
    let x0 = HitchState::initial(&p);
    assert_eq!(step(&p, &x0, &u, 0.0, 0.0).unwrap().samples, 0);
}

#[test]
fn first_sample_is_at_start_inside_first_step() {
    let p = HitchParams {
        mode: 1,
        f_lc0: 100.0,
        ..Default::default()
    };
    let u = inline_inputs(100.0 / p.k);
    let x = step(&p, &HitchState::initial(&p), &u, 0.0, 1e-4).unwrap();
    assert_eq!(x.samples, 1);
    assert!(approx(x.tau_cmd, 120.0, 1e-12)); // e = F_lc0 at t = 0
}

// ---------------------------------------------------------------- closed loop

const M_TRAILER: f64 = 1500.0;

fn m_x() -> f64 {
    M_TRAILER + 1.3 / (0.1905 * 0.1905) // spec §2: m + J_drive/r_w²
}

fn road_load(v: f64) -> f64 {
    0.01 * M_TRAILER * G * (v * 10.0).tanh() + 0.5 * 1.2 * 0.3 * 1.0 * v * v.abs()
}

struct Trace {
    t: Vec<f64>,
    f: Vec<f64>,
    tau: Vec<f64>,
}

/// Car ball at constant speed V55, point-mass trailer (m_x) tied by the hitch, road load
/// RL(u), wheel force tau_cmd/r_w (an ideal drive), Jacobi co-simulation with step h: the
/// trailer integrates [t, t+h] (RK4, 0.1 ms sub-steps, the spring continuous) with the
/// tau_cmd output at t. Starts trimmed as towed (stretch RL/k, both at V55).
fn closed_loop(p: &HitchParams, h: f64, t_end: f64, tau_avail: impl Fn(f64) -> f64) -> Trace {
    let mx = m_x();
    let ph = |t: f64| 10.0 + V55 * t;
    let mut xt = ph(0.0) - road_load(V55) / p.k;
    let mut vt = V55;
    let mut hs = HitchState::initial(&HitchParams {
        f_lc0: road_load(V55),
        ..*p
    });
    let n = (t_end / h).round() as usize;
    let sub = ((h / 1e-4).round() as usize).max(1);
    let dt = h / sub as f64;
    let mut tr = Trace {
        t: vec![],
        f: vec![],
        tau: vec![],
    };
    for i in 0..n {
        let t = i as f64 * h;
        let u = HitchInputs {
            car_hitch_x: ph(t),
            car_hitch_vx: V55,
            tongue_x: xt,
            tongue_vx: vt,
            omega_wheel: vt / p.r_w,
            tau_available: tau_avail(t),
            tau_regen_available: 855.0,
            f_drive_max: 6000.0,
            ..Default::default()
        };
        let y = outputs(p, &hs, &u);
        tr.t.push(t);
        tr.f.push(y.f_axial);
        tr.tau.push(y.tau_cmd);
        let fd = if y.enable { y.tau_cmd / p.r_w } else { 0.0 };
        hs = step(p, &hs, &u, t, h).unwrap();
        let acc = |tt: f64, x: f64, v: f64| {
            (p.k * (ph(tt) - x) + p.c * (V55 - v) + fd - road_load(v)) / mx
        };
        for j in 0..sub {
            let t0 = t + j as f64 * dt;
            let (k1x, k1v) = (vt, acc(t0, xt, vt));
            let (k2x, k2v) = (
                vt + 0.5 * dt * k1v,
                acc(t0 + 0.5 * dt, xt + 0.5 * dt * k1x, vt + 0.5 * dt * k1v),
            );
            let (k3x, k3v) = (
                vt + 0.5 * dt * k2v,
                acc(t0 + 0.5 * dt, xt + 0.5 * dt * k2x, vt + 0.5 * dt * k2v),
            );
            let (k4x, k4v) = (vt + dt * k3v, acc(t0 + dt, xt + dt * k3x, vt + dt * k3v));
            xt += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            vt += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
    }
    tr
}

fn tail_range(v: &[f64], n: usize) -> (f64, f64) {
    let s = &v[v.len() - n..];
    (
        s.iter().cloned().fold(f64::INFINITY, f64::min),
        s.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

#[test]
fn closed_loop_p_steady_state_and_pi_removes_it() {
    let rl = road_load(V55);
    assert!(approx(rl, RL_LOADED, 0.01), "RL {rl}");
    // towed (mode 0): F_axial stays at RL
    let tr = closed_loop(&in_mode(0), 1e-3, 5.0, |_| 855.0);
    let (lo, hi) = tail_range(&tr.f, 1000);
    assert!(
        approx(lo, rl, 1e-3) && approx(hi, rl, 1e-3),
        "towed {lo}..{hi}"
    );
    // P: F_axial = RL/(1 + Kp/r_w) = 35.07 N (spec §7)
    let p = in_mode(1);
    let want = rl / (1.0 + p.kp / p.r_w);
    assert!(approx(want, 35.07, 0.01), "{want}");
    let tr = closed_loop(&p, 1e-3, 10.0, |_| 855.0);
    let (lo, hi) = tail_range(&tr.f, 1000);
    println!("P: F_axial in the last second {lo:.4}..{hi:.4} N, oracle {want:.4} N");
    assert!((lo - want).abs() < 0.005 * want && (hi - want).abs() < 0.005 * want);
    // the same with a 0.1 ms and a 5 ms communication step (the controller still at 1 ms)
    for h in [1e-4, 5e-3] {
        let tr = closed_loop(&p, h, 10.0, |_| 855.0);
        let (lo, hi) = tail_range(&tr.f, (1.0 / h) as usize);
        println!("P, h = {h}: F_axial in the last second {lo:.4}..{hi:.4} N");
        assert!((lo - want).abs() < 0.005 * want && (hi - want).abs() < 0.005 * want);
    }
    // PI: |F| < 0.5 N
    let tr = closed_loop(&in_mode(2), 1e-3, 20.0, |_| 855.0);
    let (lo, hi) = tail_range(&tr.f, 5000);
    println!(
        "PI: F_axial in the last 5 s {lo:.4}..{hi:.4} N; tau {:.4} N·m",
        tr.tau.last().unwrap()
    );
    assert!(lo > -0.5 && hi < 0.5);
    assert!(approx(*tr.tau.last().unwrap(), rl * 0.1905, 0.1));
    // PI + FF (default): → 0 too
    let tr = closed_loop(&HitchParams::default(), 1e-3, 10.0, |_| 855.0);
    let (lo, hi) = tail_range(&tr.f, 5000);
    println!("PI+FF: F_axial in the last 5 s {lo:.4}..{hi:.4} N");
    assert!(lo > -0.5 && hi < 0.5);
    // PID with the §4 PID gains
    let p = HitchParams {
        mode: 3,
        kp: 1.6,
        ki: 20.0,
        kd: 0.0032,
        ..Default::default()
    };
    let tr = closed_loop(&p, 1e-3, 20.0, |_| 855.0);
    let (lo, hi) = tail_range(&tr.f, 5000);
    println!("PID: F_axial in the last 5 s {lo:.4}..{hi:.4} N");
    assert!(lo > -0.5 && hi < 0.5);
}

/// Saturation for 2 s, then release: returns (min F_axial after release, time after release
/// until |F| stays < 1 N, max ∫e magnitude·Ki during saturation).
fn windup_run(p: &HitchParams) -> (f64, f64, f64) {
    let tr = closed_loop(p, 1e-3, 12.0, |t| if t < 2.0 { 20.0 } else { 855.0 });
    let i0 = tr.t.iter().position(|&t| t >= 2.0).unwrap();
    let fmin = tr.f[i0..].iter().cloned().fold(f64::INFINITY, f64::min);
    let last_big = tr.f.iter().rposition(|f| f.abs() >= 1.0).unwrap();
    let settle = tr.t[last_big] - 2.0;
    let tau_max = tr.tau[i0..]
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    (fmin, settle, tau_max)
}

#[test]
fn anti_windup_bounds_recovery() {
    let rl = road_load(V55);
    for mode in [2, 4] {
        let p = HitchParams {
            mode,
            ..Default::default()
        };
        let (fmin, settle, tau_max) = windup_run(&p);
        // the same without anti-windup (T_t → ∞)
        let (fmin_nw, settle_nw, tau_max_nw) = windup_run(&HitchParams { t_t: 1e12, ..p });
        println!(
            "mode {mode}: with anti-windup min F after release {fmin:.4} N, settled (|F|<1 N) {settle:.2} s after, \
             max tau {tau_max:.1} N·m; without: {fmin_nw:.1} N, {settle_nw:.2} s, {tau_max_nw:.1} N·m"
        );
        // Bound asserted: after release the force overshoots (pushes) by less than 1 N
        // (0.4 % of RL) and stays within ±1 N after 1 s; without anti-windup the push-back
        // exceeds 5·RL. (With Kp > Ki·T_t the tracking winds ∫e *down* while saturated —
        // equilibrium Ki·∫e = u_sat + Ki·e·(T_t + T_s) − Kp·e — so recovery comes from below.)
        assert!(fmin > -1.0, "mode {mode}: overshoot {fmin}");
        assert!(settle < 1.0, "mode {mode}: settle {settle}");
        assert!(
            fmin_nw < -5.0 * rl,
            "the test must be able to fail: {fmin_nw}"
        );
    }
    // during saturation ∫e stays bounded: Ki·∫e ≤ u_sat + Ki·e·(T_t + T_s) − Kp·e
    let p = in_mode(2);
    let e = 150.0;
    let mut u = inline_inputs(e / p.k);
    u.tau_available = 20.0;
    let mut x = HitchState::initial(&HitchParams { f_lc0: e, ..p });
    for i in 0..3000 {
        x = step(&p, &x, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    let bound = 20.0 + p.ki * e * (p.t_t + p.t_s) - p.kp * e;
    assert!(
        approx(p.ki * x.int_e, bound, 1e-6),
        "{} vs {bound}",
        p.ki * x.int_e
    );
    assert_eq!(x.tau_cmd, 20.0);
}

#[test]
fn tracking_is_stable_for_tiny_tracking_time() {
    // T_t ≪ T_s would make forward-Euler back-calculation diverge; β = T_s/(T_t+T_s) does not.
    let p = HitchParams {
        mode: 2,
        t_t: 1e-6,
        ..Default::default()
    };
    let mut u = inline_inputs(150.0 / p.k);
    u.tau_available = 20.0;
    let mut x = HitchState::initial(&HitchParams { f_lc0: 150.0, ..p });
    for i in 0..1000 {
        x = step(&p, &x, &u, i as f64 * 1e-3, 1e-3).unwrap();
    }
    assert!(x.int_e.abs() < 100.0, "{}", x.int_e);
}

// ---------------------------------------------------------------- errors

#[test]
fn validate_names_the_parameter() {
    assert!(HitchParams::default().validate().is_ok());
    let d = HitchParams::default();
    let cases: Vec<(HitchParams, &str)> = vec![
        (HitchParams { k: 0.0, ..d }, "k"),
        (HitchParams { c: -1.0, ..d }, "c"),
        (HitchParams { tau_lc: 0.0, ..d }, "tau_lc"),
        (
            HitchParams {
                sigma_lc: -1.0,
                ..d
            },
            "sigma_lc",
        ),
        (
            HitchParams {
                bias: f64::NAN,
                ..d
            },
            "bias",
        ),
        (HitchParams { mode: 5, ..d }, "mode"),
        (HitchParams { mode: -1, ..d }, "mode"),
        (HitchParams { kp: -0.1, ..d }, "Kp"),
        (
            HitchParams {
                ki: f64::INFINITY,
                ..d
            },
            "Ki",
        ),
        (HitchParams { kd: -1.0, ..d }, "Kd"),
        (HitchParams { tau_d: 0.0, ..d }, "tau_d"),
        (HitchParams { t_t: 0.0, ..d }, "T_t"),
        (
            HitchParams {
                int_e0: f64::NAN,
                ..d
            },
            "int_e0",
        ),
        (
            HitchParams {
                f_lc0: f64::NEG_INFINITY,
                ..d
            },
            "F_lc0",
        ),
        (HitchParams { t_s: 0.0, ..d }, "T_s"),
        (HitchParams { r_w: -0.2, ..d }, "r_w"),
        (HitchParams { ff_m: 0.0, ..d }, "ff_m"),
        (HitchParams { ff_crr: -0.01, ..d }, "ff_Crr"),
        (HitchParams { ff_cd: -0.3, ..d }, "ff_Cd"),
        (HitchParams { ff_a: -1.0, ..d }, "ff_A"),
        (
            HitchParams {
                ff_rho: f64::NAN,
                ..d
            },
            "ff_rho",
        ),
    ];
    for (p, name) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!(err.name, name);
        assert!(err.to_string().contains(name));
    }
    // boundary values that are allowed
    let ok = HitchParams {
        c: 0.0,
        sigma_lc: 0.0,
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
        mode: 0,
        seed: i32::MIN,
        ..d
    };
    assert!(ok.validate().is_ok());
}

#[test]
fn non_finite_is_an_error_and_names_it() {
    let p = HitchParams::default();
    let x = HitchState::initial(&p);
    let u = inline_inputs(0.0);
    // what a step of 1 ms from t = 0 with the inputs `i` names
    let what = |i: HitchInputs| step(&p, &x, &i, 0.0, 1e-3).unwrap_err().what;
    let nan_tongue = HitchInputs {
        tongue_x: f64::NAN,
        ..u
    };
    assert_eq!(what(nan_tongue), "tongue_x");
    let inf_torque = HitchInputs {
        tau_available: f64::INFINITY,
        ..u
    };
    assert_eq!(what(inf_torque), "tau_available");
    let nan_ref = HitchInputs {
        f_ref: f64::NAN,
        ..u
    };
    assert_eq!(what(nan_ref), "F_ref");
    assert_eq!(step(&p, &x, &u, f64::NAN, 1e-3).unwrap_err().what, "t");
    assert_eq!(step(&p, &x, &u, 0.0, f64::NAN).unwrap_err().what, "h");
    assert_eq!(step(&p, &x, &u, 0.0, -1e-3).unwrap_err().what, "h");
    // finite inputs whose force overflows
    let far = HitchInputs {
        car_hitch_x: 1e306,
        ..u
    };
    assert_eq!(what(far), "F_load_cell");
    // opposite huge inputs overflow the check sum but are named
    let huge = HitchInputs {
        car_hitch_x: 1.7e308,
        car_hitch_y: 1.7e308,
        ..u
    };
    assert_eq!(what(huge), "inputs (overflow)");
    // a corrupt state (NaN lag) is caught
    let bad = HitchState {
        f_lc: f64::NAN,
        ..x
    };
    assert!(step(&p, &bad, &u, 0.0, 1e-3).is_err());
    // unvalidated T_s never hangs the sample loop
    let q = HitchParams { t_s: f64::NAN, ..p };
    assert!(step(&q, &x, &u, 0.0, 1e-3).is_ok_and(|y| y.samples == 0));
    let q = HitchParams { t_s: 0.0, ..p };
    assert_eq!(step(&q, &x, &u, 0.0, 1e-3).unwrap_err().what, "T_s");
    // a NaN gain surfaces as an error, not as a silent value
    let q = HitchParams {
        kp: f64::NAN,
        mode: 1,
        ..p
    };
    assert!(step(&q, &x, &u, 0.0, 1e-3).is_err());
}

#[test]
fn exp_cache_is_accurate() {
    let mut c = HitchState::initial(&HitchParams::default()).exp_cache;
    for &x in &[
        0.0,
        1e-9,
        5e-5,
        0.2,
        0.2 + 3e-5,
        0.2 - 9e-5,
        0.02,
        0.02 + 1e-12,
        0.02 - 9.9e-5,
        1.0,
        7.5,
        0.5,
        0.5,
    ] {
        let a = decay(&mut c, x);
        let r = (-x).exp();
        assert!(((a - r) / r).abs() < 4e-16, "x {x}: {a} vs {r}");
    }
}

#[test]
fn trig_cache_is_accurate() {
    let mut c = HitchState::initial(&HitchParams::default()).trig_cache;
    let mut worst = 0.0f64;
    let mut psi = -0.3;
    for i in 0..200_000 {
        psi += 4.9e-4 * (1.0 + (i % 7) as f64); // steps up to 3.4 mrad, re-anchoring
        let (s, co) = sin_cos_cached(&mut c, psi);
        let (rs, rc) = psi.sin_cos();
        worst = worst.max((s - rs).abs()).max((co - rc).abs());
    }
    assert!(worst < 1e-15, "worst {worst:e}");
    // far jumps (wrap-around) recompute
    let (s, co) = sin_cos_cached(&mut c, -1e4);
    assert_eq!((s, co), (-1e4f64).sin_cos());
    assert_eq!(c[0], -1e4);
    // outputs() uses the state's cache read-only and agrees with the exact value
    let p = HitchParams::default();
    let mut x = HitchState::initial(&p);
    let u = HitchInputs {
        car_hitch_x: 1e-3,
        psi_trailer: 0.004,
        ..Default::default()
    };
    let a = outputs(&p, &x, &u).f_axial;
    x.trig_cache = [2.0, 2.0f64.sin(), 2.0f64.cos()]; // far: exact path
    let b = outputs(&p, &x, &u).f_axial;
    assert!((a - b).abs() < 1e-12 && (a - 200.0 * 0.004f64.cos()).abs() < 1e-12);
}

/// `cargo test --release --lib physics::hitch::tests::bench -- --ignored --nocapture`
#[test]
#[ignore]
fn bench_step() {
    use std::hint::black_box;
    use std::time::Instant;
    for (name, p) in [
        ("PI+FF σ=0", HitchParams::default()),
        (
            "PI+FF σ=50",
            HitchParams {
                sigma_lc: 50.0,
                ..Default::default()
            },
        ),
        (
            "PID σ=0",
            HitchParams {
                mode: 3,
                kd: 0.0032,
                ..Default::default()
            },
        ),
    ] {
        let n = 20_000_000u64;
        let mut x = HitchState::initial(&p);
        let mut u = inline_inputs(35.0 / p.k);
        u.omega_wheel = V55 / 0.1905;
        u.psi_trailer = 0.01;
        u.psi_car = 0.02;
        let t0 = Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            u.car_hitch_x = 100.0 + 1e-4 + (i & 7) as f64 * 1e-7;
            x = step(black_box(&p), &x, black_box(&u), i as f64 * 1e-3, 1e-3).unwrap();
            acc += x.tau_cmd;
        }
        let dt = t0.elapsed().as_secs_f64() / n as f64;
        let t1 = Instant::now();
        for _ in 0..n {
            let y = outputs(black_box(&p), black_box(&x), black_box(&u));
            acc += y.f_axial;
        }
        let dto = t1.elapsed().as_secs_f64() / n as f64;
        println!(
            "{name}: step {:.1} ns, outputs {:.1} ns ({acc:e})",
            dt * 1e9,
            dto * 1e9
        );
    }
}

#[test]
fn step_outputs_is_step_then_outputs_to_the_bit() {
    // Every mode, with noise; headings turning fast enough to re-anchor the sin/cos cache
    // and to wrap φ; h = 2.5 ms takes some steps with a sample and some without.
    for mode in 0..=4 {
        let p = HitchParams {
            sigma_lc: 5.0,
            ..in_mode(mode)
        };
        for h in [1e-3, 2.5e-3] {
            let mut x = HitchState::initial(&p);
            for k in 0..2000 {
                let t = k as f64 * h;
                let u = HitchInputs {
                    psi_car: 0.3 * (t).sin() + 2.0 * t,
                    psi_trailer: 0.3 * (t - 0.1).sin() + 2.0 * t - 0.05,
                    car_hitch_y: 1e-3 * (3.0 * t).cos(),
                    car_hitch_vx: 1e-3 * (5.0 * t).sin(),
                    ..schedule(t)
                };
                let (a, ya) = step_outputs(&p, &x, &u, t, h).unwrap();
                let b = step(&p, &x, &u, t, h).unwrap();
                let yb = outputs(&p, &b, &u);
                assert_eq!(
                    format!("{a:?} {ya:?}"),
                    format!("{b:?} {yb:?}"),
                    "mode {mode}, h {h}, step {k}"
                );
                x = a;
            }
        }
    }
}
