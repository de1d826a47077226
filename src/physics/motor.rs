//! Drive unit of the trailer: DC motor, two-quadrant chopper with current control and a
//! reduction gear (spec §3, which corrects the paper's dimensionally wrong equations; the
//! choices the code makes where the spec leaves room are spec §3.1). SI units, no FMI.
//!
//! # Integration: exact piecewise solution
//!
//! The current loop and the saturated chopper are one Lipschitz ODE,
//! `L·di/dt = clamp(u_req(i), 0, V_bat) − R·i − K·ω_m` with
//! `u_req = R·i + L·(i_ref − i)/τ_i + K·ω_m`, linear in each of its three pieces. With the
//! inputs held over a step (`ω_m`, `i_ref` constant) the solution is known in closed form: in
//! tracking mode `i` relaxes exponentially to `i_ref` (time constant `τ_i`), in saturated mode
//! to `(u_sat − K·ω_m)/R` (time constant `L/R`). `u_req` is affine in `i` and `i` is monotone
//! in each piece, so each boundary crossing is found analytically (one `ln`). Whether the
//! chopper ends up saturated depends only on the steady-state voltage `U_ss = K·ω_m + R·i_ref`
//! of the tracking mode, which bounds a step to at most three pieces. A typical step costs one
//! `exp_m1`. `E_elec = ∫u_a·i dt` is integrated in closed form over the same pieces, so the
//! energy balance of spec §7 holds to rounding. Regeneration fades below [`OMEGA_REGEN_FADE`];
//! the clipping at communication points hands the magnetic energy back to `E_elec`; outputs that
//! are functions of state report the end of the last step (spec §3.1).

use serde::{Deserialize, Serialize};

use super::{finite, require, NonFinite, ParamError};

/// Wheel speed below which regeneration fades linearly to zero (rad/s at the wheel).
///
/// spec §3: "regeneration fades below ≈ 2 m/s". The motor knows no wheel radius;
/// 10.5 rad/s is 2.0 m/s at the trailer's r_w = 0.1905 m (§2), 2/0.1905 = 10.499.
pub const OMEGA_REGEN_FADE: f64 = 10.5;

/// Re-engagement speed as a fraction of the declutch speed (spec §3 hysteresis).
pub const REENGAGE_FRACTION: f64 = 0.95;

/// Back-EMF below which the power limit is not divided by it (spec §3:
/// `i_lim = min(I_max, P_max / max(K·|ω_m|, 1 V))`).
const MIN_EMF_FOR_POWER_LIMIT: f64 = 1.0;

