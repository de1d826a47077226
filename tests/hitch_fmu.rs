//! Oracle tests of the packed hitch FMU (`dist/hitch.fmu`) through the FMI 2.0 C ABI with
//! rust-fmi, treating the FMU as a black box: every expected value is computed here from the
//! formulas of spec §4/§7, with the FMU's own parameters read from the start values of
//! its model description (overridden through fmi2SetReal/fmi2SetInteger where a test needs it).
//!
//! The closed-loop tests are a small co-simulation master: the test's own plant (a point-mass
//! trailer pulled by a car at constant speed, and an ideal drive that applies the demanded
//! torque within its limits) exchanges values with the hitch FMU at every communication point
//! (Jacobi: all outputs read at t, then the FMU and the plant advance over [t, t + h) with the
//! values held).

mod common;

use common::*;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::traits::FmiImport;
use std::f64::consts::TAU;

// ------------------------------------------------------------------ the test's plant (§2, §6)

/// spec §2 (trailer table, loaded) and §6 (`cruise`): the plant, not the FMU.
const M_TRAILER: f64 = 1500.0;
const J_DRIVE: f64 = 1.3;
const R_W_TRAILER: f64 = 0.1905;
const CRR: f64 = 0.01;
const CD: f64 = 0.3;
const AREA: f64 = 1.0;
const RHO: f64 = 1.2;
const G: f64 = 9.81;
/// 55 mph (spec §6 `cruise`).
const V55: f64 = 24.587;
/// Table 2, loaded, 55 mph (spec §6/§7) — only a check of the plant's road load.
const RL_TABLE2: f64 = 255.965;
/// Drive limits fed to the hitch (≈ the drive's stall torque) and the tyre's traction limit
/// (large enough not to bind: 6000 N · r_w = 1143 N·m).
const TAU_AVAIL: f64 = 855.0;
const TAU_REGEN: f64 = 855.0;
const F_DRIVE_MAX: f64 = 6000.0;

/// Road load of the plant: Crr·m·g·tanh(u/0.1) + ½ρ·Cd·A·u² (grade 0, u > 0).
fn road_load(u: f64) -> f64 {
    CRR * M_TRAILER * G * (u / 0.1).tanh() + 0.5 * RHO * CD * AREA * u * u.abs()
}

/// Longitudinal mass with the drive's rotating inertia, m_x = m + J_drive / r_w².
fn m_x() -> f64 {
    M_TRAILER + J_DRIVE / (R_W_TRAILER * R_W_TRAILER)
}

// ------------------------------------------------------------------ helpers

fn hitch() -> Fmu {
    load("hitch")
}

fn set_mode(fmu: &Fmu, inst: &mut InstanceCS, mode: i32) {
    inst.set_integer(&[fmu.vr("mode")], &[mode])
        .unwrap_or_else(|e| panic!("fmi2SetInteger mode = {mode}: {e:?}"));
}

fn enable(fmu: &Fmu, inst: &mut InstanceCS) -> bool {
    let mut v = [0];
    inst.get_boolean(&[fmu.vr("enable")], &mut v)
        .expect("fmi2GetBoolean enable");
    v[0] != 0
}

fn start_int(fmu: &Fmu, name: &str) -> i32 {
    match &fmu
        .import
        .model_description()
        .model_variable_by_name(name)
        .unwrap()
        .elem
    {
        ScalarVariableElement::Integer(i) => i.start.expect("start"),
        other => panic!("{name} is not an Integer: {other:?}"),
    }
}

/// All position/velocity/heading inputs at once.
#[derive(Clone, Copy, Default)]
struct Pose {
    ball: [f64; 2],
    ball_v: [f64; 2],
    tongue: [f64; 2],
    tongue_v: [f64; 2],
    psi_car: f64,
    psi_trailer: f64,
}

fn set_pose(fmu: &Fmu, inst: &mut InstanceCS, p: &Pose) {
    set(
        fmu,
        inst,
        &HITCH_POSE,
        &[
            p.ball[0],
            p.ball[1],
            p.ball_v[0],
            p.ball_v[1],
            p.tongue[0],
            p.tongue[1],
            p.tongue_v[0],
            p.tongue_v[1],
            p.psi_car,
            p.psi_trailer,
        ],
    );
}

const FORCES: [&str; 5] = [
    "F_car_x",
    "F_car_y",
    "F_trailer_x",
    "F_trailer_y",
    "F_axial",
];

// ------------------------------------------------------------------ hitch alone (§7)

