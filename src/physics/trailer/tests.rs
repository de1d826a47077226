use super::*;
use crate::physics::planar::testing::{self, Model};

const TRAILER: Model<TrailerParams, TrailerInputs, TrailerState> =
    Model::new("trailer", TrailerState::initial, step, H_INT_DEFAULT);

/// The default trailer starting at `v0`.
fn at_speed(v0: f64) -> TrailerParams {
    TrailerParams {
        v0,
        ..TrailerParams::default()
    }
}

#[test]
fn defaults_are_valid() {
    TrailerParams::default().validate().unwrap();
    assert!((TrailerParams::default().m_x() - (1500.0 + 1.3 / 0.1905f64.powi(2))).abs() < 1e-9);
}

#[test]
fn road_load_reproduces_table_2_at_55_mph() {
    let loaded = TrailerParams::default();
    let unloaded = TrailerParams {
        m: 1000.0,
        iz: 1053.0,
        ..loaded
    };
    let v55 = 55.0 * 0.44704; // 24.5872 m/s
    assert!(
        (road_load(&loaded, v55) - 255.965).abs() < 1e-3,
        "{}",
        road_load(&loaded, v55)
    );
    assert!(
        (road_load(&unloaded, v55) - 206.91).abs() < 1e-2,
        "{}",
        road_load(&unloaded, v55)
    );
    assert_eq!(road_load(&loaded, 0.0), 0.0);
    assert!(
        (road_load(&loaded, -v55) + 255.965).abs() < 1e-3,
        "odd in u on the flat"
    );
    let up = TrailerParams {
        grade: 0.05f64.atan(),
        ..loaded
    };
    assert!(road_load(&up, 0.0) > 0.0);
}

#[test]
fn coast_down_matches_road_load_deceleration() {
    let p = at_speed(25.0);
    let s0 = TrailerState::initial(&p);
    let i = TrailerInputs::default();
    let o = outputs(&p, &s0, &i);
    let expect = -road_load(&p, 25.0) / p.m_x();
    assert!((o.ax - expect).abs() < 1e-12, "ax {} vs {expect}", o.ax);
    let s1 = step(&p, &s0, &i, 1e-3).unwrap();
    assert!(((s1.u - s0.u) / 1e-3 - expect).abs() < 1e-6);
    assert_eq!(o.f_drive, 0.0);
    // over 20 s against the closed form of u̇ = −(c0 + c2 u²)/m_x (tanh(u/0.1) = 1 here):
    // u(t) = √(c0/c2)·tan(atan(u0·√(c2/c0)) − t·√(c0·c2)/m_x)
    let c0 = p.crr * p.m * G;
    let c2 = 0.5 * p.rho * p.cd * p.area;
    let s = TRAILER.run(&p, s0, &i, 1e-3, 20.0);
    let exact = (c0 / c2).sqrt()
        * ((25.0 * (c2 / c0).sqrt()).atan() - 20.0 * (c0 * c2).sqrt() / p.m_x()).tan();
    eprintln!(
        "coast-down 25 m/s, 20 s: u = {:.9} vs exact {exact:.9}",
        s.u
    );
    assert!((s.u - exact).abs() < 1e-9, "{} vs {exact}", s.u);
    assert!(s.y == 0.0 && s.psi == 0.0);
}