crate::declare! {
    /// Parameters of the drive unit; names and defaults from the table of spec §3.
    params MotorParams;
    /// Inputs of the drive (spec §5: `tau_cmd`, `enable`, `omega_wheel`).
    inputs MotorInputs;
    /// Outputs of the drive (spec §5 names, SI units).
    outputs MotorOutputs;

    input tau_cmd: real = 0.0, "tau_cmd", "N.m", "Wheel-torque demand from the controller";
    input omega_wheel: real = 0.0, "omega_wheel", "rad/s", "Angular speed of the driven wheel" { display: "rpm" };
    output tau_wheel: real, "tau_wheel", "N.m", "Torque the drive applies to the wheel" { depends: ["omega_wheel", "enable"], init: ["K", "B", "N", "eta", "P_max", "V_bat", "omega_declutch", "soc0", "soc_limits_drive", "i0"] };
    output tau_available: real, "tau_available", "N.m", "Largest driving wheel torque available now (current, power, voltage limits)" { depends: ["omega_wheel", "enable"], init: ["V_bat", "R", "K", "B", "N", "eta", "I_max", "P_max", "omega_declutch", "soc0", "soc_limits_drive"] };
    output tau_regen_available: real, "tau_regen_available", "N.m", "Largest braking (regenerating) wheel torque available now, as a magnitude" { depends: ["omega_wheel", "enable"], init: ["V_bat", "R", "K", "B", "N", "eta", "I_max", "P_max", "omega_declutch", "soc0", "soc_limits_drive"] };
    output i: real, "i", "A", "Armature current at the end of the last step" { init: ["i0"] };
    output u_a: real, "u_a", "V", "Armature voltage set by the chopper";
    output omega_motor: real, "omega_motor", "rad/s", "Motor shaft speed N·omega_wheel (0 while declutched)" { display: "rpm", depends: ["omega_wheel", "enable"], init: ["V_bat", "K", "N", "omega_declutch", "soc0", "soc_limits_drive"] };
    output p_elec: real, "P_elec", "W", "Electrical power drawn from the battery u_a·i" { display: "kW" };
    output p_mech: real, "P_mech", "W", "Mechanical power at the motor shaft tau_m·omega_m" { display: "kW", depends: ["omega_wheel", "enable"], init: ["V_bat", "K", "B", "N", "P_max", "omega_declutch", "soc0", "soc_limits_drive", "i0"] };
    output p_wheel: real, "P_wheel", "W", "Power delivered to the wheel tau_wheel·omega_wheel" { display: "kW", depends: ["omega_wheel", "enable"], init: ["V_bat", "K", "B", "N", "eta", "P_max", "omega_declutch", "soc0", "soc_limits_drive", "i0"] };
    output e_elec: real, "E_elec", "J", "Electrical energy drawn since the start" { display: "kWh" };
    output soc: real, "soc", "1", "Battery state of charge" { init: ["soc0"] };
    param v_bat: real = 400.0, "V_bat", "V", "Battery (chopper supply) voltage" { min: 1.0, plausible: (12.0, 1000.0) };
    param r: real = 0.05, "R", "Ohm", "Armature resistance" { min: 1e-4, plausible: (0.005, 1.0) };
    param l: real = 1.0e-3, "L", "H", "Armature inductance" { min: 1e-6, plausible: (1e-5, 0.1) };
    param k: real = 0.5, "K", "V.s/rad", "Motor constant (back-EMF and torque constant)" { min: 1e-3, plausible: (0.05, 5.0) };
    param b: real = 0.01, "B", "N.m.s/rad", "Viscous friction at the motor shaft" { min: 0.0, plausible: (0.0, 0.5) };
    param n: real = 4.0, "N", "1", "Reduction ratio motor : wheel" { min: 0.1, plausible: (1.0, 20.0) };
    param eta: real = 0.95, "eta", "1", "Gear efficiency" { min: 0.01, max: 1.0, plausible: (0.7, 1.0) };
    param i_max: real = 450.0, "I_max", "A", "Current limit" { min: 0.1, plausible: (10.0, 2000.0) };
    param p_max: real = 55_927.0, "P_max", "W", "Rated air-gap power K·omega_m·|i|" { min: 1.0, display: "kW", plausible: (1000.0, 300_000.0) };
    param tau_i: real = 1.0e-3, "tau_i", "s", "Time constant of the current loop" { min: 1e-5, plausible: (1e-4, 0.05) };
    param omega_declutch: real = 194.2, "omega_declutch", "rad/s", "Wheel speed above which the drive declutches" { min: 1.0, display: "rpm", plausible: (20.0, 1000.0) };
    param e_bat: real = 7.2e7, "E_bat", "J", "Usable battery energy" { min: 3600.0, display: "kWh", plausible: (3.6e6, 7.2e8) };
    param soc0: real = 0.9, "soc0", "1", "Initial state of charge" { min: 0.0, max: 1.0 };
    input enable: boolean = true, "enable", "", "Clutch closed: the drive may apply torque";
    param soc_limits_drive: boolean = false, "soc_limits_drive", "", "When true the drive declutches at SOC 0";
    param i0: real = 0.0, "i0", "A", "Initial armature current (a trimmed start: the current of the initial torque demand)";
}

