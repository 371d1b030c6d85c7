//! Deterministic fast approximations of the two transcendental functions the sensor
//! models evaluate at every particle or grid state: the Gaussian kernel `exp(−x/2)` and
//! `atan2`. Both are plain `f64` arithmetic (no FMA, no platform intrinsics), so they
//! give the same bits on every machine, like `libm`.
//!
//! * [`exp_neg_half`]: a table of `exp(−k/64)` (k = 0 … 2 560, built once with
//!   `libm::exp`) times a degree-5 Taylor polynomial of the remainder in `[0, 1/64)`;
//!   relative error below 5e-14 on `[0, 80)`, and 0 from 80 on (below 4.3e-18: the
//!   sensor models treat such matches as none).
//! * [`atan2`]: octant reduction, then `atan(t) = π/4 + atan((t − 1)/(t + 1))` for
//!   `t > tan(π/8)`, then the odd Taylor series to t²¹ on `|t| ≤ tan(π/8)`; absolute error
//!   below 1e-10 rad.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::sync::OnceLock;

/// Table steps per unit of `x/2`.
const STEPS: f64 = 64.0;
/// `x/2` covered by the table.
const TABLE_MAX: f64 = 40.0;
const TABLE_LEN: usize = (TABLE_MAX * STEPS) as usize + 2;

/// The table of `exp(−k/64)`, built on first use.
pub(crate) fn exp_table() -> &'static [f64] {
    static TABLE: OnceLock<Vec<f64>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..TABLE_LEN)
            .map(|k| libm::exp(-(k as f64) / STEPS))
            .collect()
    })
}

/// `exp(−x/2)` for `0 ≤ x < 80` (the Gaussian kernel of a squared normalised error), 0
/// for `x ≥ 80`, with the table from [`exp_table`] passed in so hot loops fetch it once.
/// NaN for NaN; negative `x` is not supported (callers pass squares).
#[inline(always)]
pub(crate) fn exp_neg_half(table: &[f64], x: f64) -> f64 {
    let y = 0.5 * x;
    if y < TABLE_MAX {
        // y ≥ 0, so the cast floors; NaN fails the comparison above
        let k = (y * STEPS) as usize;
        let f = y - k as f64 * (1.0 / STEPS);
        // exp(−f), f ∈ [0, 1/64): Horner form of 1 − f + f²/2 − f³/6 + f⁴/24 − f⁵/120
        let p =
            1.0 - f * (1.0 - f * (0.5 - f * (1.0 / 6.0 - f * (1.0 / 24.0 - f * (1.0 / 120.0)))));
        table[k] * p
    } else if y.is_nan() {
        y
    } else {
        0.0
    }
}

/// `exp(−x/2)` for `0 ≤ x < 80` without a table (so loops of it vectorise): `2^(−k)`
/// by exponent bits times the Taylor polynomial of `exp(−z)`, `z ∈ [0, ln 2)`, to z¹⁴
/// (relative error below 1e-14). Outside `[0, 80)` the value is meaningless: callers mask
/// it.
#[inline(always)]
pub(crate) fn exp_neg_half_bits(x: f64) -> f64 {
    let t = x * (0.5 * std::f64::consts::LOG2_E);
    let k = t as i32;
    let z = (t - k as f64) * std::f64::consts::LN_2;
    // Σ (−z)ⁿ/n!, n ≤ 14, in Estrin's scheme (short dependency chains)
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let b0 = 1.0 - z;
    let b1 = 0.5 - 0.16666666666666666 * z;
    let b2 = 0.041666666666666664 - 0.008333333333333333 * z;
    let b3 = 0.001388888888888889 - 0.0001984126984126984 * z;
    let b4 = 2.48015873015873e-05 - 2.7557319223985893e-06 * z;
    let b5 = 2.755731922398589e-07 - 2.505210838544172e-08 * z;
    let b6 = 2.08767569878681e-09 - 1.6059043836821613e-10 * z;
    let b7 = 1.1470745597729725e-11;
    let c0 = b0 + b1 * z2;
    let c1 = b2 + b3 * z2;
    let c2 = b4 + b5 * z2;
    let c3 = b6 + b7 * z2;
    let d0 = c0 + c1 * z4;
    let d1 = c2 + c3 * z4;
    let p = d0 + d1 * z8;
    let scale = f64::from_bits(((1023 - k as i64) as u64) << 52);
    p * scale
}