#[test]
fn drive_force_saturates_at_mu_w_f() {
    let p = at_speed(10.0);
    let s = TrailerState::initial(&p);
    let f_rr = road_load(&p, 10.0) - 0.5 * p.rho * p.cd * p.area * 100.0;
    let pitch = |f_d: f64| (p.m * G * p.b - p.h * (f_d - f_rr)) / (p.a + p.b);
    let fmax_formula = p.mu * (p.m * G * p.b + p.h * f_rr) / (p.a + p.b + p.mu * p.h);
    let at_tau = |tau_wheel: f64| {
        let i = TrailerInputs {
            tau_wheel,
            ..TrailerInputs::default()
        };
        outputs(&p, &s, &i)
    };
    // saturated driving
    let o = at_tau(5000.0);
    eprintln!(
        "F_drive_max {:.3} N, W_front at the limit {:.3} N",
        o.f_drive_max, o.w_front
    );
    assert_eq!(
        o.f_drive, o.f_drive_max,
        "saturated F_drive equals F_drive_max"
    );
    assert!((o.f_drive - p.mu * o.w_front).abs() < 1e-9);
    assert!(
        (o.w_front - pitch(o.f_drive)).abs() < 1e-9,
        "pitch balance holds at the limit"
    );
    assert!((o.f_drive_max - fmax_formula).abs() < 1e-9);
    // F_drive_max does not depend on the torque
    for tau in [-3000.0, 0.0, 100.0, 5000.0] {
        let o2 = at_tau(tau);
        assert_eq!(o2.f_drive_max, o.f_drive_max);
    }
    // saturated braking: F_d = −μ W_f, the braking load transfer raises W_f
    let o = at_tau(-5000.0);
    assert!((o.f_drive + p.mu * o.w_front).abs() < 1e-9);
    assert!((o.w_front - pitch(o.f_drive)).abs() < 1e-9);
    assert!(o.w_front > pitch(0.0));
    // unsaturated: F_d = τ/r_w, W_f from the pitch balance
    let o = at_tau(500.0);
    assert!(
        (o.f_drive - 500.0 / p.r_w).abs() < 1e-9 && (o.w_front - pitch(o.f_drive)).abs() < 1e-9
    );
    // continuous and within the friction circle over a sweep of torque
    let mut prev: Option<f64> = None;
    for k in -4000..=4000 {
        let tau = k as f64 * 0.5;
        let o = at_tau(tau);
        assert!(o.f_drive.abs() <= p.mu * o.w_front + 1e-9);
        assert!((0.0..=p.m * G).contains(&o.w_front));
        if let Some(q) = prev {
            assert!(
                (o.f_drive - q).abs() <= 0.5 / p.r_w + 1e-9,
                "jump at tau {tau}"
            );
        }
        prev = Some(o.f_drive);
    }
    // ax uses the saturated force
    let o = at_tau(5000.0);
    assert!((o.ax - (o.f_drive - road_load(&p, 10.0)) / p.m_x()).abs() < 1e-12);
}

#[test]
fn wet_road_limit_is_lower() {
    let dry = at_speed(10.0);
    let wet = TrailerParams { mu: 0.5, ..dry };
    let i = TrailerInputs {
        tau_wheel: 5000.0,
        ..TrailerInputs::default()
    };
    let od = outputs(&dry, &TrailerState::initial(&dry), &i);
    let ow = outputs(&wet, &TrailerState::initial(&wet), &i);
    assert!(ow.f_drive < od.f_drive && ow.f_drive == ow.f_drive_max);
}

#[test]
fn goes_exactly_straight_without_steer_or_side_force() {
    let p = TrailerParams::default();
    let i = TrailerInputs {
        tau_wheel: 50.0,
        ..TrailerInputs::default()
    };
    let mut s = TrailerState::initial(&p);
    for _ in 0..100_000 {
        s = step(&p, &s, &i, 1e-3).unwrap();
        assert!(s.y == 0.0 && s.psi == 0.0 && s.v == 0.0 && s.r == 0.0);
    }
    // it has driven off from rest to the speed where τ/r_w = road load
    let f = 50.0 / p.r_w;
    let u_top = ((f - p.crr * p.m * G) / (0.5 * p.rho * p.cd * p.area)).sqrt();
    eprintln!(
        "straight 100 s: x = {:.3} m, u = {:.4} m/s (terminal {u_top:.4})",
        s.x, s.u
    );
    assert!(s.u > 5.0 && s.u < u_top, "u = {}", s.u);
}

