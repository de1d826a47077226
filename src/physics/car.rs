//! The car: linear bicycle model, 3 DOF + pose, with a limited PI driver (spec §1) whose brake
//! opposes motion and holds the car at standstill (spec §8.2).
//!
//! States X, Y, ψ, u, v, r (ground position, yaw, body-frame velocities, yaw rate) plus the
//! integral of the driver's speed error. The hitch force is an input in the ground frame acting
//! on the car at its ball, body (−c_h, 0). Inputs are held over a step; the step is classic RK4
//! with sub-steps of at most `h_int` ([`super::solver`]).

use nalgebra::SVector;

use super::planar::{
    advance, axis_point, axle_lateral_forces, brake_force, check_finite, check_step, grade_sin_cos,
    planar_outputs, Frame, PlanarState, RoadLoad,
};
use super::solver::{fmax, fmin, rk4_step, sin_cos, Rhs};
use super::{require, NonFinite, ParamError};

crate::declare! {
    /// Parameters of the car, spec §1 table. FMI names in brackets where they differ.
    params CarParams;
    /// Inputs of the car (§5: `delta`, `v_ref`, `F_hitch_x`, `F_hitch_y`), held over a step.
    inputs CarInputs;
    /// Outputs of the car (§5). `vx`, `vy` are the body-frame u, v; the hitch point and velocity
    /// are in the ground frame.
    outputs CarOutputs;

    input delta: real = 0.0, "delta", "rad", "Front road-wheel steering angle" { plausible: (-0.6, 0.6) };
    input v_ref: real = 0.0, "v_ref", "m/s", "Speed demand to the driver" { display: "km/h", plausible: (0.0, 45.0) };
    input f_hitch_x: real = 0.0, "F_hitch_x", "N", "Hitch force on the car at its ball, ground X";
    input f_hitch_y: real = 0.0, "F_hitch_y", "N", "Hitch force on the car at its ball, ground Y";
    output x: real, "x", "m", "CG position, ground X" { init: ["x0"] };
    output y: real, "y", "m", "CG position, ground Y" { init: ["y0"] };
    output psi: real, "psi", "rad", "Heading (yaw angle)" { init: ["psi0"] };
    output vx: real, "vx", "m/s", "Body-frame longitudinal speed u" { display: "km/h", init: ["v0"] };
    output vy: real, "vy", "m/s", "Body-frame lateral speed v" { display: "km/h" };
    output r: real, "r", "rad/s", "Yaw rate" { display: "deg/s" };
    output hitch_x: real, "hitch_x", "m", "Hitch ball position, ground X" { init: ["x0", "psi0", "c_h"] };
    output hitch_y: real, "hitch_y", "m", "Hitch ball position, ground Y" { init: ["y0", "psi0", "c_h"] };
    output hitch_vx: real, "hitch_vx", "m/s", "Hitch ball velocity, ground X" { display: "km/h", init: ["psi0", "v0"] };
    output hitch_vy: real, "hitch_vy", "m/s", "Hitch ball velocity, ground Y" { display: "km/h", init: ["psi0", "v0"] };
    output speed: real, "speed", "m/s", "Speed over ground sqrt(u^2 + v^2)" { display: "km/h", init: ["v0"] };
    output f_trac: real, "F_trac", "N", "Traction (or braking) force of the driver/powertrain" { depends: ["v_ref", "F_hitch_x", "F_hitch_y"], init: ["m", "Crr", "CdA", "rho", "kp_drv", "F_trac_max", "P_max", "F_brake_max", "grade", "F_trac0", "psi0", "v0"] };
    output ax: real, "ax", "m/s2", "Body-frame longitudinal acceleration du/dt" { depends: ["v_ref", "F_hitch_x", "F_hitch_y"], init: ["m", "Crr", "CdA", "rho", "kp_drv", "F_trac_max", "P_max", "F_brake_max", "grade", "F_trac0", "psi0", "v0"] };
    param m: real = 1200.0, "m", "kg", "Mass" { min: 1.0, plausible: (500.0, 3000.0) };
    param iz: real = 1800.0, "Iz", "kg.m2", "Yaw moment of inertia" { min: 1.0, plausible: (300.0, 6000.0) };
    param a1: real = 1.0, "a1", "m", "CG to front axle" { min: 0.0, plausible: (0.5, 2.5) };
    param a2: real = 1.5, "a2", "m", "CG to rear axle" { min: 0.0, plausible: (0.5, 2.5) };
    param c_af: real = 80_000.0, "C_af", "N/rad", "Front-axle cornering stiffness" { min: 0.0, plausible: (10_000.0, 200_000.0) };
    param c_ar: real = 80_000.0, "C_ar", "N/rad", "Rear-axle cornering stiffness" { min: 0.0, plausible: (10_000.0, 200_000.0) };
    param c_h: real = 2.5, "c_h", "m", "CG to hitch ball (behind)" { min: 0.0, plausible: (0.5, 4.0) };
    param f_trac_max: real = 3700.0, "F_trac_max", "N", "Largest traction force" { min: 0.0, plausible: (500.0, 20_000.0) };
    param p_max: real = 70_000.0, "P_max", "W", "Largest traction power" { min: 0.0, display: "kW", plausible: (10_000.0, 300_000.0) };
    param f_brake_max: real = 9000.0, "F_brake_max", "N", "Largest braking force" { min: 0.0, plausible: (1000.0, 30_000.0) };
    param crr: real = 0.012, "Crr", "1", "Rolling-resistance coefficient" { min: 0.0, plausible: (0.005, 0.05) };
    param cda: real = 0.70, "CdA", "m2", "Drag area" { min: 0.0, plausible: (0.3, 1.5) };
    param rho: real = 1.2, "rho", "kg/m3", "Air density" { min: 0.0, plausible: (0.9, 1.4) };
    param kp_drv: real = 3000.0, "kp_drv", "N.s/m", "Driver speed loop, proportional gain" { min: 0.0 };
    param ki_drv: real = 1500.0, "ki_drv", "N/m", "Driver speed loop, integral gain" { min: 0.0 };
    param u_min: real = 2.0, "u_min", "m/s", "Slip-angle regularisation speed (and lateral-force fade)" { min: 0.01, display: "km/h", plausible: (0.5, 5.0) };
    param grade: real = 0.0, "grade", "rad", "Road grade, uphill positive" { min: -1.5, max: 1.5, plausible: (-0.3, 0.3) };
    param f_trac0: real = 0.0, "F_trac0", "N", "Driver trim force (the steady road load for a trimmed start)";
    param x0: real = 0.0, "x0", "m", "Initial CG position, ground X";
    param y0: real = 0.0, "y0", "m", "Initial CG position, ground Y";
    param psi0: real = 0.0, "psi0", "rad", "Initial heading";
    param v0: real = 0.0, "v0", "m/s", "Initial longitudinal speed" { display: "km/h", plausible: (0.0, 45.0) };
    param h_int: real = H_INT_DEFAULT, "h_int", "s", "Internal RK4 step (the communication step is split into equal sub-steps of at most h_int)" { min: 1e-6, max: 0.01, plausible: (1e-5, 2e-3) };
}