/// tan(π/8): the bound of [`atan_small`].
pub(crate) const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// `atan(t)` for `t ∈ [0, 1]`.
#[inline(always)]
fn atan_unit(t: f64) -> f64 {
    if t > TAN_PI_8 {
        FRAC_PI_4 + atan_small((t - 1.0) / (t + 1.0))
    } else {
        atan_small(t)
    }
}

/// `atan(u)` for `|u| ≤ tan(π/8)` (absolute error below 1e-10; branch-free, so loops of
/// it vectorise).
#[inline(always)]
pub(crate) fn atan_small(u: f64) -> f64 {
    let z = u * u;
    // u·Σ (−z)ⁿ/(2n + 1), n ≤ 10 (|u| ≤ tan(π/8): next term below 1e-10), Estrin
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let b0 = 1.0 - 0.3333333333333333 * z;
    let b1 = 0.2 - 0.14285714285714285 * z;
    let b2 = 0.1111111111111111 - 0.09090909090909091 * z;
    let b3 = 0.07692307692307693 - 0.06666666666666667 * z;
    let b4 = 0.058823529411764705 - 0.05263157894736842 * z;
    let b5 = 0.047619047619047616;
    let c0 = b0 + b1 * z2;
    let c1 = b2 + b3 * z2;
    let c2 = b4 + b5 * z2;
    let s = c0 + c1 * z4 + c2 * z8;
    u * s
}

/// `atan2(y, x)` in `[−π, π]`, absolute error below 1e-10 rad; 0 for (0, 0), NaN for NaN.
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let r = if ax >= ay {
        atan_unit(ay / ax)
    } else {
        FRAC_PI_2 - atan_unit(ax / ay)
    };
    let r = if x < 0.0 { PI - r } else { r };
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    //! The approximations replace libm in the sensor models, so they must agree with it to
    //! the stated bounds over the whole range they are used on (and beyond: NaN, 0, the
    //! gate).
    use super::*;

    #[test]
    fn exp_neg_half_agrees_with_libm_to_5e_14_relative_below_80_and_is_0_above() {
        let t = exp_table();
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 80.0 / 200_000.0;
            let want = libm::exp(-0.5 * x);
            let got = exp_neg_half(t, x);
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 5e-14, "worst relative error {worst:e}");
        assert!(exp_neg_half(t, f64::NAN).is_nan());
        assert_eq!(exp_neg_half(t, 0.0), 1.0);
        assert_eq!(exp_neg_half(t, f64::INFINITY), 0.0);
        assert_eq!(exp_neg_half(t, 80.0), 0.0);
        assert!(exp_neg_half(t, 79.999) > 4e-18);
    }

    #[test]
    fn table_free_exp_agrees_with_libm_to_1e_14_relative_below_80() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 80.0 / 200_000.0;
            let want = libm::exp(-0.5 * x);
            worst = worst.max(((exp_neg_half_bits(x) - want) / want).abs());
        }
        assert!(worst < 1e-14, "worst relative error {worst:e}");
    }

    #[test]
    fn atan2_agrees_with_libm_to_1e_10_everywhere_on_the_circle() {
        let mut worst: f64 = 0.0;
        for i in 0..100_000 {
            let a = -PI + i as f64 * std::f64::consts::TAU / 100_000.0;
            for r in [1e-9, 0.3, 1.0, 7.5, 1e6] {
                let (y, x) = (r * libm::sin(a), r * libm::cos(a));
                let want = libm::atan2(y, x);
                let got = atan2(y, x);
                let d = (got - want).abs();
                // ±π are the same angle
                let d = d.min((d - std::f64::consts::TAU).abs());
                worst = worst.max(d);
            }
        }
        assert!(worst < 1e-10, "worst absolute error {worst:e}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert!((atan2(1.0, 0.0) - FRAC_PI_2).abs() < 1e-15);
        assert!((atan2(0.0, -1.0) - PI).abs() < 1e-15);
    }
}