#[test]
fn static_stretch_is_k_times_offset_and_forces_are_opposite() {
    let fmu = hitch();
    let k = fmu.start("k");
    let f_vr = fmu.vrs(&FORCES);
    let mut inst = fmu.started("hitch-static-stretch", |_| {});
    let mut worst_recovery: f64 = 0.0;
    for (psi_t, d) in [
        (0.0, 1.2798e-3),
        (0.7, 1e-3),
        (-2.5, 3.3e-4),
        (3.0, 5e-3),
        (1.2, -2e-3),
    ] {
        let (s, c) = f64::sin_cos(psi_t);
        let tongue = [1234.5, -67.25];
        let pose = Pose {
            ball: [tongue[0] + d * c, tongue[1] + d * s],
            ball_v: [24.587, -1.5],
            tongue,
            tongue_v: [24.587, -1.5],
            psi_car: psi_t + 0.05,
            psi_trailer: psi_t,
        };
        set_pose(&fmu, &mut inst, &pose);
        let f = get(&mut inst, &f_vr);
        let (fcx, fcy, ftx, fty, fax) = (f[0], f[1], f[2], f[3], f[4]);
        // k·Δp component-wise (Δp as the FMU sees it: the difference of the inputs)
        let dx = pose.ball[0] - pose.tongue[0];
        let dy = pose.ball[1] - pose.tongue[1];
        assert!(
            (ftx - k * dx).abs() <= 1e-9 * k * d.abs(),
            "ψ_t {psi_t}: F_trailer_x {ftx} vs {}",
            k * dx
        );
        assert!(
            (fty - k * dy).abs() <= 1e-9 * k * d.abs(),
            "ψ_t {psi_t}: F_trailer_y {fty} vs {}",
            k * dy
        );
        // axial force along the trailer = k·d (sign: d > 0 = the car pulls)
        assert!(
            rel(fax, k * d) < 1e-9,
            "ψ_t {psi_t}: F_axial {fax} vs k·d = {}",
            k * d
        );
        // the stretch recovered from the force: |F|/k = |d|, F_axial/k = d
        let recovered = fax / k;
        worst_recovery = worst_recovery.max((recovered - d).abs());
        assert!(
            (recovered - d).abs() < 1e-12,
            "ψ_t {psi_t}: F_axial/k = {recovered} vs d = {d}"
        );
        assert!(rel(ftx.hypot(fty) / k, d.abs()) < 1e-9);
        // action = −reaction, exactly
        assert_eq!(
            fcx.to_bits(),
            (-ftx).to_bits(),
            "F_car_x = −F_trailer_x exactly"
        );
        assert_eq!(
            fcy.to_bits(),
            (-fty).to_bits(),
            "F_car_y = −F_trailer_y exactly"
        );
    }
    println!("static stretch: worst |F_axial/k − d| = {worst_recovery:e} m");
    // the trimmed towed cruise of §7: stretch RL/k = 1.2798 mm
    assert!((RL_TABLE2 / k * 1e3 - 1.2798).abs() < 5e-5);
    step(&mut inst, 0.0, 1e-3);
}

#[test]
fn zero_force_when_the_points_coincide_and_move_together() {
    let fmu = hitch();
    let f_vr = fmu.vrs(&FORCES);
    let mut inst = fmu.started("hitch-zero-force", |_| {});
    let mut t = 0.0;
    for (p, v, psi) in [
        ([0.0, 0.0], [0.0, 0.0], 0.0),
        ([1234.5, -77.25], [24.587, -3.5], 0.2),
        ([-5.0e4, 3.0e3], [-7.0, 38.0], -2.9),
        ([1.0e5, 1.0e5], [1.0e3, -1.0e3], 3.1),
    ] {
        let pose = Pose {
            ball: p,
            ball_v: v,
            tongue: p,
            tongue_v: v,
            psi_car: psi + 0.1,
            psi_trailer: psi,
        };
        set_pose(&fmu, &mut inst, &pose);
        assert_eq!(get(&mut inst, &f_vr), vec![0.0; 5], "at p {p:?}, v {v:?}");
        step(&mut inst, t, 1e-3);
        t += 1e-3;
        assert_eq!(
            get(&mut inst, &f_vr),
            vec![0.0; 5],
            "after a step at p {p:?}, v {v:?}"
        );
    }
}