impl MotorParams {
    /// Rejects physically impossible values, naming the parameter as the FMU names it: the
    /// declared bounds, then the initial current within the current limit (spec §3).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_declared()?;
        require(
            "i0",
            self.i0,
            self.i0.abs() <= self.i_max,
            "within [-I_max, I_max]",
        )
    }

    /// Armature time constant `L/R`, s: the time constant of the current while the chopper
    /// voltage is saturated.
    fn armature_time_constant(&self) -> f64 {
        self.l / self.r
    }

    /// Wheel speed above which the drive declutches: `omega_declutch`, capped at the no-load
    /// speed `V_bat/(K·N)` (back-EMF protection, see the module documentation).
    fn declutch_speed(&self) -> f64 {
        self.omega_declutch.min(self.v_bat / (self.k * self.n))
    }
}

/// State of the drive at a communication point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorState {
    /// Armature current, A.
    pub i: f64,
    /// Electrical energy drawn from the battery since the start, `∫u_a·i dt`, J.
    pub e_elec: f64,
    /// Speed latch of the automatic declutch (spec §3 hysteresis): false once
    /// `ω_wheel` exceeded the declutch speed, true again once it fell below 0.95 of it.
    pub engaged: bool,
    /// Chopper voltage at the end of the last step, V (the `u_a` output).
    pub u_a: f64,
}

impl MotorState {
    /// The current at `i0` (spec §3; the first step clips it to i_lim, or to 0 with the clutch
    /// open, like any current when inputs take effect), no energy drawn, speed latch closed.
    pub fn initial(p: &MotorParams) -> Self {
        Self {
            i: p.i0,
            e_elec: 0.0,
            engaged: true,
            u_a: 0.0,
        }
    }
}

/// Advances the state over `[t, t+h]` with the inputs held; returns the new state (the input
/// state is untouched) or [`NonFinite`] naming the quantity.
///
/// Exact for piecewise-constant inputs (see the module documentation): stepping once by `h`
/// or `n` times by `h/n` gives the same result up to rounding. `h = 0` applies only what
/// happens at the instant the inputs take effect (clutch, clipping). A negative or non-finite
/// `h` is refused as `NonFinite { what: "h" }`.
pub fn step(
    p: &MotorParams,
    x: &MotorState,
    u: &MotorInputs,
    h: f64,
) -> Result<MotorState, NonFinite> {
    step_from(p, x, u, h).map(|(next, _)| next)
}

/// [`step`] and the [`outputs`] at its end, the same numbers as calling both. The step's
/// operating point serves the outputs too unless the step emptied the battery. The FMU's
/// fmi2DoStep calls this: one `OperatingPoint::new` per step instead of two.
pub fn step_outputs(
    p: &MotorParams,
    x: &MotorState,
    u: &MotorInputs,
    h: f64,
) -> Result<(MotorState, MotorOutputs), NonFinite> {
    let (next, op) = step_from(p, x, u, h)?;
    let op = op.after(p, &next, u);
    Ok((next, outputs_at(p, &next, u, &op)))
}

/// The step and the operating point it was taken at.
fn step_from(
    p: &MotorParams,
    x: &MotorState,
    u: &MotorInputs,
    h: f64,
) -> Result<(MotorState, OperatingPoint), NonFinite> {
    finite(&[
        ("h", h),
        ("tau_cmd", u.tau_cmd),
        ("omega_wheel", u.omega_wheel),
        ("i", x.i),
        ("E_elec", x.e_elec),
    ])?;
    if h < 0.0 {
        return Err(NonFinite { what: "h" });
    }
    let op = OperatingPoint::new(p, x, u);
    let (i_start, e_start) = op.instant_update(p, x);
    let next = if op.clutch_closed {
        let armature = integrate_armature(p, &op, i_start, h);
        // The pieces stay inside [−i_lim, i_lim] in exact arithmetic; the clip only removes
        // rounding so that the limit holds to the last bit.
        let i_end = armature.i_end.max(-op.i_lim).min(op.i_lim);
        MotorState {
            i: i_end,
            e_elec: e_start + armature.energy,
            engaged: op.speed_latch,
            u_a: op.chopper_voltage(p, i_end),
        }
    } else {
        MotorState {
            i: 0.0,
            e_elec: e_start,
            engaged: op.speed_latch,
            u_a: 0.0,
        }
    };
    finite(&[("i", next.i), ("E_elec", next.e_elec), ("u_a", next.u_a)])?;
    Ok((next, op))
}

