use super::*;

const H_DEFAULT: f64 = 1.0e-3;

fn params() -> MotorParams {
    MotorParams::default()
}

fn drive(tau_cmd: f64, omega_wheel: f64) -> MotorInputs {
    MotorInputs {
        tau_cmd,
        enable: true,
        omega_wheel,
    }
}

/// Runs `n` steps of `h` with inputs held.
fn run(p: &MotorParams, x: &MotorState, u: &MotorInputs, h: f64, n: usize) -> MotorState {
    (0..n).fold(*x, |x, _| step(p, &x, u, h).expect("finite step"))
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn defaults_are_those_of_physics_md() {
    let p = params();
    assert_eq!(p.v_bat, 400.0);
    assert_eq!((p.r, p.l, p.k, p.b), (0.05, 1.0e-3, 0.5, 0.01));
    assert_eq!((p.n, p.eta, p.i_max, p.p_max), (4.0, 0.95, 450.0, 55_927.0));
    assert_eq!((p.tau_i, p.omega_declutch), (1.0e-3, 194.2));
    assert_eq!((p.e_bat, p.soc0, p.soc_limits_drive), (7.2e7, 0.9, false));
    assert!(p.validate().is_ok());
    let u = MotorInputs::default();
    assert_eq!((u.tau_cmd, u.enable, u.omega_wheel), (0.0, true, 0.0));
    // The regeneration fade constant is 2 m/s at the trailer's wheel radius.
    assert!((OMEGA_REGEN_FADE * 0.1905 - 2.0).abs() < 1e-3);
}

#[test]
fn validate_names_the_offending_parameter() {
    type Spoil = fn(&mut MotorParams);
    let cases: [(Spoil, &str); 22] = [
        (|p| p.v_bat = 0.0, "V_bat"),
        (|p| p.r = 0.0, "R"),
        (|p| p.r = f64::NAN, "R"),
        (|p| p.l = -1e-3, "L"),
        (|p| p.k = 0.0, "K"),
        (|p| p.b = -0.01, "B"),
        (|p| p.n = 0.0, "N"),
        (|p| p.eta = 0.0, "eta"),
        (|p| p.eta = 1.01, "eta"),
        (|p| p.i_max = 0.0, "I_max"),
        (|p| p.p_max = -1.0, "P_max"),
        (|p| p.p_max = f64::INFINITY, "P_max"),
        (|p| p.tau_i = 0.0, "tau_i"),
        (|p| p.omega_declutch = 0.0, "omega_declutch"),
        (|p| p.e_bat = 0.0, "E_bat"),
        (|p| p.soc0 = -0.1, "soc0"),
        (|p| p.soc0 = 1.1, "soc0"),
        (|p| p.soc0 = f64::NAN, "soc0"),
        (|p| p.v_bat = f64::NAN, "V_bat"),
        (|p| p.k = -0.5, "K"),
        (|p| p.n = f64::NEG_INFINITY, "N"),
        (|p| p.l = 0.0, "L"),
    ];
    for (spoil, name) in cases {
        let mut p = params();
        spoil(&mut p);
        let err = p.validate().expect_err(name);
        assert_eq!(err.name, name, "{err}");
    }
    // Edges that are allowed.
    let mut p = params();
    p.b = 0.0;
    p.eta = 1.0;
    p.soc0 = 0.0;
    assert!(p.validate().is_ok());
    p.soc0 = 1.0;
    assert!(p.validate().is_ok());
}

/// §7: at constant ω_wheel, τ_wheel → tau_cmd within the limits (motoring and
/// regenerating, either side of the power corner, inside the regeneration fade).
#[test]
fn tracks_the_demand_within_the_limits() {
    let p = params();
    for &omega in &[0.5, 5.0, 20.0, 62.0, 120.0, 180.0, 194.0] {
        let probe = outputs(&p, &MotorState::initial(&p), &drive(0.0, omega));
        let (top, bottom) = (probe.tau_available, probe.tau_regen_available);
        assert!(top > 0.0, "ω {omega}: nothing available");
        for &fraction in &[
            1.0, 0.999, 0.7, 0.3, 0.01, 0.0, -0.01, -0.3, -0.7, -0.999, -1.0,
        ] {
            let tau_cmd = if fraction >= 0.0 {
                fraction * top
            } else {
                fraction * bottom
            };
            let u = drive(tau_cmd, omega);
            // ≫ τ_i, and ≫ L/R for the demands that saturate the voltage on the way.
            let x = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 400);
            let y = outputs(&p, &x, &u);
            let tol = 1e-6 * tau_cmd.abs().max(1e-3);
            assert!(
                (y.tau_wheel - tau_cmd).abs() <= tol,
                "ω {omega}, cmd {tau_cmd}: τ_wheel {}",
                y.tau_wheel
            );
            // The state-based outputs describe the same instant after a step.
            assert_eq!(y.p_wheel, y.tau_wheel * omega);
            assert!(rel_err(y.omega_motor, p.n * omega) < 1e-15);
        }
    }
}

