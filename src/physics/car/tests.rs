use super::*;
use crate::physics::planar::testing::{self, distance, Model};
use crate::physics::G;

const CAR: Model<CarParams, CarInputs, CarState> =
    Model::new("car", CarState::initial, step, H_INT_DEFAULT);

/// The default car starting at `v0`.
fn at_speed(v0: f64) -> CarParams {
    CarParams {
        v0,
        ..CarParams::default()
    }
}

/// The inputs with the speed demand `v_ref`, the rest at their defaults.
fn at_v_ref(v_ref: f64) -> CarInputs {
    CarInputs {
        v_ref,
        ..CarInputs::default()
    }
}

#[test]
fn defaults_are_valid_and_understeer_gradient_is_0_003() {
    let p = CarParams::default();
    p.validate().unwrap();
    assert!((p.understeer_gradient() - 0.003).abs() < 1e-12);
}

#[test]
fn steady_yaw_rate_gain_matches_bicycle_formula() {
    let l = 2.5;
    let delta = 0.01;
    for &speed in &[5.0, 10.0, 20.0, 30.0] {
        let mut p = at_speed(speed);
        p.f_trac0 = p.road_load(speed); // trimmed: the driver starts at its steady force
        let i = CarInputs {
            delta,
            v_ref: speed,
            ..CarInputs::default()
        };
        let s = CAR.run(&p, CarState::initial(&p), &i, 1e-3, 40.0);
        let expected = speed / (l + p.understeer_gradient() * speed * speed);
        let gain = s.r / delta;
        let err = (gain - expected).abs() / expected;
        eprintln!(
            "yaw gain at {speed} m/s: {gain:.6} vs {expected:.6} (rel. error {err:.2e}), u = {:.6}",
            s.u
        );
        assert!(err < 0.01, "speed {speed}: gain {gain} vs {expected}");
        // tighter than the brief's 1 %: the model is exactly linear once u = v_ref
        assert!(err < 1e-4, "speed {speed}: rel. error {err}");
        assert!(
            (s.u - speed).abs() < 1e-3,
            "driver holds the speed: {}",
            s.u
        );
    }
}

/// First crossing of `level` by u, linearly interpolated, with the time series' peak.
fn full_throttle(
    p: &CarParams,
    v_ref: f64,
    t_end: f64,
    level: f64,
) -> (Option<f64>, f64, CarState) {
    let h = 1e-3;
    let i = at_v_ref(v_ref);
    let mut s = CarState::initial(p);
    let mut cross = None;
    let mut peak = s.u;
    for k in 0..(t_end / h).round() as usize {
        let next = step(p, &s, &i, h).unwrap();
        if cross.is_none() && s.u < level && next.u >= level {
            cross = Some(k as f64 * h + h * (level - s.u) / (next.u - s.u));
        }
        peak = peak.max(next.u);
        s = next;
    }
    (cross, peak, s)
}

#[test]
fn car_alone_full_throttle_0_60_mph_in_10_s() {
    let p = CarParams::default();
    let (t60, peak, s) = full_throttle(&p, 40.0, 60.0, 26.8224);
    let t60 = t60.expect("reaches 60 mph");
    eprintln!(
        "0-60 mph {t60:.3} s; u(60 s) = {:.4} m/s, peak {peak:.4}",
        s.u
    );
    assert!((t60 - 10.0).abs() <= 0.5, "0-60 mph in {t60} s");
    // v_ref = 40 m/s is reachable (top speed ≈ 51 m/s): the driver settles on it
    assert!(
        (s.u - 40.0).abs() < 0.01 && peak < 40.5,
        "u = {}, peak {peak}",
        s.u
    );
    assert!(s.y == 0.0 && s.psi == 0.0 && s.v == 0.0);
}

