//! The trailer: 3 wheels, one steered and driven front wheel, 3 DOF + pose (spec §2).
//!
//! Geometry: front wheel at body (+a, 0), tongue/coupler at (+a+f, 0), rear axle at (−b, 0).
//! The front wheel's angle relative to the body is the input δ_t (the articulation angle from
//! the hitch); its drive torque τ_wheel comes from the motor. The hitch force is an input in the
//! ground frame acting on the trailer at the tongue. Inputs are held over a step; classic RK4
//! with sub-steps of at most `h_int` ([`super::solver`]).

use nalgebra::SVector;

use super::planar::{
    advance, axis_point, axle_lateral_forces, brake_force, check_finite, check_step, grade_sin_cos,
    planar_outputs, Frame, PlanarState, RoadLoad,
};
use super::solver::{fmax, fmin, rk4_step, sin_cos, Rhs};
use super::{require, NonFinite, ParamError, G};

crate::declare! {
    /// Parameters of the trailer, spec §2 table. FMI names in brackets where they differ.
    params TrailerParams;
    /// Inputs of the trailer (§5: `tau_wheel`, `F_hitch_x`, `F_hitch_y`, `delta_t`, `F_brake_cmd`), held over a step.
    inputs TrailerInputs;
    /// Outputs of the trailer (§5). `vx`, `vy` are the body-frame u, v; the tongue point and
    /// velocity are in the ground frame.
    outputs TrailerOutputs;

    input tau_wheel: real = 0.0, "tau_wheel", "N.m", "Drive torque at the front wheel";
    input f_hitch_x: real = 0.0, "F_hitch_x", "N", "Hitch force on the trailer at its coupler, ground X";
    input f_hitch_y: real = 0.0, "F_hitch_y", "N", "Hitch force on the trailer at its coupler, ground Y";
    input delta_t: real = 0.0, "delta_t", "rad", "Front-wheel angle relative to the trailer body (set by the drawbar)" { plausible: (-1.0, 1.0) };
    output x: real, "x", "m", "CG position, ground X" { init: ["x0"] };
    output y: real, "y", "m", "CG position, ground Y" { init: ["y0"] };
    output psi: real, "psi", "rad", "Heading (yaw angle)" { init: ["psi0"] };
    output vx: real, "vx", "m/s", "Body-frame longitudinal speed u" { display: "km/h", init: ["v0"] };
    output vy: real, "vy", "m/s", "Body-frame lateral speed v" { display: "km/h" };
    output r: real, "r", "rad/s", "Yaw rate" { display: "deg/s" };
    output tongue_x: real, "tongue_x", "m", "Coupler position, ground X" { init: ["a", "f", "x0", "psi0"] };
    output tongue_y: real, "tongue_y", "m", "Coupler position, ground Y" { init: ["a", "f", "y0", "psi0"] };
    output tongue_vx: real, "tongue_vx", "m/s", "Coupler velocity, ground X" { display: "km/h", init: ["psi0", "v0"] };
    output tongue_vy: real, "tongue_vy", "m/s", "Coupler velocity, ground Y" { display: "km/h", init: ["psi0", "v0"] };
    output omega_wheel: real, "omega_wheel", "rad/s", "Drive-wheel angular speed (rolling without slip)" { display: "rpm", depends: ["delta_t"], init: ["r_w", "v0"] };
    output f_drive: real, "F_drive", "N", "Drive force along the wheel after the traction limit" { depends: ["tau_wheel"], init: ["m", "a", "b", "h", "r_w", "mu", "Crr", "grade", "v0"] };
    output w_front: real, "W_front", "N", "Normal load on the drive wheel" { depends: ["tau_wheel"], init: ["m", "a", "b", "h", "r_w", "mu", "Crr", "grade", "v0"] };
    output f_drive_max: real, "F_drive_max", "N", "Traction limit of the drive wheel when driving" { init: ["m", "a", "b", "h", "mu", "Crr", "grade", "v0"] };
    output ax: real, "ax", "m/s2", "Body-frame longitudinal acceleration du/dt" { depends: ["tau_wheel", "F_hitch_x", "F_hitch_y", "delta_t", "F_brake_cmd"], init: ["m", "a", "b", "h", "r_w", "C_f", "mu", "Crr", "Cd", "A", "rho", "J_drive", "u_min", "grade", "F_brake_max", "psi0", "v0"] };
    param m: real = 1500.0, "m", "kg", "Mass (paper: loaded 1500, unloaded 1000)" { min: 1.0, plausible: (100.0, 3000.0) };
    param iz: real = 1580.0, "Iz", "kg.m2", "Yaw moment of inertia" { min: 1.0, plausible: (100.0, 6000.0) };
    retired real "l";
    retired real "b_w";
    param a: real = 1.524, "a", "m", "CG to front (drive) wheel" { min: 0.0, plausible: (0.3, 3.0) };
    param b: real = 1.524, "b", "m", "CG to rear axle" { min: 0.0, plausible: (0.3, 3.0) };
    param f: real = 0.1905, "f", "m", "Front wheel centre to coupler" { min: 0.0, plausible: (0.0, 1.0) };
    param h: real = 0.360, "h", "m", "CG height" { min: 0.0, plausible: (0.1, 1.5) };
    param r_w: real = 0.1905, "r_w", "m", "Drive-wheel radius" { min: 0.01, plausible: (0.1, 0.5) };
    param c_f: real = 60_000.0, "C_f", "N/rad", "Front-wheel cornering stiffness" { min: 0.0, plausible: (5000.0, 200_000.0) };
    param c_r: real = 60_000.0, "C_r", "N/rad", "Rear-axle cornering stiffness" { min: 0.0, plausible: (5000.0, 200_000.0) };
    param mu: real = 0.9, "mu", "1", "Tyre-road friction coefficient" { min: 0.0, max: 3.0, plausible: (0.1, 1.2) };
    param crr: real = 0.01, "Crr", "1", "Rolling-resistance coefficient" { min: 0.0, plausible: (0.005, 0.05) };
    param cd: real = 0.3, "Cd", "1", "Drag coefficient" { min: 0.0, plausible: (0.1, 1.5) };
    param area: real = 1.0, "A", "m2", "Frontal area" { min: 0.0, plausible: (0.2, 5.0) };
    param rho: real = 1.2, "rho", "kg/m3", "Air density" { min: 0.0, plausible: (0.9, 1.4) };
    param j_drive: real = 1.3, "J_drive", "kg.m2", "Inertia of wheel, gear and rotor referred to the wheel" { min: 0.0, plausible: (0.0, 10.0) };
    param u_min: real = 2.0, "u_min", "m/s", "Slip-angle regularisation speed (and lateral-force fade)" { min: 0.01, display: "km/h", plausible: (0.5, 5.0) };
    param grade: real = 0.0, "grade", "rad", "Road grade, uphill positive" { min: -1.5, max: 1.5, plausible: (-0.3, 0.3) };
    param x0: real = 0.0, "x0", "m", "Initial CG position, ground X";
    param y0: real = 0.0, "y0", "m", "Initial CG position, ground Y";
    param psi0: real = 0.0, "psi0", "rad", "Initial heading";
    param v0: real = 0.0, "v0", "m/s", "Initial longitudinal speed" { display: "km/h", plausible: (0.0, 45.0) };
    param h_int: real = H_INT_DEFAULT, "h_int", "s", "Internal RK4 step (the communication step is split into equal sub-steps of at most h_int)" { min: 1e-6, max: 0.01, plausible: (1e-5, 2e-3) };
    input f_brake_cmd: real = 0.0, "F_brake_cmd", "N", "Service-brake demand (from the hitch controller, spec §8.3; negative counts as 0)";
    param f_brake_max: real = 6000.0, "F_brake_max", "N", "Largest service-brake force on the rear wheels (spec §8.3)" { min: 0.0, plausible: (0.0, 20_000.0) };
    output f_brake: real, "F_brake", "N", "Service-brake force on the trailer along its x axis (opposes motion, holds at rest)" { depends: ["tau_wheel", "F_hitch_x", "F_hitch_y", "delta_t", "F_brake_cmd"], init: ["m", "a", "b", "h", "r_w", "C_f", "mu", "Crr", "Cd", "A", "rho", "J_drive", "u_min", "grade", "F_brake_max", "psi0", "v0"] };
}

