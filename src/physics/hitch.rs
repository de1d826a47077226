//! Load-sensing hitch and the trailer's force controller (spec §4; sampling, discretisation
//! and noise are spec §4.1), plain Rust, no FMI.
//!
//! The hitch forces, `F_axial` and `φ` are pure functions of the current inputs ([`outputs`],
//! direct feed-through, spec §5); the load cell `f_lc` is a lag advanced with its exact
//! solution, the noise one draw per controller sample.
//!
//! # Controller (sampled)
//! Samples happen at the instants `t_k = t_start + k·T_s`, `k = 0, 1, 2, …`, where `t_start`
//! is the `t` of the first call of [`step`] (the FMU's start time). A step over `[t, t + h)`
//! executes every sample with `t_k < t + h − tol` (`tol = 10⁻³·T_s`) that has not been
//! executed yet, in order, **at its own instant**: the load-cell lag is first integrated
//! exactly to `t_k`, then the sample reads the inputs held over the step. So
//! * the very first sample happens at `t = t_start`, inside the first step;
//! * with `h = T_s` each step samples once, at its start, with that step's inputs;
//! * with `h = T_s / n` the step starting at `t_k` samples, the others only integrate the lag;
//! * with `h = n·T_s` a step samples `n` times (at `t, t + T_s, …`) with the same held inputs;
//! * a sample lying within `tol` before the end of a step belongs to the next step (this
//!   absorbs the rounding of a master's time sum; it moves a sample by at most `tol`).
//!
//! The sample counter is an integer (`HitchState::samples`), so the sample instants never drift.
//! `tau_cmd` and `F_brake_cmd` (spec §8.3) are outputs of the last sample (no direct
//! feed-through from any input, §4 "Sampling and feed-through"), `0` before the first sample;
//! `enable` is `mode ≠ 0` throughout.
//!
//! The control law at a sample (`e = F_meas − F_ref`, `F_meas = f_lc + bias + noise`):
//! ```text
//! ė_f  ← (τ_d·ė_f + (e − e_prev)) / (τ_d + T_s)   backward Euler of s/(τ_d s + 1), mode 3 only
//! u    = tau_ff + Kp·e + Ki·∫e + Kd·ė_f                   terms switched by the mode
//! lo   = −max(tau_regen_available, 0)
//! hi   = max(min(tau_available, F_drive_max·r_w), 0)
//! tau_cmd = min(max(u, lo), hi)
//! ∫e   ← ∫e + T_s·e + β·(tau_cmd − u)/Ki,  β = T_s/(T_t + T_s)   (only if Ki > 0 and mode ≥ 2)
//! ```
//! With the service brake (`brake`, spec §8.3) `lo` is lowered by `r_w·F_brake_max`; the drive
//! still gets at most its regeneration and the brake the rest, `F_brake_cmd = (lo_drive −
//! u_sat)/r_w` when the saturated demand lies below the drive's limit `lo_drive`.
//! The anti-windup and derivative discretisations and why they were chosen are spec §4.1.
//!
//! Modes (§4): 0 off (`enable = false`, `tau_cmd = 0`, the plain towed trailer; the load cell
//! keeps measuring and drawing noise); 1 P; 2 PI; 3 PID; 4 PI + feed-forward (default),
//! `tau_ff = r_w·(ff_Crr·ff_m·g·tanh(u/0.1) + ½·ff_rho·ff_Cd·ff_A·u·|u|)`, `u = ω_wheel·r_w`.

use super::{finite, NonFinite, ParamError, G};
use std::f64::consts::{PI, TAU};

