//! Fixed-step classic Runge–Kutta 4 shared by the car and the trailer (spec §1, §2).
//!
//! In a co-simulation step every input is held constant over `[t, t + h]`, so the right-hand
//! side is autonomous (`f(x)`, no `t`). The step is cut into `n` equal sub-steps no longer than
//! `h_max` so that the integration lands exactly on `t + h` (no partial last step, no drift of
//! the communication grid). Fixed-size nalgebra vectors: no allocation.

use nalgebra::SVector;

/// Relative slack when dividing `h` by `h_max`: `0.003 / 0.001` is `2.9999999999999996` in
/// floating point and `0.3 / 0.1` is `2.9999999999999996` too, while `0.7 / 0.1` is
/// `6.999999999999999`; without the slack a ratio of `3.0000000000000004` would give 4 sub-steps.
const SLACK: f64 = 1e-9;

/// Number of equal sub-steps for a step `h` with sub-steps of at most `h_max`:
/// `n = ceil(h / h_max − 1e-9)`, at least 1 for `h > 0`, 0 for `h ≤ 0` or a NaN `h`.
/// A non-positive or non-finite `h_max` (rejected by the models' `validate`) gives one step
/// rather than an endless loop.
pub fn substeps(h: f64, h_max: f64) -> usize {
    if !(h.is_finite() && h > 0.0) {
        return 0;
    }
    if !(h_max.is_finite() && h_max > 0.0) {
        return 1;
    }
    let ratio = h / h_max;
    if ratio <= 1.0 + SLACK {
        return 1; // the common case h ≤ h_int: no ceil, no conversion
    }
    (ratio - SLACK).ceil() as usize
}

/// True when every value is finite, branch-free (`v·0` is NaN exactly for ±∞ and NaN, so the
/// sum of the products is ±0 exactly when all are finite).
#[inline(always)]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(0.0, |acc, v| acc + v * 0.0) == 0.0
}

/// The right-hand side `f(x)` of an autonomous system `ẋ = f(x)`.
///
/// The models implement it on a small struct of what a sub-step holds (parameters, held
/// inputs, heading frame) and mark `eval` `#[inline(always)]`, so that the four stage
/// evaluations of [`rk4_step`] compile into one function. A closure works too (the blanket
/// implementation, used by the tests), but LLVM may keep its body a separate function, called
/// four times per step with the stage state and its derivative passed through memory: the
/// car's and the trailer's steps took 1.20× and 1.26× as long that way
/// (`docs/performance.md`), for the same result bit for bit.
pub trait Rhs<const N: usize> {
    /// ẋ at `x`.
    fn eval(&self, x: &SVector<f64, N>) -> SVector<f64, N>;
}

impl<const N: usize, F: Fn(&SVector<f64, N>) -> SVector<f64, N>> Rhs<N> for F {
    #[inline(always)]
    fn eval(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        self(x)
    }
}