#[test]
fn damper_force_is_c_times_relative_velocity() {
    let fmu = hitch();
    let (k, c) = (fmu.start("k"), fmu.start("c"));
    let f_vr = fmu.vrs(&FORCES);
    let mut inst = fmu.started("hitch-damper", |_| {});
    // coincident points, relative velocity only
    let dv = [0.01, -0.004];
    let pose = Pose {
        ball: [50.0, 2.0],
        ball_v: [20.0 + dv[0], 0.3 + dv[1]],
        tongue: [50.0, 2.0],
        tongue_v: [20.0, 0.3],
        psi_car: 0.0,
        psi_trailer: 0.0,
    };
    set_pose(&fmu, &mut inst, &pose);
    let f = get(&mut inst, &f_vr);
    let want = [
        c * (pose.ball_v[0] - pose.tongue_v[0]),
        c * (pose.ball_v[1] - pose.tongue_v[1]),
    ];
    assert!(
        rel(f[2], want[0]) < 1e-9 && rel(f[3], want[1]) < 1e-9,
        "F_trailer {:?} vs c·Δv {want:?}",
        &f[2..4]
    );
    assert_eq!((f[0], f[1]), (-f[2], -f[3]));
    assert!(
        rel(f[4], want[0]) < 1e-9,
        "F_axial at ψ_t = 0 is the x component"
    );
    // spring and damper superpose: k·Δp + c·Δv
    let d = 1e-3;
    let pose2 = Pose {
        ball: [50.0 + d, 2.0],
        ..pose
    };
    set_pose(&fmu, &mut inst, &pose2);
    let f = get(&mut inst, &f_vr);
    let want_x = k * (pose2.ball[0] - pose2.tongue[0]) + c * (pose2.ball_v[0] - pose2.tongue_v[0]);
    assert!(
        rel(f[2], want_x) < 1e-9,
        "F_trailer_x {} vs k·Δx + c·Δv = {want_x}",
        f[2]
    );
}

#[test]
fn phi_wraps_at_pi_and_delta_t_is_phi() {
    let fmu = hitch();
    let mut inst = fmu.started("hitch-wrap", |_| {});
    let vr = fmu.vrs(&["phi", "delta_t"]);
    for (pc, pt) in [
        (3.1, -3.1),
        (-3.1, 3.1),
        (0.3, 0.1),
        (2.0, -2.0),
        (-1.0, 2.5),
        (10.0, 0.0),
    ] {
        set(&fmu, &mut inst, &["psi_car", "psi_trailer"], &[pc, pt]);
        let y = get(&mut inst, &vr);
        // wrap(ψ_car − ψ_trailer) into (−π, π]
        let raw: f64 = pc - pt;
        let want = raw - TAU * ((raw - std::f64::consts::PI) / TAU).ceil();
        assert!(
            y[0] > -std::f64::consts::PI && y[0] <= std::f64::consts::PI,
            "φ {} outside (−π, π]",
            y[0]
        );
        assert!(
            (y[0] - want).abs() < 1e-12,
            "ψ_car {pc}, ψ_trailer {pt}: φ {} vs {want}",
            y[0]
        );
        assert!(
            ((raw - y[0]) / TAU - ((raw - y[0]) / TAU).round()).abs() < 1e-12,
            "φ differs by 2π·n"
        );
        assert_eq!(y[1].to_bits(), y[0].to_bits(), "delta_t == phi");
    }
    // the brief's case: 3.1 − (−3.1) = 6.2 → 6.2 − 2π = −0.0831853…
    set(&fmu, &mut inst, &["psi_car", "psi_trailer"], &[3.1, -3.1]);
    let phi = out(&fmu, &mut inst, "phi");
    assert!(
        (phi - (6.2 - TAU)).abs() < 1e-12 && (phi + 0.0831853).abs() < 1e-7,
        "φ = {phi}"
    );
    println!("φ(3.1, −3.1) = {phi:.10} rad");
    step(&mut inst, 0.0, 1e-3);
    assert_eq!(out(&fmu, &mut inst, "delta_t").to_bits(), phi.to_bits());
}