crate::declare! {
    /// Parameters of the hitch and its controller (spec §4; FMI names in brackets where they
    /// differ from the field name).
    params HitchParams;
    /// Inputs (spec §5), held constant over a communication step.
    inputs HitchInputs;
    /// Outputs (spec §5).
    outputs HitchOutputs;

    input car_hitch_x: real = 0.0, "car_hitch_x", "m", "Car's hitch ball, ground X";
    input car_hitch_y: real = 0.0, "car_hitch_y", "m", "Car's hitch ball, ground Y";
    input car_hitch_vx: real = 0.0, "car_hitch_vx", "m/s", "Car's hitch ball velocity, ground X" { display: "km/h" };
    input car_hitch_vy: real = 0.0, "car_hitch_vy", "m/s", "Car's hitch ball velocity, ground Y" { display: "km/h" };
    input tongue_x: real = 0.0, "tongue_x", "m", "Trailer's coupler, ground X";
    input tongue_y: real = 0.0, "tongue_y", "m", "Trailer's coupler, ground Y";
    input tongue_vx: real = 0.0, "tongue_vx", "m/s", "Trailer's coupler velocity, ground X" { display: "km/h" };
    input tongue_vy: real = 0.0, "tongue_vy", "m/s", "Trailer's coupler velocity, ground Y" { display: "km/h" };
    input psi_car: real = 0.0, "psi_car", "rad", "Car heading";
    input psi_trailer: real = 0.0, "psi_trailer", "rad", "Trailer heading";
    input omega_wheel: real = 0.0, "omega_wheel", "rad/s", "Trailer drive-wheel speed (feed-forward)" { display: "rpm" };
    input tau_available: real = 0.0, "tau_available", "N.m", "Drive's largest driving wheel torque now" { min: 0.0 };
    input tau_regen_available: real = 0.0, "tau_regen_available", "N.m", "Drive's largest braking wheel torque now (magnitude)" { min: 0.0 };
    input f_drive_max: real = 0.0, "F_drive_max", "N", "Trailer tyre's traction limit when driving" { min: 0.0 };
    input f_ref: real = 0.0, "F_ref", "N", "Hitch-force set point (the paper: 0)";
    output f_car_x: real, "F_car_x", "N", "Hitch force on the car, ground X" { depends: ["car_hitch_x", "car_hitch_vx", "tongue_x", "tongue_vx"], init: ["k", "c"] };
    output f_car_y: real, "F_car_y", "N", "Hitch force on the car, ground Y" { depends: ["car_hitch_y", "car_hitch_vy", "tongue_y", "tongue_vy"], init: ["k", "c"] };
    output f_trailer_x: real, "F_trailer_x", "N", "Hitch force on the trailer, ground X" { depends: ["car_hitch_x", "car_hitch_vx", "tongue_x", "tongue_vx"], init: ["k", "c"] };
    output f_trailer_y: real, "F_trailer_y", "N", "Hitch force on the trailer, ground Y" { depends: ["car_hitch_y", "car_hitch_vy", "tongue_y", "tongue_vy"], init: ["k", "c"] };
    output f_axial: real, "F_axial", "N", "True axial hitch force along the trailer, positive when the car pulls" { depends: ["car_hitch_x", "car_hitch_y", "car_hitch_vx", "car_hitch_vy", "tongue_x", "tongue_y", "tongue_vx", "tongue_vy", "psi_trailer"], init: ["k", "c"] };
    output f_load_cell: real, "F_load_cell", "N", "Measured axial force: lagged, with bias and noise" { init: ["bias", "F_lc0"] };
    output phi: real, "phi", "rad", "Articulation (hitch) angle psi_car - psi_trailer, wrapped into (-pi, pi]" { depends: ["psi_car", "psi_trailer"] };
    output delta_t: real, "delta_t", "rad", "Steering angle of the trailer's front wheel (= phi)" { depends: ["psi_car", "psi_trailer"] };
    discrete_output tau_cmd: real, "tau_cmd", "N.m", "Wheel-torque demand to the drive (last controller sample)";
    param k: real = 2.0e5, "k", "N/m", "Hitch spring stiffness" { min: 1.0, plausible: (1e4, 1e7) };
    param c: real = 1.0e4, "c", "N.s/m", "Hitch damping" { min: 0.0, plausible: (0.0, 1e5) };
    param tau_lc: real = 5e-3, "tau_lc", "s", "Load-cell time constant" { min: 1e-5, plausible: (1e-4, 0.1) };
    param sigma_lc: real = 0.0, "sigma_lc", "N", "Load-cell noise standard deviation" { min: 0.0, plausible: (0.0, 100.0) };
    param bias: real = 0.0, "bias", "N", "Load-cell bias" { plausible: (-100.0, 100.0) };
    param kp: real = 1.2, "Kp", "N.m/N", "Proportional gain" { min: 0.0 };
    param ki: real = 10.0, "Ki", "N.m/(N.s)", "Integral gain" { min: 0.0 };
    param kd: real = 0.0, "Kd", "N.m.s/N", "Derivative gain (mode 3)" { min: 0.0 };
    param tau_d: real = 4e-3, "tau_d", "s", "Derivative filter time constant" { min: 1e-5, plausible: (1e-4, 0.1) };
    param t_t: real = 0.05, "T_t", "s", "Anti-windup tracking time" { min: 1e-5, plausible: (1e-3, 1.0) };
    param int_e0: real = 0.0, "int_e0", "N.s", "Initial value of the error integral (trim)";
    param f_lc0: real = 0.0, "F_lc0", "N", "Initial load-cell state (trim)";
    param t_s: real = 1e-3, "T_s", "s", "Controller sample time" { min: 1e-5, max: 0.1, plausible: (1e-4, 0.02) };
    param r_w: real = 0.1905, "r_w", "m", "Drive-wheel radius of the controller's model" { min: 0.01, plausible: (0.1, 0.5) };
    param ff_m: real = 1500.0, "ff_m", "kg", "Trailer mass of the feed-forward model" { min: 1.0, plausible: (100.0, 3000.0) };
    param ff_crr: real = 0.01, "ff_Crr", "1", "Rolling-resistance coefficient of the feed-forward model" { min: 0.0, plausible: (0.005, 0.05) };
    param ff_cd: real = 0.3, "ff_Cd", "1", "Drag coefficient of the feed-forward model" { min: 0.0, plausible: (0.1, 1.5) };
    param ff_a: real = 1.0, "ff_A", "m2", "Frontal area of the feed-forward model" { min: 0.0, plausible: (0.2, 5.0) };
    param ff_rho: real = 1.2, "ff_rho", "kg/m3", "Air density of the feed-forward model" { min: 0.0, plausible: (0.9, 1.4) };
    param mode: integer = 4, "mode", "", "Controller: 0 off (towed), 1 P, 2 PI, 3 PID, 4 PI + feed-forward" { min: 0, max: 4 };
    param seed: integer = 1, "seed", "", "Seed of the load-cell noise";
    discrete_output enable: boolean, "enable", "", "Clutch command to the drive (false in mode 0)" { init: ["mode"] };
    discrete_output f_brake_cmd: real, "F_brake_cmd", "N", "Service-brake demand to the trailer: the braking the drive cannot regenerate (last controller sample, spec §8.3)";
    param f_brake_max: real = 6000.0, "F_brake_max", "N", "The trailer's largest service-brake force (linked to the trailer's, spec §8.3)" { min: 0.0, plausible: (0.0, 20_000.0) };
    param brake: boolean = false, "brake", "", "Command the trailer's service brake with the braking the drive cannot regenerate (spec §8.3; default off: the paper's trailer has no brake)";
}

