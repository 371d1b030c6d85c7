//! Deterministic fast approximations of the two transcendental functions the sensor
//! models evaluate at every particle or grid state: the Gaussian kernel `exp(−x/2)` and
//! `atan2`. Both are plain `f64` arithmetic (no FMA, no platform intrinsics), so they
//! give the same bits on every machine, like `libm`.
//!
//! * [`exp_neg_half`]: a table of `exp(−k/64)` (k = 0 … 2 560, built once with
//!   `libm::exp`) times a degree-5 Taylor polynomial of the remainder in `[0, 1/64)`;
//!   relative error below 5e-14 on `[0, 80)`, and 0 from 80 on (below 4.3e-18: the
//!   sensor models treat such matches as none).
//! * [`exp_neg_half_bits`]: the same without a table (so that loops of it vectorise,
//!   used by the particle filters): a power of two from the exponent bits times a
//!   polynomial of degree 9; relative error below 5e-14 on `[0, 80)`.
//! * [`atan2`]: octant reduction, then `atan(t) = π/4 + atan((t − 1)/(t + 1))` for
//!   `t > tan(π/8)`, then an odd polynomial of degree 13 on `|t| ≤ tan(π/8)`
//!   ([`atan_small`], fitted on the Chebyshev nodes); absolute error below 1e-10 rad.
//!
//! And [`vectorized`], which runs a kernel compiled for x86-64-v4 (AVX-512) or v3 (AVX2)
//! when the CPU has it, and fixed-order sums ([`sum`], [`dot`]) and maxima ([`max`])
//! whose result does not depend on the vector width.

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

/// `exp(−x/2)` for `0 ≤ x < 80` without a table and without float-to-integer
/// conversions (so loops of it vectorise): with `t = x·log₂e/2`, `k = round(t)` by the
/// 1.5·2⁵² rounding trick, `2^(−k)` built in the exponent bits from the same sum, times
/// a polynomial of degree 9 for `exp(−w)`, `w = (t − k)·ln 2 ∈ [−ln 2/2, ln 2/2]`
/// (relative error below 5e-14). Outside `[0, 80)` the value is meaningless: callers mask
/// it.
#[inline(always)]
pub(crate) fn exp_neg_half_bits(x: f64) -> f64 {
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²
    let t = x * (0.5 * std::f64::consts::LOG2_E);
    // t + 1.5·2⁵² rounds t to an integer k held in the low mantissa bits
    let big = t + ROUND;
    let k = big - ROUND;
    let w = (t - k) * std::f64::consts::LN_2;
    // 2^(−k): k << 52 is the low bits of `big` shifted into the exponent field
    let scale = f64::from_bits(0x3ff0_0000_0000_0000u64.wrapping_sub(big.to_bits() << 52));
    // exp(−w) = 1 + w·q(w), q of degree 8 fitted on the Chebyshev nodes of
    // [−ln 2/2, ln 2/2] (near-minimax: relative error below 4e-14), in Estrin's scheme
    // (short dependency chains)
    let w2 = w * w;
    let w4 = w2 * w2;
    let w8 = w4 * w4;
    let b0 = -1.0000000000000007 + 0.4999999999979746 * w;
    let b1 = -0.1666666666661753 + 0.041666666891174174 * w;
    let b2 = -0.00833333336714084 + 0.0013888821644389875 * w;
    let b3 = -0.00019841190460135908 + 2.487618016915091e-05 * w;
    let c0 = b0 + b1 * w2;
    let c1 = b2 + b3 * w2;
    let d0 = c0 + c1 * w4;
    let q = d0 + -2.7632841427045423e-06 * w8;
    let p = 1.0 + w * q;
    p * scale
}