/// Outputs from the state and the current inputs.
///
/// `tau_wheel`, `tau_available` and `tau_regen_available` depend directly on `omega_wheel`
/// and `enable` (never on `tau_cmd`: the current is a state); all others are functions of the
/// state alone and describe the end of the last step (spec §5).
pub fn outputs(p: &MotorParams, x: &MotorState, u: &MotorInputs) -> MotorOutputs {
    outputs_at(p, x, u, &OperatingPoint::new(p, x, u))
}

/// [`outputs`] with the operating point of `x` and `u` already at hand.
fn outputs_at(
    p: &MotorParams,
    x: &MotorState,
    u: &MotorInputs,
    op: &OperatingPoint,
) -> MotorOutputs {
    let (i_now, _) = op.instant_update(p, x);
    let (tau_m, tau_wheel, tau_available, tau_regen_available) = if op.clutch_closed {
        let tau_m = motor_torque(p, i_now, op.omega_m);
        (
            tau_m,
            wheel_torque(p, tau_m, op.omega_m),
            op.motoring_torque_available(p),
            op.regenerating_torque_available(p),
        )
    } else {
        (0.0, 0.0, 0.0, 0.0)
    };

    // Torques, shaft speed and mechanical powers are instantaneous at the current inputs
    // (declutched ⇒ 0), so that P_wheel = tau_wheel·omega_wheel holds at every instant, also
    // before the first step. Current, chopper voltage and P_elec = u_a·i are of the end of
    // the last step: u_a is not defined at an instant where the held inputs jump.
    MotorOutputs {
        tau_wheel,
        tau_available,
        tau_regen_available,
        i: x.i,
        u_a: x.u_a,
        omega_motor: op.omega_m,
        p_elec: x.u_a * x.i,
        p_mech: tau_m * op.omega_m,
        p_wheel: tau_wheel * u.omega_wheel,
        e_elec: x.e_elec,
        soc: state_of_charge(p, x.e_elec),
    }
}

/// `τ_m = K·i − B·ω_m` (spec §3): air-gap torque less the rotor's viscous friction.
fn motor_torque(p: &MotorParams, i: f64, omega_m: f64) -> f64 {
    p.k * i - p.b * omega_m
}

/// Wheel torque through the gear, efficiency by direction of power flow (spec §3):
/// `N·η·τ_m` when motoring (`τ_m·ω_m ≥ 0`), `N·τ_m/η` when regenerating — the gear always
/// loses, whichever way the power flows.
fn wheel_torque(p: &MotorParams, tau_m: f64, omega_m: f64) -> f64 {
    if tau_m * omega_m >= 0.0 {
        p.n * p.eta * tau_m
    } else {
        p.n * tau_m / p.eta
    }
}

/// Current limit `i_lim = min(I_max, P_max / max(K·|ω_m|, 1 V))` (spec §3): the
/// armature current rating, and the rated air-gap power `K·ω_m·|i| ≤ P_max`.
fn current_limit(p: &MotorParams, omega_m: f64) -> f64 {
    let back_emf = (p.k * omega_m).abs();
    p.i_max.min(p.p_max / back_emf.max(MIN_EMF_FOR_POWER_LIMIT))
}

