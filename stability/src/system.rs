//! The coupled combination as the FMUs compute it (spec §9.1–§9.2): the four physics models of
//! `powered_trailer::physics`, wired as spec §5 wires them, in coordinates relative to the car.
//!
//! Nothing here restates an equation of the models: the continuous right-hand side is
//! `car::derivative` + `trailer::derivative` with the hitch forces of `hitch::outputs`, and the
//! sampled map is one communication step of `car::step`, `trailer::step`, `hitch::step` and
//! `motor::step` under a Jacobi master, the chain docs/model.md §7 calls "jacobi".
//!
//! Straight cruise is an equilibrium only up to the symmetries of the road: a common
//! translation and a common rotation of car and trailer change nothing. Those neutral modes
//! (eigenvalue 0, and a Jordan block coupling heading and lateral position) are removed exactly
//! by describing the trailer relative to the car: its heading Δψ = ψ_t − ψ_c and the position of
//! its CG in the car's body frame, ρ = R(ψ_c)ᵀ·(p_t − p_c).

use powered_trailer::physics::car::{self, CarInputs, CarState};
use powered_trailer::physics::hitch::{self, HitchInputs, HitchState};
use powered_trailer::physics::motor::{self, MotorInputs, MotorState};
use powered_trailer::physics::trailer::{self, TrailerInputs, TrailerState};

use crate::config::Config;

/// Reduced coordinates. Longitudinal (even under the mirror Y → −Y) first, lateral (odd) last.
pub const NAMES: [&str; N] = [
    "car u (m/s)",
    "car driver integral (m)",
    "trailer CG x rel. car (m)",
    "trailer u (m/s)",
    "load cell (N)",
    "tau_cmd (N·m)",
    "controller integral (N·s)",
    "derivative filter (N/s)",
    "previous error (N)",
    "motor current (A)",
    "car v (m/s)",
    "car r (rad/s)",
    "trailer v (m/s)",
    "trailer r (rad/s)",
    "articulation psi_t - psi_c (rad)",
    "trailer CG y rel. car (m)",
];
pub const N: usize = 16;
pub const U_C: usize = 0;
pub const INT_C: usize = 1;
pub const RHO_X: usize = 2;
pub const U_T: usize = 3;
pub const F_LC: usize = 4;
pub const TAU: usize = 5;
pub const INT_E: usize = 6;
pub const E_F: usize = 7;
pub const E_PREV: usize = 8;
pub const CUR: usize = 9;
pub const V_C: usize = 10;
pub const R_C: usize = 11;
pub const V_T: usize = 12;
pub const R_T: usize = 13;
pub const DPSI: usize = 14;
pub const RHO_Y: usize = 15;

/// The lateral (sway) coordinates.
pub const LATERAL: [usize; 6] = [V_C, R_C, V_T, R_T, DPSI, RHO_Y];
/// The mechanical longitudinal coordinates of the continuous model (the drive's current held).
pub const MECH_LON: [usize; 4] = [U_C, INT_C, RHO_X, U_T];

/// Typical magnitudes: the central-difference steps are 1e-6 of max(|z|, scale).
pub const SCALE: [f64; N] = [
    1.0, 1.0, 1.0, 1.0, 100.0, 10.0, 10.0, 100.0, 100.0, 10.0, 0.1, 0.1, 0.1, 0.1, 0.01, 0.01,
];

/// The longitudinal coordinates that are dynamic in controller mode `mode` of `cfg`: a
/// frozen state (the integral in P mode, the derivative filter outside PID) is left out,
/// since it is an eigenvalue 1 that no input reaches and no output sees.
pub fn longitudinal(cfg: &Config) -> Vec<usize> {
    let mode = cfg.hitch.mode;
    let mut v = vec![U_C, INT_C, RHO_X, U_T, F_LC, TAU, CUR];
    if mode >= 2 && cfg.hitch.ki > 0.0 {
        v.push(INT_E);
    }
    if mode == 3 {
        v.extend([E_F, E_PREV]);
    }
    v.sort();
    v
}

/// A communication point of the whole combination: every model's state and the time.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    pub car: CarState,
    pub trailer: TrailerState,
    pub hitch: HitchState,
    pub motor: MotorState,
    /// time of the point; the hitch's next sample is due now (`t_start + samples·T_s`)
    pub t: f64,
}

/// The inputs of every model at a point, wired as spec §5 wires them and resolved in the
/// order of their direct feed-through (positions → hitch → trailer ω_wheel → motor τ_wheel).
#[derive(Clone, Copy, Debug)]
pub struct Wired {
    pub car: CarInputs,
    pub trailer: TrailerInputs,
    pub hitch: HitchInputs,
    pub motor: MotorInputs,
}