/// Default internal RK4 step, s. The fastest trailer mode is yaw at u_min = 2 m/s:
/// λ ≈ (a²C_f + b²C_r)/(Iz·u_min) ≈ 88 s⁻¹ (lateral ≈ 40 s⁻¹), λ·h_int ≈ 0.09, RK4 local
/// error factor (λh)⁵/120 ≈ 5e-8 of the transient; `h_int_default_is_micrometre_accurate`
/// shows positions within 1 µm of a 0.1 ms reference over 10 s.
pub const H_INT_DEFAULT: f64 = 1e-3;

impl TrailerParams {
    /// Rejects physically impossible values, naming the parameter by its FMI name: the
    /// declared bounds, then the wheelbase and `μ·h < a + b`, required for the braking branch
    /// of the closed-form W_f (otherwise braking would lift the rear and the linear solve has
    /// no positive solution): reported on `mu` when even the default `h` breaks it, else on `h`.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_declared()?;
        require(
            "b",
            self.b,
            self.a + self.b > 0.0,
            "such that the wheelbase a + b > 0",
        )?;
        // mu·h < a + b couples two parameters: blame mu when even the default coupler
        // height breaks it, else h (the error names the one at fault).
        let wheelbase = self.a + self.b;
        let mu_alone_too_big = self.mu * TrailerParams::default().h >= wheelbase;
        require(
            if mu_alone_too_big { "mu" } else { "h" },
            if mu_alone_too_big { self.mu } else { self.h },
            self.mu * self.h < wheelbase,
            &format!(
                "such that mu*h < a + b = {wheelbase} m (mu = {}, h = {} m)",
                crate::num::Num(self.mu),
                crate::num::Num(self.h)
            ),
        )
    }

    /// Longitudinal mass m_x = m + J_drive / r_w² (§2: the rotating drive adds to it), kg.
    pub fn m_x(&self) -> f64 {
        self.m + self.j_drive / (self.r_w * self.r_w)
    }
}