/// Default internal RK4 step, s. The fastest car mode is the lateral/yaw pair at the
/// regularisation speed u_min = 2 m/s: λ ≈ (C_af + C_ar)/(m·u_min) ≈ 67 s⁻¹ and
/// (a1²C_af + a2²C_ar)/(Iz·u_min) ≈ 72 s⁻¹, so λ·h_int ≈ 0.07: RK4's local error factor
/// (λh)⁵/120 ≈ 1.5e-8 of the transient, and the test
/// `h_int_default_is_micrometre_accurate` shows positions within 1 µm of a 0.1 ms reference
/// over a 10 s steered run. At the default communication step (1 ms) it is one RK4 step.
pub const H_INT_DEFAULT: f64 = 1e-3;

impl CarParams {
    /// Rejects physically impossible values, naming the parameter by its FMI name: the
    /// declared bounds, then the wheelbase. `h_int ≤ 10 ms` keeps RK4 (stable for
    /// |λh| ≲ 2.8) three times inside its stability limit for the fastest default mode and
    /// accurate.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_declared()?;
        require(
            "a2",
            self.a2,
            self.a1 + self.a2 > 0.0,
            "such that the wheelbase a1 + a2 > 0",
        )
    }

    /// Wheelbase L = a1 + a2, m.
    pub fn wheelbase(&self) -> f64 {
        self.a1 + self.a2
    }

    /// Understeer gradient K_us = (m/L)(a2/C_af − a1/C_ar), rad/(m/s²) (§7 oracle).
    pub fn understeer_gradient(&self) -> f64 {
        self.m / self.wheelbase() * (self.a2 / self.c_af - self.a1 / self.c_ar)
    }

    /// The road load of spec §1 at forward speed u, N: what a trimmed start sets `F_trac0` to
    /// (the same [`RoadLoad`] the right-hand side uses, so the trim is exact).
    pub fn road_load(&self, u: f64) -> f64 {
        RoadLoad::new(
            self.m,
            self.crr,
            0.5 * self.rho * self.cda,
            sin_cos(self.grade),
        )
        .total(u)
    }
}