#[test]
fn top_speed_is_plausible_and_power_limited() {
    let p = CarParams::default();
    let (_, _, s) = full_throttle(&p, 100.0, 400.0, 1e9);
    // analytic: P_max/u = road load (bisection)
    let (mut lo, mut hi) = (10.0, 100.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if p.p_max / mid > p.road_load(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    eprintln!(
        "top speed {:.4} m/s ({:.1} km/h), analytic {lo:.4}",
        s.u,
        s.u * 3.6
    );
    assert!((s.u - lo).abs() < 0.05, "top speed {} vs {lo}", s.u);
    assert!((45.0..60.0).contains(&s.u), "top speed {} m/s", s.u);
    let o = outputs(&p, &s, &at_v_ref(100.0));
    assert!(
        (o.f_trac - p.p_max / s.u).abs() < 1e-9,
        "on the power limit: {}",
        o.f_trac
    );
    assert_eq!(s.int_err, 0.0, "integral frozen while clipped all the way");
}

#[test]
fn parked_steered_car_stays_put() {
    let p = CarParams::default();
    let i = CarInputs {
        delta: 7f64.to_radians(),
        v_ref: 0.0,
        ..CarInputs::default()
    };
    let s0 = CarState::initial(&p);
    let s = CAR.run(&p, s0, &i, 1e-3, 5.0);
    let o0 = outputs(&p, &s0, &i);
    let o = outputs(&p, &s, &i);
    let d_cg = distance((s.x, s.y), (s0.x, s0.y));
    let d_ball = distance((o.hitch_x, o.hitch_y), (o0.hitch_x, o0.hitch_y));
    assert!(
        d_cg < 1e-3 && d_ball < 1e-3,
        "moved {d_cg} m (ball {d_ball} m)"
    );
}

#[test]
fn reversing_from_rest_is_finite_and_steers_the_right_way() {
    let p = CarParams::default();
    let delta = 0.05;
    let i = CarInputs {
        delta,
        v_ref: -4.0,
        ..CarInputs::default()
    };
    let s = CAR.run(&p, CarState::initial(&p), &i, 1e-3, 30.0);
    assert!((s.u + 4.0).abs() < 1e-3, "u = {}", s.u);
    // reversing with left lock yaws clockwise: kinematic r = u·δ/L, linear-tyre correction small at 4 m/s
    let kin = -4.0 * delta / p.wheelbase();
    assert!(
        s.r < 0.0 && ((s.r - kin) / kin).abs() < 0.1,
        "r = {} vs kinematic {kin}",
        s.r
    );
    // forward and back through zero repeatedly
    let mut s = CarState::initial(&p);
    for k in 0..20 {
        let v_ref = if k % 2 == 0 { 3.0 } else { -3.0 };
        s = CAR.run(
            &p,
            s,
            &CarInputs {
                delta: 0.1,
                v_ref,
                ..CarInputs::default()
            },
            1e-3,
            2.0,
        );
    }
    let o = outputs(&p, &s, &CarInputs::default());
    assert!(o.x.is_finite() && o.ax.is_finite() && o.f_trac.is_finite());
}

#[test]
fn outputs_are_consistent_with_the_state() {
    let p = CarParams {
        c_h: 2.5,
        ..CarParams::default()
    };
    let s = CarState {
        x: 3.0,
        y: -1.0,
        psi: 0.7,
        u: 12.0,
        v: 0.3,
        r: 0.2,
        int_err: 0.1,
    };
    let i = CarInputs {
        delta: 0.02,
        v_ref: 12.5,
        f_hitch_x: -300.0,
        f_hitch_y: 50.0,
    };
    let o = outputs(&p, &s, &i);
    assert!((o.hitch_x - (3.0 - 2.5 * 0.7f64.cos())).abs() < 1e-12);
    assert!((o.hitch_y - (-1.0 - 2.5 * 0.7f64.sin())).abs() < 1e-12);
    assert!((o.speed - (144.0f64 + 0.09).sqrt()).abs() < 1e-12);
    // hitch velocity by finite difference of the hitch position along the motion
    let dt = 1e-6;
    let s2 = step(&p, &s, &i, dt).unwrap();
    let o2 = outputs(&p, &s2, &i);
    assert!(((o2.hitch_x - o.hitch_x) / dt - o.hitch_vx).abs() < 1e-4);
    assert!(((o2.hitch_y - o.hitch_y) / dt - o.hitch_vy).abs() < 1e-4);
    assert!(((s2.u - s.u) / dt - o.ax).abs() < 1e-4, "ax = u̇");
    // F_trac = driver law (unclipped here), ax = (F_trac − RL + Fhx)/m + v r
    let f_cmd = p.kp_drv * 0.5 + p.ki_drv * 0.1;
    assert!((o.f_trac - f_cmd).abs() < 1e-9);
    let fhx = 0.7f64.cos() * -300.0 + 0.7f64.sin() * 50.0;
    let ax = (f_cmd - p.road_load(12.0) + fhx) / p.m + 0.3 * 0.2;
    assert!((o.ax - ax).abs() < 1e-12);
}

#[test]
fn hitch_force_rotates_into_body_frame() {
    // heading north (ψ = π/2), a pull towards −Y is a pure rearward body force
    let p = CarParams::default();
    let s = CarState {
        psi: std::f64::consts::FRAC_PI_2,
        u: 10.0,
        ..CarState::initial(&p)
    };
    let i0 = at_v_ref(10.0);
    let i1 = CarInputs {
        f_hitch_y: -1200.0,
        ..i0
    };
    let d = outputs(&p, &s, &i1).ax - outputs(&p, &s, &i0).ax;
    assert!((d + 1.0).abs() < 1e-12, "Δax = {d}");
    // a lateral force at the ball (behind the CG) yaws the car the other way
    let i2 = CarInputs {
        f_hitch_x: 1000.0,
        ..i0
    }; // ground +X = body right (−y) at ψ = π/2
    let s2 = step(&p, &s, &i2, 0.01).unwrap();
    assert!(
        s2.r > 0.0,
        "force to the right behind the CG yaws left: r = {}",
        s2.r
    );
}

#[test]
fn anti_windup_freezes_integral_only_while_clipped() {
    let p = CarParams::default();
    let s = CarState {
        u: 10.0,
        ..CarState::initial(&p)
    };
    // small error: not clipped, integral grows at the error rate
    let s1 = step(&p, &s, &at_v_ref(10.1), 0.01).unwrap();
    assert!((s1.int_err - 0.001).abs() < 1e-5, "{}", s1.int_err);
    // big error: clipped at F_trac_max, integral frozen exactly
    let s2 = step(&p, &s, &at_v_ref(30.0), 0.01).unwrap();
    assert_eq!(s2.int_err, 0.0);
    let o = outputs(&p, &s, &at_v_ref(30.0));
    assert_eq!(o.f_trac, p.f_trac_max);
    let o = outputs(&p, &CarState { u: 30.0, ..s }, &at_v_ref(40.0));
    assert_eq!(o.f_trac, p.p_max / 30.0);
    let o = outputs(&p, &s, &at_v_ref(0.0));
    assert_eq!(o.f_trac, -p.f_brake_max);
    // trim: at v_ref = u with zero integral the command is F_trac0
    let pt = CarParams {
        f_trac0: 250.0,
        ..p
    };
    let o = outputs(&pt, &s, &at_v_ref(10.0));
    assert_eq!(o.f_trac, 250.0);
}

#[test]
fn grade_pulls_back() {
    let p = CarParams {
        grade: 0.05f64.atan(),
        ..CarParams::default()
    };
    let s = CarState {
        u: 20.0,
        ..CarState::initial(&p)
    };
    let i = at_v_ref(20.0);
    let o = outputs(&p, &s, &i);
    let expect = -p.road_load(20.0) / p.m;
    assert!((o.ax - expect).abs() < 1e-12);
    assert!(o.ax < -0.49 * G * 0.1, "ax {}", o.ax);
}

/// Results at communication steps 0.1 ms, 1 ms, 10 ms (h_int = 1 ms) of a steered run
/// with a constant hitch drag agree: the only difference is the RK4 sub-step (0.1 vs 1 ms).
#[test]
fn converges_in_the_communication_step() {
    let i = CarInputs {
        delta: 0.03,
        v_ref: 20.0,
        f_hitch_x: -400.0,
        f_hitch_y: 100.0,
    };
    CAR.assert_converges_in_the_communication_step(&at_speed(15.0), &i);
}

/// The accuracy argument for h_int = 1 ms (see [`H_INT_DEFAULT`]), a slalom at low and high
/// speed with a varying hitch force.
#[test]
fn h_int_default_is_micrometre_accurate() {
    CAR.assert_h_int_default_is_micrometre_accurate(
        |v0, h_int| CarParams {
            h_int,
            ..at_speed(v0)
        },
        |speed, t| CarInputs {
            delta: 0.05 * (2.0 * std::f64::consts::PI * 0.5 * t).sin(),
            v_ref: speed + 1.0,
            f_hitch_x: -300.0,
            f_hitch_y: 200.0 * (3.0 * t).sin(),
        },
    );
}

/// The same with the driver's clamp switching: the paper's 0–60 run (v_ref ramps at
/// 2.68 m/s² to 27 m/s, then holds; clipped on the traction and power limits and released
/// again) and a brake to rest, with a hitch drag. Switches are located inside the sub-step,
/// so the 1 ms solution stays within 1 µm of the 0.1 ms one.
#[test]
fn h_int_default_is_micrometre_accurate_through_driver_switches() {
    let dflt = CarParams::default();
    let ps = [
        CarParams {
            h_int: 1e-4,
            ..dflt
        },
        dflt,
    ];
    let mut s = ps.map(|p| CarState::initial(&p));
    let (mut switches, mut last): (usize, Option<Clip>) = (0, None);
    let worst = testing::worst_gap(40_000, |t| {
        let v_ref = if t < 25.0 { (2.68 * t).min(27.0) } else { 0.0 };
        let i = CarInputs {
            delta: 0.01,
            v_ref,
            f_hitch_x: -250.0,
            f_hitch_y: 0.0,
        };
        let positions = CAR.step_pair(&ps, &mut s, &i);
        let c = drive(&dflt, v_ref, s[1].u, s[1].int_err).clip();
        if last.is_some_and(|l| l != c) {
            switches += 1;
        }
        last = Some(c);
        positions
    });
    let b = s[1];
    eprintln!("car 0-60 ramp + brake, h_int 1 ms vs 0.1 ms: worst position difference {worst:.3e} m, {switches} clamp switches");
    assert!(switches >= 2, "the run must exercise the clamp: {switches}");
    assert!(worst < 1e-6, "{worst} m");
    assert!(b.u.abs() < 0.05, "braked to rest: {}", b.u);
}

#[test]
fn validate_names_the_parameter() {
    let d = CarParams::default();
    let cases: [(CarParams, &str); 12] = [
        (CarParams { m: 0.0, ..d }, "m"),
        (CarParams { iz: -1.0, ..d }, "Iz"),
        (CarParams { a1: f64::NAN, ..d }, "a1"),
        (CarParams { c_af: -1.0, ..d }, "C_af"),
        (
            CarParams {
                c_ar: f64::INFINITY,
                ..d
            },
            "C_ar",
        ),
        (CarParams { p_max: -1.0, ..d }, "P_max"),
        (CarParams { cda: -0.1, ..d }, "CdA"),
        (CarParams { u_min: 0.0, ..d }, "u_min"),
        (CarParams { grade: 1.6, ..d }, "grade"),
        (CarParams { h_int: 0.0, ..d }, "h_int"),
        (CarParams { h_int: 0.1, ..d }, "h_int"),
        (CarParams { v0: f64::NAN, ..d }, "v0"),
    ];
    testing::assert_names_the_parameter(cases, CarParams::validate);
}

#[test]
fn non_finite_is_an_error_naming_the_quantity() {
    let p = at_speed(10.0);
    let nan_force = CarInputs {
        f_hitch_x: f64::NAN,
        ..CarInputs::default()
    };
    // a blow-up: a force of 1e300 N overflows the state
    let huge = CarInputs {
        f_hitch_y: 1e300,
        ..CarInputs::default()
    };
    let states = ["x", "y", "psi", "vx", "vy", "r", "int_err"];
    CAR.assert_non_finite_is_named(&p, (&nan_force, "F_hitch_x"), f64::NAN, &huge, &states);
    let bad = CarState {
        r: f64::NAN,
        ..CarState::initial(&p)
    };
    assert!(step(&p, &bad, &CarInputs::default(), 1e-3).is_err());
}

/// `cargo test --release --lib physics::car -- --ignored --nocapture`
#[test]
#[ignore]
fn bench_step() {
    let i = CarInputs {
        delta: 0.02,
        v_ref: 20.0,
        f_hitch_x: -200.0,
        f_hitch_y: 10.0,
    };
    CAR.bench_step(&at_speed(20.0), &i);
}

/// Brakes from `v0` with v_ref = 0 and an external hitch force, for `t_end`; the lowest
/// speed and the state at the end.
fn stop_from(p: &CarParams, v0: f64, f_hitch_x: f64, t_end: f64) -> (f64, CarState) {
    let i = CarInputs {
        v_ref: 0.0,
        f_hitch_x,
        ..CarInputs::default()
    };
    let mut s = CarState {
        u: v0,
        ..CarState::initial(p)
    };
    let mut u_min = s.u;
    for _ in 0..(t_end / 1e-3).round() as usize {
        s = step(p, &s, &i, 1e-3).unwrap();
        u_min = u_min.min(s.u);
    }
    (u_min, s)
}

#[test]
fn braking_to_standstill_never_reverses_and_holds_the_car() {
    // spec §8.2: the brake opposes motion; at v_ref = 0 it holds the car, also against a
    // push from behind (the unbraked trailer) or a pull backwards below the brake force
    let p = CarParams::default();
    for f in [0.0, 800.0, -800.0] {
        let (u_min, s) = stop_from(&p, 10.0, f, 30.0);
        let (_, s_later) = stop_from(&p, 10.0, f, 60.0);
        let creep = (s_later.x - s.x) / 30.0;
        eprintln!(
            "F_hitch_x {f} N: lowest u {u_min:.2e} m/s, u(30 s) {:.2e} m/s, creep {creep:.2e} m/s, x {:.3} m",
            s.u, s.x
        );
        // with the hitch pulling backwards the brake creeps a little before the integral
        // has grown to hold it (u = u_brake·artanh(F/F_b)); it never reverses by more
        assert!(u_min > -2e-3, "rolled back: {u_min}");
        assert!(s.u.abs() < 1e-4, "held at standstill: u = {}", s.u);
        assert!(creep.abs() < 1e-5, "creep {creep} m/s");
    }
    // braking from speed is the full brake force, as before
    let o = outputs(
        &p,
        &CarState {
            u: 0.5,
            ..CarState::initial(&p)
        },
        &CarInputs::default(),
    );
    assert!(o.f_trac < 0.0 && o.f_trac > -p.f_brake_max);
}

#[test]
fn standstill_outputs_no_force_and_reverse_only_when_asked() {
    let p = CarParams::default();
    let rest = CarState::initial(&p);
    // wound brake integral at rest, v_ref = 0: no force (nothing to oppose), no reverse
    let wound = CarState {
        int_err: -2.0,
        ..rest
    };
    let o = outputs(&p, &wound, &CarInputs::default());
    assert_eq!(o.f_trac, 0.0);
    let s = step(&p, &wound, &CarInputs::default(), 1.0).unwrap();
    assert_eq!((s.u, s.x), (0.0, 0.0));
    // v_ref < 0: the reverse gear, traction backwards up to the traction limit
    let o = outputs(&p, &rest, &at_v_ref(-10.0));
    assert_eq!(o.f_trac, -p.f_trac_max);
}

#[test]
fn anti_windup_unwinds_at_once_on_overshoot_while_power_limited() {
    // issue 15 / spec §8.2: clipped at the power limit but the car above v_ref (e < 0): the
    // integral integrates e (unwinds); clipped with e > 0 it stays frozen
    let p = CarParams {
        f_trac0: 10_000.0,
        ..CarParams::default()
    };
    let s = CarState {
        u: 30.0,
        ..CarState::initial(&p)
    };
    let o = outputs(&p, &s, &at_v_ref(29.9));
    assert_eq!(o.f_trac, p.p_max / 30.0, "still power-limited");
    // e ≈ −0.1 m/s growing to −0.115 as the car accelerates on the power limit (≈ 1.5 m/s²)
    let s1 = step(&p, &s, &at_v_ref(29.9), 0.01).unwrap();
    assert!(
        (s1.int_err + 0.001075).abs() < 2e-6,
        "unwinds at e: {}",
        s1.int_err
    );
    let s2 = step(&p, &s, &at_v_ref(31.0), 0.01).unwrap();
    assert_eq!(
        s2.int_err, 0.0,
        "frozen while the error pushes into the limit"
    );
    // the brake limit likewise: pushed further (e < 0) frozen, e > 0 unwinds
    let pb = CarParams {
        f_trac0: -20_000.0,
        ..CarParams::default()
    };
    let s = CarState {
        u: 10.0,
        ..CarState::initial(&pb)
    };
    assert_eq!(step(&pb, &s, &at_v_ref(9.0), 0.01).unwrap().int_err, 0.0);
    assert!(step(&pb, &s, &at_v_ref(10.1), 0.01).unwrap().int_err > 0.0);
}

#[test]
fn step_outputs_is_step_then_outputs_to_the_bit() {
    // The driver accelerates, saturates, brakes and holds; the communication step of 2.5 ms
    // takes three sub-steps.
    let p = at_speed(8.0);
    for h in [1e-3, 2.5e-3] {
        testing::assert_fused_step_is_step_then_outputs(
            &p,
            CarState::initial(&p),
            (2000, h),
            |k| {
                let t = k as f64 * h;
                CarInputs {
                    delta: 0.05 * (0.9 * t).sin(),
                    v_ref: if t < 2.0 {
                        30.0
                    } else if t < 3.5 {
                        0.0
                    } else {
                        5.0
                    },
                    f_hitch_x: -400.0 * (2.1 * t).cos(),
                    f_hitch_y: 150.0 * (1.7 * t).sin(),
                }
            },
            step,
            outputs,
            step_outputs,
        );
    }
}