/// §7: a demand above the limit sits on tau_available: I_max below the power corner,
/// P_max/ω_m above it; and on tau_regen_available when braking.
#[test]
fn saturated_demand_sits_on_the_available_torque() {
    let p = params();
    let eta_n = p.n * p.eta;
    // Power corner at K·ω_m·I_max = P_max: ω_wheel ≈ 62.1 rad/s.
    for &(omega, power_limited) in &[
        (2.0, false),
        (20.0, false),
        (60.0, false),
        (70.0, true),
        (150.0, true),
        (194.0, true),
    ] {
        let omega_m = p.n * omega;
        let i_top = if power_limited {
            p.p_max / (p.k * omega_m)
        } else {
            p.i_max
        };
        let expected = eta_n * (p.k * i_top - p.b * omega_m);
        for &demand in &[1.0e4, 1.0e9] {
            let u = drive(demand, omega);
            let x = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 400);
            let y = outputs(&p, &x, &u);
            assert!(rel_err(y.tau_available, expected) < 1e-12, "ω {omega}");
            assert!(
                rel_err(y.tau_wheel, expected) < 1e-9,
                "ω {omega}: {}",
                y.tau_wheel
            );
            assert!(rel_err(y.i, i_top) < 1e-9);
        }
        // Braking: the faded current window, or u_a ≥ 0 (i ≥ −K·ω_m/R) if that binds first.
        let u = drive(-1.0e6, omega);
        // ≫ L/R: at low speed u_a = 0 binds and the armature time constant governs.
        let x = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 1000);
        let y = outputs(&p, &x, &u);
        let fade = regen_fade(omega);
        let i_window = (1.0 - fade) * p.b * omega_m / p.k - fade * i_top;
        let i_bottom = i_window.max(-p.k * omega_m / p.r);
        let expected_regen = -p.n * (p.k * i_bottom - p.b * omega_m) / p.eta;
        assert!(
            rel_err(y.tau_regen_available, expected_regen) < 1e-12,
            "ω {omega}"
        );
        assert!(
            rel_err(-y.tau_wheel, expected_regen) < 1e-9,
            "ω {omega}: {}",
            y.tau_wheel
        );
    }
}

/// Voltage limit in steady state (needs a weaker battery than the default, with which the
/// power limit always binds first): tau_available = N·η·(K·(V_bat − K·ω_m)/R − B·ω_m).
#[test]
fn voltage_limits_the_available_torque_near_the_no_load_speed() {
    let p = MotorParams {
        v_bat: 300.0,
        p_max: 1.0e6,
        ..params()
    };
    let omega = 145.0; // K·ω_m = 290 V, (V_bat − K·ω_m)/R = 200 A < I_max
    let omega_m = p.n * omega;
    let i_voltage = (p.v_bat - p.k * omega_m) / p.r;
    let expected = p.n * p.eta * (p.k * i_voltage - p.b * omega_m);
    let u = drive(1.0e4, omega);
    let x = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 1000); // 50 L/R
    let y = outputs(&p, &x, &u);
    assert!(rel_err(y.tau_available, expected) < 1e-12);
    assert!(
        rel_err(y.tau_wheel, expected) < 1e-9,
        "{} vs {expected}",
        y.tau_wheel
    );
    assert_eq!(y.u_a, p.v_bat);
    // Regeneration at low speed is limited by u_a ≥ 0: i ≥ −K·ω_m/R.
    let p = params();
    let omega = 12.0; // above the fade; K·ω_m/R = 480 A > I_max → current limit
    let u = drive(-1.0e4, omega);
    let y = outputs(
        &p,
        &run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 400),
        &u,
    );
    assert!(rel_err(y.i, -p.i_max) < 1e-9);
    let p = MotorParams { r: 0.2, ..params() }; // K·ω_m/R = 120 A < I_max → voltage limit
    let y = outputs(
        &p,
        &run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 400),
        &u,
    );
    assert!(rel_err(y.i, -p.k * p.n * omega / p.r) < 1e-9, "{}", y.i);
    assert!(y.u_a.abs() < 1e-9);
    assert!(rel_err(y.tau_regen_available, -y.tau_wheel) < 1e-9);
}