#[test]
fn forces_and_angles_feed_through_tau_cmd_does_not() {
    let fmu = hitch();
    let k = fmu.start("k");
    let mut inst = fmu.started("hitch-feedthrough", |_| {});
    set(
        &fmu,
        &mut inst,
        &["tau_available", "tau_regen_available", "F_drive_max"],
        &[TAU_AVAIL, TAU_REGEN, F_DRIVE_MAX],
    );
    let a = Pose {
        ball: [10.0 + 1e-3, 0.0],
        tongue: [10.0, 0.0],
        ..Default::default()
    };
    set_pose(&fmu, &mut inst, &a);
    let h = 1e-3;
    for i in 0..50 {
        step(&mut inst, i as f64 * h, h);
    }
    let t = 50.0 * h;
    let direct = [
        "F_car_x",
        "F_car_y",
        "F_trailer_x",
        "F_trailer_y",
        "F_axial",
        "phi",
        "delta_t",
    ];
    let state = ["tau_cmd", "F_load_cell"];
    let before_direct = get(&mut inst, &fmu.vrs(&direct));
    let before_state = get(&mut inst, &fmu.vrs(&state));
    let before_enable = enable(&fmu, &mut inst);
    assert!(
        before_state[0] != 0.0,
        "test premise: the controller acts ({before_state:?})"
    );
    // new positions, velocities and headings, no step
    let b = Pose {
        ball: [10.0 + 3e-3, 1e-3],
        ball_v: [0.01, 0.0],
        tongue: [10.0, 0.0],
        tongue_v: [0.0, 0.0],
        psi_car: 0.2,
        psi_trailer: 0.05,
    };
    set_pose(&fmu, &mut inst, &b);
    let after_direct = get(&mut inst, &fmu.vrs(&direct));
    let after_state = get(&mut inst, &fmu.vrs(&state));
    for (i, n) in direct.iter().enumerate() {
        assert_ne!(
            after_direct[i], before_direct[i],
            "{n} must follow the inputs at once"
        );
    }
    let c = fmu.start("c");
    let fx = k * (b.ball[0] - b.tongue[0]) + c * (b.ball_v[0] - b.tongue_v[0]);
    let fy = k * (b.ball[1] - b.tongue[1]);
    let (s, co) = b.psi_trailer.sin_cos();
    assert!(rel(after_direct[2], fx) < 1e-9 && rel(after_direct[3], fy) < 1e-9);
    assert!(
        rel(after_direct[4], fx * co + fy * s) < 1e-9,
        "F_axial {} vs {}",
        after_direct[4],
        fx * co + fy * s
    );
    assert!((after_direct[5] - 0.15).abs() < 1e-12);
    // no feed-through: the controller output and the load-cell state wait for a step
    assert_eq!(
        after_state[0].to_bits(),
        before_state[0].to_bits(),
        "tau_cmd changed without a step"
    );
    assert_eq!(
        after_state[1].to_bits(),
        before_state[1].to_bits(),
        "F_load_cell changed without a step"
    );
    assert_eq!(enable(&fmu, &mut inst), before_enable);
    step(&mut inst, t, h);
    let stepped = get(&mut inst, &fmu.vrs(&state));
    assert_ne!(stepped[0], before_state[0], "tau_cmd moves after the step");
    assert_ne!(
        stepped[1], before_state[1],
        "F_load_cell moves after the step"
    );
}

#[test]
fn load_cell_reaches_63_percent_after_tau_lc() {
    let fmu = hitch();
    let (k, tau_lc, bias, f_lc0) = (
        fmu.start("k"),
        fmu.start("tau_lc"),
        fmu.start("bias"),
        fmu.start("F_lc0"),
    );
    assert_eq!(
        fmu.start("sigma_lc"),
        0.0,
        "test premise: no noise by default"
    );
    let h = 1e-4;
    let mut inst = fmu.started("hitch-load-cell", |_| {});
    // F_axial = 0 for 10 ms (the lag sits at F_lc0), then a step to F1
    set_pose(&fmu, &mut inst, &Pose::default());
    let mut t = 0.0;
    let mut n = 0usize;
    for _ in 0..100 {
        step(&mut inst, t, h);
        n += 1;
        t = n as f64 * h;
    }
    let f0 = f_lc0 * (-(t / tau_lc)).exp(); // F_lc0 decaying to 0 (0 by default)
    let lc0 = out(&fmu, &mut inst, "F_load_cell");
    assert!(
        (lc0 - (f0 + bias)).abs() < 1e-9 * f_lc0.abs().max(1.0),
        "F_load_cell before the step {lc0}"
    );
    let f1 = 1000.0;
    set_pose(
        &fmu,
        &mut inst,
        &Pose {
            ball: [f1 / k, 0.0],
            ..Default::default()
        },
    );
    assert!(rel(out(&fmu, &mut inst, "F_axial"), f1) < 1e-12);
    let steps = (tau_lc / h).round() as usize;
    let mut trace = Vec::new();
    for _ in 0..steps {
        step(&mut inst, t, h);
        n += 1;
        t = n as f64 * h;
        trace.push(out(&fmu, &mut inst, "F_load_cell") - bias);
    }
    let lc = *trace.last().unwrap();
    let want = f1 + (f0 - f1) * (-(steps as f64 * h) / tau_lc).exp();
    let frac = (lc - f0) / (f1 - f0);
    println!(
        "load cell: after τ_lc = {tau_lc} s at h = {h}: {lc:.6} N = {:.4} % of the step",
        100.0 * frac
    );
    assert!(
        (lc - want).abs() < 1e-9 * f1,
        "F_load_cell {lc} vs F1·(1 − e⁻¹) = {want}"
    );
    assert!((frac - 0.632).abs() < 5e-4, "{frac}");
    // a first-order lag: monotone, every point on the exponential
    for (i, &v) in trace.iter().enumerate() {
        let w = f1 + (f0 - f1) * (-((i + 1) as f64 * h) / tau_lc).exp();
        assert!((v - w).abs() < 1e-9 * f1, "sample {i}: {v} vs {w}");
    }
    assert!(trace.windows(2).all(|w| w[1] > w[0]));
}