super::planar::planar_state! {
    /// State of the car.
    CarState[7] for CarParams {
        /// driver integral ∫(v_ref − u) dt, m; it starts at 0: the trim of the speed loop is
        /// the parameter `F_trac0` (F_cmd = F_trac0 at v_ref = u), so that a master starting
        /// in steady cruise sets F_trac0 = road load instead of touching the integral
        int_err,
    }
}

/// Quantities constant over one step (inputs and grade), computed once per step.
struct Held {
    delta: f64,
    v_ref: f64,
    fx: f64,
    fy: f64,
    road: RoadLoad,
    inv_m: f64,
    inv_iz: f64,
    inv_u_min: f64,
}

impl Held {
    fn new(p: &CarParams, i: &CarInputs) -> Self {
        let grade = grade_sin_cos(p.grade);
        Held {
            delta: i.delta,
            v_ref: i.v_ref,
            fx: i.f_hitch_x,
            fy: i.f_hitch_y,
            road: RoadLoad::new(p.m, p.crr, 0.5 * p.rho * p.cda, grade),
            inv_m: 1.0 / p.m,
            inv_iz: 1.0 / p.iz,
            inv_u_min: 1.0 / p.u_min,
        }
    }

    /// The heading frame of a sub-step starting at heading ψ0.
    #[inline(always)]
    fn frame(&self, psi0: f64) -> Frame {
        Frame::new(psi0, self.fx, self.fy)
    }
}

pub use super::planar::T_HOLD;

/// Which branch of the driver law is active (spec §1, §8.2), ordered by the command along the
/// gear direction d·F_cmd: brake limit (`Low`) < braking (`Brake`) < 0 ≤ traction (`Free`)
/// ≤ traction/power limit < `High`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Clip {
    Free,
    High,
    Brake,
    Low,
}

/// The driver/powertrain law of spec §1 as refined by §8.2 (command, gear direction,
/// traction and brake limits), evaluated once per right-hand side so that the clamp's branch
/// can be held over a sub-step ([`substep`]).
struct Drive {
    e: f64,
    f_cmd: f64,
    d: f64,
    hi: f64,
    f_brake_max: f64,
}

#[inline]
fn drive(p: &CarParams, v_ref: f64, u: f64, int_err: f64) -> Drive {
    let e = v_ref - u;
    let d = if v_ref < 0.0 { -1.0 } else { 1.0 };
    Drive {
        e,
        f_cmd: p.kp_drv * e + p.ki_drv * int_err + p.f_trac0,
        d,
        hi: fmin(p.f_trac_max, p.p_max / fmax(d * u, 1.0)),
        f_brake_max: p.f_brake_max,
    }
}

impl Drive {
    /// The active branch from the command along the gear direction, c = d·F_cmd (§8.2).
    #[inline]
    fn clip(&self) -> Clip {
        let c = self.d * self.f_cmd;
        if c > self.hi {
            Clip::High
        } else if c >= 0.0 {
            Clip::Free
        } else if c >= -self.f_brake_max {
            Clip::Brake
        } else {
            Clip::Low
        }
    }