impl HitchParams {
    /// Rejects physically impossible values, naming the parameter as the FMU's variable table
    /// does (spec §5: `Kp`, `T_t`, `F_lc0`, …): the declared bounds are all there is.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_declared()
    }
}

/// State of the load cell and the controller. Everything a step depends on lives here (the
/// noise generator included), so an FMU state snapshot reproduces a run bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HitchState {
    /// Load-cell lag state [N] (true axial force through the lag, without bias and noise).
    pub f_lc: f64,
    /// ∫e dt [N·s].
    pub int_e: f64,
    /// Filtered derivative of e [N/s].
    pub e_f: f64,
    /// e at the previous sample [N].
    pub e_prev: f64,
    /// Wheel torque demand of the last sample [N·m].
    pub tau_cmd: f64,
    /// Service-brake demand of the last sample [N] (spec §8.3). The clutch command `enable` is
    /// not kept: it is `mode ≠ 0` at every instant (a parameter's function, see [`outputs`]).
    pub f_brake_cmd: f64,
    /// SplitMix64 generator state (starts at `seed` as a 64-bit two's-complement integer).
    pub rng: u64,
    /// Second Box–Muller variate, kept for the next draw. Whether it is pending is not kept
    /// either: one draw per sample (when `sigma_lc > 0`), so it is pending after an odd
    /// number of samples (see [`gauss`]). Neither flag in the state keeps it at 128 bytes.
    pub gauss_spare: f64,
    /// Noise of the current sample [N] (held until the next sample).
    pub noise: f64,
    /// Number of samples executed; the next one is at `t_start + samples·T_s`.
    pub samples: u64,
    /// Time of the first sample (set by the first [`step`]).
    pub t_start: f64,
    /// Cache `[x, e^(−x)]` of the lag's decay factor, `x = Δt/τ_lc` of the last segment that
    /// needed `exp`: a pure function cache (any consistent pair gives the same results to
    /// ≈ 1e-17), so that steady stepping calls no `exp` (segments are ≈ 0, ≈ h or ≈ T_s long).
    /// Why both caches stay in the state: the results depend on them in the last bits, so a
    /// snapshot must hold them to reproduce a run (contract §3), and removing them would change
    /// every hitch output; their speed is not the reason (the whole hitch doStep is 41 ns of a
    /// 22.6 µs system step with the fmpy master, docs/performance.md).
    pub exp_cache: [f64; 2],
    /// Cache `[ψ, sin ψ, cos ψ]` of the trailer heading last evaluated with `sin_cos`; headings
    /// within 0.01 rad of it are rotated from it by a Taylor series exact to ≈ 1 ulp, so that
    /// steady stepping calls no `sin_cos` (a pure function cache, like `exp_cache`).
    pub trig_cache: [f64; 3],
}