// ------------------------------------------------------------------ closed loop (§4, §7)

struct Trace {
    t: Vec<f64>,
    f_axial: Vec<f64>,
    tau_cmd: Vec<f64>,
    enable: Vec<bool>,
}

impl Trace {
    /// (min, max) of F_axial over t ≥ t0.
    fn range_from(&self, t0: f64) -> (f64, f64) {
        let i0 = self
            .t
            .iter()
            .position(|&t| t >= t0 - 1e-12)
            .expect("t0 inside the run");
        self.f_axial[i0..]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &f| {
                (lo.min(f), hi.max(f))
            })
    }
}

/// The car's ball moves at V55 along X; the trailer (point mass m_x, road load RL(u)) starts at
/// V55 with zero stretch. The drive is ideal: τ_wheel = clamp(tau_cmd, −regen, avail) when
/// enable, 0 otherwise; wheel force τ/r_w. Jacobi coupling with step h: at each communication
/// point the test sets the hitch's inputs from the plant, reads F_trailer_x, F_axial, tau_cmd,
/// enable (tau_cmd and enable of the last sample, before this step), then steps the FMU and
/// integrates the plant (RK4, forces held) over [t, t + h).
fn closed_loop(
    fmu: &Fmu,
    name: &str,
    configure: impl FnOnce(&Fmu, &mut InstanceCS),
    h: f64,
    t_end: f64,
    avail: impl Fn(f64) -> f64,
) -> Trace {
    let mut inst = fmu.started(name, |inst| configure(fmu, inst));
    let in_vr = fmu.vrs(&[
        "car_hitch_x",
        "car_hitch_vx",
        "tongue_x",
        "tongue_vx",
        "omega_wheel",
        "tau_available",
        "tau_regen_available",
        "F_drive_max",
    ]);
    let out_vr = fmu.vrs(&["F_trailer_x", "F_axial", "tau_cmd"]);
    let en_vr = fmu.vr("enable");
    let mx = m_x();
    let n = (t_end / h).round() as usize;
    let (mut x, mut u) = (0.0, V55); // tongue position and trailer speed
    let mut tr = Trace {
        t: Vec::with_capacity(n),
        f_axial: Vec::new(),
        tau_cmd: Vec::new(),
        enable: Vec::new(),
    };
    for i in 0..n {
        let t = i as f64 * h;
        let ball = V55 * t;
        let a = avail(t);
        inst.set_real(
            &in_vr,
            &[ball, V55, x, u, u / R_W_TRAILER, a, TAU_REGEN, F_DRIVE_MAX],
        )
        .expect("set inputs");
        let y = get(&mut inst, &out_vr);
        let mut en = [0];
        inst.get_boolean(&[en_vr], &mut en).expect("get enable");
        let (f_hitch, f_axial, tau_cmd, en) = (y[0], y[1], y[2], en[0] != 0);
        tr.t.push(t);
        tr.f_axial.push(f_axial);
        tr.tau_cmd.push(tau_cmd);
        tr.enable.push(en);
        step(&mut inst, t, h);
        let tau_wheel = if en {
            tau_cmd.clamp(-TAU_REGEN, a)
        } else {
            0.0
        };
        let f_wheel = tau_wheel / R_W_TRAILER;
        // RK4 on ẋ = u, u̇ = (F_hitch + F_wheel − RL(u))/m_x with the forces held
        let acc = |u: f64| (f_hitch + f_wheel - road_load(u)) / mx;
        let k1 = (u, acc(u));
        let k2 = (u + 0.5 * h * k1.1, acc(u + 0.5 * h * k1.1));
        let k3 = (u + 0.5 * h * k2.1, acc(u + 0.5 * h * k2.1));
        let k4 = (u + h * k3.1, acc(u + h * k3.1));
        x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        u += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
    }
    tr
}

fn with_mode(mode: i32) -> impl FnOnce(&Fmu, &mut InstanceCS) {
    move |fmu, inst| set_mode(fmu, inst, mode)
}

#[test]
fn plant_road_load_matches_table_2() {
    let rl = road_load(V55);
    assert!(
        (rl - RL_TABLE2).abs() < 0.01,
        "RL(55 mph) = {rl} vs Table 2 {RL_TABLE2}"
    );
}