    /// The switching function between branches `a` and `b` when they are neighbours (zero on
    /// the boundary): c − hi (traction limit), c (traction ↔ brake), c + F_brake_max (brake
    /// limit); None for non-neighbours.
    #[inline]
    fn boundary(&self, a: Clip, b: Clip) -> Option<f64> {
        let c = self.d * self.f_cmd;
        match (a, b) {
            (Clip::Free, Clip::High) | (Clip::High, Clip::Free) => Some(c - self.hi),
            (Clip::Free, Clip::Brake) | (Clip::Brake, Clip::Free) => Some(c),
            (Clip::Brake, Clip::Low) | (Clip::Low, Clip::Brake) => Some(c + self.f_brake_max),
            _ => None,
        }
    }

    /// (traction force, brake demand B, d∫e/dt) on branch `c` (spec §8.2): traction F_cmd,
    /// on its limit d·hi; braking B = min(|F_cmd|, F_brake_max), applied by [`brake_force`].
    /// Conditional-integration anti-windup: ∫e freezes only while clipped and the error pushes
    /// further into that limit (d·e > 0 on the traction limit, d·e < 0 on the brake limit);
    /// it unwinds at once otherwise. d∫e/dt is continuous at e = 0.
    #[inline]
    fn on(&self, c: Clip) -> (f64, Option<f64>, f64) {
        match c {
            Clip::Free => (self.f_cmd, None, self.e),
            Clip::High => (
                self.d * self.hi,
                None,
                if self.d * self.e > 0.0 { 0.0 } else { self.e },
            ),
            Clip::Brake => (0.0, Some(-self.d * self.f_cmd), self.e),
            Clip::Low => (
                0.0,
                Some(self.f_brake_max),
                if self.d * self.e < 0.0 { 0.0 } else { self.e },
            ),
        }
    }
}

#[inline]
fn clip_at(p: &CarParams, k: &Held, s: &SVector<f64, 7>) -> Clip {
    drive(p, k.v_ref, s[3], s[6]).clip()
}

/// The right-hand side of spec §1 for state s = [X, Y, ψ, u, v, r, ∫e]; returns (ṡ, F_trac).
/// The state carries ∫e so that RK4 integrates the driver's integral with the body, at the
/// same stages.
///
/// `branch`: `None` evaluates the driver's clamp at `s` (the model as written); `Some(c)`
/// holds the branch `c`, which makes the right-hand side smooth over an RK4 sub-step.
/// `fr` is the sub-step's heading frame (sin/cos of ψ near ψ0, the hitch force in the body
/// frame at ψ0).
#[inline(always)]
fn rhs(
    p: &CarParams,
    k: &Held,
    fr: &Frame,
    s: &SVector<f64, 7>,
    branch: Option<Clip>,
) -> (SVector<f64, 7>, f64) {
    let (psi, u, v, r, int_err) = (s[2], s[3], s[4], s[5], s[6]);
    let hd = fr.at(psi);
    let d = drive(p, k.v_ref, u, int_err);
    let (f_drive, brake, int_dot) = d.on(branch.unwrap_or_else(|| d.clip()));
    let f_rr = k.road.rolling(u);
    let f_aero = k.road.aero(u);
    let (fhx, fhy) = fr.hitch_force(&hd);
    let f_trac = match brake {
        None => f_drive,
        // spec §8.2: the brake opposes motion and holds the car at rest (F_ext with m·v·r)
        Some(b) => brake_force(
            b,
            p.m,
            u,
            fhx - f_rr - f_aero - k.road.f_grade + p.m * v * r,
        ),
    };
    let (fyf, fyr) = axle_lateral_forces(
        (u, v, r),
        k.delta,
        (p.a1, p.c_af),
        (p.a2, p.c_ar),
        (p.u_min, k.inv_u_min),
    );
    // (F_trac − F_rr − F_aero − F_grade + Fhx)/m + v·r, grouped so that the heading-dependent
    // term comes last (shortest dependency chain)
    let u_dot = fhx * k.inv_m + ((f_trac - f_rr - f_aero - k.road.f_grade) * k.inv_m + v * r);
    let v_dot = (fyf + fyr + fhy) * k.inv_m - u * r;
    let r_dot = (p.a1 * fyf - p.a2 * fyr - p.c_h * fhy) * k.inv_iz;
    let (x_dot, y_dot) = hd.ground_velocity(u, v);
    (
        SVector::<f64, 7>::from([x_dot, y_dot, r, u_dot, v_dot, r_dot, int_dot]),
        f_trac,
    )
}