/// The road load of spec §2 at forward speed u, N (positive opposes forward motion), through
/// the same [`RoadLoad`] as the right-hand side; at 55 mph, flat, the paper's Table 2 RL.
pub fn road_load(p: &TrailerParams, u: f64) -> f64 {
    RoadLoad::new(p.m, p.crr, aero_factor(p), sin_cos(p.grade)).total(u)
}

/// ½ρ·Cd·A, N/(m/s)².
fn aero_factor(p: &TrailerParams) -> f64 {
    0.5 * p.rho * p.cd * p.area
}

super::planar::planar_state! {
    /// State of the trailer.
    TrailerState[6] for TrailerParams {}
}

/// Quantities constant over one step (inputs, grade, masses), computed once per step.
struct Held {
    /// requested drive force τ_wheel / r_w
    f_req: f64,
    fx: f64,
    fy: f64,
    delta: f64,
    sd: f64,
    cd: f64,
    road: RoadLoad,
    /// m·g·cos θ·b
    w_static: f64,
    /// 1 / m_x
    inv_mx: f64,
    /// m·g, the upper clamp of W_f
    mg: f64,
    /// 1/(a + b), 1/(a + b + μh), 1/(a + b − μh): free, driving-limit and braking-limit W_f
    inv_ab: f64,
    inv_ab_drive: f64,
    inv_ab_brake: f64,
    inv_m: f64,
    inv_iz: f64,
    inv_u_min: f64,
    /// service-brake demand min(max(F_brake_cmd, 0), F_brake_max), N
    brake: f64,
    /// m_x, kg
    m_x: f64,
}

impl Held {
    fn new(p: &TrailerParams, i: &TrailerInputs) -> Self {
        let (s, c) = grade_sin_cos(p.grade);
        let (sd, cd) = sin_cos(i.delta_t);
        Held {
            f_req: i.tau_wheel / p.r_w,
            fx: i.f_hitch_x,
            fy: i.f_hitch_y,
            delta: i.delta_t,
            sd,
            cd,
            road: RoadLoad::new(p.m, p.crr, aero_factor(p), (s, c)),
            w_static: p.m * G * c * p.b,
            inv_mx: 1.0 / p.m_x(),
            mg: p.m * G,
            inv_ab: 1.0 / (p.a + p.b),
            inv_ab_drive: 1.0 / (p.a + p.b + p.mu * p.h),
            inv_ab_brake: 1.0 / (p.a + p.b - p.mu * p.h),
            inv_m: 1.0 / p.m,
            inv_iz: 1.0 / p.iz,
            inv_u_min: 1.0 / p.u_min,
            brake: fmin(fmax(i.f_brake_cmd, 0.0), p.f_brake_max),
            m_x: p.m_x(),
        }
    }

    /// The heading frame of a sub-step starting at heading ψ0.
    #[inline(always)]
    fn frame(&self, psi0: f64) -> Frame {
        Frame::new(psi0, self.fx, self.fy)
    }
}

#[inline]
fn clamp_load(w: f64, mg: f64) -> f64 {
    // compare-selects rather than clamp: no panic path; a NaN state is caught by the step check
    fmin(fmax(w, 0.0), mg)
}