#[test]
fn closed_loop_mode_0_towed_carries_the_road_load() {
    let fmu = hitch();
    let rl = road_load(V55);
    let tr = closed_loop(&fmu, "hitch-cl-mode0", with_mode(0), 1e-3, 6.0, |_| {
        TAU_AVAIL
    });
    let (lo, hi) = tr.range_from(5.0);
    println!("mode 0: F_axial in [5, 6] s {lo:.4}..{hi:.4} N, RL {rl:.4} N");
    assert!(
        rel(lo, rl) < 0.005 && rel(hi, rl) < 0.005,
        "towed F_axial {lo}..{hi} vs RL {rl}"
    );
    assert!(
        tr.enable.iter().all(|&e| !e),
        "enable must be false in mode 0"
    );
    assert!(
        tr.tau_cmd.iter().all(|&t| t == 0.0),
        "tau_cmd must be 0 in mode 0"
    );
}

#[test]
fn closed_loop_mode_1_p_leaves_the_steady_state_error() {
    let fmu = hitch();
    let (kp, r_w) = (fmu.start("Kp"), fmu.start("r_w"));
    assert_eq!(
        r_w, R_W_TRAILER,
        "test premise: the controller's r_w is the plant's wheel"
    );
    let rl = road_load(V55);
    let g = kp / r_w;
    let want = rl / (1.0 + g); // spec §4 with F_ref = bias = 0
    assert!((want - 35.07).abs() < 0.01, "oracle {want}");
    for h in [1e-3, 1e-4] {
        let tr = closed_loop(
            &fmu,
            &format!("hitch-cl-mode1-{h}"),
            with_mode(1),
            h,
            10.0,
            |_| TAU_AVAIL,
        );
        let (lo, hi) = tr.range_from(9.0);
        println!(
            "mode 1 (P), h = {h}: F_axial in [9, 10] s {lo:.4}..{hi:.4} N, oracle RL/(1 + Kp/r_w) = {want:.4} N \
             (relative error {:+.2e} / {:+.2e})",
            (lo - want) / want,
            (hi - want) / want
        );
        assert!(
            rel(lo, want) < 0.005 && rel(hi, want) < 0.005,
            "P: F_axial {lo}..{hi} vs {want}"
        );
        assert!(tr.enable.iter().all(|&e| e));
        let tau = *tr.tau_cmd.last().unwrap();
        assert!(
            rel(tau, kp * want) < 0.005,
            "tau_cmd {tau} vs Kp·F = {}",
            kp * want
        );
    }
}

#[test]
fn closed_loop_mode_2_pi_removes_the_error() {
    let fmu = hitch();
    let rl = road_load(V55);
    let tr = closed_loop(&fmu, "hitch-cl-mode2", with_mode(2), 1e-3, 20.0, |_| {
        TAU_AVAIL
    });
    let (lo, hi) = tr.range_from(15.0);
    println!(
        "mode 2 (PI): F_axial in [15, 20] s {lo:.4}..{hi:.4} N; tau_cmd {:.4} N·m",
        tr.tau_cmd.last().unwrap()
    );
    assert!(lo > -0.5 && hi < 0.5, "PI: F_axial {lo}..{hi}");
    // the drive carries the whole road load
    assert!(rel(*tr.tau_cmd.last().unwrap(), rl * R_W_TRAILER) < 0.005);
}

#[test]
fn closed_loop_mode_4_pi_feed_forward_removes_the_error() {
    let fmu = hitch();
    let tr = closed_loop(&fmu, "hitch-cl-mode4", with_mode(4), 1e-3, 10.0, |_| {
        TAU_AVAIL
    });
    let (lo, hi) = tr.range_from(5.0);
    println!("mode 4 (PI+FF): F_axial in [5, 10] s {lo:.4}..{hi:.4} N");
    assert!(lo > -0.5 && hi < 0.5, "PI+FF: F_axial {lo}..{hi}");
}

/// Mode 2 with tau_available = 20 N·m for 2 s, then 1000 N·m. Returns (min F_axial after the
/// release, max |F_axial| from 1.5 s after the release, the trace).
fn windup_run(fmu: &Fmu, name: &str, t_t: Option<f64>) -> (f64, f64, Trace) {
    let release = 2.0;
    let tr = closed_loop(
        fmu,
        name,
        move |fmu, inst| {
            set_mode(fmu, inst, 2);
            if let Some(t_t) = t_t {
                set1(fmu, inst, "T_t", t_t);
            }
        },
        1e-3,
        8.0,
        move |t| if t < release { 20.0 } else { 1000.0 },
    );
    let (fmin, _) = tr.range_from(release);
    let (lo, hi) = tr.range_from(release + 1.5);
    (fmin, lo.abs().max(hi.abs()), tr)
}