/// §3: regeneration fades linearly to nothing below OMEGA_REGEN_FADE. With the default
/// R the chopper's u_a ≥ 0 bound (i ≥ −K·ω_m/R) already binds first at low speed, so the
/// fade is shown with a smaller R, where only the fade keeps regeneration from the
/// current limit at a crawl.
#[test]
fn regeneration_fades_at_low_speed() {
    let p = MotorParams {
        r: 0.01,
        ..params()
    };
    let regen_at =
        |omega: f64| outputs(&p, &MotorState::initial(&p), &drive(0.0, omega)).tau_regen_available;
    // Full regeneration (current limit) from OMEGA_REGEN_FADE up.
    let full = |omega: f64| p.n * (p.k * p.i_max + p.b * p.n * omega) / p.eta;
    assert!(rel_err(regen_at(OMEGA_REGEN_FADE), full(OMEGA_REGEN_FADE)) < 1e-12);
    assert!(rel_err(regen_at(20.0), full(20.0)) < 1e-12);
    assert!(regen_at(1e-9) < 1e-6);
    // Half-way down the fade: half the regenerative wheel torque.
    let omega = 0.5 * OMEGA_REGEN_FADE;
    assert!(rel_err(regen_at(omega), 0.5 * full(omega)) < 1e-12);
    let mut previous = 0.0;
    for k in 1..=20 {
        let now = regen_at(k as f64 * OMEGA_REGEN_FADE / 20.0);
        assert!(now > previous);
        previous = now;
    }
    // A braking demand at 1 m/s gets the faded torque, no more.
    let u = drive(-1.0e4, omega);
    let y = outputs(
        &p,
        &run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 2000),
        &u,
    );
    assert!(
        rel_err(-y.tau_wheel, 0.5 * full(omega)) < 1e-9,
        "{}",
        y.tau_wheel
    );
    // Defaults: regeneration is at most the faded window and vanishes at rest.
    let d = params();
    let y = outputs(&d, &MotorState::initial(&d), &drive(0.0, omega));
    let omega_m = d.n * omega;
    let faded = 0.5 * d.n * (d.k * d.i_max + d.b * omega_m) / d.eta;
    let voltage = d.n * (d.k * d.k * omega_m / d.r + d.b * omega_m) / d.eta;
    assert!(rel_err(y.tau_regen_available, faded.min(voltage)) < 1e-12);
}

/// §7: K·ω_m·|i| ≤ P_max and |i| ≤ I_max always — every 0.1 ms over a sweep of speeds
/// and demands that jump around, including right after each input change.
#[test]
fn current_and_power_limits_hold_at_every_instant() {
    let p = params();
    let mut x = MotorState::initial(&p);
    let demands = [1.0e5, -1.0e5, 300.0, -900.0, 0.0, 2.0e3, -2.0e3];
    let mut checked = 0;
    let mut max_power = 0.0_f64;
    for k in 0..400 {
        let omega = 0.3 + 193.5 * (0.5 - 0.5 * (k as f64 * 0.05).cos()); // 0.3 … 193.8
        let u = drive(demands[k % demands.len()], omega);
        x = step(&p, &x, &u, 0.0).unwrap(); // the instant the inputs change
        for _ in 0..30 {
            let omega_m = p.n * omega;
            assert!(x.i.abs() <= p.i_max, "{}", x.i);
            let power = p.k * omega_m * x.i.abs();
            assert!(power <= p.p_max * (1.0 + 1e-12), "{power} at ω {omega}");
            max_power = max_power.max(power);
            let y = outputs(&p, &x, &u);
            assert!(y.tau_available >= 0.0 && y.tau_regen_available >= 0.0);
            assert!(y.tau_wheel <= y.tau_available * (1.0 + 1e-12) + 1e-12);
            x = step(&p, &x, &u, 1.0e-4).unwrap();
            checked += 1;
        }
    }
    assert_eq!(checked, 12_000);
    // The sweep does press against the power limit.
    assert!(max_power > 0.999 * p.p_max, "{max_power}");
}