impl HitchState {
    /// The state at the start: `f_lc = F_lc0`, `∫e = int_e0`, no sample taken yet
    /// (`tau_cmd = F_brake_cmd = 0`), the noise generator seeded from `seed`.
    pub fn initial(p: &HitchParams) -> Self {
        let rng = i64::from(p.seed) as u64;
        let x_s = p.t_s / p.tau_lc;
        Self {
            f_lc: p.f_lc0,
            int_e: p.int_e0,
            e_f: 0.0,
            e_prev: 0.0,
            tau_cmd: 0.0,
            f_brake_cmd: 0.0,
            rng,
            gauss_spare: 0.0,
            noise: 0.0,
            samples: 0,
            t_start: 0.0,
            exp_cache: [x_s, (-x_s).exp()],
            trig_cache: [0.0, 0.0, 1.0],
        }
    }
}

/// Articulation angle wrapped into (−π, π] (spec §4: `φ = wrap(ψ_car − ψ_trailer)`).
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let r = a.rem_euclid(TAU);
    // rem_euclid gives [0, 2π] (2π itself by rounding for tiny negative a).
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// Spring-damper force on the trailer (ground frame), spec §4.
#[inline]
fn force_on_trailer(p: &HitchParams, u: &HitchInputs) -> (f64, f64) {
    (
        p.k * (u.car_hitch_x - u.tongue_x) + p.c * (u.car_hitch_vx - u.tongue_vx),
        p.k * (u.car_hitch_y - u.tongue_y) + p.c * (u.car_hitch_vy - u.tongue_vy),
    )
}

/// Axial force, positive when the car pulls (spec §4).
#[inline]
fn axial(fx: f64, fy: f64, (s, c): (f64, f64)) -> f64 {
    fx * c + fy * s
}

/// `(sin ψ, cos ψ)` rotated from the cached anchor when `|ψ − ψ_a| < 0.01` (series through
/// δ⁵ / δ⁶: truncation < 3e-18), `None` otherwise.
#[inline]
fn sin_cos_near(cache: &[f64; 3], psi: f64) -> Option<(f64, f64)> {
    let d = psi - cache[0];
    if d.abs() < 0.01 {
        let d2 = d * d;
        // (multiplications by rounded reciprocals: no divisions; the error is far below 1 ulp)
        let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
        let cd = 1.0 - 0.5 * d2 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
        Some((cache[1] * cd + cache[2] * sd, cache[2] * cd - cache[1] * sd))
    } else {
        None
    }
}