#[test]
fn anti_windup_bounds_the_recovery() {
    let fmu = hitch();
    let rl = road_load(V55);
    let (fmin, late, tr) = windup_run(&fmu, "hitch-windup", None);
    // during saturation: tau_cmd sits on the limit, the hitch carries RL − 20/r_w
    let i_sat = tr.t.iter().position(|&t| t >= 1.9).unwrap();
    assert_eq!(tr.tau_cmd[i_sat], 20.0, "saturated at tau_available");
    let sat_force = rl - 20.0 / R_W_TRAILER;
    assert!(
        (tr.f_axial[i_sat] - sat_force).abs() < 0.01 * sat_force,
        "{} vs {sat_force}",
        tr.f_axial[i_sat]
    );
    let last_big = tr.t[tr.f_axial.iter().rposition(|f| f.abs() >= 1.0).unwrap()] - 2.0;
    // the same without anti-windup (tracking time → ∞): the test can fail
    let (fmin_nw, late_nw, _) = windup_run(&fmu, "hitch-windup-off", Some(1e12));
    println!(
        "anti-windup (mode 2, 20 N·m for 2 s, then 1000 N·m): min F_axial after release {fmin:.4} N, \
         max |F_axial| from 1.5 s after release {late:.4} N, last |F| ≥ 1 N at release + {last_big:.3} s; \
         without anti-windup (T_t = 1e12): min {fmin_nw:.1} N, late {late_nw:.2} N"
    );
    // Bounds: after the release the force may undershoot (the trailer push) by at most 5 N
    // (2 % of RL), and from 1.5 s after the release it stays within ±1 N.
    assert!(fmin >= -5.0, "undershoot after release: {fmin} N");
    assert!(late <= 1.0, "not settled 1.5 s after release: {late} N");
    assert!(
        fmin_nw < -5.0,
        "without anti-windup the bound must be violated (else the test proves nothing): {fmin_nw}"
    );
}

// ------------------------------------------------------------------ sampling (§4)

/// Open loop, inputs constant on each 5 ms interval (stretch, speed, drive limit, headings),
/// communication step h; returns (tau_cmd, F_load_cell, whether tau_cmd sits on a limit) after
/// every 5 ms.
fn sampled_run(fmu: &Fmu, name: &str, mode: i32, pid: bool, h: f64) -> Vec<(f64, f64, bool)> {
    let mut inst = fmu.started(name, |inst| {
        set_mode(fmu, inst, mode);
        if pid {
            set(
                fmu,
                inst,
                &["Kp", "Ki", "Kd", "tau_d"],
                &[1.6, 20.0, 0.0032, 4e-3],
            );
        }
    });
    let k = fmu.start("k");
    let names = [
        "car_hitch_x",
        "car_hitch_y",
        "tongue_x",
        "tongue_y",
        "psi_car",
        "psi_trailer",
        "omega_wheel",
        "tau_available",
        "tau_regen_available",
        "F_drive_max",
        "F_ref",
    ];
    let vr = fmu.vrs(&names);
    let out_vr = fmu.vrs(&["tau_cmd", "F_load_cell"]);
    let per = (5e-3 / h).round() as usize;
    let mut rows = Vec::new();
    let mut n = 0usize;
    for j in 0..300 {
        let jf = j as f64;
        let f = 40.0 + 120.0 * (0.37 * jf).sin() + 40.0 * (1.7 * jf).cos();
        let psi = 0.02 * (0.11 * jf).sin();
        let x0 = 0.12 * jf;
        let values = [
            x0 + f / k * psi.cos(),
            f / k * psi.sin(),
            x0,
            0.0,
            psi + 0.01,
            psi,
            (24.0 + 2.0 * (0.05 * jf).sin()) / 0.1905,
            150.0 + 120.0 * (0.23 * jf).sin(), // the limits bind now and then
            80.0,
            6000.0,
            10.0 * (0.07 * jf).sin(),
        ];
        inst.set_real(&vr, &values).expect("set inputs");
        for _ in 0..per {
            step(&mut inst, n as f64 * h, h);
            n += 1;
        }
        let y = get(&mut inst, &out_vr);
        rows.push((y[0], y[1], y[0] == values[7] || y[0] == -values[8]));
    }
    rows
}