/// `exp(−x/2)` in single precision for `0 ≤ x < 80`, the form of [`exp_neg_half_bits`]
/// (no table, no float-to-integer conversion, so loops of it vectorise eight wide under
/// AVX2): `2^(−k)` from the exponent bits times `1 + w·q(w)`, q of degree 5 fitted on the
/// Chebyshev nodes of `[−ln 2/2, ln 2/2]`, in Estrin's scheme; relative error below 3e-6
/// (most of it the rounding of `x·log₂e/2` to single precision, which grows with `x`;
/// the polynomial's own is below 3e-7). Outside `[0, 80)` the value is meaningless:
/// callers mask it.
#[inline(always)]
pub(crate) fn exp_neg_half_f32(x: f32) -> f32 {
    const ROUND: f32 = 12_582_912.0; // 1.5·2²³
    let t = x * 0.721_347_5; // log₂e / 2
    // t + 1.5·2²³ rounds t to an integer k held in the low mantissa bits
    let big = t + ROUND;
    let k = big - ROUND;
    let w = (t - k) * std::f32::consts::LN_2;
    // 2^(−k): k << 23 is the low bits of `big` shifted into the exponent field
    let scale = f32::from_bits(0x3f80_0000u32.wrapping_sub(big.to_bits() << 23));
    let w2 = w * w;
    let w4 = w2 * w2;
    let b0 = -1.0 + 0.5 * w;
    let b1 = -0.166_665_05 + 0.041_666_35 * w;
    let b2 = -0.008_369_151 + 0.001_394_111_1 * w;
    let q = (b0 + b1 * w2) + b2 * w4;
    let p = 1.0 + w * q;
    p * scale
}

/// `atan(u)` in single precision for `|u| ≤ tan(π/8)`: `u·(1 + z·q(z))`, `z = u²`, q of
/// degree 3 fitted on the Chebyshev nodes of `[0, tan²(π/8)]`; absolute error below 1e-7
/// (branch-free, so loops of it vectorise).
#[inline(always)]
pub(crate) fn atan_small_f32(u: f32) -> f32 {
    let z = u * u;
    let z2 = z * z;
    let q = (-0.333_332_87 + 0.199_913_93 * z) + z2 * (-0.140_265_5 + 0.085_297_91 * z);
    u * (1.0 + z * q)
}

/// tan(π/8) rounded to `f32`: the bound of [`atan_small_f32`].
pub(crate) const TAN_PI_8_F32: f32 = 0.414_213_57;

/// Runs `f` compiled for x86-64-v4 (AVX-512) or x86-64-v3 (AVX2, FMA, BMI): `pulp`'s
/// `V4` and `V3` tokens, which exist only when run-time detection found those features;
/// elsewhere (and under valgrind, which has no AVX-512: V3 there) `f` runs as it is. `f` must
/// inline its kernel (`#[inline(always)]`) for the wider instructions to reach it.
///
/// The results are the same bits either way: the kernels use only IEEE-exact operations
/// (add, multiply, divide, square root, compare, select, conversions), which give one
/// result whatever the vector width, and Rust never fuses a multiply and an add into an
/// FMA by itself (the workspace also bans `mul_add`). Sums over many elements go through
/// [`sum`] and [`dot`], whose order is fixed by the code, not by the vector width.
#[inline(always)]
pub(crate) fn vectorized<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        let widest = widest();
        if widest >= Level::V4
            && let Some(simd) = pulp::x86::V4::try_new()
        {
            return simd.vectorize(f);
        }
        if widest >= Level::V3
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            return simd.vectorize(f);
        }
    }
    f()
}

/// The vector instruction sets the localizers' kernels may use, narrowest first
/// ([`crate::VectorLevel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The build's baseline (SSE2 on x86-64).
    Portable,
    /// x86-64-v3 (AVX2).
    V3,
    /// x86-64-v4 (AVX-512).
    V4,
}

/// The widest level [`vectorized`] may use in this process ([`cap_level`]; tests use the
/// per-thread [`WIDEST`] instead).
#[cfg(not(test))]
static CAP: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(Level::V4 as u8);

/// Caps the vector level the localizers' kernels may use ([`crate::VectorLevel`]), in this
/// process (in the crate's tests: on this thread). Every level gives the same bits, so
/// this changes speed only (for profiling one level against another); by default every
/// level the CPU has may be used.
pub fn cap_level(level: Level) {
    #[cfg(test)]
    WIDEST.with(|w| w.set(level));
    #[cfg(not(test))]
    CAP.store(level as u8, std::sync::atomic::Ordering::Relaxed);
}

#[cfg(test)]
thread_local! {
    /// The widest level [`vectorized`] uses on this thread (tests compare the levels).
    pub(crate) static WIDEST: std::cell::Cell<Level> = const { std::cell::Cell::new(Level::V4) };
}

/// The levels this CPU runs, narrowest first (for the tests that compare them).
#[cfg(test)]
pub(crate) fn levels() -> Vec<Level> {
    let mut v = vec![Level::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        if pulp::x86::V3::try_new().is_some() {
            v.push(Level::V3);
        }
        if pulp::x86::V4::try_new().is_some() {
            v.push(Level::V4);
        }
    }
    v
}