/// `(sin ψ, cos ψ)`, re-anchoring the cache when ψ has moved too far from it.
#[inline]
fn sin_cos_cached(cache: &mut [f64; 3], psi: f64) -> (f64, f64) {
    sin_cos_near(cache, psi).unwrap_or_else(|| {
        let (s, c) = psi.sin_cos();
        *cache = [psi, s, c];
        (s, c)
    })
}

/// The outputs at the current inputs (forces, angles: direct feed-through) and state
/// (measured force, `tau_cmd`, `F_brake_cmd`: those of the last sample; `enable` from the
/// mode), spec §4–§5, §8.3.
pub fn outputs(p: &HitchParams, x: &HitchState, u: &HitchInputs) -> HitchOutputs {
    let (fx, fy) = force_on_trailer(p, u);
    let sc = sin_cos_near(&x.trig_cache, u.psi_trailer).unwrap_or_else(|| u.psi_trailer.sin_cos());
    outputs_at(p, x, u, (fx, fy), axial(fx, fy, sc))
}

/// The outputs with the hitch force on the trailer `(fx, fy)` and its axial part `f_ax`.
#[inline(always)]
fn outputs_at(
    p: &HitchParams,
    x: &HitchState,
    u: &HitchInputs,
    (fx, fy): (f64, f64),
    f_ax: f64,
) -> HitchOutputs {
    let phi = wrap_angle(u.psi_car - u.psi_trailer);
    HitchOutputs {
        f_car_x: -fx,
        f_car_y: -fy,
        f_trailer_x: fx,
        f_trailer_y: fy,
        f_axial: f_ax,
        f_load_cell: x.f_lc + p.bias + x.noise,
        phi,
        delta_t: phi,
        tau_cmd: x.tau_cmd,
        // the clutch follows the mode alone (spec §4: mode 0 off), before and after samples
        enable: p.mode != 0,
        f_brake_cmd: x.f_brake_cmd,
    }
}

/// [`step`] and the [`outputs`] at its end, the same numbers as calling both: the step's
/// hitch force and axial force are the outputs' (the step leaves the heading's sin/cos in
/// the new state's cache, which the outputs would read back). The FMU's fmi2DoStep calls this.
pub fn step_outputs(
    p: &HitchParams,
    x: &HitchState,
    u: &HitchInputs,
    t: f64,
    h: f64,
) -> Result<(HitchState, HitchOutputs), NonFinite> {
    let (s, f, f_ax) = step_forces(p, x, u, t, h)?;
    Ok((s, outputs_at(p, &s, u, f, f_ax)))
}

/// Advances the load cell and the controller over `[t, t + h]` with the inputs held
/// (spec §4; the sampling convention is in the module documentation: samples at
/// `t_start + k·T_s`, each executed at its own instant inside the step that contains it).
/// Returns the new state; `x` is never touched. `h = 0` is allowed and changes nothing but the
/// start time. Errors: a non-finite input, `t`, a negative or non-finite `h` (`what = "h"`), or
/// a non-finite result, each named.
pub fn step(
    p: &HitchParams,
    x: &HitchState,
    u: &HitchInputs,
    t: f64,
    h: f64,
) -> Result<HitchState, NonFinite> {
    step_forces(p, x, u, t, h).map(|(s, _, _)| s)
}