/// One classic RK4 step of length `h` for the autonomous system `ẋ = f(x)`.
#[inline(always)]
pub fn rk4_step<const N: usize, F: Rhs<N>>(x: &SVector<f64, N>, h: f64, f: &F) -> SVector<f64, N> {
    let half = 0.5 * h;
    let k1 = f.eval(x);
    let k2 = f.eval(&(x + k1 * half));
    let k3 = f.eval(&(x + k2 * half));
    let k4 = f.eval(&(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// fdlibm's constants exactly as published (the decimal literals carry more digits than an
/// f64 holds; `fdlibm_constants_have_their_published_bits` checks the bits).
#[allow(clippy::excessive_precision)]
mod fdlibm {
    pub const K_S1: f64 = -1.666_666_666_666_663_243_48e-1; // 0xBFC55555_55555549
    pub const K_S2: f64 = 8.333_333_333_322_489_461_24e-3; // 0x3F811111_1110F8A6
    pub const K_S3: f64 = -1.984_126_982_985_794_931_34e-4; // 0xBF2A01A0_19C161D5
    pub const K_S4: f64 = 2.755_731_370_707_006_767_89e-6; // 0x3EC71DE3_57B1FE7D
    pub const K_S5: f64 = -2.505_076_025_340_686_341_95e-8; // 0xBE5AE5E6_8A2B9CEB
    pub const K_S6: f64 = 1.589_690_995_211_550_102_21e-10; // 0x3DE5D93A_5ACFD57C
    pub const K_C1: f64 = 4.166_666_666_666_660_190_37e-2; // 0x3FA55555_5555554C
    pub const K_C2: f64 = -1.388_888_888_887_410_957_49e-3; // 0xBF56C16C_16C15177
    pub const K_C3: f64 = 2.480_158_728_947_672_941_78e-5; // 0x3EFA01A0_19CB1590
    pub const K_C4: f64 = -2.755_731_435_139_066_330_35e-7; // 0xBE927E4F_809C52AD
    pub const K_C5: f64 = 2.087_572_321_298_174_827_90e-9; // 0x3E21EE9E_BDB4B1C4
    pub const K_C6: f64 = -1.135_964_755_778_819_482_65e-11; // 0xBDA8FAE9_BE8838D4
    pub const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0; // 0x3FF921FB_54400000
    pub const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11; // 0x3DD0B461_1A600000
    pub const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21; // 0x3BA3198A_2E000000
}
use fdlibm::*;

/// `(sin x, cos x)` for |x| ≤ π/4 (+ rounding): the minimax polynomials of fdlibm's
/// `__kernel_sin` / `__kernel_cos` (degree 13 / 14, error < 2⁻⁵⁸ on the interval; cos with
/// fdlibm's compensated 1 − x²/2), evaluated Estrin-style: the heading's sin/cos sit on the
/// critical path of every step, and a Horner chain is latency-bound.
#[inline(always)]
fn sin_cos_kernel(x: f64) -> (f64, f64) {
    let z = x * x;
    let z2 = z * z;
    let z4 = z2 * z2;
    // sin x = x + x³·(S1 + z S2 + z² (S3 + z S4) + z⁴ (S5 + z S6)), z = x²
    let ps = (K_S1 + z * K_S2) + z2 * (K_S3 + z * K_S4) + z4 * (K_S5 + z * K_S6);
    let sin = x + (x * z) * ps;
    // cos x = 1 − z/2 + z²·(C1 + z C2 + z² (C3 + z C4) + z⁴ (C5 + z C6)), with w = 1 − z/2
    // rounded and its rounding error added back (fdlibm)
    let pc = (K_C1 + z * K_C2) + z2 * (K_C3 + z * K_C4) + z4 * (K_C5 + z * K_C6);
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z2 * pc);
    (sin, cos)
}

/// `(sin x, cos x)` within 2 ulp of libm (tests: ≤ 1 ulp on [−π/4, π/4], ≤ 1.2e-16 absolute
/// over ±1e4 rad), in plain IEEE multiply/add.
/// Why it stays: the car's and the trailer's results are the same bits with any libm and on
/// every platform (test `sin_cos_bits_do_not_depend_on_the_platform`), and replacing it by
/// `f64::sin_cos` would change them (glibc rounds ≈ 24 % of angles differently). Not for speed:
/// the car's and the trailer's whole doSteps are 118 + 111 ns of a 22.6 µs system step with
/// the fmpy master (docs/performance.md), so what the port saves is below 1 % of a run. (The hitch and the motor call libm — `exp`, `expm1`, `tanh`,
/// `sin_cos` — so their results may differ across libm versions; docs/performance.md.) |x| ≤ π/4 (every steering angle): the kernel directly; |x| < 1e5: reduced
/// by n·π/2 with the three-part Cody–Waite constants of fdlibm (each 33 bits, so n·part is
/// exact for |n| < 2²⁰) and the quadrant; larger |x|: libm.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²: x + ROUND − ROUND rounds x to an integer
    let a = x.abs();
    if a <= std::f64::consts::FRAC_PI_4 {
        sin_cos_kernel(x)
    } else if a < 1e5 {
        let n = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
        let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
        let (s, c) = sin_cos_kernel(r);
        match (n as i64) & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    } else {
        x.sin_cos()
    }
}

/// sin and cos of angles near a reference angle ψ0, from one `sin_cos(ψ0)` and the angle
/// addition theorem with a Taylor series of the small offset d = ψ − ψ0 (|d| < 0.005 rad;
/// truncation error below 2e-20; farther angles fall back to `sin_cos`). Within an RK4 step
/// the heading moves by r·h ≲ 1e-3 rad, so this replaces the three further stage evaluations
/// of sin_cos by a few multiplications.
/// Why it stays: removing it changes the car's and trailer's results in the last bits (its
/// rotation and a fresh `sin_cos` differ in ≈ 68 % of the headings); it saved a quarter of the
/// car's step when profiled, ≈ 30 ns of a 22.6 µs system step (≈ 0.13 %).
#[derive(Clone, Copy, Debug)]
pub struct SinCosNear {
    psi0: f64,
    s0: f64,
    c0: f64,
}

impl SinCosNear {
    /// Caches sin ψ0 and cos ψ0.
    #[inline]
    pub fn new(psi0: f64) -> Self {
        let (s0, c0) = sin_cos(psi0);
        SinCosNear { psi0, s0, c0 }
    }

    /// (sin ψ0, cos ψ0).
    #[inline(always)]
    pub fn base(&self) -> (f64, f64) {
        (self.s0, self.c0)
    }

    /// (sin d, cos d) of the offset d = ψ − ψ0: exactly (0, 1) at ψ = ψ0. Rotating by d
    /// quantities already rotated by ψ0 once per step (a body-frame force) keeps the stage
    /// evaluations to one short polynomial, off libm and off the long dependency chain.
    #[inline(always)]
    pub fn offset(&self, psi: f64) -> (f64, f64) {
        let d = psi - self.psi0;
        if d.abs() < 0.005 {
            // sin d = d − d³/3! + d⁵/5!, cos d = 1 − d²/2! + d⁴/4! − d⁶/6! (first omitted
            // terms below 2e-20 for |d| < 0.005); constant coefficients, Estrin-style grouping
            const S3: f64 = -1.0 / 6.0;
            const S5: f64 = 1.0 / 120.0;
            const C2: f64 = -0.5;
            const C4: f64 = 1.0 / 24.0;
            const C6: f64 = -1.0 / 720.0;
            let d2 = d * d;
            let d4 = d2 * d2;
            let sd = d + (d * d2) * (S3 + d2 * S5);
            let cd = (1.0 + d2 * C2) + d4 * (C4 + d2 * C6);
            (sd, cd)
        } else {
            sin_cos(d)
        }
    }

    /// (sin ψ, cos ψ) = rotation of (sin ψ0, cos ψ0) by the offset; exactly the cached values
    /// at ψ = ψ0.
    #[inline(always)]
    pub fn sin_cos(&self, psi: f64) -> (f64, f64) {
        let (sd, cd) = self.offset(psi);
        (self.s0 * cd + self.c0 * sd, self.c0 * cd - self.s0 * sd)
    }
}

/// max(a, b) as one compare-select (`maxsd`), without `f64::max`'s NaN fix-up; a NaN operand
/// yields `b`. Used only where a NaN state is caught by the step's finiteness check anyway.
#[inline(always)]
pub fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// min(a, b) as one compare-select (`minsd`); a NaN operand yields `b`. See [`fmax`].
#[inline(always)]
pub fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `tanh(x)`, returning ±1 without calling libm where tanh rounds to ±1 in f64 (|x| ≥ 20:
/// 1 − tanh x ≈ 2e^(−2x) < 1e-17, below half an ulp of 1), bit-identical to `f64::tanh`.
#[inline]
pub fn tanh_fast(x: f64) -> f64 {
    if x >= 20.0 {
        1.0
    } else if x <= -20.0 {
        -1.0
    } else {
        x.tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector1, Vector2};

    /// RK4 over `h` in `substeps(h, h_max)` equal sub-steps, the loop of `planar::advance`
    /// (test helper: the car and the trailer step through `advance`).
    #[inline]
    fn rk4_substeps<const N: usize, F: Rhs<N>>(
        x: SVector<f64, N>,
        h: f64,
        h_max: f64,
        f: F,
    ) -> SVector<f64, N> {
        let n = substeps(h, h_max);
        if n == 0 {
            return x;
        }
        let hs = h / n as f64;
        let mut x = x;
        for _ in 0..n {
            x = rk4_step(&x, hs, &f);
        }
        x
    }

    /// Harmonic oscillator `ẍ = −ω² x`, `x(0) = 1`, `ẋ(0) = 0`: exact `(cos ωt, −ω sin ωt)`.
    fn oscillator_error(h_max: f64) -> f64 {
        let w = 3.0;
        let t_end = 2.0;
        let f = |s: &Vector2<f64>| Vector2::new(s[1], -w * w * s[0]);
        let x = rk4_substeps(Vector2::new(1.0, 0.0), t_end, h_max, f);
        let exact = Vector2::new((w * t_end).cos(), -w * (w * t_end).sin());
        (x - exact).norm()
    }

    #[test]
    fn fourth_order_convergence_on_harmonic_oscillator() {
        let hs = [0.02, 0.01, 0.005, 0.0025];
        let errs: Vec<f64> = hs.iter().map(|&h| oscillator_error(h)).collect();
        for i in 1..errs.len() {
            let order = (errs[i - 1] / errs[i]).log2();
            assert!(
                (3.9..4.1).contains(&order),
                "observed order {order} between h={} and h={}",
                hs[i - 1],
                hs[i]
            );
        }
        // and it is accurate in absolute terms: error ≈ t·ω⁵h⁴/120·… well below 1e-7 at h = 2.5 ms
        assert!(errs[3] < 1e-7, "error {}", errs[3]);
    }

    #[test]
    fn sub_step_count_lands_exactly() {
        assert_eq!(substeps(0.003, 0.001), 3);
        assert_eq!(substeps(0.0035, 0.001), 4);
        assert_eq!(substeps(0.01, 0.001), 10);
        assert_eq!(substeps(0.3, 0.1), 3);
        assert_eq!(substeps(0.7, 0.1), 7);
        assert_eq!(substeps(1e-4, 1e-3), 1);
        assert_eq!(substeps(1e-3, 1e-3), 1);
        assert_eq!(substeps(1e-3 * (1.0 + 1e-6), 1e-3), 2);
        assert_eq!(substeps(0.0, 1e-3), 0);
        assert_eq!(substeps(-1.0, 1e-3), 0);
        assert_eq!(substeps(f64::NAN, 1e-3), 0);
        assert_eq!(substeps(1.0, 0.0), 1);
        assert_eq!(substeps(1.0, f64::NAN), 1);
    }

    #[test]
    fn integrates_time_exactly_to_t_plus_h() {
        // ẋ = 1: RK4 is exact, so x(h) − h is pure rounding of the n sub-step sum.
        for &(h, h_max) in &[
            (0.0035, 0.001),
            (0.01, 0.001),
            (0.001, 0.001),
            (1e-4, 1e-3),
            (1.234, 0.01),
        ] {
            let x = rk4_substeps(Vector1::new(0.0), h, h_max, |_: &Vector1<f64>| {
                Vector1::new(1.0)
            });
            assert!(
                (x[0] - h).abs() <= 4.0 * f64::EPSILON * h * substeps(h, h_max) as f64,
                "h={h}: {}",
                x[0]
            );
        }
        // ẋ = x over a step split into sub-steps reaches e^h (not e^(n·h_max)).
        let h = 0.0035;
        let x = rk4_substeps(Vector1::new(1.0), h, 0.001, |s: &Vector1<f64>| *s);
        assert!((x[0] - h.exp()).abs() < 1e-15, "{}", x[0] - h.exp());
        // h = 0 leaves the state alone
        let x = rk4_substeps(Vector2::new(1.0, 2.0), 0.0, 0.001, |_: &Vector2<f64>| {
            Vector2::new(f64::NAN, f64::NAN)
        });
        assert_eq!(x, Vector2::new(1.0, 2.0));
    }

    #[test]
    fn fdlibm_constants_have_their_published_bits() {
        let bits = [
            (K_S1, 0xBFC5_5555_5555_5549u64),
            (K_S2, 0x3F81_1111_1110_F8A6),
            (K_S3, 0xBF2A_01A0_19C1_61D5),
            (K_S4, 0x3EC7_1DE3_57B1_FE7D),
            (K_S5, 0xBE5A_E5E6_8A2B_9CEB),
            (K_S6, 0x3DE5_D93A_5ACF_D57C),
            (K_C1, 0x3FA5_5555_5555_554C),
            (K_C2, 0xBF56_C16C_16C1_5177),
            (K_C3, 0x3EFA_01A0_19CB_1590),
            (K_C4, 0xBE92_7E4F_809C_52AD),
            (K_C5, 0x3E21_EE9E_BDB4_B1C4),
            (K_C6, 0xBDA8_FAE9_BE88_38D4),
            (PIO2_1, 0x3FF9_21FB_5440_0000),
            (PIO2_2, 0x3DD0_B461_1A60_0000),
            (PIO2_3, 0x3BA3_198A_2E00_0000),
            (std::f64::consts::FRAC_2_PI, 0x3FE4_5F30_6DC9_C883),
        ];
        for (v, b) in bits {
            assert_eq!(v.to_bits(), b, "{v:e}");
        }
    }

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for k in -100_000..=100_000 {
            let x = k as f64 * (std::f64::consts::FRAC_PI_4 / 100_000.0);
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            // relative to the value's ulp (cos ≥ 0.7 here; sin relative)
            let es = (s - se).abs() / (se.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
            let ec = (c - ce).abs() / (ce * f64::EPSILON);
            worst = worst.max(es).max(ec);
        }
        eprintln!("sin_cos worst error vs libm on [-pi/4, pi/4]: {worst:.2} ulp");
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        // reduced range: absolute error within 2 ulp of 1 against libm, headings of ±10⁴ rad
        let mut worst: f64 = 0.0;
        for k in -1_000_000..=1_000_000 {
            let x = k as f64 * 0.010_000_037;
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            worst = worst.max((s - se).abs()).max((c - ce).abs());
        }
        eprintln!("sin_cos worst absolute error vs libm over ±1e4 rad: {worst:.2e}");
        assert!(worst <= 2.0 * f64::EPSILON, "worst absolute error {worst}");
        for k in -8..=8 {
            // near the quadrant boundaries
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            for x in [x, x + 1e-12, x - 1e-12, x + 0.3, x - 0.3] {
                let ((s, c), (se, ce)) = (sin_cos(x), x.sin_cos());
                assert!(
                    (s - se).abs() <= 2.0 * f64::EPSILON && (c - ce).abs() <= 2.0 * f64::EPSILON,
                    "{x}"
                );
            }
        }
        assert_eq!(sin_cos(2e5), 2e5f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    #[test]
    fn sin_cos_near_matches_libm() {
        for &psi0 in &[0.0, 0.7, -2.9, 3.1, 1e3, -57.3] {
            let t = SinCosNear::new(psi0);
            assert_eq!(t.sin_cos(psi0), sin_cos(psi0));
            assert_eq!(t.offset(psi0), (0.0, 1.0));
            assert_eq!(t.base(), sin_cos(psi0));
            for &d in &[
                1e-12, -3e-7, 1e-4, -1e-3, 4.9e-3, -4.99e-3, 0.0051, 0.03, -1.0,
            ] {
                let (s, c) = t.sin_cos(psi0 + d);
                let (se, ce) = (psi0 + d).sin_cos();
                let (sd, cd) = t.offset(psi0 + d);
                let (sde, cde) = ((psi0 + d) - psi0).sin_cos();
                assert!(
                    (sd - sde).abs() < 2e-16 && (cd - cde).abs() < 2e-16,
                    "offset {d}"
                );
                assert!(
                    (s - se).abs() < 4e-16 && (c - ce).abs() < 4e-16,
                    "psi0 {psi0} d {d}: {} {}",
                    s - se,
                    c - ce
                );
            }
        }
    }

    #[test]
    fn tanh_fast_is_bit_identical() {
        for k in -3000..=3000 {
            let x = k as f64 * 0.01;
            assert_eq!(tanh_fast(x).to_bits(), x.tanh().to_bits(), "x = {x}");
        }
        assert_eq!(tanh_fast(1e300), 1.0);
        assert!(tanh_fast(f64::NAN).is_nan());
    }

    #[test]
    fn all_finite_detects_nan_and_infinities() {
        assert!(all_finite(&[0.0, -0.0, 1e308, -1e308, 5e-324]));
        assert!(!all_finite(&[1.0, f64::NAN]));
        assert!(!all_finite(&[f64::INFINITY, 1.0]));
        assert!(!all_finite(&[f64::NEG_INFINITY]));
        assert!(all_finite(&[]));
    }

    #[test]
    fn polynomial_of_degree_four_is_exact() {
        // ẋ = 4t³ written autonomously with t as a state: RK4 integrates quartics exactly.
        let f = |s: &Vector2<f64>| Vector2::new(1.0, 4.0 * s[0].powi(3));
        let x = rk4_substeps(Vector2::new(0.0, 0.0), 1.5, 0.5, f);
        assert!((x[1] - 1.5f64.powi(4)).abs() < 1e-13, "{}", x[1]);
    }

    /// The port's reason is determinism (see [`sin_cos`]): pure IEEE-754 multiply/add, so the
    /// same bits with any libm on any platform. These bits were computed once and checked in:
    /// a toolchain or platform that changed them (fused multiply-add, another evaluation order)
    /// would change every car and trailer trajectory, and fails here first.
    #[test]
    // -3.14159 is a chosen input just short of -pi (reference bits), not an approximation of it.
    #[allow(clippy::approx_constant)]
    fn sin_cos_bits_do_not_depend_on_the_platform() {
        const GOLDEN: &[(f64, u64, u64)] = &[
            (0.0, 0x0000000000000000, 0x3ff0000000000000),
            (0.02, 0x3f947a87cda55867, 0x3feffe5c95658d96),
            (-0.1227, 0xbfbf551ae8d13ce9, 0x3fefc2692e2850ca),
            (0.7, 0x3fe49d6e694619b8, 0x3fe87996529f9d93),
            (0.785, 0x3fe69e4fd79ac743, 0x3fe6a2ecb934b59a),
            (1.0, 0x3feaed548f090cee, 0x3fe14a280fb5068c),
            (-1.5, 0xbfefeb7a9b2c6d8b, 0x3fb21bd54fc5f9a7),
            (2.5, 0x3fe326af0dcfcab0, 0xbfe9a2f7ef858b7d),
            (3.1, 0x3fa54a0f8298102e, 0xbfeff8ea4756a624),
            (-3.14159, 0xbec6428a6aa44cd1, 0xbfefffffffff8420),
            (10.0, 0xbfe1689ef5f34f53, 0xbfead9ac890c6b1f),
            (1234.5, 0x3fc29c531dfd031b, 0xbfefa8f2ceb78372),
        ];
        for &(x, s, c) in GOLDEN {
            let (ps, pc) = sin_cos(x);
            assert_eq!((ps.to_bits(), pc.to_bits()), (s, c), "sin_cos({x})");
        }
        // and the reason it is kept: libm (here glibc) rounds a quarter of the angles differently
        let n = 20_000;
        let differ = (0..n)
            .map(|k| -3.2 + 6.4 * f64::from(k) / f64::from(n))
            .filter(|&x| {
                let ((s, c), (ls, lc)) = (sin_cos(x), x.sin_cos());
                s.to_bits() != ls.to_bits() || c.to_bits() != lc.to_bits()
            })
            .count();
        println!("sin_cos vs this platform's libm: {differ} of {n} angles in [-3.2, 3.2] differ in a bit");
    }
}