/// Partial sums of [`sum`] and [`dot`].
pub(crate) const LANES: usize = 8;

/// Combines [`LANES`] partial sums in a fixed order.
#[inline(always)]
pub(crate) fn combine(a: [f64; LANES]) -> f64 {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

/// Σ aᵢ in a fixed order: [`LANES`] interleaved partial sums (element i into sum i mod
/// 8), combined by [`combine`], then the tail in order. The same bits on every machine
/// (and whether or not the loop is vectorised); not the order of a plain loop.
#[inline(always)]
pub(crate) fn sum(a: &[f64]) -> f64 {
    reduce([a], |[a]| a, |s, [a]| s.add(a, s.zero()))
}

/// The largest of 0 and the non-NaN elements of `a` ([`LANES`] running maxima, so the
/// loop vectorises; the maximum does not depend on the order).
#[inline(always)]
pub(crate) fn max(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let chunks = a.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for k in 0..LANES {
            acc[k] = acc[k].max(c[k]);
        }
    }
    let mut m = acc.iter().fold(0.0f64, |a, &b| a.max(b));
    for &v in tail {
        m = m.max(v);
    }
    m
}

/// Σ aᵢ·bᵢ over the shorter length, in the order of [`sum`].
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    reduce([a, b], |[a, b]| a * b, |s, [a, b]| s.mul(a, b))
}

/// Σ aᵢ·bᵢ·cᵢ (as `(a·b)·c`) over the shortest length, in the order of [`sum`] (the
/// reference the estimate's fused covariance pass, [`reduce_many`], is tested on).
#[cfg(test)]
#[inline(always)]
pub(crate) fn dot3(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    reduce(
        [a, b, c],
        |[a, b, c]| a * b * c,
        |s, [a, b, c]| s.mul(s.mul(a, b), c),
    )
}

/// The fixed-order reduction behind [`sum`], [`dot`] and [`dot3`] over the columns'
/// common length: element `i`'s term goes into partial sum `i mod 8` over the whole
/// chunks of eight, the partial sums are combined by [`combine`], then the tail's terms
/// are added in order. `term` is the term of one element, `term4` the same operations
/// on four elements at once ([`Quad`]).
///
/// With AVX2 the chunks run as two 256-bit vectors of partial sums (sums 0–3 and 4–7)
/// through `pulp`'s `V3` operations: the same additions and multiplications in the same
/// order, so the same bits as the portable loop (which the compiler vectorised with
/// 128-bit registers only).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // the index picks one element of each column
pub(crate) fn reduce<const K: usize>(
    cols: [&[f64]; K],
    term: impl Fn([f64; K]) -> f64,
    term4: impl Fn(Quad, [Quad4; K]) -> Quad4,
) -> f64 {
    let n = cols.iter().map(|c| c.len()).min().unwrap_or(0);
    let cols = cols.map(|c| &c[..n]);
    let whole = n - n % LANES;
    let acc = reduce_chunks(cols.map(|c| &c[..whole]), &term, term4);
    let mut s = combine(acc);
    for i in whole..n {
        s += term(std::array::from_fn(|c| cols[c][i]));
    }
    s
}

/// `M` fixed-order reductions over the same columns in one pass: result `m` is the
/// [`reduce`] of term `m` (`term` gives the `M` terms of one element, `term4` the same
/// operations on four elements at once), bit for bit, with each column read once instead
/// of once per reduction. For the `M` running sums of both halves of a chunk to stay in
/// registers, `M` is small (≤ 6 with AVX2's sixteen).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // the index picks one element of each column
pub(crate) fn reduce_many<const K: usize, const M: usize>(
    cols: [&[f64]; K],
    term: impl Fn([f64; K]) -> [f64; M],
    term4: impl Fn(Quad, [Quad4; K]) -> [Quad4; M],
) -> [f64; M] {
    let n = cols.iter().map(|c| c.len()).min().unwrap_or(0);
    let cols = cols.map(|c| &c[..n]);
    let whole = n - n % LANES;
    let acc = reduce_many_chunks(cols.map(|c| &c[..whole]), &term, term4);
    let mut s = acc.map(combine);
    for i in whole..n {
        let t = term(std::array::from_fn(|c| cols[c][i]));
        for m in 0..M {
            s[m] += t[m];
        }
    }
    s
}