/// [`step`], with the hitch force on the trailer and its axial part it was taken at.
#[inline(always)]
fn step_forces(
    p: &HitchParams,
    x: &HitchState,
    u: &HitchInputs,
    t: f64,
    h: f64,
) -> Result<(HitchState, (f64, f64), f64), NonFinite> {
    if !h.is_finite() || h < 0.0 {
        return Err(NonFinite { what: "h" });
    }
    if p.t_s <= 0.0 {
        // unvalidated parameters: the sample loop would never end
        return Err(NonFinite { what: "T_s" });
    }
    check_inputs(u, t)?;
    let mut s = *x;
    let (fx, fy) = force_on_trailer(p, u);
    let f_ax = axial(fx, fy, sin_cos_cached(&mut s.trig_cache, u.psi_trailer));
    if s.samples == 0 {
        s.t_start = t;
    }
    let inv_tau = 1.0 / p.tau_lc;
    let t_end = t + h;
    let limit = t_end - 1e-3 * p.t_s;
    let mut tc = t; // the lag state is at time tc
    let mut tk = s.t_start + s.samples as f64 * p.t_s;
    // (a NaN T_s ends the loop at once; `validate` rules out T_s ≤ 0, which would never end it)
    while tk < limit {
        if tk > tc {
            let a = decay(&mut s.exp_cache, (tk - tc) * inv_tau);
            s.f_lc = f_ax + (s.f_lc - f_ax) * a;
            tc = tk;
        }
        sample(p, &mut s, u);
        s.samples += 1;
        tk = s.t_start + s.samples as f64 * p.t_s;
    }
    if t_end > tc {
        let a = decay(&mut s.exp_cache, (t_end - tc) * inv_tau);
        s.f_lc = f_ax + (s.f_lc - f_ax) * a;
    }
    if (s.f_lc + s.int_e + s.e_f + s.tau_cmd + s.noise).is_finite() {
        return Ok((s, (fx, fy), f_ax));
    }
    finite(&[
        ("F_load_cell", s.f_lc),
        ("int_e", s.int_e),
        ("e_f", s.e_f),
        ("tau_cmd", s.tau_cmd),
        ("noise", s.noise),
    ])?;
    Err(NonFinite {
        what: "state (overflow)",
    })
}

/// One cheap test of all inputs; names the culprit only when it fails.
#[inline]
fn check_inputs(u: &HitchInputs, t: f64) -> Result<(), NonFinite> {
    // a tree, not a chain: short latency
    let sum = (((u.car_hitch_x + u.car_hitch_y) + (u.car_hitch_vx + u.car_hitch_vy))
        + ((u.tongue_x + u.tongue_y) + (u.tongue_vx + u.tongue_vy)))
        + (((u.psi_car + u.psi_trailer) + (u.omega_wheel + u.tau_available))
            + ((u.tau_regen_available + u.f_drive_max) + (u.f_ref + t)));
    if sum.is_finite() {
        return Ok(());
    }
    finite(&[
        ("car_hitch_x", u.car_hitch_x),
        ("car_hitch_y", u.car_hitch_y),
        ("car_hitch_vx", u.car_hitch_vx),
        ("car_hitch_vy", u.car_hitch_vy),
        ("tongue_x", u.tongue_x),
        ("tongue_y", u.tongue_y),
        ("tongue_vx", u.tongue_vx),
        ("tongue_vy", u.tongue_vy),
        ("psi_car", u.psi_car),
        ("psi_trailer", u.psi_trailer),
        ("omega_wheel", u.omega_wheel),
        ("tau_available", u.tau_available),
        ("tau_regen_available", u.tau_regen_available),
        ("F_drive_max", u.f_drive_max),
        ("F_ref", u.f_ref),
        ("t", t),
    ])?;
    // All finite but the sum overflowed: magnitudes no physical run produces.
    Err(NonFinite {
        what: "inputs (overflow)",
    })
}