/// The right-hand side over one RK4 sub-step: parameters, held inputs, the heading frame at
/// the sub-step's start and the driver branch ([`rhs`]'s `branch`).
struct SubStep<'a> {
    p: &'a CarParams,
    k: &'a Held,
    fr: &'a Frame,
    branch: Option<Clip>,
}

impl Rhs<7> for SubStep<'_> {
    #[inline(always)]
    fn eval(&self, s: &SVector<f64, 7>) -> SVector<f64, 7> {
        rhs(self.p, self.k, self.fr, s, self.branch).0
    }
}

/// One RK4 step with the driver branch held at `c`, monomorphised per branch so that the
/// right-hand side is compiled without the branch test.
#[inline(always)]
fn rk4_held(
    p: &CarParams,
    k: &Held,
    fr: &Frame,
    s0: &SVector<f64, 7>,
    h: f64,
    c: Clip,
) -> SVector<f64, 7> {
    let held = |branch| SubStep {
        p,
        k,
        fr,
        branch: Some(branch),
    };
    match c {
        Clip::Free => rk4_step(s0, h, &held(Clip::Free)),
        Clip::High => rk4_step(s0, h, &held(Clip::High)),
        Clip::Brake => rk4_step(s0, h, &held(Clip::Brake)),
        Clip::Low => rk4_step(s0, h, &held(Clip::Low)),
    }
}

/// One RK4 sub-step of length `hs` from `s0` whose driver branch is `c0`; returns the new
/// state and its branch.
///
/// The clamp and the integral freeze make the right-hand side switch (∫e's derivative jumps
/// from e ≈ (hi − ki∫e − F_trac0)/kp, up to ~1 m/s, to 0). A switch inside an RK4 step costs
/// an O(h·e) error in ∫e — ≈ 1e-4 m·s at h = 1 ms, i.e. a lasting 0.15 N force error and a
/// 0.1 mm position offset, far above the µm the hitch spring needs. So the sub-step is taken
/// with the branch held; if the end state lies on another branch, the switching time is found
/// by regula falsi on the boundary function of the two branches ([`Drive::boundary`]) along
/// the held-branch solution, and the sub-step is
/// split there. If the split does not land on the new branch (sliding along the limit, or a
/// jump from one limit to the other within one sub-step), the sub-step is redone with the
/// clamp evaluated at every stage (the plain model, first-order at the switch).
#[inline]
fn substep(
    p: &CarParams,
    k: &Held,
    s0: &SVector<f64, 7>,
    c0: Clip,
    hs: f64,
) -> (SVector<f64, 7>, Clip) {
    let fr = k.frame(s0[2]);
    let held = |s: &SVector<f64, 7>, h: f64, c: Clip| rk4_held(p, k, &fr, s, h, c);
    let s1 = held(s0, hs, c0);
    let c1 = clip_at(p, k, &s1);
    if c1 == c0 {
        return (s1, c1);
    }
    let g = |s: &SVector<f64, 7>| drive(p, k.v_ref, s[3], s[6]).boundary(c0, c1);
    if let (Some(g0), Some(g1)) = (g(s0), g(&s1)) {
        let g = |s: &SVector<f64, 7>| g(s).unwrap_or(0.0);
        // regula falsi on θ ∈ [0, 1] (fraction of the sub-step), g(θ=0) and g(θ=1) of opposite sign
        let (mut t_a, mut g_a, mut t_b, mut g_b) = (0.0, g0, 1.0, g1);
        let mut theta = t_a;
        let mut s_theta = *s0;
        for _ in 0..3 {
            let t = t_a - g_a * (t_b - t_a) / (g_b - g_a);
            if !(0.0..=1.0).contains(&t) {
                break;
            }
            theta = t;
            s_theta = held(s0, theta * hs, c0);
            let g_t = g(&s_theta);
            if (g_t > 0.0) == (g_a > 0.0) {
                (t_a, g_a) = (t, g_t);
            } else {
                (t_b, g_b) = (t, g_t);
            }
            if g_t.abs() <= 1e-9 * (1.0 + g_a.abs().max(g_b.abs())) {
                break;
            }
        }
        let s2 = held(&s_theta, (1.0 - theta) * hs, c1);
        if clip_at(p, k, &s2) == c1 {
            return (s2, c1);
        }
    }
    let s2 = rk4_step(
        s0,
        hs,
        &SubStep {
            p,
            k,
            fr: &fr,
            branch: None,
        },
    );
    (s2, clip_at(p, k, &s2))
}