/// The cruise being analysed: the combination and the car's speed demand.
#[derive(Clone, Copy, Debug)]
pub struct Cruise {
    pub cfg: Config,
    /// the driver's set speed v_ref = the trim speed, m/s
    pub u0: f64,
    /// how the master exchanges the values
    pub master: Master,
}

/// The co-simulation master whose communication step is linearised (spec §9.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Master {
    /// every model steps from the values of the step's start (libcosim, ecos, fmpy's Jacobi)
    Jacobi,
    /// car → trailer → hitch → motor, each from the latest values (trailersim's default)
    GaussSeidel,
    /// Jacobi for the signals (tau_cmd, tau_wheel), but positions and the hitch force
    /// exchanged n times per step: the idealised "jacobi" model of docs/model.md §7
    JacobiSubstepped(usize),
}

impl Cruise {
    /// Every model's inputs at `pt` (steering δ = 0, v_ref = u0, F_ref = 0).
    pub fn wire(&self, pt: &Point) -> Wired {
        let c = &self.cfg;
        let car_in = CarInputs {
            v_ref: self.u0,
            ..CarInputs::default()
        };
        // positions and velocities of ball and tongue are functions of state (spec §5)
        let co = car::outputs(&c.car, &pt.car, &car_in);
        let to0 = trailer::outputs(&c.trailer, &pt.trailer, &TrailerInputs::default());
        let mut hi = HitchInputs {
            car_hitch_x: co.hitch_x,
            car_hitch_y: co.hitch_y,
            car_hitch_vx: co.hitch_vx,
            car_hitch_vy: co.hitch_vy,
            tongue_x: to0.tongue_x,
            tongue_y: to0.tongue_y,
            tongue_vx: to0.tongue_vx,
            tongue_vy: to0.tongue_vy,
            psi_car: pt.car.psi,
            psi_trailer: pt.trailer.psi,
            f_drive_max: to0.f_drive_max,
            ..HitchInputs::default()
        };
        let ho = hitch::outputs(&c.hitch, &pt.hitch, &hi);
        let mut ti = TrailerInputs {
            tau_wheel: 0.0,
            f_hitch_x: ho.f_trailer_x,
            f_hitch_y: ho.f_trailer_y,
            delta_t: ho.delta_t,
            // spec §8.3 wiring (0 unless the hitch's `brake` is on)
            f_brake_cmd: ho.f_brake_cmd,
        };
        let omega = trailer::outputs(&c.trailer, &pt.trailer, &ti).omega_wheel;
        let mi = MotorInputs {
            tau_cmd: ho.tau_cmd,
            enable: ho.enable,
            omega_wheel: omega,
        };
        let mo = motor::outputs(&c.motor, &pt.motor, &mi);
        ti.tau_wheel = mo.tau_wheel;
        hi.omega_wheel = omega;
        hi.tau_available = mo.tau_available;
        hi.tau_regen_available = mo.tau_regen_available;
        Wired {
            car: CarInputs {
                f_hitch_x: ho.f_car_x,
                f_hitch_y: ho.f_car_y,
                ..car_in
            },
            trailer: ti,
            hitch: hi,
            motor: mi,
        }
    }

    /// One communication step of length `h` under a Jacobi master: every model steps from
    /// the inputs wired at `pt` (what fmpy or any Jacobi master does at h = T_s).
    pub fn step(&self, pt: &Point, h: f64) -> Result<Point, String> {
        let c = &self.cfg;
        let w = self.wire(pt);
        let e = |what: &str, err: powered_trailer::physics::NonFinite| format!("{what}: {err}");
        if self.master == Master::GaussSeidel {
            // car and trailer read only hitch and motor outputs, which have not moved yet
            let car = car::step(&c.car, &pt.car, &w.car, h).map_err(|x| e("car", x))?;
            let trailer = trailer::step(&c.trailer, &pt.trailer, &w.trailer, h)
                .map_err(|x| e("trailer", x))?;
            let co = car::outputs(&c.car, &car, &w.car);
            let to = trailer::outputs(&c.trailer, &trailer, &w.trailer);
            let hi = HitchInputs {
                car_hitch_x: co.hitch_x,
                car_hitch_y: co.hitch_y,
                car_hitch_vx: co.hitch_vx,
                car_hitch_vy: co.hitch_vy,
                tongue_x: to.tongue_x,
                tongue_y: to.tongue_y,
                tongue_vx: to.tongue_vx,
                tongue_vy: to.tongue_vy,
                psi_car: car.psi,
                psi_trailer: trailer.psi,
                omega_wheel: to.omega_wheel,
                f_drive_max: to.f_drive_max,
                ..w.hitch
            };
            let hitch =
                hitch::step(&c.hitch, &pt.hitch, &hi, pt.t, h).map_err(|x| e("hitch", x))?;
            let ho = hitch::outputs(&c.hitch, &hitch, &hi);
            let mi = MotorInputs {
                tau_cmd: ho.tau_cmd,
                enable: ho.enable,
                omega_wheel: to.omega_wheel,
            };
            let motor = motor::step(&c.motor, &pt.motor, &mi, h).map_err(|x| e("motor", x))?;
            return Ok(Point {
                car,
                trailer,
                hitch,
                motor,
                t: pt.t + h,
            });
        }
        let motor = motor::step(&c.motor, &pt.motor, &w.motor, h).map_err(|x| e("motor", x))?;
        let n = match self.master {
            Master::JacobiSubstepped(n) => n.max(1),
            _ => 1,
        };
        let hs = h / n as f64;
        let mut p = *pt;
        for j in 0..n {
            let wj = if j == 0 { w } else { self.wire(&p) };
            let ti = TrailerInputs {
                tau_wheel: w.trailer.tau_wheel,
                ..wj.trailer
            };
            p.car = car::step(&c.car, &p.car, &wj.car, hs).map_err(|x| e("car", x))?;
            p.trailer =
                trailer::step(&c.trailer, &p.trailer, &ti, hs).map_err(|x| e("trailer", x))?;
            p.hitch =
                hitch::step(&c.hitch, &p.hitch, &wj.hitch, p.t, hs).map_err(|x| e("hitch", x))?;
            p.t = pt.t + (j + 1) as f64 * hs;
        }
        p.motor = motor;
        p.t = pt.t + h;
        Ok(p)
    }