/// The whole chunks of [`reduce_many`]: each reduction's eight partial sums.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // the index picks one chunk of each column
fn reduce_many_chunks<const K: usize, const M: usize>(
    cols: [&[f64]; K],
    term: &impl Fn([f64; K]) -> [f64; M],
    term4: impl Fn(Quad, [Quad4; K]) -> [Quad4; M],
) -> [[f64; LANES]; M] {
    let n = cols.first().map_or(0, |c| c.len());
    #[cfg(target_arch = "x86_64")]
    if widest() >= Level::V3
        && let Some(simd) = pulp::x86::V3::try_new()
    {
        let q = Quad(simd);
        return simd.vectorize(
            #[inline(always)]
            || {
                let len = n / LANES;
                let chunks = cols.map(|c| &c.as_chunks::<LANES>().0[..len]);
                let mut lo = [q.zero(); M];
                let mut hi = [q.zero(); M];
                for j in 0..len {
                    let halves = |c: usize| -> [[f64; 4]; 2] { pulp::cast(chunks[c][j]) };
                    let a: [Quad4; K] = std::array::from_fn(|c| pulp::cast(halves(c)[0]));
                    let b: [Quad4; K] = std::array::from_fn(|c| pulp::cast(halves(c)[1]));
                    let (ta, tb) = (term4(q, a), term4(q, b));
                    for m in 0..M {
                        lo[m] = q.add(lo[m], ta[m]);
                        hi[m] = q.add(hi[m], tb[m]);
                    }
                }
                std::array::from_fn(|m| {
                    let (lo, hi): ([f64; 4], [f64; 4]) = (pulp::cast(lo[m]), pulp::cast(hi[m]));
                    [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]]
                })
            },
        );
    }
    let _ = &term4;
    let mut acc = [[0.0; LANES]; M];
    for i in (0..n).step_by(LANES) {
        for k in 0..LANES {
            let t = term(std::array::from_fn(|c| cols[c][i + k]));
            for m in 0..M {
                acc[m][k] += t[m];
            }
        }
    }
    acc
}

/// Four `f64` lanes of [`Quad`]'s operations.
#[cfg(target_arch = "x86_64")]
pub(crate) type Quad4 = pulp::f64x4;
/// Four `f64` lanes of [`Quad`]'s operations.
#[cfg(not(target_arch = "x86_64"))]
pub(crate) type Quad4 = [f64; 4];