/// The front-wheel load at the driving friction limit (spec §2, clamped as §2.1 says), from
/// the per-step constants in [`Held`]: shared by the drive force and `F_drive_max`, so a
/// saturated drive force equals the limit exactly.
#[inline]
fn w_limit_driving(p: &TrailerParams, k: &Held, f_rr: f64) -> f64 {
    clamp_load((k.w_static + p.h * f_rr) * k.inv_ab_drive, k.mg)
}

/// `F_drive_max` of spec §2: independent of τ_wheel, so the hitch controller never asks for
/// torque the tyre cannot pass.
#[inline]
fn drive_max(p: &TrailerParams, k: &Held, f_rr: f64) -> f64 {
    p.mu * w_limit_driving(p, k, f_rr)
}

/// Drive force and front load (F_d, W_f) in the closed form of spec §2: the request if it
/// passes the friction test with the load it produces, else the friction limit with the load
/// solved at it (§2.1). With μ·h < a + b (§1.1) the choice is unique and F_d continuous in τ.
#[inline]
fn drive_force(p: &TrailerParams, k: &Held, f_rr: f64) -> (f64, f64) {
    let f_req = k.f_req;
    let w_free = clamp_load((k.w_static - p.h * (f_req - f_rr)) * k.inv_ab, k.mg);
    if f_req.abs() <= p.mu * w_free {
        (f_req, w_free)
    } else if f_req > 0.0 {
        let w = w_limit_driving(p, k, f_rr);
        (p.mu * w, w)
    } else {
        let w = clamp_load((k.w_static + p.h * f_rr) * k.inv_ab_brake, k.mg);
        (-p.mu * w, w)
    }
}

/// Everything the right-hand side computes, for the outputs.
struct Eval {
    ds: SVector<f64, 6>,
    f_d: f64,
    w_f: f64,
    f_rr: f64,
    f_b: f64,
}

/// The right-hand side of spec §2 for s = [X, Y, ψ, u, v, r], with what the outputs need
/// besides ([`Eval`]). `fr` is the sub-step's heading frame (sin/cos of ψ near ψ0, the hitch
/// force in the body frame at ψ0): rotating within a sub-step instead of a fresh sin/cos per
/// stage is what keeps the trajectories bit-identical (docs/performance.md, devices).
#[inline(always)]
fn rhs(p: &TrailerParams, k: &Held, fr: &Frame, s: &SVector<f64, 6>) -> Eval {
    let (psi, u, v, r) = (s[2], s[3], s[4], s[5]);
    let hd = fr.at(psi);
    let f_rr = k.road.rolling(u);
    let f_aero = k.road.aero(u);
    let (f_d, w_f) = drive_force(p, k, f_rr);
    let (fhx, fhy) = fr.hitch_force(&hd);
    let (fyf, fyr) = axle_lateral_forces(
        (u, v, r),
        k.delta,
        (p.a, p.c_f),
        (p.b, p.c_r),
        (p.u_min, k.inv_u_min),
    );
    let lat_f = f_d * k.sd + fyf * k.cd;
    // (m·v·r + F_d cos δ_t − F_yf sin δ_t − F_rr − F_aero − F_grade + Fhx)/m_x, the
    // heading-dependent term last (shortest dependency chain)
    let (u_dot, f_b) = if k.brake > 0.0 {
        // spec §8.3: the service brake opposes motion and holds at rest, as the car's (§8.2)
        let f_ext = fhx + (p.m * v * r + f_d * k.cd - fyf * k.sd - f_rr - f_aero - k.road.f_grade);
        let f_b = brake_force(k.brake, k.m_x, u, f_ext);
        ((f_ext + f_b) * k.inv_mx, f_b)
    } else {
        let u_dot = fhx * k.inv_mx
            + (p.m * v * r + f_d * k.cd - fyf * k.sd - f_rr - f_aero - k.road.f_grade) * k.inv_mx;
        (u_dot, 0.0)
    };
    let v_dot = -u * r + (lat_f + fyr + fhy) * k.inv_m;
    let r_dot = (p.a * lat_f - p.b * fyr + (p.a + p.f) * fhy) * k.inv_iz;
    let (x_dot, y_dot) = hd.ground_velocity(u, v);
    Eval {
        ds: SVector::<f64, 6>::from([x_dot, y_dot, r, u_dot, v_dot, r_dot]),
        f_d,
        w_f,
        f_rr,
        f_b,
    }
}