/// §7: enable = false gives exactly zero torque and current, at once, and no drag.
#[test]
fn disabled_drive_gives_exactly_zero() {
    let p = params();
    let x = run(
        &p,
        &MotorState::initial(&p),
        &drive(800.0, 30.0),
        H_DEFAULT,
        50,
    );
    assert!(x.i > 400.0);
    let off = MotorInputs {
        tau_cmd: 800.0,
        enable: false,
        omega_wheel: 30.0,
    };
    let y = outputs(&p, &x, &off);
    assert_eq!(
        (y.tau_wheel, y.tau_available, y.tau_regen_available),
        (0.0, 0.0, 0.0)
    );
    let x_off = step(&p, &x, &off, H_DEFAULT).unwrap();
    // Field energy ½·L·i² is returned to the battery when the current is cut.
    assert!(rel_err(x.e_elec - x_off.e_elec, 0.5 * p.l * x.i * x.i) < 1e-9);
    let x_off = run(&p, &x_off, &off, H_DEFAULT, 100);
    let y = outputs(&p, &x_off, &off);
    for value in [
        y.tau_wheel,
        y.i,
        y.u_a,
        y.p_elec,
        y.p_mech,
        y.p_wheel,
        y.omega_motor,
    ] {
        assert_eq!(value, 0.0);
    }
    assert_eq!(y.tau_available, 0.0);
    // Re-enabling starts from zero current.
    let back = step(&p, &x_off, &drive(800.0, 30.0), 1e-4).unwrap();
    assert!(back.i > 0.0 && back.i < 100.0);
}

/// §3: declutches above omega_declutch, stays out until below 0.95·omega_declutch.
#[test]
fn declutch_has_hysteresis() {
    let p = params();
    let torque_at = |x: &MotorState, omega: f64| -> (MotorState, f64) {
        let u = drive(200.0, omega);
        let x = run(&p, x, &u, H_DEFAULT, 30);
        (x, outputs(&p, &x, &u).tau_wheel)
    };
    let x = MotorState::initial(&p);
    let (x, t) = torque_at(&x, 190.0);
    assert!(x.engaged && rel_err(t, 200.0) < 1e-6);
    let (x, t) = torque_at(&x, 194.2); // at the threshold: still engaged
    assert!(x.engaged && rel_err(t, 200.0) < 1e-6);
    let (x, t) = torque_at(&x, 194.3);
    assert!(!x.engaged && t == 0.0 && x.i == 0.0);
    let (x, t) = torque_at(&x, 190.0); // inside the hysteresis band
    assert!(!x.engaged && t == 0.0);
    let (x, t) = torque_at(&x, 0.95 * 194.2 + 0.01);
    assert!(!x.engaged && t == 0.0);
    let (x, t) = torque_at(&x, 0.95 * 194.2 - 0.01);
    assert!(x.engaged && rel_err(t, 200.0) < 1e-6);
    // The instant the speed crosses the threshold the torque output drops.
    let y = outputs(&p, &x, &drive(200.0, 195.0));
    assert_eq!((y.tau_wheel, y.tau_available), (0.0, 0.0));
}

/// §3: a one-way chopper cannot hold current in reverse: declutched at ω_wheel ≤ 0,
/// engaged again as soon as the wheel turns forward (no hysteresis there).
#[test]
fn declutches_at_standstill_and_in_reverse() {
    let p = params();
    for omega in [0.0, -1e-9, -5.0] {
        let u = drive(500.0, omega);
        let x = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 10);
        let y = outputs(&p, &x, &u);
        assert_eq!(
            (x.i, y.tau_wheel, y.tau_available, y.tau_regen_available),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert!(x.engaged); // the speed latch only concerns overspeed
        let u = drive(500.0, 0.01);
        let y = outputs(&p, &run(&p, &x, &u, H_DEFAULT, 20), &u);
        assert!(rel_err(y.tau_wheel, 500.0) < 1e-6);
    }
    // Back-EMF protection: with omega_declutch above the no-load speed the cap acts.
    let p = MotorParams {
        omega_declutch: 300.0,
        ..params()
    };
    let x = run(
        &p,
        &MotorState::initial(&p),
        &drive(100.0, 201.0),
        H_DEFAULT,
        5,
    );
    assert!(!x.engaged && x.i == 0.0);
}

/// §3: soc = soc0 − E_elec/E_bat; with soc_limits_drive the drive declutches at SOC 0.
#[test]
fn state_of_charge_and_its_optional_cut_off() {
    for limits in [false, true] {
        let p = MotorParams {
            soc0: 0.001,
            e_bat: 2.0e4,
            soc_limits_drive: limits,
            ..params()
        };
        let u = drive(800.0, 50.0); // ≈ 40 kW: 20 J of charge go in < 1 ms
        let mut x = MotorState::initial(&p);
        for _ in 0..100 {
            x = step(&p, &x, &u, H_DEFAULT).unwrap();
        }
        let y = outputs(&p, &x, &u);
        assert!(rel_err(y.soc, p.soc0 - x.e_elec / p.e_bat) < 1e-15);
        if limits {
            assert!(y.soc <= 0.0 && y.soc > -0.01, "{}", y.soc);
            assert_eq!((x.i, y.tau_wheel), (0.0, 0.0));
        } else {
            assert!(y.soc < -0.1);
            assert!(rel_err(y.tau_wheel, 800.0) < 1e-6);
        }
    }
}