#[test]
fn outputs_are_consistent_with_the_state() {
    let p = TrailerParams::default();
    let s = TrailerState {
        x: 1.0,
        y: 2.0,
        psi: -0.4,
        u: 15.0,
        v: -0.2,
        r: 0.1,
    };
    let i = TrailerInputs {
        tau_wheel: 100.0,
        f_hitch_x: 200.0,
        f_hitch_y: -50.0,
        delta_t: 0.05,
        f_brake_cmd: 0.0,
    };
    let o = outputs(&p, &s, &i);
    let lt = p.a + p.f;
    assert!((o.tongue_x - (1.0 + lt * (-0.4f64).cos())).abs() < 1e-12);
    assert!((o.tongue_y - (2.0 + lt * (-0.4f64).sin())).abs() < 1e-12);
    let om = (15.0 * 0.05f64.cos() + (-0.2 + p.a * 0.1) * 0.05f64.sin()) / p.r_w;
    assert!((o.omega_wheel - om).abs() < 1e-12);
    let dt = 1e-6;
    let s2 = step(&p, &s, &i, dt).unwrap();
    let o2 = outputs(&p, &s2, &i);
    assert!(((o2.tongue_x - o.tongue_x) / dt - o.tongue_vx).abs() < 1e-4);
    assert!(((o2.tongue_y - o.tongue_y) / dt - o.tongue_vy).abs() < 1e-4);
    assert!(((s2.u - s.u) / dt - o.ax).abs() < 1e-4);
    // the equations of §2 written out once more, independently
    let (sn, cs) = (-0.4f64).sin_cos();
    let (fhx, fhy) = (cs * 200.0 + sn * -50.0, -sn * 200.0 + cs * -50.0);
    let fd = 100.0 / p.r_w;
    let fyf = -p.c_f * ((-0.2 + p.a * 0.1) / 15.0 - 0.05);
    let fyr = -p.c_r * ((-0.2 - p.b * 0.1) / 15.0);
    let ud = (p.m * -0.2 * 0.1 + fd * 0.05f64.cos() - fyf * 0.05f64.sin() - road_load(&p, 15.0)
        + fhx)
        / p.m_x();
    let vd = -15.0 * 0.1 + (fd * 0.05f64.sin() + fyf * 0.05f64.cos() + fyr + fhy) / p.m;
    let rd = (p.a * (fd * 0.05f64.sin() + fyf * 0.05f64.cos()) - p.b * fyr + lt * fhy) / p.iz;
    assert!((o.ax - ud).abs() < 1e-10);
    let e = rhs(
        &p,
        &Held::new(&p, &i),
        &Held::new(&p, &i).frame(s.psi),
        &s.to_vector(),
    );
    assert!((e.ds[4] - vd).abs() < 1e-10 && (e.ds[5] - rd).abs() < 1e-10);
}

#[test]
fn towed_with_steer_from_rest_and_backwards_stays_finite() {
    let p = TrailerParams::default();
    // pulled forward from rest at the tongue with the wheel turned
    let i = TrailerInputs {
        f_hitch_x: 400.0,
        delta_t: 0.1,
        ..TrailerInputs::default()
    };
    let s = TRAILER.run(&p, TrailerState::initial(&p), &i, 1e-3, 10.0);
    assert!(s.u > 0.0 && s.x.is_finite() && s.r.is_finite());
    // pushed backwards, regenerating torque on, steering alternating through zero speed
    let mut s = TrailerState::initial(&p);
    for k in 0..20 {
        let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
        let i = TrailerInputs {
            tau_wheel: 20.0 * sign,
            f_hitch_x: 300.0 * sign,
            f_hitch_y: 0.0,
            delta_t: 0.05,
            f_brake_cmd: 0.0,
        };
        s = TRAILER.run(&p, s, &i, 1e-3, 2.0);
    }
    let o = outputs(&p, &s, &TrailerInputs::default());
    assert!(o.x.is_finite() && o.ax.is_finite() && o.omega_wheel.is_finite());
    // a parked trailer with the wheel turned stays put
    let i = TrailerInputs {
        delta_t: 0.2,
        ..TrailerInputs::default()
    };
    let s0 = TrailerState::initial(&p);
    let s = TRAILER.run(&p, s0, &i, 1e-3, 5.0);
    assert_eq!(s, s0);
}

