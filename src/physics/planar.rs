//! Planar rigid-body vehicle pieces shared by the car (spec §1) and the trailer (§2).
//!
//! Both are 3-DOF bodies (u, v, r in body axes) plus a ground pose (X, Y, ψ), on two linear
//! axles with the slip-angle regularisation and low-speed fade of §1, pulled by the hitch force
//! given in the ground frame, against the same road load. What lives here is what the two
//! models share to the letter (the state's pose and velocity fields, the sub-step loop of a
//! step, the pose outputs, the axle and road forces); each model's own u̇, v̇, ṙ sums stay in its
//! own file.
//!
//! Every floating-point expression keeps the operation order the models had when they were
//! written out separately, so that their trajectories are bit-for-bit the same.

use nalgebra::SVector;

use super::solver::{all_finite, fmax, fmin, sin_cos, substeps, tanh_fast, SinCosNear};
use super::{finite, NonFinite, G};

/// The state of a planar body as the RK4 integration sees it: the ground pose (X, Y, ψ) and
/// the body-frame velocities (u, v, r) of spec §1 and §2, then the model's own states, in
/// that order. `planar_state!` defines such a state; [`advance`] integrates it.
pub trait PlanarState<const N: usize>: Copy {
    /// The name of each entry in a step's error (`NonFinite`): the pose and the velocities by
    /// their FMI output names (`vx`, `vy` for u, v), the model's own states by their fields.
    const NAMES: [&'static str; N];
    /// The state as the RK4 vector.
    fn to_vector(self) -> SVector<f64, N>;
    /// The state from the RK4 vector.
    fn from_vector(s: &SVector<f64, N>) -> Self;
}

/// Defines a planar body's state struct: the pose and velocity fields x, y, psi, u, v, r
/// (the same for the car and the trailer) followed by the model's own `f64` states, with
/// `initial`, `at_pose` and [`PlanarState`]. The fields stay flat, so the serialised FMU
/// state and the names a restored state's error gives are those of a hand-written struct.
///
/// `planar_state! { /// doc
///     CarState[7] for CarParams { /// doc
///         int_err } }`: the name, the vector length (6 + own states), the parameters whose
/// `x0`, `y0`, `psi0`, `v0` give the initial state, and the own states.
macro_rules! planar_state {
    ($(#[$attr:meta])* $name:ident[$n:literal] for $params:ty {
        $($(#[$own_attr:meta])* $own:ident),* $(,)?
    }) => {
        $(#[$attr])*
        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name {
            /// ground X of the CG, m
            pub x: f64,
            /// ground Y of the CG, m
            pub y: f64,
            /// yaw ψ, rad (continuous, not wrapped)
            pub psi: f64,
            /// body-frame forward velocity, m/s
            pub u: f64,
            /// body-frame lateral velocity, m/s
            pub v: f64,
            /// yaw rate, rad/s
            pub r: f64,
            $($(#[$own_attr])* pub $own: f64,)*
        }

        impl $name {
            /// The initial state of spec §1/§2: the pose (x0, y0, psi0) moving straight
            /// ahead at u = v0 ([`Self::at_pose`]).
            pub fn initial(p: &$params) -> Self {
                Self::at_pose(p.x0, p.y0, p.psi0, p.v0)
            }

            /// At the pose (x, y, ψ) moving straight ahead at u: v = r = 0 and every own
            /// state 0.
            pub fn at_pose(x: f64, y: f64, psi: f64, u: f64) -> Self {
                $name { x, y, psi, u, v: 0.0, r: 0.0, $($own: 0.0,)* }
            }
        }

        impl $crate::physics::planar::PlanarState<$n> for $name {
            const NAMES: [&'static str; $n] =
                ["x", "y", "psi", "vx", "vy", "r", $(stringify!($own)),*];

            #[inline]
            fn to_vector(self) -> nalgebra::SVector<f64, $n> {
                nalgebra::SVector::<f64, $n>::from([
                    self.x, self.y, self.psi, self.u, self.v, self.r, $(self.$own),*
                ])
            }

            #[inline]
            fn from_vector(s: &nalgebra::SVector<f64, $n>) -> Self {
                let [x, y, psi, u, v, r, $($own),*]: [f64; $n] = (*s).into();
                $name { x, y, psi, u, v, r, $($own),* }
            }
        }
    };
}
pub(super) use planar_state;

/// A model's outputs struct whose pose and velocity outputs are those of state `s` (spec §5:
/// `x`, `y`, `psi`, and `vx`, `vy`, `r` the body-frame u, v, r), the rest as given:
/// `planar_outputs!(CarOutputs from s { hitch_x: …, … })`.
macro_rules! planar_outputs {
    ($outputs:ident from $s:ident { $($rest:tt)* }) => {
        $outputs {
            x: $s.x,
            y: $s.y,
            psi: $s.psi,
            vx: $s.u,
            vy: $s.v,
            r: $s.r,
            $($rest)*
        }
    };
}
pub(super) use planar_outputs;

/// Advances a planar body by `h` with its inputs held (spec §1, §2): `ceil(h/h_int)` equal
/// sub-steps landing exactly on t + h ([`substeps`]), each `substep(s, carry, hs)` from `s`
/// with what the model carries from one sub-step to the next (the car: its driver branch,
/// `start` gives the first; the trailer: nothing), then the finiteness check of the result,
/// naming the first offending state ([`PlanarState::NAMES`]). Never touches `x`.
#[inline(always)]
pub(super) fn advance<S: PlanarState<N>, const N: usize, C>(
    x: &S,
    h: f64,
    h_int: f64,
    start: impl FnOnce(&SVector<f64, N>) -> C,
    mut substep: impl FnMut(&SVector<f64, N>, C, f64) -> (SVector<f64, N>, C),
) -> Result<S, NonFinite> {
    let n = substeps(h, h_int);
    let mut s = x.to_vector();
    if n > 0 {
        let hs = h / n as f64;
        let mut c = start(&s);
        for _ in 0..n {
            (s, c) = substep(&s, c, hs);
        }
    }
    check_finite(&S::NAMES, &s.data.0[0])?;
    Ok(S::from_vector(&s))
}

/// Speed scale of the rolling-resistance sign smoothing `tanh(u / 0.1)`, m/s (§1, §2).
pub const U_RR: f64 = 0.1;

/// (sin θ, cos θ) of the road grade, with the flat road (the default) exactly (0, 1) without
/// evaluating the polynomial.
#[inline]
pub(super) fn grade_sin_cos(grade: f64) -> (f64, f64) {
    if grade == 0.0 {
        (0.0, 1.0)
    } else {
        sin_cos(grade)
    }
}

/// The road load of spec §1 (the trailer's, §2, is the same) with what is constant over a
/// step computed once, outside the RK4 stages.
#[derive(Clone, Copy, Debug)]
pub(super) struct RoadLoad {
    /// Crr·m·g·cos θ
    pub f_rr0: f64,
    /// m·g·sin θ
    pub f_grade: f64,
    /// ½ρ·CdA
    pub k_aero: f64,
}

impl RoadLoad {
    /// From mass `m`, rolling-resistance coefficient `crr`, `k_aero` = ½ρ·CdA and the grade's
    /// (sin θ, cos θ).
    #[inline]
    pub fn new(m: f64, crr: f64, k_aero: f64, (s, c): (f64, f64)) -> Self {
        RoadLoad {
            f_rr0: crr * m * G * c,
            f_grade: m * G * s,
            k_aero,
        }
    }

    /// Rolling resistance F_rr at forward speed u, N.
    #[inline(always)]
    pub fn rolling(&self, u: f64) -> f64 {
        self.f_rr0 * tanh_fast(u * (1.0 / U_RR))
    }

    /// Aerodynamic drag F_aero at forward speed u, N.
    #[inline(always)]
    pub fn aero(&self, u: f64) -> f64 {
        self.k_aero * u * u.abs()
    }

    /// F_rr + F_aero + F_grade at forward speed u, N.
    #[inline]
    pub fn total(&self, u: f64) -> f64 {
        self.rolling(u) + self.aero(u) + self.f_grade
    }
}

/// sign(u) as ±1 by the sign bit (branch-free). At u = ±0 the lateral fade is exactly 0, so
/// the steering term vanishes there as with sign(0) = 0 (a parked vehicle's wheels push nothing).
#[inline(always)]
pub(super) fn sign(u: f64) -> f64 {
    1f64.copysign(u)
}

/// (F_yf, F_yr) of the two linear axles of spec §1 (the trailer's of §2 are the same with its
/// geometry), the steered front `a_f` ahead of the CG and the rear `a_r` behind it, at body
/// velocities u, v, yaw rate r and front-wheel angle δ, regularised and faded at low speed as
/// §1 says.
///
/// `front` and `rear` are (distance from the CG, cornering stiffness); `u_min` is
/// (u_min, 1/u_min).
/// (A function since issue 14: as a macro it saved 2.5–3.5 % of a car or trailer step,
/// ≈ 3 ns of a 22.6 µs system step with the fmpy master; the results are the same bits.)
#[inline(always)]
pub(super) fn axle_lateral_forces(
    (u, v, r): (f64, f64, f64),
    delta: f64,
    (a_f, c_f): (f64, f64),
    (a_r, c_r): (f64, f64),
    (u_min, inv_u_min): (f64, f64),
) -> (f64, f64) {
    let ua = u.abs();
    let inv_ur = 1.0 / fmax(ua, u_min);
    let fade = fmin(ua * inv_u_min, 1.0);
    let alpha_f = (v + a_f * r) * inv_ur - delta * sign(u);
    let alpha_r = (v - a_r * r) * inv_ur;
    (-c_f * alpha_f * fade, -c_r * alpha_r * fade)
}

/// The heading frame of one sub-step: sin/cos near its initial heading ψ0 and the hitch
/// force rotated into the body frame at ψ0, [F0x, F0y] = R(ψ0)ᵀ[F_hitch_x, F_hitch_y].
pub(super) struct Frame {
    trig: SinCosNear,
    f0x: f64,
    f0y: f64,
}

/// The heading at one stage: sin ψ, cos ψ and the offset rotation (sin d, cos d),
/// d = ψ − ψ0, from the sub-step's frame.
pub(super) struct Heading {
    pub sin: f64,
    pub cos: f64,
    sd: f64,
    cd: f64,
}

impl Frame {
    /// The frame at ψ0 for the ground-frame hitch force (fx, fy).
    #[inline(always)]
    pub fn new(psi0: f64, fx: f64, fy: f64) -> Self {
        let trig = SinCosNear::new(psi0);
        let (s0, c0) = trig.base();
        Frame {
            trig,
            f0x: c0 * fx + s0 * fy,
            f0y: c0 * fy - s0 * fx,
        }
    }

    /// The heading at ψ (near ψ0): one short rotation by d = ψ − ψ0 of (sin ψ0, cos ψ0).
    #[inline(always)]
    pub fn at(&self, psi: f64) -> Heading {
        let (sd, cd) = self.trig.offset(psi);
        let (s0, c0) = self.trig.base();
        Heading {
            sin: s0 * cd + c0 * sd,
            cos: c0 * cd - s0 * sd,
            sd,
            cd,
        }
    }

    /// The hitch force in body axes at heading `hd`, [Fhx, Fhy] = R(ψ)ᵀF = R(d)ᵀ·(R(ψ0)ᵀF):
    /// one short rotation of what the frame holds. Apart from [`Frame::at`] so that each model
    /// computes it where it did, after its own branches (computed with the heading, the
    /// trailer's stage spilled it across its drive-force branches: +1 % instructions).
    #[inline(always)]
    pub fn hitch_force(&self, hd: &Heading) -> (f64, f64) {
        (
            self.f0x * hd.cd + self.f0y * hd.sd,
            self.f0y * hd.cd - self.f0x * hd.sd,
        )
    }
}

impl Heading {
    /// The pose kinematics (Ẋ, Ẏ) of spec §1 at this heading.
    #[inline(always)]
    pub fn ground_velocity(&self, u: f64, v: f64) -> (f64, f64) {
        (u * self.cos - v * self.sin, u * self.sin + v * self.cos)
    }
}

/// A point on the body's x axis, `l` ahead of the CG (negative: behind), in the ground frame.
pub(super) struct AxisPoint {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// The point `l` ahead of the CG at ground position `xy`, ground velocity `xy_dot`, heading
/// `psi` and yaw rate `r`: the car's hitch ball (l = −c_h, spec §1) and the trailer's tongue
/// (l = a + f, §2), computed one way so that the hitch sees both ends alike.
#[inline]
pub(super) fn axis_point(
    xy: (f64, f64),
    xy_dot: (f64, f64),
    psi: f64,
    r: f64,
    l: f64,
) -> AxisPoint {
    let (sn, cs) = sin_cos(psi);
    AxisPoint {
        x: xy.0 + l * cs,
        y: xy.1 + l * sn,
        vx: xy_dot.0 - l * r * sn,
        vy: xy_dot.1 + l * r * cs,
    }
}

/// A step length must be finite and ≥ 0 (`h` is named otherwise).
#[inline(always)]
pub(super) fn check_step(h: f64) -> Result<(), NonFinite> {
    if h.is_finite() && h >= 0.0 {
        Ok(())
    } else {
        Err(NonFinite { what: "h" })
    }
}

/// Every value finite, tested branch-free ([`all_finite`]); otherwise the error names the
/// first offending one.
#[inline(always)]
pub(super) fn check_finite<const N: usize>(
    names: &[&'static str; N],
    values: &[f64; N],
) -> Result<(), NonFinite> {
    if all_finite(values) {
        Ok(())
    } else {
        finite(&std::array::from_fn::<_, N, _>(|i| (names[i], values[i])))
    }
}

/// Time constant with which the brake stops the last creep at standstill, s (spec §8.2): why
/// 10 ms: the full demand acts down to ≈ 0.1 m/s, and λ·h_int = 0.1 at the default 1 ms
/// keeps RK4 accurate on the stiff hold.
pub const T_HOLD: f64 = 0.01;

/// The brake force of spec §8.2 for demand `b` ≥ 0 on a body of mass `m` at speed `u` with
/// every other longitudinal force `f_ext`: one function for the car's brake and the
/// trailer's service brake (§8.3), so both hold at rest the same way.
#[inline]
pub fn brake_force(b: f64, m: f64, u: f64, f_ext: f64) -> f64 {
    // a held branch is evaluated a little past its boundary inside an RK4 step: b < 0 there
    // means no brake, not a negative one
    let b = fmax(b, 0.0);
    -fmin(fmax(f_ext + m * u * (1.0 / T_HOLD), -b), b)
}

/// Helpers of the car's and the trailer's tests.
#[cfg(test)]
pub(super) mod testing {
    use super::PlanarState;
    use crate::physics::NonFinite;

    /// `s0` advanced by `round(t_end / h)` calls of `step(s, h)`.
    pub fn run<S>(s0: S, h: f64, t_end: f64, mut step: impl FnMut(&S, f64) -> S) -> S {
        let n = (t_end / h).round() as usize;
        let mut s = s0;
        for _ in 0..n {
            s = step(&s, h);
        }
        s
    }

    /// Distance between two ground positions (x, y).
    pub fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
        (a.0 - b.0).hypot(a.1 - b.1)
    }

    /// Worst distance between the positions of two runs advanced side by side over `n`
    /// communication steps of 1 ms: `step_both(t)` advances both over the step from time t and
    /// returns their positions.
    pub fn worst_gap(n: usize, mut step_both: impl FnMut(f64) -> [(f64, f64); 2]) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let [a, b] = step_both(k as f64 * 1e-3);
            worst = worst.max(distance(a, b));
        }
        worst
    }

    /// A model's `step_outputs`.
    pub type Fused<P, I, S, Y> = fn(&P, &S, &I, f64) -> Result<(S, Y), NonFinite>;

    /// A model's fused `step_outputs` along `n` steps of `h` with the inputs `inputs(k)` is
    /// its `step` then `outputs` to the bit (the Debug forms of f64 differ for different
    /// bits, -0.0 included).
    pub fn assert_fused_step_is_step_then_outputs<P, I, S: std::fmt::Debug, Y: std::fmt::Debug>(
        p: &P,
        mut x: S,
        (n, h): (usize, f64),
        inputs: impl Fn(usize) -> I,
        step: fn(&P, &S, &I, f64) -> Result<S, NonFinite>,
        outputs: fn(&P, &S, &I) -> Y,
        fused: Fused<P, I, S, Y>,
    ) {
        for k in 0..n {
            let u = inputs(k);
            let (a, ya) = fused(p, &x, &u, h).unwrap();
            let b = step(p, &x, &u, h).unwrap();
            let yb = outputs(p, &b, &u);
            assert_eq!(format!("{a:?} {ya:?}"), format!("{b:?} {yb:?}"), "step {k}");
            x = a;
        }
    }

    /// The ground position (X, Y) of a planar state.
    pub fn position<S: PlanarState<N>, const N: usize>(s: S) -> (f64, f64) {
        let v = s.to_vector();
        (v[0], v[1])
    }

    /// A planar model as its tests drive it: the car's or the trailer's `initial` and `step`,
    /// and its default internal step.
    pub struct Model<P, I, S> {
        name: &'static str,
        initial: fn(&P) -> S,
        step: fn(&P, &S, &I, f64) -> Result<S, NonFinite>,
        h_int_default: f64,
    }

    impl<P, I, S> Model<P, I, S> {
        /// The model `name` with its `initial`, `step` and default h_int.
        pub const fn new(
            name: &'static str,
            initial: fn(&P) -> S,
            step: fn(&P, &S, &I, f64) -> Result<S, NonFinite>,
            h_int_default: f64,
        ) -> Self {
            Model {
                name,
                initial,
                step,
                h_int_default,
            }
        }
    }

    impl<P, I, S: Copy + PartialEq + std::fmt::Debug> Model<P, I, S> {
        /// `s0` advanced over `t_end` in steps of `h` with the inputs `i` held.
        pub fn run(&self, p: &P, s0: S, i: &I, h: f64, t_end: f64) -> S {
            run(s0, h, t_end, |s, h| (self.step)(p, s, i, h).unwrap())
        }

        /// Two runs advanced side by side over one communication step of 1 ms with the
        /// inputs `i`, `s[k]` with the parameters `ps[k]`; their positions.
        pub fn step_pair<const N: usize>(
            &self,
            ps: &[P; 2],
            s: &mut [S; 2],
            i: &I,
        ) -> [(f64, f64); 2]
        where
            S: PlanarState<N>,
        {
            for (s, p) in s.iter_mut().zip(ps) {
                *s = (self.step)(p, s, i, 1e-3).unwrap();
            }
            s.map(position)
        }

        /// A 5 s run from the initial state with the inputs `i` held, at communication steps
        /// 0.1 ms, 1 ms and 10 ms (h_int = 1 ms): the final [X, Y, ψ, u, r] must agree; 1 ms
        /// and 10 ms both use 1 ms sub-steps, so they are identical up to rounding.
        pub fn assert_converges_in_the_communication_step<const N: usize>(&self, p: &P, i: &I)
        where
            S: PlanarState<N>,
        {
            let run_at = |h| {
                let s = self.run(p, (self.initial)(p), i, h, 5.0).to_vector();
                [s[0], s[1], s[2], s[3], s[5]]
            };
            let (a, b, c) = (run_at(1e-4), run_at(1e-3), run_at(1e-2));
            let d_ab = distance((a[0], a[1]), (b[0], b[1]));
            let d_bc = distance((b[0], b[1]), (c[0], c[1]));
            eprintln!("{} h-convergence: |p(0.1 ms) − p(1 ms)| = {d_ab:.3e} m, |p(1 ms) − p(10 ms)| = {d_bc:.3e} m", self.name);
            assert!(d_ab < 1e-7, "{d_ab}");
            assert!(d_bc < 1e-9, "{d_bc}");
            assert!(
                (a[2] - b[2]).abs() < 1e-9
                    && (a[3] - b[3]).abs() < 1e-8
                    && (a[4] - b[4]).abs() < 1e-8
            );
        }

        /// The accuracy argument for the default h_int: at 3 and 25 m/s, with inputs
        /// `inputs(speed, t)` that change every 1 ms communication step, the positions at the
        /// default and at a 0.1 ms reference (`params(v0, h_int)`) agree to better than 1 µm
        /// after 10 s (1 µm ≈ 0.2 N in the hitch spring).
        pub fn assert_h_int_default_is_micrometre_accurate<const N: usize>(
            &self,
            params: impl Fn(f64, f64) -> P,
            inputs: impl Fn(f64, f64) -> I,
        ) where
            S: PlanarState<N>,
        {
            for speed in [3.0, 25.0] {
                let ps = [params(speed, 1e-4), params(speed, self.h_int_default)];
                let mut s = [(self.initial)(&ps[0]), (self.initial)(&ps[1])];
                let worst = worst_gap(10_000, |t| self.step_pair(&ps, &mut s, &inputs(speed, t)));
                eprintln!(
                    "{} h_int 1 ms vs 0.1 ms at {speed} m/s: worst position difference {worst:.3e} m",
                    self.name
                );
                assert!(worst < 1e-6, "{speed} m/s: {worst} m");
            }
        }

        /// Steps from the initial state of `p` fail naming what is not finite: the input
        /// `name` of the inputs `bad`; `h` for a NaN or negative step `bad_h`; one of the
        /// states `states` when the inputs `overflow` blow the state up within 1 s. A step of
        /// h = 0 is the identity (and no step touches the caller's state).
        pub fn assert_non_finite_is_named(
            &self,
            p: &P,
            (bad, name): (&I, &str),
            bad_h: f64,
            overflow: &I,
            states: &[&str],
        ) where
            I: Default,
        {
            let s = (self.initial)(p);
            let what = |i: &I, h: f64| (self.step)(p, &s, i, h).unwrap_err().what;
            assert_eq!(what(bad, 1e-3), name);
            assert_eq!(what(&I::default(), bad_h), "h");
            let e = what(overflow, 1.0);
            assert!(states.contains(&e), "{e}");
            assert_eq!((self.step)(p, &s, &I::default(), 0.0).unwrap(), s);
        }

        /// Prints the CPU time of one step at h = 1 ms from the initial state (`BENCH_N`
        /// steps, see [`bench_ns`]).
        pub fn bench_step<const N: usize>(&self, p: &P, i: &I)
        where
            S: PlanarState<N>,
        {
            let mut s = (self.initial)(p);
            let (ns, wall) = bench_ns(|| {
                s = (self.step)(p, std::hint::black_box(&s), std::hint::black_box(i), 1e-3)
                    .unwrap();
            });
            eprintln!(
                "{} step at h = 1 ms: {ns:.1} ns CPU ({wall:.1} ns wall; x = {})",
                self.name,
                position(s).0
            );
        }
    }

    /// `validate` rejects each case's parameters, naming the parameter given with it.
    pub fn assert_names_the_parameter<P>(
        cases: impl IntoIterator<Item = (P, &'static str)>,
        validate: impl Fn(&P) -> Result<(), crate::physics::ParamError>,
    ) {
        for (p, name) in cases {
            let e = validate(&p).unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(e.to_string().contains(name));
        }
    }

    /// Thread CPU time, s, so that a loaded machine (time slicing) does not inflate a figure.
    fn cpu() -> f64 {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: valid pointer to a timespec; CLOCK_THREAD_CPUTIME_ID is always available on Linux
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    }

    /// (CPU, wall) nanoseconds per call of `f`, over `BENCH_N` calls (default 2 000 000).
    pub fn bench_ns(mut f: impl FnMut()) -> (f64, f64) {
        let n: usize = std::env::var("BENCH_N")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(2_000_000);
        let t0 = cpu();
        let w0 = std::time::Instant::now();
        for _ in 0..n {
            f();
        }
        let ns = (cpu() - t0) * 1e9 / n as f64;
        let wall = w0.elapsed().as_secs_f64() * 1e9 / n as f64;
        (ns, wall)
    }
}