#[test]
fn controller_samples_do_not_depend_on_the_communication_step() {
    let fmu = hitch();
    for (mode, pid) in [(4, false), (3, true), (2, false)] {
        let runs: Vec<_> = [1e-4, 1e-3, 5e-3]
            .iter()
            .map(|&h| sampled_run(&fmu, &format!("hitch-sampling-{mode}-{h}"), mode, pid, h))
            .collect();
        let base = &runs[1];
        let saturated = base.iter().filter(|r| r.2).count();
        assert!(
            base.iter().any(|r| r.0 != 0.0),
            "test premise: tau_cmd is active"
        );
        let mut worst: f64 = 0.0;
        let mut worst_lc: f64 = 0.0;
        for (r, h) in runs.iter().zip([1e-4, 1e-3, 5e-3]) {
            for (j, (&(a, la, _), &(b, lb, _))) in r.iter().zip(base).enumerate() {
                let d = (a - b).abs() / a.abs().max(b.abs()).max(1.0);
                let dl = (la - lb).abs() / la.abs().max(lb.abs()).max(1.0);
                worst = worst.max(d);
                worst_lc = worst_lc.max(dl);
                assert!(
                    d <= 1e-9,
                    "mode {mode}, h = {h}, t = {} ms: tau_cmd {a} vs {b} at h = 1e-3",
                    5 * (j + 1)
                );
                assert!(
                    dl <= 1e-9,
                    "mode {mode}, h = {h}, t = {} ms: F_load_cell {la} vs {lb}",
                    5 * (j + 1)
                );
            }
        }
        println!(
            "sampling, mode {mode}: worst relative difference over h ∈ {{1e-4, 1e-3, 5e-3}}: tau_cmd {worst:e}, \
             F_load_cell {worst_lc:e} ({saturated} of {} compared samples on a limit)",
            base.len()
        );
    }
}

// ------------------------------------------------------------------ parameter validation

#[test]
fn invalid_k_is_refused_and_named() {
    let fmu = hitch();
    let k_min: f64 = fmu
        .type_attribute("k", "min")
        .expect("k declares min")
        .parse()
        .unwrap();
    // k = −1 is below the declared min: fmi2SetReal refuses it at once, naming k, and nothing
    // is set (the start value stays in force).
    let name = "hitch-k-negative";
    let mut inst = fmu.import.instantiate_cs(name, false, true).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    assert!(-1.0 < k_min);
    assert_eq!(status(inst.set_real(&[fmu.vr("k")], &[-1.0])), "Error");
    assert_logged(name, &["fmi2SetReal", "k (vr", "-1", "min"]);
    assert_eq!(
        get1(&mut inst, fmu.vr("k")),
        fmu.start("k"),
        "a refused set changes nothing"
    );
    Common::exit_initialization_mode(&mut inst).expect("k kept its start value");
    // spec §5.1: the declared minimum is the real one: k = 0 (no stiffness) is refused
    // where it is set, and k = min is a valid stiffness that initialises.
    let name = "hitch-k-zero";
    let mut inst = fmu.import.instantiate_cs(name, false, true).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    assert!(0.0 < k_min);
    assert_eq!(status(inst.set_real(&[fmu.vr("k")], &[0.0])), "Error");
    assert_logged(name, &["fmi2SetReal", "k (vr", "below min"]);
    inst.set_real(&[fmu.vr("k")], &[k_min])
        .expect("k = min is accepted by fmi2SetReal");
    Common::exit_initialization_mode(&mut inst).expect("k = min is a valid stiffness");
    println!(
        "k = −1: {:?}",
        log_of("hitch-k-negative")
            .iter()
            .find(|l| l.contains("fmi2SetReal"))
    );
    println!(
        "k = 0: {:?}",
        log_of(name).iter().find(|l| l.contains("fmi2SetReal"))
    );
}

#[test]
fn mode_above_max_is_refused_by_set_integer() {
    let fmu = hitch();
    let max: i32 = fmu
        .type_attribute("mode", "max")
        .expect("mode declares max")
        .parse()
        .unwrap();
    assert_eq!(max, 4);
    let name = "hitch-mode-7";
    let mut inst = fmu.import.instantiate_cs(name, false, true).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    assert_eq!(status(inst.set_integer(&[fmu.vr("mode")], &[7])), "Error");
    assert_logged(
        name,
        &["fmi2SetInteger", "mode", "7", &format!("max = {max}")],
    );
    let mut m = [0];
    inst.get_integer(&[fmu.vr("mode")], &mut m).unwrap();
    assert_eq!(
        m[0],
        start_int(&fmu, "mode"),
        "a refused set changes nothing"
    );
    Common::exit_initialization_mode(&mut inst).unwrap();
    step(&mut inst, 0.0, 1e-3);
    println!(
        "mode = 7: {:?}",
        log_of(name).iter().find(|l| l.contains("fmi2SetInteger"))
    );
}