/// Fraction of the regenerative torque capacity kept at this wheel speed: 0 at rest, linear
/// up to 1 at [`OMEGA_REGEN_FADE`] (spec §3 "regeneration fades below ≈ 2 m/s").
fn regen_fade(omega_wheel: f64) -> f64 {
    (omega_wheel / OMEGA_REGEN_FADE).clamp(0.0, 1.0)
}

/// Unclipped current reference for a wheel-torque demand (spec §3): inverts the gear
/// with the efficiency of the power-flow direction and adds the current that cancels the
/// friction `B·ω_m`, so that `τ_wheel = tau_cmd` in steady state.
fn current_reference(p: &MotorParams, tau_cmd: f64, omega_m: f64) -> f64 {
    let tau_m = if tau_cmd * omega_m >= 0.0 {
        tau_cmd / (p.n * p.eta)
    } else {
        tau_cmd * p.eta / p.n
    };
    (tau_m + p.b * omega_m) / p.k
}

/// Whether the drive may draw: charge left, or SOC not limiting the drive (spec §3).
fn charge_left(p: &MotorParams, x: &MotorState) -> bool {
    !p.soc_limits_drive || state_of_charge(p, x.e_elec) > 0.0
}

/// `soc = soc0 − E_elec/E_bat` (spec §3).
fn state_of_charge(p: &MotorParams, e_elec: f64) -> f64 {
    p.soc0 - e_elec / p.e_bat
}

/// Next value of the automatic-declutch speed latch (spec §3): opens above the
/// declutch speed, closes again below 0.95 of it, keeps its value in between (hysteresis).
/// A non-finite speed keeps the latch as it was.
fn next_speed_latch(p: &MotorParams, engaged: bool, omega_wheel: f64) -> bool {
    let omega_off = p.declutch_speed();
    if omega_wheel > omega_off {
        false
    } else if omega_wheel < REENGAGE_FRACTION * omega_off {
        true
    } else {
        engaged
    }
}

/// Everything about the drive that stays constant over a step with the inputs held.
#[derive(Clone, Copy, Debug)]
struct OperatingPoint {
    /// The speed latch after these inputs took effect.
    speed_latch: bool,
    /// Charge left in the battery, or SOC not limiting the drive.
    charge_left: bool,
    /// Clutch closed: enabled, speed latch closed, wheel turning forward (a one-way-voltage
    /// chopper cannot hold current in reverse) and, if SOC limits the drive, charge left.
    clutch_closed: bool,
    /// `ω_m = N·ω_wheel`, rad/s (0 while declutched).
    omega_m: f64,
    /// `K·ω_m`, V.
    back_emf: f64,
    /// `i_lim`, A: `|i| ≤ i_lim` at every instant.
    i_lim: f64,
    /// Lowest current the reference may ask for, A: `−i_lim`, raised by the regeneration fade.
    i_lowest: f64,
    /// Current reference `i_ref`, clipped to `[i_lowest, i_lim]`, A.
    i_ref: f64,
    /// Steady-state voltage of the tracking mode, `U_ss = K·ω_m + R·i_ref`, V. The chopper
    /// ends a long step saturated at `V_bat` iff `U_ss > V_bat`, at 0 iff `U_ss < 0`.
    u_ss: f64,
    /// `du_req/di = R − L/τ_i`, Ω: the voltage tracking needs is `U_ss + slope·(i − i_ref)`.
    slope: f64,
}