/// One controller sample at the current lag state (spec §4; law in the module docs).
#[inline]
fn sample(p: &HitchParams, s: &mut HitchState, u: &HitchInputs) {
    s.noise = if p.sigma_lc > 0.0 {
        p.sigma_lc * gauss(s)
    } else {
        0.0
    };
    let e = s.f_lc + p.bias + s.noise - u.f_ref;
    if p.mode == 3 {
        // only PID reads ė_f (it stays 0 otherwise)
        let de = if s.samples == 0 { 0.0 } else { e - s.e_prev };
        s.e_f = (p.tau_d * s.e_f + de) / (p.tau_d + p.t_s);
    }
    s.e_prev = e;
    if p.mode == 0 {
        s.tau_cmd = 0.0;
        s.f_brake_cmd = 0.0;
        return;
    }
    let mut u_unsat = p.kp * e;
    if p.mode >= 2 {
        u_unsat += p.ki * s.int_e;
    }
    if p.mode == 3 {
        u_unsat += p.kd * s.e_f;
    }
    if p.mode == 4 {
        let v = u.omega_wheel * p.r_w;
        let rl = p.ff_crr * p.ff_m * G * (v * 10.0).tanh()
            + 0.5 * p.ff_rho * p.ff_cd * p.ff_a * v * v.abs();
        u_unsat += p.r_w * rl;
    }
    // The inputs are finite here (checked by `step`): plain comparisons, lo ≤ 0 ≤ hi.
    let regen = u.tau_regen_available;
    let lo_drive = if regen > 0.0 { -regen } else { 0.0 };
    // spec §8.3: with the service brake the actuator is drive + brake, its lower limit the
    // drive's regeneration plus the brake's torque at the wheel radius
    let lo = if p.brake {
        lo_drive - p.r_w * p.f_brake_max
    } else {
        lo_drive
    };
    let tyre = u.f_drive_max * p.r_w;
    let hi = if u.tau_available < tyre {
        u.tau_available
    } else {
        tyre
    };
    let hi = if hi > 0.0 { hi } else { 0.0 };
    let u_sat = if u_unsat > hi {
        hi
    } else if u_unsat < lo {
        lo
    } else {
        u_unsat
    };
    if p.mode >= 2 && p.ki > 0.0 {
        s.int_e += p.t_s * e;
        if u_sat != u_unsat {
            // back-calculation, β = T_s/(T_t + T_s)
            s.int_e += p.t_s * (u_sat - u_unsat) / ((p.t_t + p.t_s) * p.ki);
        }
    }
    if u_sat < lo_drive {
        // only with the brake on (lo < lo_drive): the drive regenerates what it can, the
        // brake takes the rest
        s.tau_cmd = lo_drive;
        s.f_brake_cmd = (lo_drive - u_sat) / p.r_w;
    } else {
        s.tau_cmd = u_sat;
        s.f_brake_cmd = 0.0;
    }
}

/// `e^(−δ)` for `|δ| ≤ 1e-4` to within 5e-18 relative (Taylor to third order).
#[inline]
fn exp_neg_small(d: f64) -> f64 {
    1.0 - d * (1.0 - 0.5 * d * (1.0 - d * (1.0 / 3.0)))
}

/// `e^(−x)`, `x ≥ 0`, from the cache when `x` is within 1e-4 of the cached abscissa (or of 0).
#[inline]
fn decay(cache: &mut [f64; 2], x: f64) -> f64 {
    const NEAR: f64 = 1e-4;
    if x < NEAR {
        return exp_neg_small(x);
    }
    let d = x - cache[0];
    if d.abs() < NEAR {
        return cache[1] * exp_neg_small(d);
    }
    let a = (-x).exp();
    *cache = [x, a];
    a
}

/// SplitMix64 (Steele, Lea, Flood 2014; the reference `splitmix64.c` of Vigna): a single
/// 64-bit state, period 2⁶⁴, passes BigCrush. Chosen over xoshiro256** seeded by it because
/// its state is 8 bytes instead of 32, which keeps `HitchState` at 128 bytes (copied inline
/// instead of by `memmove`, a measurable part of a ~50 ns step); at one draw pair per 2 ms of
/// simulated time the period is never approached. Integer seeds differing by d start streams
/// d·γ⁻¹ mod 2⁶⁴ steps apart (γ odd): disjoint for any run length.
#[inline]
fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Standard normal variate, Box–Muller: two per pair of uniforms, the second kept in the state.
/// Called once per sample (only when `sigma_lc > 0`, a parameter fixed for the run), before
/// `samples` counts it: the samples 0, 2, 4, … draw a pair, the odd ones take the spare.
fn gauss(s: &mut HitchState) -> f64 {
    if s.samples % 2 == 1 {
        return s.gauss_spare;
    }
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    let u1 = ((splitmix64(&mut s.rng) >> 11) as f64 + 1.0) * SCALE; // (0, 1]
    let u2 = (splitmix64(&mut s.rng) >> 11) as f64 * SCALE; // [0, 1)
    let r = (-2.0 * u1.ln()).sqrt();
    let (sn, cs) = (TAU * u2).sin_cos();
    s.gauss_spare = r * sn;
    r * cs
}

#[cfg(test)]
mod tests;