/// §7 energy oracle over a 2 s run whose demand and speed change every step (tracking,
/// both voltage saturations, current and power limits, regeneration, fade, clutch
/// toggling): E_elec = ∫P_shaft + ∫R·i² + ∫B·ω_m² + ½·L·(i² − i0²), with P_shaft from
/// P_wheel (÷η motoring, ×η regenerating). The right side is a composite Simpson rule on
/// 32 sub-steps of each step (sampled through `step` and `outputs`), independent of the
/// closed-form ∫u_a·i the model keeps.
#[test]
fn energy_balance_holds_over_a_varying_run() {
    let p = params();
    let h = H_DEFAULT;
    let m = 32;
    let mut x = MotorState::initial(&p);
    let (mut int_shaft, mut int_ohmic, mut int_friction) = (0.0, 0.0, 0.0);
    let mut gross = 0.0;
    let i_initial = x.i;
    for k in 0..2000 {
        let t = k as f64 * h;
        let omega = 2.0 + 96.0 * (1.0 - (0.8 * t).cos()) + 8.0 * (37.0 * t).sin();
        let tau_cmd = match (k / 50) % 8 {
            0 => 600.0 * (25.0 * t).sin(),
            1 => 5.0e3,
            2 => -5.0e3,
            3 => 150.0,
            4 => -400.0 + 800.0 * ((k % 7) as f64 / 6.0),
            5 => 2.0e3 * (-1.0f64).powi(k / 3),
            6 => 0.0,
            _ => -1.0e3,
        };
        let enable = !(1400..1430).contains(&k);
        let omega = if (1700..1720).contains(&k) {
            0.5
        } else {
            omega
        };
        let u = MotorInputs {
            tau_cmd,
            enable,
            omega_wheel: omega,
        };
        x = step(&p, &x, &u, 0.0).unwrap(); // right limit at the step's start
        let mut samples = Vec::with_capacity(m + 1);
        samples.push(x);
        for _ in 0..m {
            x = step(&p, &x, &u, h / m as f64).unwrap();
            samples.push(x);
        }
        for (j, s) in samples.iter().enumerate() {
            let weight = if j == 0 || j == m {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let w = weight * (h / m as f64) / 3.0;
            let y = outputs(&p, s, &u);
            let p_shaft = if y.p_wheel >= 0.0 {
                y.p_wheel / p.eta
            } else {
                y.p_wheel * p.eta
            };
            int_shaft += w * p_shaft;
            int_ohmic += w * p.r * y.i * y.i;
            int_friction += w * p.b * y.omega_motor * y.omega_motor;
            gross += w * y.p_elec.abs();
        }
    }
    let magnetic = 0.5 * p.l * (x.i * x.i - i_initial * i_initial);
    let rhs = int_shaft + int_ohmic + int_friction + magnetic;
    let err = (x.e_elec - rhs).abs() / x.e_elec.abs();
    eprintln!(
        "E_elec {} J, gross {gross} J, relative error {err:e}",
        x.e_elec
    );
    assert!(x.e_elec > 1.0e3, "the run does work: {}", x.e_elec);
    assert!(gross > 1.5 * x.e_elec, "the run regenerates too");
    assert!(err < 1e-6, "E_elec {} vs {rhs}: relative {err:e}", x.e_elec);
}

/// Piecewise-constant inputs on a 10 ms grid, run at h = 0.1 ms, 1 ms and 10 ms: the
/// solution is exact, so the states at the common 10 ms points agree to rounding. Bound
/// stated: |Δi| ≤ 1e-10 A, |Δu_a| ≤ 1e-10 V, |ΔE_elec| ≤ 1e-12·max(|E_elec|, 1 J)
/// (observed: 2.3e-13 A, 1.7e-13 V, 4.5e-15 relative).
/// Includes voltage saturation switching inside a step, both ways.
#[test]
fn result_does_not_depend_on_the_step_size() {
    struct Case {
        params: MotorParams,
        blocks: Vec<MotorInputs>,
    }
    let d = params();
    let weak = MotorParams {
        v_bat: 300.0,
        p_max: 1.0e6,
        ..params()
    };
    let on = |tau_cmd, omega_wheel| MotorInputs {
        tau_cmd,
        enable: true,
        omega_wheel,
    };
    let cases = [
        // Near the no-load speed: a step demand saturates V_bat at once, tracking resumes
        // ≈ 7 ms later, inside a 10 ms step; dropping it saturates at 0 V mid-step.
        Case {
            params: d,
            blocks: vec![
                on(0.0, 190.0),
                on(1.0e4, 190.0),
                on(1.0e4, 190.0),
                on(0.0, 190.0),
                on(-1.0e4, 190.0),
                on(1.0e4, 192.0),
                on(200.0, 191.0),
                on(-1.0e4, 60.0),
                on(1.0e4, 60.0),
                on(-1.0e4, 8.0),
                on(-1.0e4, 5.0),
                on(0.0, 5.0),
                MotorInputs {
                    tau_cmd: 500.0,
                    enable: false,
                    omega_wheel: 50.0,
                },
                on(500.0, 50.0),
                on(500.0, 195.0),
                on(500.0, 180.0),
            ],
        },
        // Weak battery: tracking runs into V_bat inside a step and stays there.
        Case {
            params: weak,
            blocks: vec![
                on(1.0e4, 40.0),
                on(1.0e4, 145.0),
                on(0.6e3, 145.0),
                on(1.0e4, 140.0),
                on(-1.0e4, 140.0),
                on(1.0e4, 100.0),
            ],
        },
    ];
    let mut saturated_mid_step = 0;
    for case in &cases {
        let p = &case.params;
        let mut runs: Vec<Vec<MotorState>> = Vec::new();
        for &n_per_block in &[100usize, 10, 1] {
            let h = 10.0e-3 / n_per_block as f64;
            let mut x = MotorState::initial(p);
            let mut at_block_ends = Vec::new();
            for u in &case.blocks {
                x = run(p, &x, u, h, n_per_block);
                at_block_ends.push(x);
            }
            runs.push(at_block_ends);
        }
        for run_h in &runs[1..] {
            for (a, b) in runs[0].iter().zip(run_h) {
                assert!((a.i - b.i).abs() <= 1e-10, "{} vs {}", a.i, b.i);
                assert!((a.u_a - b.u_a).abs() <= 1e-10, "{} vs {}", a.u_a, b.u_a);
                let e_tol = 1e-12 * a.e_elec.abs().max(1.0);
                assert!(
                    (a.e_elec - b.e_elec).abs() <= e_tol,
                    "{} vs {}",
                    a.e_elec,
                    b.e_elec
                );
                assert_eq!(a.engaged, b.engaged);
            }
        }
        // Count 10 ms blocks in which the voltage changes mode between saturated and not:
        // seen at 0.1 ms resolution.
        let mut x = MotorState::initial(p);
        for u in &case.blocks {
            let mut saturated = Vec::new();
            for _ in 0..100 {
                x = step(p, &x, u, 1e-4).unwrap();
                saturated.push(x.u_a == p.v_bat || (x.u_a == 0.0 && x.i != 0.0));
            }
            if saturated.iter().any(|&s| s) && saturated.iter().any(|&s| !s) {
                saturated_mid_step += 1;
            }
        }
    }
    assert!(saturated_mid_step >= 4, "{saturated_mid_step}");
}

/// The analytic pieces against a brute-force RK4 solution (1 µs) of the one ODE
/// L·di/dt = clamp(u_req(i), 0, V_bat) − R·i − K·ω_m, dE/dt = u_a·i.
#[test]
fn matches_a_brute_force_solution_of_the_switched_ode() {
    fn reference(p: &MotorParams, x: &MotorState, u: &MotorInputs, t_end: f64) -> (f64, f64) {
        let start = step(p, x, u, 0.0).unwrap();
        let op = OperatingPoint::new(p, &start, u);
        let rate = |i: f64| {
            let u_a = op.required_voltage(i).max(0.0).min(p.v_bat);
            ((u_a - p.r * i - op.back_emf) / p.l, u_a * i)
        };
        let n = (t_end / 1e-7).round() as usize;
        let dt = t_end / n as f64;
        let (mut i, mut e) = (start.i, start.e_elec);
        for _ in 0..n {
            let (k1, q1) = rate(i);
            let (k2, q2) = rate(i + 0.5 * dt * k1);
            let (k3, q3) = rate(i + 0.5 * dt * k2);
            let (k4, q4) = rate(i + dt * k3);
            i += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            e += dt / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
        }
        (i, e)
    }
    let d = params();
    let weak = MotorParams {
        v_bat: 300.0,
        p_max: 1.0e6,
        ..params()
    };
    let slow_loop = MotorParams {
        tau_i: 0.1e-3,
        ..params()
    }; // R < L/τ_i more so
    let fast_r = MotorParams { r: 2.0, ..params() }; // slope R − L/τ_i > 0
    let scenarios = [
        (d, 0.0, 1.0e4, 190.0),
        (d, 1.0e4, 0.0, 190.0),
        (d, 1.0e4, -1.0e4, 120.0),
        (d, 0.0, -1.0e4, 5.0),
        (d, -1.0e4, 1.0e4, 30.0),
        (weak, 0.0, 1.0e4, 145.0),
        (weak, 1.0e4, 300.0, 140.0),
        (slow_loop, 0.0, 1.0e4, 150.0),
        (fast_r, 0.0, 1.0e4, 100.0),
        (fast_r, 1.0e4, -1.0e4, 100.0),
    ];
    for (p, tau_before, tau_after, omega) in scenarios {
        let x0 = run(
            &p,
            &MotorState::initial(&p),
            &drive(tau_before, omega),
            1e-3,
            100,
        );
        let u = drive(tau_after, omega);
        let t_end = 0.03;
        let (i_ref, e_ref) = reference(&p, &x0, &u, t_end);
        let x = run(&p, &x0, &u, 1e-3, 30);
        // Observed: |Δi| ≈ 1e-10 A, ΔE ≈ 3e-8 relative where a kink of u_a limits RK4.
        assert!((x.i - i_ref).abs() < 1e-8, "{p:?}: i {} vs {i_ref}", x.i);
        let de = (x.e_elec - x0.e_elec, e_ref - x0.e_elec);
        assert!(
            (de.0 - de.1).abs() < 1e-7 * de.1.abs().max(0.01),
            "{p:?}: ΔE {de:?}"
        );
    }
}

/// A non-finite input, state or step size is refused, named, and no state is produced.
#[test]
fn non_finite_values_are_refused_by_name() {
    let p = params();
    let x = MotorState::initial(&p);
    let u = drive(100.0, 50.0);
    let what = |r: Result<MotorState, NonFinite>| r.unwrap_err().what;
    assert_eq!(
        what(step(
            &p,
            &x,
            &MotorInputs {
                tau_cmd: f64::NAN,
                ..u
            },
            1e-3
        )),
        "tau_cmd"
    );
    assert_eq!(
        what(step(
            &p,
            &x,
            &MotorInputs {
                omega_wheel: f64::NAN,
                ..u
            },
            1e-3
        )),
        "omega_wheel"
    );
    assert_eq!(
        what(step(
            &p,
            &x,
            &MotorInputs {
                tau_cmd: f64::INFINITY,
                ..u
            },
            1e-3
        )),
        "tau_cmd"
    );
    assert_eq!(
        what(step(&p, &MotorState { i: f64::NAN, ..x }, &u, 1e-3)),
        "i"
    );
    assert_eq!(
        what(step(
            &p,
            &MotorState {
                e_elec: f64::NAN,
                ..x
            },
            &u,
            1e-3
        )),
        "E_elec"
    );
    assert_eq!(what(step(&p, &x, &u, f64::NAN)), "h");
    assert_eq!(what(step(&p, &x, &u, -1e-3)), "h");
    // outputs() with a NaN speed does not panic and reports the drive declutched.
    let y = outputs(
        &p,
        &x,
        &MotorInputs {
            omega_wheel: f64::NAN,
            ..u
        },
    );
    assert_eq!(y.tau_wheel, 0.0);
}

/// Any positive h works, from tiny to far beyond every time constant.
#[test]
fn any_positive_step_size_is_stable() {
    let p = params();
    let u = drive(700.0, 80.0);
    let reference = run(&p, &MotorState::initial(&p), &u, 1e-3, 10_000);
    for h in [1e-9, 3.7e-5, 0.1, 10.0] {
        let x = run(
            &p,
            &MotorState::initial(&p),
            &u,
            h,
            (10.0 / h).min(100.0) as usize,
        );
        if h >= 0.1 {
            assert!(
                rel_err(x.i, reference.i) < 1e-12,
                "h {h}: {} vs {}",
                x.i,
                reference.i
            );
        } else {
            assert!(x.i.is_finite() && x.i > 0.0 && x.i <= reference.i);
        }
    }
    // The steady electrical power is u_a·i, integrated exactly over one huge step.
    let x = step(&p, &reference, &u, 100.0).unwrap();
    let y = outputs(&p, &x, &u);
    assert!(rel_err(x.e_elec - reference.e_elec, 100.0 * y.p_elec) < 1e-12);
}

/// The state (de)serialises exactly, as the FMU state needs.
#[test]
fn state_round_trips_through_serde() {
    let p = params();
    let x = run(&p, &MotorState::initial(&p), &drive(321.0, 77.7), 1e-3, 7);
    let bytes = postcard::to_stdvec(&x).unwrap();
    let back: MotorState = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back, x);
    assert_eq!(
        step(&p, &back, &drive(1.0, 2.0), 1e-3),
        step(&p, &x, &drive(1.0, 2.0), 1e-3)
    );
}

