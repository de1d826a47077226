//! Lateral/yaw (sway) modes of the combination in straight cruise (spec §9.3): the Jacobian of
//! the continuous right-hand side in relative coordinates, its eigenvalues against speed, and
//! the critical speed where the least-damped mode crosses into the right half-plane.

use nalgebra::{Complex, DMatrix};
use powered_trailer::physics::car::{self, CarInputs, CarParams, CarState};

use crate::config::Config;
use crate::linear::{damping, eigen, jacobian, Eigen};
use crate::system::{expand, reduce, LATERAL, MECH_LON, N, NAMES, SCALE};
use crate::trim::{trim, Trim};

/// The lateral modes at one speed.
#[derive(Clone, Debug)]
pub struct Lateral {
    /// speed, m/s
    pub u: f64,
    pub trim: Trim,
    /// the eigen-pairs of the 6×6 lateral block, by decreasing real part
    pub modes: Vec<Eigen>,
    /// largest |entry| of the lateral ↔ longitudinal cross-blocks relative to the largest
    /// entry of the Jacobian: 0 up to rounding, by the mirror symmetry of straight cruise
    pub coupling: f64,
}

impl Lateral {
    /// The least-damped mode (largest real part; of a conjugate pair the one with ω > 0).
    pub fn least_damped(&self) -> &Eigen {
        let re = self.modes[0].value.re;
        self.modes
            .iter()
            .filter(|m| (m.value.re - re).abs() <= 1e-9 * (1.0 + re.abs()))
            .max_by(|a, b| a.value.im.partial_cmp(&b.value.im).unwrap())
            .unwrap_or(&self.modes[0])
    }

    /// The largest real part of the lateral eigenvalues, 1/s.
    pub fn max_real(&self) -> f64 {
        self.modes[0].value.re
    }
}

/// The Jacobian of the continuous reduced right-hand side over `idx` at the trim.
pub fn continuous_jacobian(t: &Trim, idx: &[usize]) -> Result<DMatrix<f64>, String> {
    let base = t.point;
    let f = |z: &[f64; N]| Ok(t.cruise.derivative(&expand(&base, z)));
    jacobian(f, &reduce(&base), idx, &SCALE)
}

/// Lateral modes of `cfg` in straight cruise at `u` m/s.
pub fn lateral(cfg: &Config, u: f64) -> Result<Lateral, String> {
    let t = trim(cfg, u)?;
    let idx: Vec<usize> = MECH_LON.iter().chain(LATERAL.iter()).copied().collect();
    let j = continuous_jacobian(&t, &idx)?;
    let nl = MECH_LON.len();
    let big = j.amax().max(1e-300);
    let cross = j
        .view((0, nl), (nl, LATERAL.len()))
        .amax()
        .max(j.view((nl, 0), (LATERAL.len(), nl)).amax());
    let lat = j
        .view((nl, nl), (LATERAL.len(), LATERAL.len()))
        .into_owned();
    Ok(Lateral {
        u,
        trim: t,
        modes: eigen(&lat),
        coupling: cross / big,
    })
}

/// Names of the lateral coordinates, in the order of the eigenvectors' components.
pub fn lateral_names() -> Vec<&'static str> {
    LATERAL.iter().map(|&k| NAMES[k]).collect()
}

/// Where the least-damped lateral mode crosses into the right half-plane.
#[derive(Clone, Debug)]
pub struct Critical {
    /// critical speed, m/s
    pub speed: f64,
    /// the crossing eigenvalue (≈ ±jω for a flutter-type (sway) crossing, ≈ 0 for divergence)
    pub value: Complex<f64>,
    /// true when it crosses as a complex pair (oscillatory sway), false as a real root
    /// (divergence)
    pub oscillatory: bool,
}

/// Speeds of the coarse scan, m/s.
pub fn speed_grid(u_lo: f64, u_hi: f64, du: f64) -> Vec<f64> {
    let n = ((u_hi - u_lo) / du).round() as usize;
    (0..=n).map(|i| u_lo + i as f64 * du).collect()
}

/// The lowest speed in [u_lo, u_hi] at which the largest lateral real part becomes positive
/// (scan at `du`, then bisection to 1e-6 m/s), or `None` if it stays negative.
pub fn critical_speed(
    cfg: &Config,
    u_lo: f64,
    u_hi: f64,
    du: f64,
) -> Result<Option<Critical>, String> {
    let f = |u: f64| lateral(cfg, u).map(|l| l.max_real());
    let grid = speed_grid(u_lo, u_hi, du);
    let mut prev = (grid[0], f(grid[0])?);
    if prev.1 >= 0.0 {
        return Err(format!(
            "the combination is laterally unstable already at {u_lo} m/s (max Re λ = {:.4} 1/s)",
            prev.1
        ));
    }
    for &u in &grid[1..] {
        let g = f(u)?;
        if g >= 0.0 {
            let (mut a, mut b) = (prev.0, u);
            while b - a > 1e-6 {
                let m = 0.5 * (a + b);
                if f(m)? < 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            let l = lateral(cfg, b)?;
            let m = l.least_damped().value;
            return Ok(Some(Critical {
                speed: 0.5 * (a + b),
                value: m,
                oscillatory: m.im.abs() > 1e-6,
            }));
        }
        prev = (u, g);
    }
    Ok(None)
}

/// The car alone (no hitch force) at speed `u`: the lateral block A over (v, r), the steering
/// column B = ∂(v̇, ṙ)/∂δ, both by central differences of `car::derivative`, and the steady
/// yaw-rate gain r/δ = −(A⁻¹B)_r.
pub struct CarAlone {
    pub a: DMatrix<f64>,
    pub b: [f64; 2],
    pub yaw_gain: f64,
    pub poles: Vec<Complex<f64>>,
}

pub fn car_alone(p: &CarParams, u: f64) -> Result<CarAlone, String> {
    let mut p = *p;
    p.f_trac0 = p.road_load(u);
    let f = |z: &[f64; 3]| {
        let x = CarState {
            v: z[0],
            r: z[1],
            ..CarState::at_pose(0.0, 0.0, 0.0, u)
        };
        let i = CarInputs {
            delta: z[2],
            v_ref: u,
            ..CarInputs::default()
        };
        let d = car::derivative(&p, &x, &i);
        Ok([d.v, d.r, 0.0])
    };
    let scale = [0.1, 0.1, 0.01];
    let j = jacobian(f, &[0.0; 3], &[0, 1, 2], &scale)?;
    let a = j.view((0, 0), (2, 2)).into_owned();
    let b = [j[(0, 2)], j[(1, 2)]];
    let x = a
        .clone()
        .lu()
        .solve(&nalgebra::DVector::from_row_slice(&b))
        .ok_or("car alone: singular lateral matrix")?;
    let poles = eigen(&a).into_iter().map(|e| e.value).collect();
    Ok(CarAlone {
        yaw_gain: -x[1],
        a,
        b,
        poles,
    })
}

/// ζ of the least-damped lateral mode.
pub fn least_damping(l: &Lateral) -> f64 {
    damping(l.least_damped().value)
}