impl OperatingPoint {
    fn new(p: &MotorParams, x: &MotorState, u: &MotorInputs) -> Self {
        let speed_latch = next_speed_latch(p, x.engaged, u.omega_wheel);
        let charge_left = charge_left(p, x);
        let clutch_closed = u.enable && speed_latch && u.omega_wheel > 0.0 && charge_left;
        let slope = p.r - p.l / p.tau_i;
        if !clutch_closed {
            return Self {
                speed_latch,
                charge_left,
                clutch_closed,
                omega_m: 0.0,
                back_emf: 0.0,
                i_lim: 0.0,
                i_lowest: 0.0,
                i_ref: 0.0,
                u_ss: 0.0,
                slope,
            };
        }
        let omega_m = p.n * u.omega_wheel;
        let back_emf = p.k * omega_m;
        let i_lim = current_limit(p, omega_m);
        // Regenerative window: fade·(full current-limited regen) + (1 − fade)·(zero torque,
        // i.e. the friction current B·ω_m/K) — linear in the regenerative wheel torque.
        let fade = regen_fade(u.omega_wheel);
        let friction_current = p.b * omega_m / p.k;
        let i_lowest = ((1.0 - fade) * friction_current - fade * i_lim).min(i_lim);
        let i_ref = current_reference(p, u.tau_cmd, omega_m)
            .max(i_lowest)
            .min(i_lim);
        Self {
            speed_latch,
            charge_left,
            clutch_closed,
            omega_m,
            back_emf,
            i_lim,
            i_lowest,
            i_ref,
            u_ss: back_emf + p.r * i_ref,
            slope,
        }
    }

    /// The operating point at `next`, the state a step from this one's state reached with
    /// the same inputs: the same one, since the latch it stored is already `next.engaged`
    /// (the latch rule is idempotent at a fixed speed) and nothing else of the state enters,
    /// unless the step used up the last charge.
    fn after(self, p: &MotorParams, next: &MotorState, u: &MotorInputs) -> Self {
        if charge_left(p, next) == self.charge_left {
            self
        } else {
            OperatingPoint::new(p, next, u)
        }
    }

    /// What happens at the instant these inputs take effect: the current is clipped to the
    /// new `i_lim` (0 if the clutch opens); the removed magnetic energy `½·L·(i_old² − i_new²)`
    /// returns to the battery (module documentation). Returns `(i, E_elec)` just after.
    fn instant_update(&self, p: &MotorParams, x: &MotorState) -> (f64, f64) {
        let i = x.i.max(-self.i_lim).min(self.i_lim);
        if i == x.i {
            (i, x.e_elec)
        } else {
            (i, x.e_elec - 0.5 * p.l * (x.i * x.i - i * i))
        }
    }

    /// Voltage the current loop needs to follow `i_ref` with `τ_i` from current `i`:
    /// `u_req = R·i + L·(i_ref − i)/τ_i + K·ω_m` (spec §3), written about `i_ref`.
    fn required_voltage(&self, i: f64) -> f64 {
        self.u_ss + self.slope * (i - self.i_ref)
    }

    /// Voltage the two-quadrant chopper applies: the required one, within `[0, V_bat]`.
    fn chopper_voltage(&self, p: &MotorParams, i: f64) -> f64 {
        if self.clutch_closed {
            self.required_voltage(i).max(0.0).min(p.v_bat)
        } else {
            0.0
        }
    }

    /// Mode of the chopper at current `i`. On a bound, the mode is the one the trajectory
    /// continues in: saturated iff tracking would leave `[0, V_bat]` (`U_ss` beyond it).
    fn mode_at(&self, p: &MotorParams, i: f64) -> ChopperMode {
        let u = self.required_voltage(i);
        if u > p.v_bat || (u == p.v_bat && self.u_ss > p.v_bat) {
            ChopperMode::Saturated(p.v_bat)
        } else if u < 0.0 || (u == 0.0 && self.u_ss < 0.0) {
            ChopperMode::Saturated(0.0)
        } else {
            ChopperMode::Tracking
        }
    }

    /// Voltage bound a tracking trajectory will reach, if any: `u_req` moves monotonically
    /// towards `U_ss`, so it crosses `V_bat` iff `U_ss > V_bat` and 0 iff `U_ss < 0`.
    fn bound_tracking_reaches(&self, p: &MotorParams) -> Option<f64> {
        if self.u_ss > p.v_bat {
            Some(p.v_bat)
        } else if self.u_ss < 0.0 {
            Some(0.0)
        } else {
            None
        }
    }