/// Timing: `cargo test --release --lib physics::motor -- --ignored --nocapture`.
#[test]
#[ignore]
fn bench_step_at_one_millisecond() {
    use std::hint::black_box;
    let p = params();
    let mut x = MotorState::initial(&p);
    let n = 5_000_000;
    let start = std::time::Instant::now();
    for k in 0..n {
        let tau_cmd = if (k / 20) % 2 == 0 { 900.0 } else { -300.0 };
        let u = drive(black_box(tau_cmd), black_box(150.0 + (k % 40) as f64));
        x = step(black_box(&p), &x, &u, black_box(1e-3)).unwrap();
    }
    let ns = start.elapsed().as_nanos() as f64 / n as f64;
    black_box(x);
    println!("step at h = 1 ms: {ns:.1} ns");
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        let u = drive(500.0, black_box(150.0 + (k % 40) as f64));
        acc += outputs(black_box(&p), &x, &u).tau_wheel;
    }
    black_box(acc);
    println!(
        "outputs: {:.1} ns",
        start.elapsed().as_nanos() as f64 / n as f64
    );
    let start = std::time::Instant::now();
    for _ in 0..n {
        let u = drive(black_box(500.0), black_box(150.0));
        x = step(black_box(&p), &x, &u, black_box(1e-3)).unwrap();
    }
    println!(
        "steady step: {:.1} ns",
        start.elapsed().as_nanos() as f64 / n as f64
    );
}