#[test]
fn steady_towed_turn_is_stable() {
    // constant lateral+axial pull at the tongue with the articulation angle held: the
    // yaw rate settles (no divergence at 25 m/s with the default C_f = C_r)
    let p = at_speed(25.0);
    let i = TrailerInputs {
        f_hitch_x: road_load(&p, 25.0),
        f_hitch_y: 100.0,
        delta_t: 0.0,
        tau_wheel: 0.0,
        f_brake_cmd: 0.0,
    };
    let a = TRAILER.run(&p, TrailerState::initial(&p), &i, 1e-3, 10.0);
    let b = step(&p, &a, &i, 1e-3).unwrap();
    assert!(
        ((b.r - a.r) / 1e-3).abs() < 1e-3,
        "ṙ = {}",
        (b.r - a.r) / 1e-3
    );
    assert!(a.r.abs() < 1.0);
}

/// Results at communication steps 0.1 ms, 1 ms, 10 ms (h_int = 1 ms) agree.
#[test]
fn converges_in_the_communication_step() {
    let i = TrailerInputs {
        tau_wheel: 150.0,
        f_hitch_x: -200.0,
        f_hitch_y: 150.0,
        delta_t: 0.04,
        f_brake_cmd: 0.0,
    };
    TRAILER.assert_converges_in_the_communication_step(&at_speed(12.0), &i);
}

/// The accuracy argument for h_int = 1 ms (see [`H_INT_DEFAULT`]).
#[test]
fn h_int_default_is_micrometre_accurate() {
    TRAILER.assert_h_int_default_is_micrometre_accurate(
        |v0, h_int| TrailerParams {
            h_int,
            ..at_speed(v0)
        },
        |speed, t| TrailerInputs {
            tau_wheel: 100.0 + 50.0 * (2.0 * t).sin(),
            f_hitch_x: road_load(&TrailerParams::default(), speed),
            f_hitch_y: 150.0 * (3.0 * t).sin(),
            delta_t: 0.05 * (std::f64::consts::PI * t).sin(),
            f_brake_cmd: 0.0,
        },
    );
}

#[test]
fn validate_names_the_parameter() {
    let d = TrailerParams::default();
    let cases: [(TrailerParams, &str); 13] = [
        (TrailerParams { m: -1.0, ..d }, "m"),
        (TrailerParams { iz: 0.0, ..d }, "Iz"),
        (TrailerParams { r_w: 0.0, ..d }, "r_w"),
        (TrailerParams { mu: -0.1, ..d }, "mu"),
        (TrailerParams { h: 4.0, ..d }, "h"),
        (TrailerParams { mu: 1e308, ..d }, "mu"),
        (TrailerParams { c_f: f64::NAN, ..d }, "C_f"),
        (TrailerParams { area: -1.0, ..d }, "A"),
        (TrailerParams { j_drive: -1.0, ..d }, "J_drive"),
        (TrailerParams { u_min: 0.0, ..d }, "u_min"),
        (TrailerParams { grade: -2.0, ..d }, "grade"),
        (TrailerParams { h_int: -1e-3, ..d }, "h_int"),
        (
            TrailerParams {
                x0: f64::INFINITY,
                ..d
            },
            "x0",
        ),
    ];
    testing::assert_names_the_parameter(cases, TrailerParams::validate);
}

#[test]
fn non_finite_is_an_error_naming_the_quantity() {
    let nan_steer = TrailerInputs {
        delta_t: f64::NAN,
        ..TrailerInputs::default()
    };
    let huge = TrailerInputs {
        f_hitch_y: 1e300,
        ..TrailerInputs::default()
    };
    let states = ["x", "y", "psi", "vx", "vy", "r"];
    TRAILER.assert_non_finite_is_named(
        &at_speed(10.0),
        (&nan_steer, "delta_t"),
        -1.0,
        &huge,
        &states,
    );
}