    /// The time derivative of the reduced mechanical coordinates (car, trailer, relative
    /// pose) at `pt`, the drive's current and the controller held: `car::derivative` and
    /// `trailer::derivative` with the wired inputs. Entries of other coordinates are 0.
    pub fn derivative(&self, pt: &Point) -> [f64; N] {
        let c = &self.cfg;
        let w = self.wire(pt);
        let dc = car::derivative(&c.car, &pt.car, &w.car);
        let dt = trailer::derivative(&c.trailer, &pt.trailer, &w.trailer);
        let z = reduce(pt);
        let mut d = [0.0; N];
        d[U_C] = dc.u;
        d[INT_C] = dc.int_err;
        d[U_T] = dt.u;
        d[V_C] = dc.v;
        d[R_C] = dc.r;
        d[V_T] = dt.v;
        d[R_T] = dt.r;
        d[DPSI] = dt.psi - dc.psi;
        // ρ = R(ψ_c)ᵀ(p_t − p_c): ρ̇ = R(ψ_c)ᵀ(ṗ_t − ṗ_c) − r_c × ρ (the car frame turns)
        let (s, co) = pt.car.psi.sin_cos();
        let (dx, dy) = (dt.x - dc.x, dt.y - dc.y);
        d[RHO_X] = co * dx + s * dy + dc.psi * z[RHO_Y];
        d[RHO_Y] = -s * dx + co * dy - dc.psi * z[RHO_X];
        d
    }
}

/// The reduced coordinates of a point.
pub fn reduce(pt: &Point) -> [f64; N] {
    let (s, c) = pt.car.psi.sin_cos();
    let (dx, dy) = (pt.trailer.x - pt.car.x, pt.trailer.y - pt.car.y);
    let mut z = [0.0; N];
    z[U_C] = pt.car.u;
    z[INT_C] = pt.car.int_err;
    z[RHO_X] = c * dx + s * dy;
    z[U_T] = pt.trailer.u;
    z[F_LC] = pt.hitch.f_lc;
    z[TAU] = pt.hitch.tau_cmd;
    z[INT_E] = pt.hitch.int_e;
    z[E_F] = pt.hitch.e_f;
    z[E_PREV] = pt.hitch.e_prev;
    z[CUR] = pt.motor.i;
    z[V_C] = pt.car.v;
    z[R_C] = pt.car.r;
    z[V_T] = pt.trailer.v;
    z[R_T] = pt.trailer.r;
    z[DPSI] = pt.trailer.psi - pt.car.psi;
    z[RHO_Y] = -s * dx + c * dy;
    z
}

/// The point with reduced coordinates `z`, the car at the origin heading along X, every
/// discrete state (samples, latches, caches) taken from `base`.
pub fn expand(base: &Point, z: &[f64; N]) -> Point {
    let mut p = *base;
    p.car = CarState {
        x: 0.0,
        y: 0.0,
        psi: 0.0,
        u: z[U_C],
        v: z[V_C],
        r: z[R_C],
        int_err: z[INT_C],
    };
    p.trailer = TrailerState {
        x: z[RHO_X],
        y: z[RHO_Y],
        psi: z[DPSI],
        u: z[U_T],
        v: z[V_T],
        r: z[R_T],
    };
    p.hitch.f_lc = z[F_LC];
    p.hitch.tau_cmd = z[TAU];
    p.hitch.int_e = z[INT_E];
    p.hitch.e_f = z[E_F];
    p.hitch.e_prev = z[E_PREV];
    p.motor.i = z[CUR];
    p
}