    /// Whether a saturated trajectory at `u_sat` returns to tracking: under saturation
    /// `u_req` tends to `u_sat + (L/τ_i)·(U_ss − u_sat)/R`, which lies inside the feasible
    /// range iff `U_ss` does.
    fn saturation_ends(&self, p: &MotorParams, u_sat: f64) -> bool {
        if u_sat >= p.v_bat {
            self.u_ss < p.v_bat
        } else {
            self.u_ss > 0.0
        }
    }

    /// Tracking-mode piece from current `i` for at most `duration`:
    /// `i(t) = i_ref + d·e^(−t/τ_i)`, ending early where `u_req` reaches a bound.
    fn tracking_piece(&self, p: &MotorParams, i: f64, duration: f64) -> Piece {
        let gap = i - self.i_ref;
        let closed = -(-duration / p.tau_i).exp_m1(); // 1 − e^(−T/τ_i), accurate for small T
        let remaining = 1.0 - closed;
        if let Some(bound) = self.bound_tracking_reaches(p) {
            // u_req − U_ss = slope·gap·e^(−t/τ_i) shrinks by the same factor as the gap.
            let remaining_at_bound = ((bound - self.u_ss) / (self.slope * gap)).clamp(0.0, 1.0);
            if remaining_at_bound > remaining {
                let t_bound = -p.tau_i * remaining_at_bound.ln();
                return Piece {
                    i_end: self.i_ref + gap * remaining_at_bound,
                    energy: self.tracking_energy(p, gap, t_bound, 1.0 - remaining_at_bound),
                    duration: t_bound,
                    next: Some(ChopperMode::Saturated(bound)),
                };
            }
        }
        Piece {
            i_end: self.i_ref + gap * remaining,
            energy: self.tracking_energy(p, gap, duration, closed),
            duration,
            next: None,
        }
    }

    /// `∫u_a·i dt` over a tracking piece of length `t`, in closed form. With
    /// `φ = e^(−t/τ_i)`, `i = i_ref + d·φ` and `u_a = U_ss + slope·d·φ`:
    /// `∫u_a·i = U_ss·i_ref·t + d·(U_ss + slope·i_ref)·∫φ + slope·d²·∫φ²`,
    /// `∫φ = τ_i·c`, `∫φ² = ½·τ_i·c·(2 − c)`, where `c = 1 − e^(−t/τ_i)` (`closed`).
    fn tracking_energy(&self, p: &MotorParams, gap: f64, t: f64, closed: f64) -> f64 {
        let int_phi = p.tau_i * closed;
        let int_phi_sq = 0.5 * p.tau_i * closed * (2.0 - closed);
        self.u_ss * self.i_ref * t
            + gap * (self.u_ss + self.slope * self.i_ref) * int_phi
            + self.slope * gap * gap * int_phi_sq
    }

    /// Saturated piece at chopper voltage `u_sat` from current `i` for at most `duration`:
    /// the armature equation `L·di/dt = u_sat − R·i − K·ω_m` (spec §3) gives
    /// `i(t) = i_∞ + (i − i_∞)·e^(−t·R/L)`, `i_∞ = (u_sat − K·ω_m)/R`; ends early where the
    /// voltage tracking needs is back at `u_sat`.
    fn saturated_piece(&self, p: &MotorParams, u_sat: f64, i: f64, duration: f64) -> Piece {
        let t_a = p.armature_time_constant();
        let i_inf = (u_sat - self.back_emf) / p.r;
        let gap = i - i_inf;
        let closed = -(-duration / t_a).exp_m1();
        let remaining = 1.0 - closed;
        if self.saturation_ends(p, u_sat) {
            let i_at_bound = self.i_ref + (u_sat - self.u_ss) / self.slope;
            let remaining_at_bound = ((i_at_bound - i_inf) / gap).clamp(0.0, 1.0);
            if remaining_at_bound > remaining {
                let t_bound = -t_a * remaining_at_bound.ln();
                return Piece {
                    i_end: i_inf + gap * remaining_at_bound,
                    energy: u_sat * (i_inf * t_bound + gap * t_a * (1.0 - remaining_at_bound)),
                    duration: t_bound,
                    next: Some(ChopperMode::Tracking),
                };
            }
        }
        Piece {
            i_end: i_inf + gap * remaining,
            energy: u_sat * (i_inf * duration + gap * t_a * closed),
            duration,
            next: None,
        }
    }