/// `cargo test --release --lib physics::trailer -- --ignored --nocapture`
#[test]
#[ignore]
fn bench_step() {
    let i = TrailerInputs {
        tau_wheel: 50.0,
        f_hitch_x: 200.0,
        f_hitch_y: 10.0,
        delta_t: 0.01,
        f_brake_cmd: 0.0,
    };
    TRAILER.bench_step(&at_speed(20.0), &i);
}

#[test]
fn service_brake_opposes_motion_and_holds_at_rest() {
    // spec §8.3: B = min(max(F_brake_cmd, 0), F_brake_max), F_b = −clamp(F_ext + m_x·u/T_hold, −B, B)
    let p = at_speed(10.0);
    let s0 = TrailerState::initial(&p);
    let braked = TrailerInputs {
        f_brake_cmd: 3000.0,
        ..TrailerInputs::default()
    };
    let o = outputs(&p, &s0, &braked);
    assert_eq!(o.f_brake, -3000.0, "the full demand against the motion");
    let expect = -(road_load(&p, 10.0) + 3000.0) / p.m_x();
    assert!((o.ax - expect).abs() < 1e-12, "ax {} vs {expect}", o.ax);
    // the demand is clamped to F_brake_max; a negative one is no brake at all (bit for bit)
    let hard = TrailerInputs {
        f_brake_cmd: 1e5,
        ..braked
    };
    assert_eq!(outputs(&p, &s0, &hard).f_brake, -p.f_brake_max);
    let none = TrailerInputs::default();
    let neg = TrailerInputs {
        f_brake_cmd: -500.0,
        ..none
    };
    assert_eq!(outputs(&p, &s0, &neg).f_brake, 0.0);
    assert_eq!(
        TRAILER.run(&p, s0, &neg, 1e-3, 1.0),
        TRAILER.run(&p, s0, &none, 1e-3, 1.0)
    );
    // it stops the trailer (≈ 10 m/s / 2.1 m/s² ≈ 4.8 s) and never pushes it backwards
    let mut s = s0;
    let mut min_u = f64::INFINITY;
    for _ in 0..8000 {
        s = step(&p, &s, &braked, 1e-3).unwrap();
        min_u = min_u.min(s.u);
    }
    assert!(
        min_u > -1e-9 && s.u.abs() < 1e-9,
        "min u {min_u}, u {}",
        s.u
    );
    // held at rest against a pull below the demand, released above it
    let pull = |f: f64| TrailerInputs {
        f_hitch_x: f,
        ..braked
    };
    let held = TRAILER.run(&p, s, &pull(2500.0), 1e-3, 2.0);
    assert!(
        held.u.abs() < 1e-9 && (held.x - s.x).abs() < 1e-6,
        "{held:?}"
    );
    let f_b = outputs(&p, &held, &pull(2500.0)).f_brake;
    assert!((f_b + 2500.0).abs() < 1e-6, "F_brake {f_b}");
    let moving = TRAILER.run(&p, s, &pull(4000.0), 1e-3, 1.0);
    let a = (1000.0 - road_load(&p, moving.u)) / p.m_x();
    assert!(
        moving.u > 0.3 && (moving.u - a).abs() < 0.05,
        "u {} vs ≈ {a}",
        moving.u
    );
}

#[test]
fn step_outputs_is_step_then_outputs_to_the_bit() {
    // Drive and regeneration through the traction limit, then the brake; 2.5 ms takes three
    // sub-steps.
    let p = at_speed(15.0);
    for h in [1e-3, 2.5e-3] {
        testing::assert_fused_step_is_step_then_outputs(
            &p,
            TrailerState::initial(&p),
            (2000, h),
            |k| {
                let t = k as f64 * h;
                TrailerInputs {
                    tau_wheel: 2500.0 * (1.3 * t).sin(),
                    f_hitch_x: 300.0 * (2.1 * t).cos(),
                    f_hitch_y: -120.0 * (1.7 * t).sin(),
                    delta_t: 0.04 * (0.8 * t).sin(),
                    f_brake_cmd: if t > 3.0 { 4000.0 } else { 0.0 },
                }
            },
            step,
            outputs,
            step_outputs,
        );
    }
}
