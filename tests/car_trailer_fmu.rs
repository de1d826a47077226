//! Oracle tests of the packed car and trailer FMUs (`dist/car.fmu`, `dist/trailer.fmu`)
//! through the FMI 2.0 C ABI with rust-fmi, treating each FMU as a black box: every expected
//! value is computed here from the formulas of spec §1, §2, §5 and §7, with the FMU's
//! own parameters read from the start values of its model description (and overridden through
//! fmi2SetReal where a test needs it).
//!
//! Car (§1, §7 "Car alone"): steady yaw-rate gain r/δ = u/(L + K_us·u²); full-throttle
//! 0–60 mph in 10 ± 0.5 s against the test's own integration of m·u̇ = F_trac − RL(u); top
//! speed at P_max/u = RL(u); a parked steered car stays put; reversing; trimmed cruise; grade.
//! Trailer (§2): coast-down against −RL(u)/m_x (m_x = m + J_drive/r_w²); traction limit
//! F_drive = F_drive_max = μ·W_front in closed form; straight running with δ_t = 0; ω_wheel.
//! Both (§5, FMI): the ModelStructure's feed-through declarations are what the FMU does;
//! invalid parameters are refused by fmi2ExitInitializationMode naming the parameter; results
//! do not depend on the communication step; FMU-state round trips are bit-identical.

mod common;

use common::*;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::traits::FmiImport;
use std::collections::{BTreeMap, BTreeSet};

/// the spec (docs/spec/equations.md) conventions: g = 9.81 m/s².
const G: f64 = 9.81;
/// 60 mph in m/s (spec §6 `accel_0_60`: the first crossing of 26.8224 m/s).
const MPH60: f64 = 26.8224;
/// 55 mph (spec §6 `cruise`).
const V55: f64 = 24.587;
/// Speed scale of the rolling-resistance sign smoothing tanh(u/0.1) (§1).
const U_RR: f64 = 0.1;

// ------------------------------------------------------------------ helpers

/// A started instance with the parameters `params` set during initialisation.
fn started_with(fmu: &Fmu, name: &str, params: &[(&str, f64)]) -> InstanceCS {
    fmu.started(name, |inst| {
        for &(n, v) in params {
            inst.set_real(&[fmu.vr(n)], &[v])
                .unwrap_or_else(|e| panic!("fmi2SetReal {n} = {v}: {e:?}"));
        }
    })
}

/// A parameter's value for the test's formulas: the override if the test sets one, else the
/// FMU's start value.
fn param(fmu: &Fmu, overrides: &[(&str, f64)], name: &str) -> f64 {
    overrides
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, v)| v)
        .unwrap_or_else(|| fmu.start(name))
}

/// ModelStructure/Outputs of the archive's description: output name → names of the inputs
/// it declares a direct dependency on (indices are 1-based into ModelVariables).
fn declared_dependencies(fmu: &Fmu) -> BTreeMap<String, BTreeSet<String>> {
    let md = fmu.import.model_description();
    let name = |index: u32| {
        md.model_variables.variables[index as usize - 1]
            .name
            .clone()
    };
    md.model_structure
        .outputs
        .unknowns
        .iter()
        .map(|u| {
            (
                name(u.index),
                u.dependencies.iter().map(|&i| name(i)).collect(),
            )
        })
        .collect()
}