    /// Largest wheel torque the drive can give at this speed in steady state: current `i_lim`
    /// (rating and air-gap power) and voltage (`R·i + K·ω_m ≤ V_bat`), less friction, through
    /// the gear (spec §3). Exactly what a saturated demand settles on.
    fn motoring_torque_available(&self, p: &MotorParams) -> f64 {
        let i_voltage = (p.v_bat - self.back_emf) / p.r;
        let i_top = self.i_lim.min(i_voltage);
        (p.n * p.eta * motor_torque(p, i_top, self.omega_m)).max(0.0)
    }

    /// Largest wheel torque (magnitude) the drive can absorb at this speed in steady state:
    /// the faded regenerative current window and the chopper's lower voltage bound
    /// (`u_a = R·i + K·ω_m ≥ 0`, i.e. `i ≥ −K·ω_m/R`), plus friction, through the gear.
    fn regenerating_torque_available(&self, p: &MotorParams) -> f64 {
        let i_voltage = -self.back_emf / p.r;
        let i_bottom = self.i_lowest.max(i_voltage);
        (-p.n * motor_torque(p, i_bottom, self.omega_m) / p.eta).max(0.0)
    }
}

/// How the chopper sets the voltage.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ChopperMode {
    /// `u_a = u_req`: the current follows `i_ref` with `τ_i`.
    Tracking,
    /// `u_a` held at a bound (0 or `V_bat`): the armature equation governs.
    Saturated(f64),
}

/// One analytic piece of the current trajectory.
#[derive(Clone, Copy, Debug)]
struct Piece {
    i_end: f64,
    /// `∫u_a·i dt` over the piece, J.
    energy: f64,
    duration: f64,
    /// Mode after a bound was reached inside the piece; `None` if it ran to its end.
    next: Option<ChopperMode>,
}

/// End of the current's trajectory over a step.
#[derive(Clone, Copy, Debug)]
struct ArmatureSolution {
    i_end: f64,
    /// `∫u_a·i dt` over the step, J.
    energy: f64,
}

/// Solves the current loop and armature over `h` with the inputs held, exactly, piece by
/// piece. At most three pieces: a saturated piece can only be followed by tracking, tracking
/// only by saturation at the bound `U_ss` lies beyond, and that saturation never ends.
fn integrate_armature(p: &MotorParams, op: &OperatingPoint, i0: f64, h: f64) -> ArmatureSolution {
    const MAX_PIECES: usize = 3;
    let mut i = i0;
    let mut energy = 0.0;
    let mut time_left = h;
    let mut mode = op.mode_at(p, i);
    for _ in 0..MAX_PIECES {
        if time_left <= 0.0 {
            break;
        }
        let piece = match mode {
            ChopperMode::Tracking => op.tracking_piece(p, i, time_left),
            ChopperMode::Saturated(u_sat) => op.saturated_piece(p, u_sat, i, time_left),
        };
        i = piece.i_end;
        energy += piece.energy;
        time_left -= piece.duration;
        match piece.next {
            Some(next) => mode = next,
            None => break,
        }
    }
    ArmatureSolution { i_end: i, energy }
}

#[cfg(test)]
mod tests;