/// Advances the car by `h` with the inputs held (§1): RK4 with `ceil(h/h_int)` equal sub-steps
/// (landing exactly on t + h), switches of the driver's clamp located inside a sub-step (see
/// [`substep`]). Never touches `x`. Errors: a non-finite input or `h` (named), or a non-finite
/// resulting state (the first offending state named: x, y, psi, vx, vy, r, int_err).
pub fn step(p: &CarParams, x: &CarState, u: &CarInputs, h: f64) -> Result<CarState, NonFinite> {
    check_step(h)?;
    check_inputs(u)?;
    advance_held(p, x, &Held::new(p, u), h)
}

/// [`step`] and the [`outputs`] at its end, the same numbers as calling both, with the held
/// inputs' [`Held`] built once; the FMU's fmi2DoStep calls this.
pub fn step_outputs(
    p: &CarParams,
    x: &CarState,
    u: &CarInputs,
    h: f64,
) -> Result<(CarState, CarOutputs), NonFinite> {
    check_step(h)?;
    check_inputs(u)?;
    let k = Held::new(p, u);
    let next = advance_held(p, x, &k, h)?;
    Ok((next, outputs_held(p, &next, &k)))
}

fn check_inputs(u: &CarInputs) -> Result<(), NonFinite> {
    check_finite(
        &["delta", "v_ref", "F_hitch_x", "F_hitch_y"],
        &[u.delta, u.v_ref, u.f_hitch_x, u.f_hitch_y],
    )
}

#[inline(always)]
fn advance_held(p: &CarParams, x: &CarState, k: &Held, h: f64) -> Result<CarState, NonFinite> {
    let first = |s: &SVector<f64, 7>| clip_at(p, k, s);
    advance(x, h, p.h_int, first, |s, c, hs| substep(p, k, s, c, hs))
}

/// The time derivative ẋ of the car's state at `x` with inputs `u` (the right-hand side of §1
/// that [`step`] integrates, driver clamp evaluated at `x`), as a state-shaped struct: for
/// linearisation (the `stability` crate, spec §9), not for integration.
pub fn derivative(p: &CarParams, x: &CarState, u: &CarInputs) -> CarState {
    let k = Held::new(p, u);
    CarState::from_vector(&rhs(p, &k, &k.frame(x.psi), &x.to_vector(), None).0)
}

/// Outputs of spec §5 at state `x` with inputs `u` (hitch ball as spec §1 places it). `ax`
/// and `F_trac` come from one more evaluation of the right-hand side, so they are exactly
/// what the integration used at this state.
///
/// Direct feed-through (for ModelStructure): `ax` depends on `F_hitch_x`, `F_hitch_y` and
/// `v_ref` (through F_trac) — not on `delta`, which the linear bicycle's u̇ does not contain;
/// `F_trac` depends on `v_ref`, and on the hitch force while the brake holds the car or
/// creeps below its demand (spec §8.2: it cancels every other force). All else is a function
/// of state.
pub fn outputs(p: &CarParams, x: &CarState, u: &CarInputs) -> CarOutputs {
    outputs_held(p, x, &Held::new(p, u))
}

#[inline(always)]
fn outputs_held(p: &CarParams, x: &CarState, k: &Held) -> CarOutputs {
    let (d, f_trac) = rhs(p, k, &k.frame(x.psi), &x.to_vector(), None);
    let ball = axis_point((x.x, x.y), (d[0], d[1]), x.psi, x.r, -p.c_h);
    planar_outputs!(CarOutputs from x {
        hitch_x: ball.x,
        hitch_y: ball.y,
        hitch_vx: ball.vx,
        hitch_vy: ball.vy,
        speed: x.u.hypot(x.v),
        f_trac,
        ax: d[3],
    })
}

#[cfg(test)]
mod tests;