/// Scalar RK4 of the state (x, u) with ẋ = u, u̇ = f(u), from (0, u0) over `t_end` in steps of `dt`.
fn rk4_scalar(f: impl Fn(f64) -> f64, u0: f64, t_end: f64, dt: f64) -> (f64, f64) {
    let n = (t_end / dt).round() as usize;
    let (mut x, mut u) = (0.0, u0);
    for _ in 0..n {
        let k1 = f(u);
        let u2 = u + 0.5 * dt * k1;
        let k2 = f(u2);
        let u3 = u + 0.5 * dt * k2;
        let k3 = f(u3);
        let u4 = u + dt * k3;
        let k4 = f(u4);
        x += dt / 6.0 * (u + 2.0 * u2 + 2.0 * u3 + u4);
        u += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    (x, u)
}

/// Root of a continuous f on [lo, hi] (f(lo), f(hi) of opposite sign) by bisection.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    assert!(f_lo * f(hi) < 0.0, "no sign change on [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

// ------------------------------------------------------------------ the car's formulas (§1)

/// The car's parameters the oracles need, from the FMU's start values (plus overrides).
#[derive(Clone, Copy, Debug)]
struct CarP {
    m: f64,
    a1: f64,
    a2: f64,
    c_af: f64,
    c_ar: f64,
    f_trac_max: f64,
    p_max: f64,
    crr: f64,
    cda: f64,
    rho: f64,
    grade: f64,
}

impl CarP {
    fn read(fmu: &Fmu, o: &[(&str, f64)]) -> Self {
        let p = |n| param(fmu, o, n);
        CarP {
            m: p("m"),
            a1: p("a1"),
            a2: p("a2"),
            c_af: p("C_af"),
            c_ar: p("C_ar"),
            f_trac_max: p("F_trac_max"),
            p_max: p("P_max"),
            crr: p("Crr"),
            cda: p("CdA"),
            rho: p("rho"),
            grade: p("grade"),
        }
    }

    fn wheelbase(&self) -> f64 {
        self.a1 + self.a2
    }

    /// K_us = (m/L)(a2/C_af − a1/C_ar) (§7).
    fn k_us(&self) -> f64 {
        self.m / self.wheelbase() * (self.a2 / self.c_af - self.a1 / self.c_ar)
    }

    /// F_rr + F_aero + F_grade = Crr·m·g·cos θ·tanh(u/0.1) + ½ρ·CdA·u|u| + m·g·sin θ (§1).
    fn road_load(&self, u: f64) -> f64 {
        self.crr * self.m * G * self.grade.cos() * (u / U_RR).tanh()
            + 0.5 * self.rho * self.cda * u * u.abs()
            + self.m * G * self.grade.sin()
    }

    /// Full-throttle traction: min(F_trac_max, P_max / max(u, 1 m/s)) (§1).
    fn full_throttle(&self, u: f64) -> f64 {
        self.f_trac_max.min(self.p_max / u.max(1.0))
    }
}

fn car() -> Fmu {
    load("car")
}

const CAR_INPUTS: [&str; 4] = ["delta", "v_ref", "F_hitch_x", "F_hitch_y"];

// ------------------------------------------------------------------ car (§1, §7)

#[test]
fn car_steady_yaw_rate_gain_matches_the_bicycle_formula() {
    let fmu = car();
    let delta = 0.01;
    let h = 1e-2;
    for u in [10.0, 20.0, 30.0] {
        let p = CarP::read(&fmu, &[]);
        let name = format!("car-yaw-gain-{u}");
        let mut inst = started_with(&fmu, &name, &[("v0", u)]);
        set(&fmu, &mut inst, &["delta", "v_ref"], &[delta, u]);
        let n = (30.0 / h) as usize;
        for k in 0..n {
            step(&mut inst, k as f64 * h, h);
        }
        let (vx, r) = (out(&fmu, &mut inst, "vx"), out(&fmu, &mut inst, "r"));
        let r_prev = r;
        step(&mut inst, n as f64 * h, h);
        let r_next = out(&fmu, &mut inst, "r");
        assert!(
            (r_next - r_prev).abs() < 1e-7 * r.abs(),
            "{u} m/s: not steady ({r_prev} → {r_next})"
        );
        assert!(
            (vx - u).abs() < 1e-3,
            "{u} m/s: the driver holds the speed: vx = {vx}"
        );
        // steady yaw rate of the linear bicycle at the speed the car actually runs
        let gain = r / delta;
        let want = vx / (p.wheelbase() + p.k_us() * vx * vx);
        let err = (gain - want) / want;
        println!(
            "yaw gain at {u} m/s: r/δ = {gain:.6} 1/s, u/(L + K_us·u²) = {want:.6} 1/s (K_us = {:.6} rad/(m/s²)), \
             error {:+.4e} %",
            p.k_us(),
            100.0 * err
        );
        assert!(
            err.abs() < 0.01,
            "{u} m/s: r/δ = {gain} vs {want} ({:+.3} %)",
            100.0 * err
        );
    }
}

/// First crossing of `level` by linear interpolation between samples (t, v).
fn first_crossing(samples: &[(f64, f64)], level: f64) -> Option<f64> {
    samples
        .windows(2)
        .find(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
}

#[test]
fn car_full_throttle_0_60_mph_in_10_seconds() {
    let fmu = car();
    let p = CarP::read(&fmu, &[]);
    let h = 1e-3;
    let mut inst = started_with(&fmu, "car-0-60", &[]);
    set1(&fmu, &mut inst, "v_ref", 40.0);
    let (vx_vr, ft_vr) = (fmu.vr("vx"), fmu.vr("F_trac"));
    let mut samples = vec![(0.0, get1(&mut inst, vx_vr))];
    let n = (12.0 / h) as usize;
    for k in 0..n {
        let t = k as f64 * h;
        step(&mut inst, t, h);
        let u = get1(&mut inst, vx_vr);
        // full throttle: the driver sits on its traction/power limit all the way
        let f = get1(&mut inst, ft_vr);
        assert!(
            rel(f, p.full_throttle(u)) < 1e-12,
            "t = {}: F_trac {f} vs limit {}",
            t + h,
            p.full_throttle(u)
        );
        samples.push((t + h, u));
    }
    let t60 = first_crossing(&samples, MPH60).expect("60 mph reached within 12 s");
    // the test's own solution of m·u̇ = min(F_trac_max, P_max/max(u, 1)) − RL(u), straight ahead
    let dt = 1e-5;
    let (mut t, mut u) = (0.0, 0.0);
    let acc = |u: f64| (p.full_throttle(u) - p.road_load(u)) / p.m;
    let mut ode = vec![(0.0, 0.0)];
    while t < 11.0 {
        let k1 = acc(u);
        let k2 = acc(u + 0.5 * dt * k1);
        let k3 = acc(u + 0.5 * dt * k2);
        let k4 = acc(u + dt * k3);
        u += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += dt;
        ode.push((t, u));
    }
    let t60_ode = first_crossing(&ode, MPH60).unwrap();
    println!("car alone, full throttle: 0–60 mph in {t60:.4} s (the test's ODE: {t60_ode:.4} s; paper 10 s ± 0.5 s)");
    assert!(
        (t60 - 10.0).abs() <= 0.5,
        "0–60 mph in {t60} s, not 10 ± 0.5 s"
    );
    assert!(
        (t60 - t60_ode).abs() < 2e-3,
        "0–60 mph: FMU {t60} s vs ODE {t60_ode} s"
    );
}

#[test]
fn car_top_speed_is_where_power_meets_road_load() {
    let fmu = car();
    let p = CarP::read(&fmu, &[]);
    // P_max/u = Crr·m·g + ½ρ·CdA·u² (flat; tanh = 1 at these speeds)
    let u_top = bisect(|u| p.p_max / u - p.road_load(u), 5.0, 200.0);
    assert!(
        p.p_max / u_top < p.f_trac_max,
        "premise: power-limited at the top speed"
    );
    assert!(
        (45.0..=60.0).contains(&u_top),
        "analytic top speed {u_top} m/s is not plausible (45–60 m/s)"
    );
    let h = 1e-2;
    let mut inst = started_with(&fmu, "car-top-speed", &[]);
    set1(&fmu, &mut inst, "v_ref", 100.0);
    let n = (400.0 / h) as usize;
    let mut u_max: f64 = 0.0;
    for k in 0..n {
        step(&mut inst, k as f64 * h, h);
        u_max = u_max.max(out(&fmu, &mut inst, "vx"));
    }
    let u = out(&fmu, &mut inst, "vx");
    let f = out(&fmu, &mut inst, "F_trac");
    println!(
        "car top speed: {u:.6} m/s after 400 s ({:.2} km/h; analytic root {u_top:.6} m/s, error {:+.3e} %)",
        u * 3.6,
        100.0 * (u - u_top) / u_top
    );
    assert!(rel(u, u_top) < 0.01, "top speed {u} vs {u_top}");
    assert!(
        u_max <= u_top * (1.0 + 1e-9),
        "no overshoot of the top speed: {u_max}"
    );
    assert!(
        rel(f, p.p_max / u) < 1e-12,
        "power-limited: F_trac {f} vs P_max/u {}",
        p.p_max / u
    );
}

#[test]
fn parked_car_with_7_degrees_of_lock_stays_put() {
    let fmu = car();
    let h = 1e-3;
    let mut inst = started_with(&fmu, "car-parked", &[]);
    set(
        &fmu,
        &mut inst,
        &["delta", "v_ref"],
        &[7f64.to_radians(), 0.0],
    );
    let pos = fmu.vrs(&["x", "y", "hitch_x", "hitch_y"]);
    let p0 = get(&mut inst, &pos);
    let (mut d_cg, mut d_ball): (f64, f64) = (0.0, 0.0);
    for k in 0..(5.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
        let p = get(&mut inst, &pos);
        d_cg = d_cg.max((p[0] - p0[0]).hypot(p[1] - p0[1]));
        d_ball = d_ball.max((p[2] - p0[2]).hypot(p[3] - p0[3]));
    }
    println!("parked car, δ = 7°, 5 s: CG moved {d_cg:e} m, hitch ball {d_ball:e} m");
    assert!(
        d_cg < 1e-3 && d_ball < 1e-3,
        "moved: CG {d_cg} m, ball {d_ball} m (limit 1 mm)"
    );
}

#[test]
fn car_reversing_is_finite_and_steers_the_right_way() {
    let fmu = car();
    let p = CarP::read(&fmu, &[]);
    let h = 1e-3;
    let delta = 0.05;
    let mut inst = started_with(&fmu, "car-reverse", &[]);
    set(&fmu, &mut inst, &["delta", "v_ref"], &[delta, -3.0]);
    let outs = fmu.vrs(
        &fmu.reals("output")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    for k in 0..(30.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
        let o = get(&mut inst, &outs);
        assert!(
            o.iter().all(|v| v.is_finite()),
            "t = {}: non-finite output {o:?}",
            (k + 1) as f64 * h
        );
    }
    let (u, r) = (out(&fmu, &mut inst, "vx"), out(&fmu, &mut inst, "r"));
    // Steady reversing, solved from §1 with u_r = |u| and the sign(u)·δ term: with w = −u > 0,
    // α_f = (v + a1·r)/w + δ, α_r = (v − a2·r)/w, a1·F_yf = a2·F_yr, F_yf + F_yr = m·u·r give
    // r = u·δ/(L − K_us·u²) — the understeer term changes sign in reverse (the rear axle
    // leads), and r < 0 for δ > 0 (the wheels still steer the car's nose left of its path).
    let want = u * delta / (p.wheelbase() - p.k_us() * u * u);
    println!("reversing at v_ref = −3 m/s, δ = {delta}: u = {u:.6} m/s, r = {r:.6} rad/s (formula {want:.6})");
    assert!((u + 3.0).abs() < 1e-3, "reverses at v_ref: u = {u}");
    assert!(
        r < 0.0 && rel(r, want) < 0.01,
        "reversing with left lock yaws clockwise: r = {r} vs {want}"
    );
}

#[test]
fn trimmed_cruise_holds_its_speed() {
    let fmu = car();
    let p = CarP::read(&fmu, &[]);
    let rl = p.road_load(V55);
    let h = 1e-3;
    let mut inst = started_with(&fmu, "car-trimmed-cruise", &[("v0", V55), ("F_trac0", rl)]);
    set1(&fmu, &mut inst, "v_ref", V55);
    assert!(
        rel(out(&fmu, &mut inst, "F_trac"), rl) < 1e-12,
        "trim: F_trac = F_trac0 at t = 0"
    );
    let mut worst: f64 = 0.0;
    for k in 0..(5.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
        worst = worst.max((out(&fmu, &mut inst, "vx") - V55).abs());
    }
    println!("trimmed cruise at {V55} m/s (F_trac0 = {rl:.4} N): worst speed deviation over 5 s {worst:e} m/s");
    assert!(worst < 1e-3, "trimmed cruise drifts by {worst} m/s");
}

#[test]
fn uphill_5_percent_steady_traction_is_road_load_plus_grade_force() {
    let fmu = car();
    let theta = 0.05f64.atan();
    let o = [("grade", theta), ("v0", 20.0)];
    let p = CarP::read(&fmu, &o);
    let h = 1e-2;
    let mut inst = started_with(&fmu, "car-grade", &o);
    set1(&fmu, &mut inst, "v_ref", 20.0);
    for k in 0..(60.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
    }
    let (u, f, ax) = (
        out(&fmu, &mut inst, "vx"),
        out(&fmu, &mut inst, "F_trac"),
        out(&fmu, &mut inst, "ax"),
    );
    let want = p.road_load(u); // includes m·g·sin θ
    let flat = CarP { grade: 0.0, ..p }.road_load(u);
    println!(
        "5 % uphill at {u:.6} m/s: F_trac {f:.4} N vs RL + m·g·sin θ = {want:.4} N (flat RL {flat:.4} N), \
         error {:+.3e} %, ax {ax:e}",
        100.0 * (f - want) / want
    );
    assert!((u - 20.0).abs() < 1e-3, "holds 20 m/s uphill: {u}");
    assert!(rel(f, want) < 0.005, "F_trac {f} vs {want}");
    assert!(
        f - flat > 0.99 * p.m * G * theta.sin(),
        "the grade force is there"
    );
}

// ------------------------------------------------------------------ the trailer's formulas (§2)

#[derive(Clone, Copy, Debug)]
struct TrailerP {
    m: f64,
    a: f64,
    b: f64,
    h: f64,
    r_w: f64,
    mu: f64,
    crr: f64,
    cd: f64,
    area: f64,
    rho: f64,
    j_drive: f64,
    grade: f64,
}

impl TrailerP {
    fn read(fmu: &Fmu, o: &[(&str, f64)]) -> Self {
        let p = |n| param(fmu, o, n);
        TrailerP {
            m: p("m"),
            a: p("a"),
            b: p("b"),
            h: p("h"),
            r_w: p("r_w"),
            mu: p("mu"),
            crr: p("Crr"),
            cd: p("Cd"),
            area: p("A"),
            rho: p("rho"),
            j_drive: p("J_drive"),
            grade: p("grade"),
        }
    }

    /// m_x = m + J_drive / r_w² (§2).
    fn m_x(&self) -> f64 {
        self.m + self.j_drive / (self.r_w * self.r_w)
    }

    /// F_rr = Crr·m·g·cos θ·tanh(u/0.1).
    fn f_rr(&self, u: f64) -> f64 {
        self.crr * self.m * G * self.grade.cos() * (u / U_RR).tanh()
    }

    /// F_rr + ½ρ·Cd·A·u|u| + m·g·sin θ.
    fn road_load(&self, u: f64) -> f64 {
        self.f_rr(u)
            + 0.5 * self.rho * self.cd * self.area * u * u.abs()
            + self.m * G * self.grade.sin()
    }

    /// F_drive_max = μ(m g b cos θ + h F_rr)/(a + b + μ h) (§2).
    fn f_drive_max(&self, u: f64) -> f64 {
        self.mu * (self.m * G * self.b * self.grade.cos() + self.h * self.f_rr(u))
            / (self.a + self.b + self.mu * self.h)
    }

    /// W_f = (m g cos θ b − h (F_d − F_rr))/(a + b) (§2), unclamped.
    fn w_front(&self, u: f64, f_d: f64) -> f64 {
        (self.m * G * self.grade.cos() * self.b - self.h * (f_d - self.f_rr(u))) / (self.a + self.b)
    }
}

fn trailer() -> Fmu {
    load("trailer")
}

const TRAILER_INPUTS: [&str; 4] = ["tau_wheel", "F_hitch_x", "F_hitch_y", "delta_t"];

// ------------------------------------------------------------------ trailer (§2)

#[test]
fn trailer_coast_down_matches_the_road_load_deceleration() {
    let fmu = trailer();
    let o = [("v0", 25.0)];
    let p = TrailerP::read(&fmu, &o);
    let mx = p.m_x();
    let mut inst = started_with(&fmu, "trailer-coast-down", &o);
    // t = 0+: the derivative at the start, before any step
    let ax0 = out(&fmu, &mut inst, "ax");
    let want0 = -p.road_load(25.0) / mx;
    let err0 = (ax0 - want0) / want0;
    println!("coast-down from 25 m/s: ax(0+) = {ax0:.9} m/s² vs −RL(25)/m_x = {want0:.9} m/s² (relative {err0:+.3e})");
    assert!(err0.abs() < 1e-6, "ax(0+) {ax0} vs {want0}");

    let h = 1e-3;
    let (x_vr, u_vr, w_vr) = (fmu.vr("x"), fmu.vr("vx"), fmu.vr("omega_wheel"));
    let decel = |u: f64| -p.road_load(u) / mx;
    let mut worst_u: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for k in 0..(20.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
        let u = get1(&mut inst, u_vr);
        // ω_wheel = u/r_w when δ_t = 0
        let w = get1(&mut inst, w_vr);
        assert!(
            (w - u / p.r_w).abs() <= 1e-12 * (u / p.r_w).abs(),
            "ω_wheel {w} vs u/r_w {}",
            u / p.r_w
        );
        let t = (k + 1) as f64 * h;
        if (k + 1) % 1000 == 0 {
            // the test's fine RK4 of du/dt = −RL(u)/m_x (and dx/dt = u)
            let (x_ref, u_ref) = rk4_scalar(decel, 25.0, t, 1e-4);
            worst_u = worst_u.max((u - u_ref).abs());
            worst_x = worst_x.max((get1(&mut inst, x_vr) - x_ref).abs());
        }
    }
    let u20 = get1(&mut inst, u_vr);
    let (_, u_ref) = rk4_scalar(decel, 25.0, 20.0, 1e-4);
    println!(
        "coast-down: u(20 s) = {u20:.9} m/s vs ODE {u_ref:.9} m/s (|Δ| = {:.3e}); worst over the 1 s samples |Δu| {worst_u:.3e} m/s, |Δx| {worst_x:.3e} m",
        (u20 - u_ref).abs()
    );
    assert!((u20 - u_ref).abs() < 1e-6, "u(20 s) {u20} vs {u_ref}");
    assert!(
        worst_u < 1e-6 && worst_x < 1e-6,
        "trajectory: |Δu| {worst_u}, |Δx| {worst_x}"
    );
}

#[test]
fn trailer_drive_force_saturates_at_mu_times_front_load() {
    let fmu = trailer();
    let cases: [&[(&str, f64)]; 4] = [
        &[("v0", 0.0)],
        &[("v0", 10.0)],
        &[("v0", 10.0), ("grade", 0.05f64.atan())],
        &[("v0", 20.0), ("mu", 0.5)],
    ];
    for (c, o) in cases.iter().enumerate() {
        let p = TrailerP::read(&fmu, o);
        let name = format!("trailer-saturation-{c}");
        let mut inst = started_with(&fmu, &name, o);
        let names = ["vx", "F_drive", "F_drive_max", "W_front"];
        let vrs = fmu.vrs(&names);
        // tau_wheel = 0: the limit is already known and does not depend on the torque
        let idle = get(&mut inst, &vrs);
        assert!(
            rel(idle[2], p.f_drive_max(idle[0])) < 1e-9,
            "case {c}: F_drive_max {} vs closed form {}",
            idle[2],
            p.f_drive_max(idle[0])
        );
        // moderate torque: passes unclipped, W_f from the pitch balance
        let tau = 100.0;
        set1(&fmu, &mut inst, "tau_wheel", tau);
        let v = get(&mut inst, &vrs);
        assert!(
            rel(v[1], tau / p.r_w) < 1e-12,
            "case {c}: F_drive {} vs τ/r_w {}",
            v[1],
            tau / p.r_w
        );
        assert!(
            rel(v[3], p.w_front(v[0], v[1])) < 1e-9,
            "case {c}: W_front {} vs {}",
            v[3],
            p.w_front(v[0], v[1])
        );
        assert_eq!(
            v[2].to_bits(),
            idle[2].to_bits(),
            "case {c}: F_drive_max is independent of tau_wheel"
        );
        // braking beyond the limit: F_d = −μ·W_f, W_f = (m g b cos θ + h F_rr)/(a + b − μ h)
        set1(&fmu, &mut inst, "tau_wheel", -1e6);
        let v = get(&mut inst, &vrs);
        let w_brake =
            (p.m * G * p.b * p.grade.cos() + p.h * p.f_rr(v[0])) / (p.a + p.b - p.mu * p.h);
        assert!(
            rel(v[3], w_brake) < 1e-9,
            "case {c}: braking W_front {} vs {w_brake}",
            v[3]
        );
        assert!(
            rel(v[1], -p.mu * v[3]) < 1e-9,
            "case {c}: braking F_drive {} vs −μ·W_front {}",
            v[1],
            -p.mu * v[3]
        );
        // driving with a huge torque: F_drive == F_drive_max == μ·W_front, and the closed form
        set1(&fmu, &mut inst, "tau_wheel", 1e6);
        let h = 1e-3;
        for k in 0..=2000usize {
            if k > 0 {
                step(&mut inst, (k - 1) as f64 * h, h);
            }
            if k % 500 != 0 {
                continue;
            }
            let v = get(&mut inst, &vrs);
            let (u, f_d, f_max, w) = (v[0], v[1], v[2], v[3]);
            let closed = p.f_drive_max(u);
            assert!(
                rel(f_d, f_max) < 1e-9,
                "case {c}, t = {}: F_drive {f_d} vs F_drive_max {f_max}",
                k as f64 * h
            );
            assert!(
                rel(f_d, p.mu * w) < 1e-9,
                "case {c}: F_drive {f_d} vs μ·W_front {}",
                p.mu * w
            );
            assert!(
                rel(f_max, closed) < 1e-9,
                "case {c}: F_drive_max {f_max} vs closed form {closed}"
            );
            if k == 2000 {
                println!(
                    "saturation case {o:?}: u = {u:.4} m/s, F_drive = {f_d:.6} N, F_drive_max = {f_max:.6} N, \
                     closed form {closed:.6} N (rel {:.2e}), μ·W_front = {:.6} N",
                    rel(f_max, closed),
                    p.mu * w
                );
            }
        }
    }
}

#[test]
fn trailer_with_straight_wheel_and_no_hitch_force_goes_straight_forever() {
    let fmu = trailer();
    let p = TrailerP::read(&fmu, &[]);
    let h = 1e-3;
    let mut inst = started_with(&fmu, "trailer-straight", &[]);
    set(&fmu, &mut inst, &TRAILER_INPUTS, &[50.0, 0.0, 0.0, 0.0]);
    let vrs = fmu.vrs(&["x", "y", "psi", "vx", "vy", "r", "tongue_y", "omega_wheel"]);
    let mut x_prev = -1.0;
    for k in 0..(100.0 / h) as usize {
        step(&mut inst, k as f64 * h, h);
        let v = get(&mut inst, &vrs);
        let t = (k + 1) as f64 * h;
        assert!(
            v[1] == 0.0 && v[2] == 0.0,
            "t = {t}: y = {:e}, psi = {:e}",
            v[1],
            v[2]
        );
        assert!(
            v[4] == 0.0 && v[5] == 0.0 && v[6] == 0.0,
            "t = {t}: vy {:e}, r {:e}, tongue_y {:e}",
            v[4],
            v[5],
            v[6]
        );
        assert!(v[0] > x_prev, "t = {t}: moves forward");
        assert!(
            (v[7] - v[3] / p.r_w).abs() <= 1e-12 * (v[3] / p.r_w).abs(),
            "ω_wheel = u/r_w"
        );
        x_prev = v[0];
    }
    let v = get(&mut inst, &vrs);
    println!(
        "straight, τ = 50 N·m, 100 s: x = {:.3} m, u = {:.4} m/s, y = {:e}, psi = {:e}",
        v[0], v[3], v[1], v[2]
    );
}

// ------------------------------------------------------------------ both: feed-through (§5)

/// At an operating point where every declared dependency has an effect (heading ≠ 0 so that
/// both hitch-force components enter the body frame, a drive force so that δ_t enters u̇),
/// changing one input at a time without a step changes exactly the outputs that
/// ModelStructure declares dependent on it; all other outputs stay bit-identical. `checked`
/// picks the outputs judged at this point: the trailer's service brake (spec §8.3) needs two
/// points, as a friction force does — sliding, F_brake = −B whatever the other forces while
/// u̇ sees them all; held at rest, F_brake = −F_ext sees them all while u̇ = 0.
fn feed_through_matches_model_structure(
    fmu: &Fmu,
    params: &[(&str, f64)],
    inputs: &[&str],
    base: &[f64],
    delta: &[f64],
    checked: fn(&str) -> bool,
) {
    let deps = declared_dependencies(fmu);
    let outputs = fmu.reals("output");
    assert_eq!(
        deps.keys().cloned().collect::<BTreeSet<_>>(),
        outputs.iter().cloned().collect(),
        "every output is in ModelStructure"
    );
    let out_vrs = fmu.vrs(&outputs.iter().map(String::as_str).collect::<Vec<_>>());
    let name = format!("{}-feed-through", fmu.id);
    let mut inst = started_with(fmu, &name, params);
    set(fmu, &mut inst, inputs, base);
    for k in 0..100 {
        step(&mut inst, k as f64 * 1e-3, 1e-3);
    }
    let mut seen = Vec::new();
    for (j, input) in inputs.iter().enumerate() {
        let before = get(&mut inst, &out_vrs);
        set1(fmu, &mut inst, input, base[j] + delta[j]);
        let after = get(&mut inst, &out_vrs);
        for (i, o) in outputs.iter().enumerate().filter(|(_, o)| checked(o)) {
            let changed = before[i].to_bits() != after[i].to_bits();
            let declared = deps[o].contains(*input);
            assert_eq!(
                changed,
                declared,
                "{}: {o} {} when {input} changes without a step ({:e} → {:e}), ModelStructure declares {:?}",
                fmu.id,
                if changed { "changes" } else { "does not change" },
                before[i],
                after[i],
                deps[o]
            );
            if changed {
                seen.push(format!("{o}←{input}"));
            }
        }
        set1(fmu, &mut inst, input, base[j]);
        let back = get(&mut inst, &out_vrs);
        assert!(
            before
                .iter()
                .zip(&back)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{}: restoring {input} restores the outputs",
            fmu.id
        );
    }
    println!(
        "{} direct feed-through observed: {}",
        fmu.id,
        seen.join(", ")
    );
}

#[test]
fn trailer_feed_through_is_what_model_structure_declares() {
    let fmu = trailer();
    let p = TrailerP::read(&fmu, &[]);
    let deps = declared_dependencies(&fmu);
    for (o, i) in [
        ("F_drive", "tau_wheel"),
        ("W_front", "tau_wheel"),
        ("omega_wheel", "delta_t"),
        ("ax", "tau_wheel"),
    ] {
        assert!(
            deps[o].contains(i),
            "spec §5 declares {o} on {i}: {:?}",
            deps[o]
        );
    }
    // moving (the brake, when applied, slides at −B): every output but F_brake
    let with_brake = [TRAILER_INPUTS.as_slice(), &["F_brake_cmd"]].concat();
    feed_through_matches_model_structure(
        &fmu,
        &[("v0", 10.0), ("psi0", 0.3)],
        &with_brake,
        &[100.0, -200.0, 50.0, 0.02, 0.0],
        &[300.0, 40.0, 30.0, 0.03, 3000.0],
        |o| o != "F_brake",
    );
    // held at rest by the brake (F_ext ≈ 350 N < B = 1000 N): F_brake = −F_ext; a step of
    // τ breaks the hold (F_brake = −B), and B − 800 N < F_ext lets it slide
    feed_through_matches_model_structure(
        &fmu,
        &[("v0", 0.0), ("psi0", 0.3)],
        &with_brake,
        &[100.0, -200.0, 50.0, 0.02, 1000.0],
        &[300.0, 40.0, 30.0, 0.03, -800.0],
        |o| o == "F_brake",
    );
    // the new values are the formulas': F_drive = τ/r_w, x untouched
    let mut inst = started_with(&fmu, "trailer-feed-through-values", &[("v0", 10.0)]);
    set1(&fmu, &mut inst, "tau_wheel", 100.0);
    step(&mut inst, 0.0, 1e-3);
    let x = out(&fmu, &mut inst, "x");
    set1(&fmu, &mut inst, "tau_wheel", 400.0);
    let f = out(&fmu, &mut inst, "F_drive");
    assert!(
        rel(f, 400.0 / p.r_w) < 1e-12,
        "F_drive {f} vs {}",
        400.0 / p.r_w
    );
    let u = out(&fmu, &mut inst, "vx");
    assert!(rel(out(&fmu, &mut inst, "W_front"), p.w_front(u, f)) < 1e-9);
    assert_eq!(
        out(&fmu, &mut inst, "x").to_bits(),
        x.to_bits(),
        "x waits for a step"
    );
}

#[test]
fn car_feed_through_is_what_model_structure_declares() {
    let fmu = car();
    let deps = declared_dependencies(&fmu);
    for i in ["F_hitch_x", "F_hitch_y"] {
        assert!(
            deps["ax"].contains(i),
            "spec §5 declares ax on {i}: {:?}",
            deps["ax"]
        );
    }
    // Which outputs move with which input, exactly: `car_outputs_are_exact` in
    // tests/model_structure.rs, at this operating point (cruise) and at the others it needs —
    // F_trac follows the hitch force only while the brake holds or creeps (spec §8.2), so no
    // single point shows all of the car's feed-through.
}

// ------------------------------------------------------------------ both: parameter refusal

/// spec §5.1: the declared minimum is the real one (m ≥ 1 kg), so m = 0 is refused where it is
/// set, naming m and the bound, and the refusal changes nothing: initialisation then succeeds
/// with the default mass. (Before, the description said min = 0 and only the end of
/// initialisation refused it.)
#[test]
fn zero_mass_is_refused_when_set_naming_m_and_its_minimum() {
    for fmu in [car(), trailer()] {
        let name = format!("{}-m-zero", fmu.id);
        let mut inst = fmu.import.instantiate_cs(&name, false, true).unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        assert_eq!(
            status(inst.set_real(&[fmu.vr("m")], &[0.0])),
            "Error",
            "{}",
            fmu.id
        );
        assert_logged(&name, &["fmi2SetReal", "m (vr", "below min = 1"]);
        assert_eq!(
            status(Common::exit_initialization_mode(&mut inst)),
            "OK",
            "{}: the refused value was not set",
            fmu.id
        );
    }
}

// ------------------------------------------------------------------ both: step-size independence

/// Inputs that change only at multiples of 10 ms: their value on [t_j, t_j + 10 ms), t_j = j·10 ms.
fn car_inputs_at(t_j: f64) -> [f64; 4] {
    [
        0.03 * (1.5 * t_j).sin(),
        15.0 + 3.0 * (0.8 * t_j).sin(),
        -300.0,
        100.0 * t_j.sin(),
    ]
}

fn trailer_inputs_at(t_j: f64) -> [f64; 4] {
    [
        200.0 + 150.0 * (3.0 * t_j).sin(),
        100.0,
        -40.0 * t_j.cos(),
        0.05 * (2.0 * t_j).sin(),
    ]
}

/// (x, y) after `t_end` at communication step h = 10 ms / `per_segment`.
fn run_segments(
    fmu: &Fmu,
    name: &str,
    params: &[(&str, f64)],
    inputs_at: fn(f64) -> [f64; 4],
    names: &[&str],
    per_segment: usize,
    t_end: f64,
) -> (f64, f64) {
    let seg = 1e-2;
    let h = seg / per_segment as f64;
    let mut inst = started_with(fmu, name, params);
    let vrs = fmu.vrs(names);
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        if k % per_segment == 0 {
            let u = inputs_at((k / per_segment) as f64 * seg);
            inst.set_real(&vrs, &u).unwrap();
        }
        step(&mut inst, k as f64 * h, h);
    }
    (out(fmu, &mut inst, "x"), out(fmu, &mut inst, "y"))
}

#[test]
#[allow(clippy::type_complexity)] // one table of cases: (FMU, parameters, inputs at t, input names)
fn results_do_not_depend_on_the_communication_step() {
    let cases: [(Fmu, &[(&str, f64)], fn(f64) -> [f64; 4], &[&str]); 2] = [
        (car(), &[("v0", 12.0)], car_inputs_at, &CAR_INPUTS),
        (
            trailer(),
            &[("v0", 10.0)],
            trailer_inputs_at,
            &TRAILER_INPUTS,
        ),
    ];
    for (fmu, params, inputs_at, names) in cases {
        let runs: Vec<(f64, (f64, f64))> = [100usize, 10, 1]
            .iter()
            .map(|&per| {
                (
                    1e-2 / per as f64,
                    run_segments(
                        &fmu,
                        &format!("{}-h-{per}", fmu.id),
                        params,
                        inputs_at,
                        names,
                        per,
                        5.0,
                    ),
                )
            })
            .collect();
        for a in 0..runs.len() {
            for b in a + 1..runs.len() {
                let ((ha, pa), (hb, pb)) = (runs[a], runs[b]);
                let d = (pa.0 - pb.0).hypot(pa.1 - pb.1);
                println!(
                    "{}: |p(h = {ha:e}) − p(h = {hb:e})| after 5 s = {d:.3e} m (x ≈ {:.3} m, y ≈ {:.3} m)",
                    fmu.id, pa.0, pa.1
                );
                assert!(
                    (pa.0 - pb.0).abs() < 1e-6 && (pa.1 - pb.1).abs() < 1e-6,
                    "{}: h = {ha} vs {hb}: Δx {}, Δy {}",
                    fmu.id,
                    pa.0 - pb.0,
                    pa.1 - pb.1
                );
            }
        }
    }
}

// ------------------------------------------------------------------ both: FMU-state round trip

/// All outputs after each of `n` steps of `h` from `t0`, the inputs from `inputs(t)`.
fn record(
    fmu: &Fmu,
    inst: &mut InstanceCS,
    names: &[&str],
    inputs: fn(f64) -> [f64; 4],
    t0: f64,
    h: f64,
    n: usize,
) -> Vec<Vec<f64>> {
    let in_vrs = fmu.vrs(names);
    let outs = fmu.vrs(
        &fmu.reals("output")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            inst.set_real(&in_vrs, &inputs(t)).unwrap();
            step(inst, t, h);
            get(inst, &outs)
        })
        .collect()
}

/// Car: full throttle with weaving, the driver clamp released at 6 s (v_ref drops to 16 m/s),
/// pulled back by a trailer-like hitch force.
fn car_scenario(t: f64) -> [f64; 4] {
    [
        0.02 * (1.3 * t).sin(),
        if t < 6.0 { 40.0 } else { 16.0 },
        -260.0,
        40.0 * (2.0 * t).sin(),
    ]
}

/// Trailer: driven hard enough to hit the traction limit now and then, steered by a weaving
/// drawbar, pushed and pulled at the coupler.
fn trailer_scenario(t: f64) -> [f64; 4] {
    [
        400.0 + 1200.0 * (1.1 * t).sin(),
        150.0,
        -50.0 * (1.7 * t).cos(),
        0.06 * (0.9 * t).sin(),
    ]
}

#[test]
#[allow(clippy::type_complexity)] // one table of cases: (FMU, parameters, inputs at t, input names)
fn fmu_state_round_trip_reproduces_the_trajectory_bit_for_bit() {
    let cases: [(Fmu, &[(&str, f64)], fn(f64) -> [f64; 4], &[&str]); 2] = [
        (car(), &[], car_scenario, &CAR_INPUTS),
        (trailer(), &[("v0", 5.0)], trailer_scenario, &TRAILER_INPUTS),
    ];
    let h = 1e-3;
    for (fmu, params, scenario, names) in cases {
        let name = format!("{}-state-scenario", fmu.id);
        let mut inst = started_with(&fmu, &name, params);
        let n0 = 4000;
        record(&fmu, &mut inst, names, scenario, 0.0, h, n0);
        let t1 = n0 as f64 * h;
        let saved = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&saved).unwrap();
        let reference = record(&fmu, &mut inst, names, scenario, t1, h, 4000);

        assert_eq!(status(Result::from(inst.set_fmu_state(&saved))), "OK");
        assert_bitwise_equal(
            &reference,
            &record(&fmu, &mut inst, names, scenario, t1, h, 4000),
            &format!("{}: in-memory state", fmu.id),
        );
        let restored = inst.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(status(Result::from(inst.set_fmu_state(&restored))), "OK");
        assert_bitwise_equal(
            &reference,
            &record(&fmu, &mut inst, names, scenario, t1, h, 4000),
            &format!("{}: deserialised state", fmu.id),
        );

        // into a fresh instance started with the default parameters: the state carries them
        let mut fresh = fmu.started(&format!("{}-state-scenario-fresh", fmu.id), |_| {});
        let s = fresh.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(status(Result::from(fresh.set_fmu_state(&s))), "OK");
        assert_bitwise_equal(
            &reference,
            &record(&fmu, &mut fresh, names, scenario, t1, h, 4000),
            &format!("{}: state in a fresh instance", fmu.id),
        );
        println!(
            "{}: FMU state ({} bytes) at t = {t1} s: 3 × 4000 steps bit-identical",
            fmu.id,
            blob.len()
        );
    }
}