/// The right-hand side over one RK4 sub-step: parameters, held inputs and the heading frame
/// at the sub-step's start.
struct SubStep<'a> {
    p: &'a TrailerParams,
    k: &'a Held,
    fr: Frame,
}

impl Rhs<6> for SubStep<'_> {
    #[inline(always)]
    fn eval(&self, s: &SVector<f64, 6>) -> SVector<f64, 6> {
        rhs(self.p, self.k, &self.fr, s).ds
    }
}

/// Advances the trailer by `h` with the inputs held (§2), RK4 with `ceil(h/h_int)` equal
/// sub-steps. Never touches `x`. Errors: a non-finite input or `h` (named), or a non-finite
/// resulting state (first offending state named: x, y, psi, vx, vy, r).
pub fn step(
    p: &TrailerParams,
    x: &TrailerState,
    u: &TrailerInputs,
    h: f64,
) -> Result<TrailerState, NonFinite> {
    check_step(h)?;
    check_inputs(u)?;
    advance_held(p, x, &Held::new(p, u), h)
}

/// [`step`] and the [`outputs`] at its end, the same numbers as calling both, with the held
/// inputs' [`Held`] (its divisions and the steering angle's sin/cos) built once; the FMU's
/// fmi2DoStep calls this.
pub fn step_outputs(
    p: &TrailerParams,
    x: &TrailerState,
    u: &TrailerInputs,
    h: f64,
) -> Result<(TrailerState, TrailerOutputs), NonFinite> {
    check_step(h)?;
    check_inputs(u)?;
    let k = Held::new(p, u);
    let next = advance_held(p, x, &k, h)?;
    Ok((next, outputs_held(p, &next, &k)))
}

fn check_inputs(u: &TrailerInputs) -> Result<(), NonFinite> {
    check_finite(
        &[
            "tau_wheel",
            "F_hitch_x",
            "F_hitch_y",
            "delta_t",
            "F_brake_cmd",
        ],
        &[
            u.tau_wheel,
            u.f_hitch_x,
            u.f_hitch_y,
            u.delta_t,
            u.f_brake_cmd,
        ],
    )
}

#[inline(always)]
fn advance_held(
    p: &TrailerParams,
    x: &TrailerState,
    k: &Held,
    h: f64,
) -> Result<TrailerState, NonFinite> {
    advance(
        x,
        h,
        p.h_int,
        |_| (),
        |s, (), hs| {
            let sub = SubStep {
                p,
                k,
                fr: k.frame(s[2]),
            };
            (rk4_step(s, hs, &sub), ())
        },
    )
}

/// The time derivative ẋ of the trailer's state at `x` with inputs `u` (the right-hand side
/// of §2 that [`step`] integrates), as a state-shaped struct: for linearisation (the
/// `stability` crate, spec §9), not for integration.
pub fn derivative(p: &TrailerParams, x: &TrailerState, u: &TrailerInputs) -> TrailerState {
    let k = Held::new(p, u);
    TrailerState::from_vector(&rhs(p, &k, &k.frame(x.psi), &x.to_vector()).ds)
}

/// Outputs of spec §5 at state `x` with inputs `u` (tongue point and wheel speed as spec §2
/// defines them). The forces and `ax` come from one more evaluation of the right-hand side,
/// so they are exactly what the integration used at this state.
///
/// Direct feed-through: `omega_wheel` on `delta_t`; `F_drive`, `W_front` on `tau_wheel`;
/// `ax` on `tau_wheel`, `F_hitch_*`, `delta_t`; the rest is a function of state.
pub fn outputs(p: &TrailerParams, x: &TrailerState, u: &TrailerInputs) -> TrailerOutputs {
    outputs_held(p, x, &Held::new(p, u))
}

#[inline(always)]
fn outputs_held(p: &TrailerParams, x: &TrailerState, k: &Held) -> TrailerOutputs {
    let e = rhs(p, k, &k.frame(x.psi), &x.to_vector());
    let tongue = axis_point((x.x, x.y), (e.ds[0], e.ds[1]), x.psi, x.r, p.a + p.f);
    planar_outputs!(TrailerOutputs from x {
        tongue_x: tongue.x,
        tongue_y: tongue.y,
        tongue_vx: tongue.vx,
        tongue_vy: tongue.vy,
        omega_wheel: (x.u * k.cd + (x.v + p.a * x.r) * k.sd) / p.r_w,
        f_drive: e.f_d,
        w_front: e.w_f,
        f_drive_max: drive_max(p, k, e.f_rr),
        ax: e.ds[3],
        f_brake: e.f_b,
    })
}

#[cfg(test)]
mod tests;