/// spec §3: the current starts at `i0`; a start trimmed to the steady current of the torque
/// demand is steady from the first step, an untrimmed one rises through τ_i.
#[test]
fn a_start_at_the_steady_current_i0_has_no_initial_transient() {
    let p = params();
    let u = drive(300.0, 50.0);
    let steady = run(&p, &MotorState::initial(&p), &u, H_DEFAULT, 200).i;
    assert!(steady > 100.0, "a demand that needs current: {steady} A");
    let trimmed = MotorParams { i0: steady, ..p };
    trimmed.validate().unwrap();
    let x0 = MotorState::initial(&trimmed);
    assert_eq!(x0.i, steady);
    let first = step(&trimmed, &x0, &u, H_DEFAULT).unwrap();
    assert!(rel_err(first.i, steady) < 1e-9, "{} vs {steady}", first.i);
    let untrimmed = step(&p, &MotorState::initial(&p), &u, H_DEFAULT).unwrap();
    assert!(
        rel_err(untrimmed.i, steady) > 0.3,
        "the test must be able to fail"
    );
}

#[test]
fn an_initial_current_beyond_the_limit_is_refused_naming_i0() {
    let p = MotorParams {
        i0: 451.0,
        ..params()
    };
    assert_eq!(p.validate().unwrap_err().name, "i0");
    let p = MotorParams {
        i0: -450.0,
        ..params()
    };
    p.validate().unwrap();
}

/// `step_outputs` is `step` then `outputs` to the bit, through tracking, saturation,
/// regeneration, declutching and the step that empties the battery (where the operating point
/// of the step no longer serves the outputs).
#[test]
fn step_outputs_is_step_then_outputs_to_the_bit() {
    let p = MotorParams {
        soc0: 0.002,
        e_bat: 2.0e5,
        soc_limits_drive: true,
        ..params()
    };
    let mut x = MotorState::initial(&p);
    let mut emptied = false;
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let u = MotorInputs {
            tau_cmd: 900.0 * (7.0 * t).sin(),
            enable: k % 700 < 650,
            omega_wheel: 120.0 * (1.3 * t).sin() + 20.0,
        };
        let (a, ya) = step_outputs(&p, &x, &u, H_DEFAULT).unwrap();
        let b = step(&p, &x, &u, H_DEFAULT).unwrap();
        let yb = outputs(&p, &b, &u);
        assert_eq!(format!("{a:?} {ya:?}"), format!("{b:?} {yb:?}"), "step {k}");
        emptied |= charge_left(&p, &x) && !charge_left(&p, &a);
        x = a;
    }
    assert!(emptied, "the run never emptied the battery");
}
