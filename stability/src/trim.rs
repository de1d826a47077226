//! Steady straight cruise at speed u (spec §9.2): the fixed point of the co-simulation's own
//! communication step, found by Newton's method from the closed-form road-load trim.

use nalgebra::DVector;
use powered_trailer::physics::car::CarState;
use powered_trailer::physics::hitch::HitchState;
use powered_trailer::physics::motor::{self, MotorInputs, MotorState};
use powered_trailer::physics::trailer::{self, TrailerState};

use crate::config::Config;
use crate::linear::jacobian;
use crate::system::{expand, longitudinal, reduce, Cruise, Master, Point, N, SCALE};

/// Samples taken before the analysed point (any number > 0: the first sample is special).
const SAMPLES_BEFORE: u64 = 1000;

/// A trimmed cruise.
#[derive(Clone, Copy, Debug)]
pub struct Trim {
    /// the combination as analysed: the car's trim force set, load-cell noise off, and the
    /// car's traction/power limits lifted where it could not hold the speed
    pub cruise: Cruise,
    pub point: Point,
    /// the car's own F_trac_max / P_max could not hold this speed (the limits were lifted)
    pub car_limited: bool,
    /// the drive's clutch is closed (false: towed, by mode 0 or by the automatic declutch)
    pub drive_engaged: bool,
    /// axial hitch force, N (positive: the car pulls)
    pub f_axial: f64,
    /// drive torque at the wheel, N·m
    pub tau_wheel: f64,
    /// largest |Φ(z) − z| / scale at the fixed point
    pub residual: f64,
}

/// Trims the combination `cfg` for straight cruise at `u0` m/s (the co-simulation as run).
pub fn trim(cfg: &Config, u0: f64) -> Result<Trim, String> {
    trim_with(cfg, u0, Master::Jacobi)
}

/// [`trim`] as the fixed point of `master`'s communication step.
pub fn trim_with(cfg: &Config, u0: f64, master: Master) -> Result<Trim, String> {
    if !(u0.is_finite() && u0 > 0.0) {
        return Err(format!("speed {u0} m/s: expected a positive speed"));
    }
    let mut c = *cfg;
    c.hitch.sigma_lc = 0.0; // the linearisation is of the mean motion
    let rl_t = trailer::road_load(&c.trailer, u0);
    let f_ax = if c.hitch.mode == 0 { rl_t } else { 0.0 };
    // the car's driver: trim force = its road load + the hitch pull (the master's trim, §6);
    // lift the limits if the car alone could not hold u0 towing the plain trailer
    let need = c.car.road_load(u0) + rl_t;
    let hi = c.car.f_trac_max.min(c.car.p_max / u0.max(1.0));
    let car_limited = need > hi;
    if car_limited {
        c.car.f_trac_max = c.car.f_trac_max.max(2.0 * need);
        c.car.p_max = c.car.p_max.max(2.0 * need * u0);
    }
    c.car.f_trac0 = c.car.road_load(u0) + f_ax;
    let geom = c.car.c_h + f_ax / c.hitch.k + c.trailer.a + c.trailer.f;
    let tau = if c.hitch.mode == 0 {
        0.0
    } else {
        c.trailer.r_w * (rl_t - f_ax)
    };
    let omega = u0 / c.trailer.r_w;
    let relaxed = motor::step(
        &c.motor,
        &MotorState::initial(&c.motor),
        &MotorInputs {
            tau_cmd: tau,
            enable: c.hitch.mode != 0,
            omega_wheel: omega,
        },
        1.0,
    )
    .map_err(|e| format!("motor trim: {e}"))?;
    let mut hitch = HitchState::initial(&c.hitch);
    hitch.samples = SAMPLES_BEFORE;
    hitch.t_start = 0.0;
    hitch.f_lc = f_ax;
    hitch.tau_cmd = tau;
    hitch.e_prev = f_ax + c.hitch.bias;
    let mut base = Point {
        car: CarState::at_pose(0.0, 0.0, 0.0, u0),
        trailer: TrailerState::at_pose(-geom, 0.0, 0.0, u0),
        hitch,
        motor: relaxed,
        t: hitch.t_start + SAMPLES_BEFORE as f64 * c.hitch.t_s,
    };
    let cruise = Cruise { cfg: c, u0, master };
    let h = c.hitch.t_s;
    let idx = longitudinal(&c);
    let mut z = reduce(&base);
    let mut residual = f64::INFINITY;
    for _ in 0..40 {
        let next = cruise.step(&expand(&base, &z), h)?;
        // the discrete latches follow the iteration
        base.motor.engaged = next.motor.engaged;
        let zn = reduce(&next);
        residual = idx
            .iter()
            .map(|&k| ((zn[k] - z[k]) / SCALE[k]).abs())
            .fold(0.0, f64::max);
        if residual < 1e-11 {
            break;
        }
        let map = |y: &[f64; N]| Ok::<_, String>(reduce(&cruise.step(&expand(&base, y), h)?));
        let mut j = jacobian(map, &z, &idx, &SCALE)?;
        for d in 0..idx.len() {
            j[(d, d)] -= 1.0;
        }
        let rhs = DVector::from_iterator(idx.len(), idx.iter().map(|&k| z[k] - zn[k]));
        let dz = j
            .lu()
            .solve(&rhs)
            .ok_or_else(|| format!("trim at {u0} m/s: singular Jacobian"))?;
        for (d, &k) in idx.iter().enumerate() {
            z[k] += dz[d];
        }
    }
    if residual > 1e-7 {
        return Err(format!(
            "trim at {u0} m/s did not converge (residual {residual:.2e})"
        ));
    }
    let point = expand(&base, &z);
    let w = cruise.wire(&point);
    let ho = powered_trailer::physics::hitch::outputs(&c.hitch, &point.hitch, &w.hitch);
    let drive_engaged = point.motor.engaged && w.motor.enable;
    let car_limited = car_limited || {
        let f = c.car.road_load(u0) + ho.f_axial;
        f > cfg.car.f_trac_max.min(cfg.car.p_max / u0.max(1.0))
    };
    Ok(Trim {
        cruise,
        point,
        car_limited,
        drive_engaged,
        f_axial: ho.f_axial,
        tau_wheel: w.trailer.tau_wheel,
        residual,
    })
}