/// Lane-wise operations on four `f64` ([`Quad4`]) for the terms of [`reduce`]: AVX2
/// instructions where the CPU has them, else plain code (the same IEEE results).
#[derive(Clone, Copy)]
pub(crate) struct Quad(#[cfg(target_arch = "x86_64")] pulp::x86::V3);

impl Quad {
    /// `a + b` lane-wise.
    #[inline(always)]
    pub fn add(self, a: Quad4, b: Quad4) -> Quad4 {
        #[cfg(target_arch = "x86_64")]
        return self.0.add_f64x4(a, b);
        #[cfg(not(target_arch = "x86_64"))]
        return std::array::from_fn(|k| a[k] + b[k]);
    }

    /// `a · b` lane-wise.
    #[inline(always)]
    pub fn mul(self, a: Quad4, b: Quad4) -> Quad4 {
        #[cfg(target_arch = "x86_64")]
        return self.0.mul_f64x4(a, b);
        #[cfg(not(target_arch = "x86_64"))]
        return std::array::from_fn(|k| a[k] * b[k]);
    }

    /// Four zeros.
    #[inline(always)]
    pub fn zero(self) -> Quad4 {
        #[cfg(target_arch = "x86_64")]
        return self.0.splat_f64x4(0.0);
        #[cfg(not(target_arch = "x86_64"))]
        return [0.0; 4];
    }
}

/// The whole chunks of [`reduce`] (column lengths a multiple of [`LANES`]): the eight
/// partial sums, as [`reduce_many_chunks`] of the one term (the same additions in the same
/// order).
#[inline(always)]
fn reduce_chunks<const K: usize>(
    cols: [&[f64]; K],
    term: &impl Fn([f64; K]) -> f64,
    term4: impl Fn(Quad, [Quad4; K]) -> Quad4,
) -> [f64; LANES] {
    let [acc] = reduce_many_chunks(cols, &|x| [term(x)], |q, a| [term4(q, a)]);
    acc
}

/// The widest level [`vectorized`] may use on this thread (for kernels that pick their
/// own instructions).
#[inline(always)]
pub(crate) fn widest_level() -> Level {
    widest()
}

/// The widest level [`vectorized`] may use on this thread.
#[inline(always)]
fn widest() -> Level {
    #[cfg(test)]
    return WIDEST.with(|w| w.get());
    #[cfg(not(test))]
    return match CAP.load(std::sync::atomic::Ordering::Relaxed) {
        0 => Level::Portable,
        1 => Level::V3,
        _ => Level::V4,
    };
}

/// `!(a < b)`: true when `a ≥ b` or either is NaN (the flag the vector passes raise for
/// the scalar path; `partial_cmp` would hide the NaN case and the vectorisation).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn not_below(a: f64, b: f64) -> bool {
    !(a < b)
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
/// it vectorise): an odd polynomial of degree 13.
#[inline(always)]
pub(crate) fn atan_small(u: f64) -> f64 {
    let z = u * u;
    // atan(u) = u·(1 + z·q(z)), z = u², q of degree 5 fitted on the Chebyshev nodes of
    // [0, tan²(π/8)] (near-minimax: absolute error below 4e-11), Estrin
    let z2 = z * z;
    let z4 = z2 * z2;
    let b0 = -0.333333332801781 + 0.19999977677971822 * z;
    let b1 = -0.14284171989722141 + 0.11071712073861513 * z;
    let b2 = -0.08627012721899278 + 0.050536180084924075 * z;
    let q = (b0 + b1 * z2) + b2 * z4;
    let s = 1.0 + z * q;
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
    fn table_free_exp_agrees_with_libm_to_5e_14_relative_below_80() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 80.0 / 200_000.0;
            let want = libm::exp(-0.5 * x);
            worst = worst.max(((exp_neg_half_bits(x) - want) / want).abs());
        }
        assert!(worst < 5e-14, "worst relative error {worst:e}");
        assert_eq!(exp_neg_half_bits(0.0), 1.0);
    }

    #[test]
    fn single_precision_kernels_agree_with_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f32 * 80.0 / 200_000.0;
            let want = libm::exp(-0.5 * x as f64);
            let got = exp_neg_half_f32(x) as f64;
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 3e-6, "exp: worst relative error {worst:e}");
        assert_eq!(exp_neg_half_f32(0.0), 1.0);
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let u = (-1.0 + 2.0 * i as f64 / 200_000.0) * TAN_PI_8_F32 as f64;
            let got = atan_small_f32(u as f32) as f64;
            worst = worst.max((got - libm::atan(u as f32 as f64)).abs());
        }
        assert!(worst < 1e-7, "atan: worst absolute error {worst:e}");
    }

    /// Columns of `n` values with both signs, signed zeros and a spread of magnitudes.
    fn columns(n: usize, seed: u64) -> [Vec<f64>; 4] {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        std::array::from_fn(|_| {
            (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    match x % 11 {
                        0 => 0.0,
                        1 => -0.0,
                        k => {
                            ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
                                * 10f64.powi(k as i32 - 5)
                        }
                    }
                })
                .collect()
        })
    }

    #[test]
    fn reduce_many_is_each_reduction_bit_for_bit() {
        for level in levels() {
            WIDEST.with(|w| w.set(level));
            for n in [0, 1, 5, 7, 8, 9, 16, 23, 64, 203, 1000] {
                let [a, b, c, d] = columns(n, n as u64 + 1);
                let got = vectorized(|| {
                    reduce_many(
                        [&a, &b, &c, &d],
                        |[m, a, b, c]| {
                            let (ma, mb, mc) = (m * a, m * b, m * c);
                            [m, m * b, ma * a, ma * b, mb * c, mc * c]
                        },
                        |q, [m, a, b, c]| {
                            let (ma, mb, mc) = (q.mul(m, a), q.mul(m, b), q.mul(m, c));
                            [
                                q.add(m, q.zero()),
                                q.mul(m, b),
                                q.mul(ma, a),
                                q.mul(ma, b),
                                q.mul(mb, c),
                                q.mul(mc, c),
                            ]
                        },
                    )
                });
                let want = vectorized(|| {
                    [
                        sum(&a),
                        dot(&a, &c),
                        dot3(&a, &b, &b),
                        dot3(&a, &b, &c),
                        dot3(&a, &c, &d),
                        dot3(&a, &d, &d),
                    ]
                });
                assert_eq!(
                    got.map(f64::to_bits),
                    want.map(f64::to_bits),
                    "{level:?}, n = {n}: {got:?} vs {want:?}"
                );
            }
        }
        WIDEST.with(|w| w.set(Level::V4));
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
