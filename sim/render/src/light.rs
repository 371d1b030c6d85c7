//! Light-model helpers: white balance, the illuminance field, tone LUTs, the noise table
//! and the motion blur.

use super::{Lighting, NOMINAL_COLOUR_TEMPERATURE_K};
use glam::DVec2;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_core_compat::next_u32;

/// Second radiation constant h·c/k, metres·kelvin.
const C2: f64 = 0.014_388;
/// Effective wavelengths of the sensor's red, green and blue channels, metres.
const LAMBDA: [f64; 3] = [610e-9, 545e-9, 465e-9];

/// Planck radiance at wavelength `l` and temperature `k`, without the λ⁻⁵ factor (it
/// cancels in the normalised ratios).
fn planck(l: f64, k: f64) -> f64 {
    1.0 / (libm::exp(C2 / (l * k)) - 1.0)
}

/// Per-channel white-balance error T(K) of a camera balanced for
/// [`NOMINAL_COLOUR_TEMPERATURE_K`] under black-body light of temperature `k`: the
/// channel's Planck radiance relative to green's, divided by the same ratio at the nominal
/// temperature. Green is always 1, T = (1, 1, 1) at the nominal temperature; warmer
/// (lower K) light gives more red and less blue.
pub(super) fn white_balance(k: f64) -> [f64; 3] {
    let k = k.clamp(1000.0, 40_000.0);
    let k0 = NOMINAL_COLOUR_TEMPERATURE_K;
    let g = planck(LAMBDA[1], k) / planck(LAMBDA[1], k0);
    let ch = |i: usize| planck(LAMBDA[i], k) / planck(LAMBDA[i], k0) / g;
    [ch(0), 1.0, ch(2)]
}

/// The illuminance field E(p) of the module doc, with `p` already clamped to the carpet.
#[derive(Debug, Clone, Copy)]
pub(super) struct Illuminance {
    level: f64,
    gradient: f64,
    dir: DVec2,
    half_len: f64,
    half: DVec2,
}

impl Illuminance {
    /// For a lighting and a carpet of half extents `half`.
    pub fn new(l: &Lighting, half: DVec2) -> Illuminance {
        Illuminance {
            level: l.illuminance,
            gradient: l.gradient,
            dir: DVec2::new(
                libm::cos(l.gradient_direction_rad),
                libm::sin(l.gradient_direction_rad),
            ),
            half_len: half.x.max(1e-6),
            half,
        }
    }

    /// True when E does not depend on the position.
    pub fn uniform(&self) -> bool {
        self.gradient == 0.0
    }

    /// E at field position `p` (clamped to the carpet first).
    #[inline]
    pub fn at(&self, p: DVec2) -> f64 {
        let p = p.clamp(-self.half, self.half);
        self.level * (1.0 + self.gradient * self.dir.dot(p) / self.half_len).max(0.05)
    }

    /// Coefficients `(a, b, c)` of the linear part `a·x + b·y + c` with the floor applied
    /// by the caller: E = max(0.05·level, a·x + b·y + c) for a clamped `(x, y)`.
    pub fn linear(&self) -> (f32, f32, f32, f32) {
        let k = self.level * self.gradient / self.half_len;
        (
            (k * self.dir.x) as f32,
            (k * self.dir.y) as f32,
            self.level as f32,
            (0.05 * self.level) as f32,
        )
    }
}

/// Number of mantissa bits kept by the log-domain LUT index.
const MANT_BITS: u32 = 7;
/// The smallest signal the LUTs resolve (smaller is black): 2⁻¹⁶.
const LUT_MIN_EXP: i32 = -16;
/// `(bits of 2^LUT_MIN_EXP) >> (23 − MANT_BITS)`.
const LUT_BASE: i32 = (127 + LUT_MIN_EXP) << MANT_BITS;
/// Entries: one for "below the minimum", then `(−LUT_MIN_EXP) · 2^MANT_BITS` bins up to 1,
/// and one for exactly 1.
pub(super) const LUT_LEN: usize = ((-LUT_MIN_EXP) as usize) * (1 << MANT_BITS) + 2;
/// Allocated entries: [`LUT_LEN`] rounded up to a power of two, so that a masked index
/// needs no bounds check (the entries past `LUT_LEN` are never read).
pub(super) const LUT_SIZE: usize = LUT_LEN.next_power_of_two();
/// Bits of the largest signal below the LUT's minimum whose index is 0 (the signal is
/// clamped up to it, which maps everything below the minimum, and NaN, to bin 0).
const LUT_FLOOR_BITS: u32 = ((LUT_BASE - 1) as u32) << (23 - MANT_BITS);

/// Entries of each of the tone LUT's tables: [`LUT_SIZE`] plus a window's width, so that
/// the eight entries from any index (`< LUT_SIZE`) on are in the table.
pub(super) const TONE_LEN: usize = LUT_SIZE + 8;

/// The tone LUT (see [`tone_lut`]) as two tables indexed by the signal bin: `v[i]` = Γ(s),
/// `s[i]` = σ_Γ(s). Two tables rather than pairs, so that eight neighbouring entries of one
/// are one vector load (the row kernels' window look-up).
#[derive(Debug, Clone)]
pub(super) struct ToneLut {
    /// Γ per bin.
    pub v: [f32; TONE_LEN],
    /// σ_Γ per bin.
    pub s: [f32; TONE_LEN],
}

impl ToneLut {
    /// An unset table (white, noise-free); [`tone_lut`] fills it.
    pub fn new() -> Box<ToneLut> {
        Box::new(ToneLut {
            v: [1.0; TONE_LEN],
            s: [0.0; TONE_LEN],
        })
    }
}

/// Index into a log-domain LUT for a signal `s` clamped to `[0, 1]` (relative bin width
/// 1/128; below 2⁻¹⁶ and NaN: bin 0). Branch-free and without integer clamps, so that it
/// vectorises.
#[inline(always)]
pub(super) fn lut_index(s: f32) -> usize {
    let lo = LUT_FLOOR;
    let s = if s > lo { s } else { lo };
    let s = if s < 1.0 { s } else { 1.0 };
    ((s.to_bits() >> LUT_SHIFT) - LUT_OFFSET) as usize & (LUT_SIZE - 1)
}

/// [`lut_index`]'s lower clamp: the largest signal below the LUT's minimum.
pub(super) const LUT_FLOOR: f32 = f32::from_bits(LUT_FLOOR_BITS);
/// [`lut_index`]'s shift of the clamped signal's bits.
pub(super) const LUT_SHIFT: u32 = 23 - MANT_BITS;
/// [`lut_index`]'s offset subtracted after the shift (bin 0 for [`LUT_FLOOR`]).
pub(super) const LUT_OFFSET: u32 = LUT_BASE as u32 - 1;

/// The signal a LUT bin stands for (its geometric middle).
fn lut_value(i: usize) -> f64 {
    if i == 0 {
        return 0.0;
    }
    if i == LUT_LEN - 1 {
        return 1.0;
    }
    let j = (i - 1) as i32;
    let e = LUT_MIN_EXP + (j >> MANT_BITS);
    let m = f64::from(j & ((1 << MANT_BITS) - 1)) + 0.5;
    libm::ldexp(1.0 + m / f64::from(1 << MANT_BITS), e)
}

/// The gamma curve `s ↦ s^(1/2.2)` (clamped to `[0, 1]`).
fn gamma(s: f64) -> f64 {
    libm::pow(s.clamp(0.0, 1.0), 1.0 / 2.2)
}

/// Fills the tone LUT: per signal bin `s` (linear, after gain), the gamma-encoded value
/// `Γ(s)` and the gamma-domain noise standard deviation `Γ(s + σ(s)) − Γ(s)`, where
/// `σ(s) = sqrt(shot · gain · s + (read · gain)²)` is the linear-domain sensor noise
/// (shot noise: variance ∝ photo-electrons, amplified by the gain; read noise: ∝ gain).
/// The secant (not the tangent) of Γ keeps the noise finite at black.
pub(super) fn tone_lut(out: &mut ToneLut, shot: f64, read: f64, gain: f64) {
    for i in 0..LUT_LEN {
        let s = lut_value(i);
        let sigma = (shot.max(0.0) * gain * s + (read * gain) * (read * gain)).sqrt();
        let g = gamma(s);
        out.v[i] = g as f32;
        out.s[i] = (gamma(s + sigma) - g) as f32;
    }
}

/// Size of the Gaussian table (a power of two).
pub(super) const GAUSS_LEN: usize = 1 << 16;

/// A table of standard normal deviates (Box–Muller from a fixed stream): the noise is
/// read from it at random per-row offsets.
pub(super) fn gauss_table() -> Vec<f32> {
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(0, "camera-noise-table"));
    let mut out = Vec::with_capacity(GAUSS_LEN);
    while out.len() < GAUSS_LEN {
        let u1 = (f64::from(next_u32(&mut rng)) + 1.0) / 4_294_967_297.0;
        let u2 = f64::from(next_u32(&mut rng)) / 4_294_967_296.0;
        let r = (-2.0 * libm::log(u1)).sqrt();
        let a = std::f64::consts::TAU * u2;
        out.push((r * libm::cos(a)) as f32);
        out.push((r * libm::sin(a)) as f32);
    }
    out
}

/// The offset of row `v`'s noise in the Gaussian table, in `0..span`: a counter-based
/// hash of the frame's key (one `u64` drawn from the caller's generator per frame) and the
/// row index, so that every row's block of noise is addressed by its position alone (the
/// rows could be shaded in any order, by any number of threads, with the same bits). The
/// hash is SplitMix64's output function of `key ^ ((v + 1) · φ64)`, φ64 = ⌊2⁶⁴/φ⌋ odd
/// (0x9E37_79B9_7F4A_7C15), reduced modulo `span` (≥ 1).
#[inline]
pub(super) fn noise_offset(key: u64, v: usize, span: usize) -> usize {
    let mut z = key
        ^ (v as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z % span.max(1) as u64) as usize
}

/// Horizontal box blur of width `w` pixels (centred; the row's edge pixels extended) of
/// the three channels `src` into `dst`. Exact for a piecewise-constant row: each output is
/// the mean of the row over `[x + ½ − w/2, x + ½ + w/2]`. `pad` and `prefix` are scratch
/// (per channel) of length ≥ `n + 2·(⌈w/2⌉ + 2)` (+1 for `prefix`), `n` the shortest
/// channel; `w` must be ≥ 1e-3. The three running sums are one loop (three independent
/// dependency chains instead of one at a time), each in its own order, so every channel
/// gets the bits of blurring it alone.
#[inline(always)]
pub(super) fn blur_rows(
    src: [&[f32]; 3],
    dst: &mut [Vec<f32>; 3],
    pad: &mut [Vec<f32>; 3],
    prefix: &mut [Vec<f32>; 3],
    w: f64,
) {
    let n = src.iter().map(|s| s.len()).min().unwrap_or(0);
    if n == 0 {
        return;
    }
    let half = w / 2.0;
    let p = half.ceil() as usize + 2;
    let m = n + 2 * p;
    // edge-extended row: pad[i] = src[clamp(i − p)]
    for (pad, src) in pad.iter_mut().zip(src) {
        pad[..p].fill(src[0]);
        pad[p..p + n].copy_from_slice(&src[..n]);
        pad[p + n..m].fill(src[n - 1]);
    }
    {
        let [p0, p1, p2] = &*pad;
        let [q0, q1, q2] = prefix;
        let (p0, p1, p2) = (&p0[..m], &p1[..m], &p2[..m]);
        let (q0, q1, q2) = (&mut q0[..=m], &mut q1[..=m], &mut q2[..=m]);
        q0[0] = 0.0;
        q1[0] = 0.0;
        q2[0] = 0.0;
        let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
        for i in 0..m {
            s0 += p0[i];
            s1 += p1[i];
            s2 += p2[i];
            q0[i + 1] = s0;
            q1[i + 1] = s1;
            q2[i + 1] = s2;
        }
    }
    // window of pixel x in padded coordinates: [x + p + ½ − half, x + p + ½ + half]
    let lo = p as f64 + 0.5 - half;
    let hi = p as f64 + 0.5 + half;
    let (kl, kh) = (lo.floor() as usize, hi.floor() as usize);
    let (fl, fh) = ((lo - lo.floor()) as f32, (hi - hi.floor()) as f32);
    let inv = (1.0 / w) as f32;
    // pixel x reads index a = x + kl and b = x + kh, with b < m − 1 since
    // kh ≤ p + ½ + half < 2p − 1
    for ((dst, pad), prefix) in dst.iter_mut().zip(&*pad).zip(&*prefix) {
        let lo = prefix[kl..kl + n].iter().zip(&pad[kl..kl + n]);
        let hi = prefix[kh..kh + n].iter().zip(&pad[kh..kh + n]);
        for ((d, (&pa, &va)), (&pb, &vb)) in dst[..n].iter_mut().zip(lo).zip(hi) {
            let f_lo = pa + fl * va;
            let f_hi = pb + fh * vb;
            *d = (f_hi - f_lo) * inv;
        }
    }
}

/// The reach of a kernel [`BoxKernel::extend_edges`] writes as one block on either side
/// of the row (at most [`BoxKernel::ROW_OFFSET`] and [`BoxKernel::ROW_TAIL`]).
pub(super) const EDGE_BLOCK: usize = 8;

/// Taps of the box blur as a fixed kernel (see [`BoxKernel::new`]) at most this many: a
/// wider blur takes [`blur_rows`]'s running sums.
pub(super) const MAX_TAPS: usize = 48;

/// The box blur of width `w` pixels over a row that is constant within each pixel, as a
/// fixed kernel: pixel `x`'s window `[x + ½ − w/2, x + ½ + w/2]` overlaps pixels
/// `x + lo ..= x + hi` (edges extended), the first by `1 − frac(½ − w/2)`, the last by
/// `frac(½ + w/2)`, the rest fully; the weights are those overlaps over `w` (computed in
/// f64, then rounded once). The same kernel for every pixel, so it vectorises across
/// pixels without a serial running sum, and a pixel whose taps all lie in one constant run
/// keeps that run's value exactly.
#[derive(Debug, Clone, Copy)]
pub(super) struct BoxKernel {
    /// Offset of the first tap (≤ 0).
    pub lo: isize,
    /// Offset of the last tap (≥ 0).
    pub hi: isize,
    /// Weights, `hi − lo + 1` of them.
    pub weights: [f32; MAX_TAPS],
}

impl BoxKernel {
    /// The kernel of a blur of `w ≥ 1e-3` pixels, or `None` if it needs more than
    /// [`MAX_TAPS`] taps.
    pub fn new(w: f64) -> Option<BoxKernel> {
        if w.is_nan() || w < 1e-3 || w > MAX_TAPS as f64 {
            return None;
        }
        let half = w / 2.0;
        let (a, b) = (0.5 - half, 0.5 + half);
        let (lo, hi) = (a.floor(), b.floor());
        let n = (hi - lo) as usize + 1;
        if n > MAX_TAPS {
            return None;
        }
        let mut weights = [0.0f32; MAX_TAPS];
        for (k, wt) in weights.iter_mut().enumerate().take(n) {
            // overlap of pixel [lo + k, lo + k + 1) with [a, b]
            let p0 = lo + k as f64;
            let overlap = (b.min(p0 + 1.0) - a.max(p0)).max(0.0);
            *wt = (overlap / w) as f32;
        }
        Some(BoxKernel {
            lo: lo as isize,
            hi: hi as isize,
            weights,
        })
    }

    /// Number of taps, `hi − lo + 1`.
    pub fn taps(&self) -> usize {
        (self.hi - self.lo) as usize + 1
    }

    /// Pixels the row buffers of [`blur_pieces`] need before the row: the widest
    /// kernel's reach to the left (≤ [`MAX_TAPS`] / 2 + 1), rounded up.
    pub const ROW_OFFSET: usize = 32;

    /// Pixels the row buffers of [`blur_pieces`] need past the row's end: the widest
    /// window read past the last group's first tap.
    pub const ROW_TAIL: usize = MAX_TAPS + 8;

    /// Extends the row of `n ≥ 1` pixels at `buf[ROW_OFFSET..ROW_OFFSET + n]` by its edge
    /// pixels over the kernel's reach on either side (`buf` at least `ROW_OFFSET + n +
    /// ROW_TAIL` long), so that every tap of every pixel reads the buffer in place. A reach
    /// of up to [`EDGE_BLOCK`] pixels is written as one block of that many on either side
    /// (one store each; the taps never read past the reach, and the buffer's room before
    /// and after the row holds nothing else).
    #[inline(always)]
    pub fn extend_edges(&self, buf: &mut [f32], n: usize) {
        let off = Self::ROW_OFFSET;
        let (left, right) = (self.lo.unsigned_abs(), self.hi.unsigned_abs());
        if n == 0 || left > off || buf.len() < off + n + right {
            return;
        }
        let (first, last) = (buf[off], buf[off + n - 1]);
        const B: usize = EDGE_BLOCK;
        if left <= B && right <= B && buf.len() >= off + n + B {
            buf[off - B..off].copy_from_slice(&[first; B]);
            buf[off + n..off + n + B].copy_from_slice(&[last; B]);
            return;
        }
        buf[off - left..off].fill(first);
        buf[off + n..off + n + right].fill(last);
    }

    /// Blurs the pixels of every run of `runs` that is not constant (`a..b`, from the
    /// row's left) of the three channels of a row of `n` pixels into `dst`, the row in
    /// `ext` as [`BoxKernel::extend_edges`] leaves it: per pixel and channel the taps in
    /// order from the first, each weight times its pixel, summed from zero (the bits of
    /// blurring that pixel alone). Eight pixels at a time, the three channels in one pass
    /// (the taps outer, the pixels inner: one vector of sums per eight pixels and channel,
    /// the weights loaded once for the three), so a run is rounded up to whole groups of
    /// eight, which may blur up to seven pixels past `b` (their true blurred values; the
    /// last group of the row moved back to end at `n`). The kernel's width is dispatched
    /// on once for all the runs. Rows too short for the buffers' layout are left
    /// untouched.
    #[inline(always)]
    pub fn apply(
        &self,
        ext: [&[f32]; 3],
        n: usize,
        runs: &[crate::row::Run],
        dst: [&mut [f32]; 3],
    ) {
        let [dr, dg, db] = dst;
        if [dr.len(), dg.len(), db.len()].into_iter().any(|l| l < n) {
            return;
        }
        let Some(ext) = self.taps_from(ext, n) else {
            return;
        };
        let dst = [&mut dr[..n], &mut dg[..n], &mut db[..n]];
        if n < 8 {
            let wts = &self.weights[..self.taps().min(MAX_TAPS)];
            for (s, d) in ext.into_iter().zip(dst) {
                for &(a, b, constant) in runs {
                    if constant.is_some() {
                        continue;
                    }
                    for (x, d) in d.iter_mut().enumerate().take(b.min(n)).skip(a) {
                        let mut acc = 0.0f32;
                        for (&wt, &v) in wts.iter().zip(&s[x..]) {
                            acc += wt * v;
                        }
                        *d = acc;
                    }
                }
            }
            return;
        }
        self.apply_groups(ext, n, runs, &mut Store(dst));
    }

    /// The rows of a row of `n` pixels extended at its edges ([`BoxKernel::extend_edges`])
    /// from the first pixel's first tap on, up to the last one's last tap and the
    /// buffers' tail (`None` where the buffers are too short for the layout).
    #[inline(always)]
    fn taps_from<'e>(&self, ext: [&'e [f32]; 3], n: usize) -> Option<[&'e [f32]; 3]> {
        let need = Self::ROW_OFFSET + n + Self::ROW_TAIL;
        let left = self.lo.unsigned_abs();
        if n == 0 || left > Self::ROW_OFFSET || ext.iter().any(|r| r.len() < need) {
            return None;
        }
        // pixel x's first tap at x in these
        let s0 = Self::ROW_OFFSET - left;
        Some(ext.map(|r| &r[s0..need]))
    }

    /// The groups of eight pixels of [`BoxKernel::apply`] (`8 ≤ n`, `ext` from
    /// [`BoxKernel::taps_from`]) over every run that is not constant, handed to `sink`;
    /// the kernel's width dispatched on once for all the runs.
    #[inline(always)]
    fn apply_groups<G: GroupSink>(
        &self,
        ext: [&[f32]; 3],
        n: usize,
        runs: &[crate::row::Run],
        sink: &mut G,
    ) {
        // a kernel of up to 16 taps with its weights as constants of the loop (kept in
        // registers, the taps unrolled), a wider one with them read per group
        macro_rules! fixed {
            ($($t:literal)*) => {
                match self.taps() {
                    $($t => {
                        let mut wts = [0.0f32; $t];
                        wts.copy_from_slice(&self.weights[..$t]);
                        runs_of::<{ $t + 7 }, G>(&wts, ext, n, runs, sink)
                    })*
                    t => runs_of::<{ MAX_TAPS + 7 }, G>(
                        &self.weights[..t.min(MAX_TAPS)],
                        ext,
                        n,
                        runs,
                        sink,
                    ),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
    }
}

/// Where [`groups`] puts the blurred groups of eight pixels.
trait GroupSink {
    /// The `m ≥ 1` groups from pixel `x` on, blurred by the weights `wts` (`wts.len() + 7
    /// ≤ W`) from the rows `ext` (from the first pixel's first tap on).
    fn run<const W: usize>(&mut self, wts: &[f32], ext: [&[f32]; 3], x: usize, m: usize);
}

/// The blurred groups stored into three rows (of the row's length).
struct Store<'a>([&'a mut [f32]; 3]);

impl GroupSink for Store<'_> {
    #[inline(always)]
    fn run<const W: usize>(&mut self, wts: &[f32], ext: [&[f32]; 3], x: usize, m: usize) {
        let [r, g, b] = &mut self.0;
        run::<W>(wts, ext, x, m, [&mut **r, &mut **g, &mut **b]);
    }
}

/// The runs of [`BoxKernel::apply`] that are not constant, each by [`groups`] (`8 ≤ n`).
#[inline(always)]
fn runs_of<const W: usize, G: GroupSink>(
    wts: &[f32],
    ext: [&[f32]; 3],
    n: usize,
    runs: &[crate::row::Run],
    sink: &mut G,
) {
    for &(a, b, constant) in runs {
        let b = b.min(n);
        if constant.is_none() && a < b {
            groups::<W, G>(wts, ext, n, a, b, sink);
        }
    }
}

/// The blur of a row by `kern`: [`BoxKernel::extend_edges`] on the three channels of
/// `rows` (the row at [`BoxKernel::ROW_OFFSET`], `w` pixels), then [`BoxKernel::apply`]
/// over every run of `runs` that is not constant into `dst`. With `simd`, in a function of
/// its own compiled for AVX2 ([`crate::row::isolated`]).
#[inline(always)]
pub(super) fn blur_pieces(
    kern: &BoxKernel,
    rows: [&mut [f32]; 3],
    w: usize,
    runs: &[crate::row::Run],
    dst: [&mut [f32]; 3],
    simd: Option<crate::row::Simd>,
) {
    let op = BlurPieces {
        kern,
        rows,
        w,
        runs,
        dst,
    };
    match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) => crate::row::isolated(simd, op),
        #[cfg(not(target_arch = "x86_64"))]
        Some(never) => match never {},
        None => pulp::NullaryFnOnce::call(op),
    }
}

/// [`blur_pieces`] as an operation for [`crate::row::isolated`].
struct BlurPieces<'a> {
    kern: &'a BoxKernel,
    rows: [&'a mut [f32]; 3],
    w: usize,
    runs: &'a [crate::row::Run],
    dst: [&'a mut [f32]; 3],
}

impl pulp::NullaryFnOnce for BlurPieces<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let BlurPieces {
            kern,
            rows: [r, g, b],
            w,
            runs,
            dst: [dr, dg, db],
        } = self;
        if runs.iter().all(|r| r.2.is_some()) {
            return;
        }
        for row in [&mut *r, &mut *g, &mut *b] {
            kern.extend_edges(row, w);
        }
        kern.apply([r, g, b], w, runs, [dr, dg, db]);
    }
}

/// The sums of one group of eight pixels of [`BoxKernel::apply`] for the weights `wts`
/// in the three channels' windows `win` (from the first pixel's first tap on, at least
/// `wts.len() + 7` values): per pixel the sum from zero over the taps in order.
#[inline(always)]
fn group<const W: usize>(wts: &[f32], win: [&[f32; W]; 3]) -> [[f32; 8]; 3] {
    let mut acc = [[0.0f32; 8]; 3];
    for (k, &wt) in wts.iter().enumerate() {
        for (acc, win) in acc.iter_mut().zip(win) {
            let Some(col) = win.get(k..k + 8) else {
                continue;
            };
            for (s, &v) in acc.iter_mut().zip(col) {
                *s += wt * v;
            }
        }
    }
    acc
}

/// The groups of eight pixels of [`BoxKernel::apply`] (`8 ≤ n`; `ext` the rows from the
/// first pixel's first tap on, at least `n − 8 + W` long) for the weights `wts`
/// (`wts.len() + 7 ≤ W`), into `sink`: from `a` on in steps of eight while below `b`, each
/// group moved back to end at `n` at the latest.
#[inline(always)]
fn groups<const W: usize, G: GroupSink>(
    wts: &[f32],
    ext: [&[f32]; 3],
    n: usize,
    a: usize,
    b: usize,
    sink: &mut G,
) {
    // the groups that fit before the row's end, then the one moved back to end there
    let m = if a + 8 <= n {
        (b - a).div_ceil(8).min((n - 8 - a) / 8 + 1)
    } else {
        0
    };
    if m > 0 {
        sink.run::<W>(wts, ext, a, m);
    }
    if a + 8 * m < b {
        sink.run::<W>(wts, ext, n - 8, 1);
    }
}

/// The `m ≥ 1` groups of [`groups`] from pixel `x` on: the rows' pieces they read and
/// write sliced once, so that every window and store is in bounds by construction.
#[inline(always)]
fn run<const W: usize>(wts: &[f32], ext: [&[f32]; 3], x: usize, m: usize, dst: [&mut [f32]; 3]) {
    let len = 8 * (m - 1) + W;
    let [Some(r), Some(g), Some(bl)] = ext.map(|s| s.get(x..x + len)) else {
        return;
    };
    let [Some(or), Some(og), Some(ob)] = dst.map(|d| d.get_mut(x..x + 8 * m)) else {
        return;
    };
    let outs = or
        .as_chunks_mut::<8>()
        .0
        .iter_mut()
        .zip(og.as_chunks_mut::<8>().0)
        .zip(ob.as_chunks_mut::<8>().0);
    for (j, ((or, og), ob)) in outs.enumerate() {
        let o = 8 * j;
        let (Some(wr), Some(wg), Some(wb)) =
            (window::<W>(r, o), window::<W>(g, o), window::<W>(bl, o))
        else {
            return;
        };
        [*or, *og, *ob] = group(wts, [wr, wg, wb]);
    }
}

/// The blurred groups toned (with noise) and stored into three gamma rows: the noise
/// rows, the tone LUT and the gamma rows (each of the row's length at least).
#[cfg(target_arch = "x86_64")]
struct ToneSink<'a> {
    noise: [&'a [f32]; 3],
    tone: &'a ToneLut,
    out: [&'a mut [f32]; 3],
    simd: crate::row::Simd,
}

#[cfg(target_arch = "x86_64")]
impl GroupSink for ToneSink<'_> {
    /// [`run`]'s groups, each group's three channels of sums toned in registers
    /// ([`crate::row::tone8`]) instead of stored and read back.
    #[inline(always)]
    fn run<const W: usize>(&mut self, wts: &[f32], ext: [&[f32]; 3], x: usize, m: usize) {
        let (tone, simd) = (self.tone, self.simd);
        let len = 8 * (m - 1) + W;
        let [Some(r), Some(g), Some(bl)] = ext.map(|s| s.get(x..x + len)) else {
            return;
        };
        let [Some(nr), Some(ng), Some(nb)] = self.noise.map(|s| s.get(x..x + 8 * m)) else {
            return;
        };
        let [or, og, ob] = &mut self.out;
        let (Some(or), Some(og), Some(ob)) = (
            or.get_mut(x..x + 8 * m),
            og.get_mut(x..x + 8 * m),
            ob.get_mut(x..x + 8 * m),
        ) else {
            return;
        };
        let outs = or
            .as_chunks_mut::<8>()
            .0
            .iter_mut()
            .zip(og.as_chunks_mut::<8>().0)
            .zip(ob.as_chunks_mut::<8>().0)
            .zip(
                nr.as_chunks::<8>()
                    .0
                    .iter()
                    .zip(ng.as_chunks::<8>().0)
                    .zip(nb.as_chunks::<8>().0),
            );
        for (j, (((or, og), ob), ((nr, ng), nb))) in outs.enumerate() {
            let o = 8 * j;
            let (Some(wr), Some(wg), Some(wb)) =
                (window::<W>(r, o), window::<W>(g, o), window::<W>(bl, o))
            else {
                return;
            };
            let [sr, sg, sb] = group(wts, [wr, wg, wb]);
            crate::row::tone8(simd, &sr, nr, tone, or);
            crate::row::tone8(simd, &sg, ng, tone, og);
            crate::row::tone8(simd, &sb, nb, tone, ob);
        }
    }
}

/// The blur of a row by `kern` and the tone mapping with noise of the blurred row in one
/// pass, in a function of its own compiled for AVX2 ([`crate::row::isolated`]): for a row
/// of `w ≥ 8` pixels the bits of [`blur_pieces`] into rows of signal, then
/// [`crate::row::tone_runs`] of those over the same runs into `out`, without the rows of
/// blurred signal. Every group of eight blurred pixels (the three channels' sums in
/// registers) is toned at once, then every constant run by [`crate::row::tone_const`]
/// over them: a group past its run's end tones the true blurred values there, as the
/// separate passes' spans do, and every pixel ends up with its own run's value. For a row
/// narrower than eight (or rows too short for [`blur_pieces`]' layout), only the constant
/// runs are toned: the caller takes the separate passes there.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn blur_tone(
    kern: &BoxKernel,
    rows: [&mut [f32]; 3],
    w: usize,
    runs: &[crate::row::Run],
    noise: [&[f32]; 3],
    tone: &ToneLut,
    out: [&mut [f32]; 3],
    simd: crate::row::Simd,
) {
    crate::row::isolated(
        simd,
        BlurTone {
            kern,
            rows,
            w,
            runs,
            noise,
            tone,
            out,
            simd,
        },
    );
}

/// [`blur_tone`] as an operation for [`crate::row::isolated`].
#[cfg(target_arch = "x86_64")]
struct BlurTone<'a> {
    kern: &'a BoxKernel,
    rows: [&'a mut [f32]; 3],
    w: usize,
    runs: &'a [crate::row::Run],
    noise: [&'a [f32]; 3],
    tone: &'a ToneLut,
    out: [&'a mut [f32]; 3],
    simd: crate::row::Simd,
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for BlurTone<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let BlurTone {
            kern,
            rows: [r, g, b],
            w,
            runs,
            noise,
            tone,
            out,
            simd,
        } = self;
        if !runs.iter().all(|r| r.2.is_some()) {
            for row in [&mut *r, &mut *g, &mut *b] {
                kern.extend_edges(row, w);
            }
            if let Some(ext) = kern.taps_from([&*r, &*g, &*b], w)
                && w >= 8
            {
                let [o0, o1, o2] = out;
                let mut sink = ToneSink {
                    noise,
                    tone,
                    out: [&mut *o0, &mut *o1, &mut *o2],
                    simd,
                };
                kern.apply_groups(ext, w, runs, &mut sink);
                tone_constants(noise, tone, [o0, o1, o2], runs, simd);
            }
            return;
        }
        tone_constants(noise, tone, out, runs, simd);
    }
}

/// The constant runs of `runs` toned with noise into the three gamma rows `out`
/// ([`crate::row::tone_const`]).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn tone_constants(
    noise: [&[f32]; 3],
    tone: &ToneLut,
    out: [&mut [f32]; 3],
    runs: &[crate::row::Run],
    simd: crate::row::Simd,
) {
    for (ch, (noise, out)) in noise.into_iter().zip(out).enumerate() {
        for &(a, b, constant) in runs {
            if let (Some(k), Some(n), Some(o)) = (constant, noise.get(a..b), out.get_mut(a..b)) {
                crate::row::tone_const(k[ch], n, tone, o, Some(simd));
            }
        }
    }
}

/// The `W` pixels of `s` from `o` on.
#[inline(always)]
fn window<const W: usize>(s: &[f32], o: usize) -> Option<&[f32; W]> {
    s.get(o..o + W).and_then(|s| s.try_into().ok())
}

/// `next_u32` without depending on how rand 0.10 names its traits in this file's users.
mod rand_core_compat {
    use rand_chacha::rand_core::Rng;

    /// The next `u32` of a generator.
    #[inline]
    pub fn next_u32<R: Rng>(r: &mut R) -> u32 {
        r.next_u32()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of the row (constant within each pixel, edges extended) over
    /// `[x + ½ − w/2, x + ½ + w/2]`, in f64 by numeric integration of its pieces.
    fn exact_box(src: &[f32], x: usize, w: f64) -> f64 {
        let (a, b) = (x as f64 + 0.5 - w / 2.0, x as f64 + 0.5 + w / 2.0);
        let n = src.len() as isize;
        let mut sum = 0.0;
        let mut j = a.floor() as isize;
        while (j as f64) < b {
            let overlap = (b.min(j as f64 + 1.0) - a.max(j as f64)).max(0.0);
            sum += overlap * f64::from(src[j.clamp(0, n - 1) as usize]);
            j += 1;
        }
        sum / w
    }

    fn row(n: usize, seed: u32) -> Vec<f32> {
        // piecewise constant with some per-pixel stretches
        (0..n)
            .map(|i| {
                let k = (i as u32 / 7 + seed) % 5;
                if k == 4 {
                    0.2 + 0.5 * libm::sinf(i as f32 * 0.3).abs()
                } else {
                    0.1 + 0.2 * k as f32
                }
            })
            .collect()
    }

    /// The vector units to test the row kernels with: none, and AVX2 where the CPU has it.
    fn simds() -> Vec<Option<crate::row::Simd>> {
        #[cfg(target_arch = "x86_64")]
        return vec![None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        vec![None]
    }

    /// The three rows `src` blurred by `kern` over the pieces `pieces` as the renderer
    /// does it ([`blur_pieces`]: each row at [`BoxKernel::ROW_OFFSET`] in a buffer of NaN,
    /// its edges extended, the kernel over the pieces); NaN where nothing was written.
    fn blurred(
        kern: &BoxKernel,
        src: [&[f32]; 3],
        pieces: &[(usize, usize)],
        simd: Option<crate::row::Simd>,
    ) -> [Vec<f32>; 3] {
        let n = src[0].len();
        let mut rows: [Vec<f32>; 3] = std::array::from_fn(|ch| {
            let mut r = vec![f32::NAN; BoxKernel::ROW_OFFSET + n + BoxKernel::ROW_TAIL];
            r[BoxKernel::ROW_OFFSET..BoxKernel::ROW_OFFSET + n].copy_from_slice(src[ch]);
            r
        });
        let mut out: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; n]);
        let runs: Vec<crate::row::Run> = pieces.iter().map(|&(a, b)| (a, b, None)).collect();
        let [r0, r1, r2] = &mut rows;
        let [o0, o1, o2] = &mut out;
        blur_pieces(
            kern,
            [&mut r0[..], &mut r1[..], &mut r2[..]],
            n,
            &runs,
            [&mut o0[..], &mut o1[..], &mut o2[..]],
            simd,
        );
        out
    }

    #[test]
    fn the_kernel_is_the_exact_box_and_agrees_with_the_running_sums() {
        for (n, w) in [
            (208, 0.002),
            (208, 0.7),
            (208, 1.0),
            (208, 3.3),
            (320, 12.25),
            (50, 40.9),
        ] {
            let src = row(n, n as u32);
            let kern = BoxKernel::new(w).expect("few taps");
            for simd in simds() {
                // in pieces, as the renderer calls it
                let [out, _, _] =
                    blurred(&kern, [&src, &src, &src], &[(0, n / 3), (n / 3, n)], simd);
                let mut pad3: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; 4 * n + 8]);
                let mut prefix: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; 4 * n + 9]);
                let mut sums: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; n]);
                blur_rows([&src, &src, &src], &mut sums, &mut pad3, &mut prefix, w);
                for x in 0..n {
                    let want = exact_box(&src, x, w);
                    assert!(
                        (f64::from(out[x]) - want).abs() < 2e-6,
                        "w {w} x {x}: {} vs {want}",
                        out[x]
                    );
                    // the running sums lose digits for a narrow blur (a difference of
                    // large prefix sums over w): compare only where they keep five
                    if w >= 0.5 {
                        assert!((out[x] - sums[0][x]).abs() < 1e-4, "w {w} x {x}");
                    }
                }
            }
        }
        assert!(BoxKernel::new(MAX_TAPS as f64 + 1.0).is_none());
        assert!(BoxKernel::new(0.0).is_none());
        assert!(BoxKernel::new(f64::NAN).is_none());
    }

    #[test]
    fn a_tiny_blur_is_the_identity() {
        let src = row(100, 3);
        let kern = BoxKernel::new(0.01).unwrap();
        assert_eq!((kern.lo, kern.hi), (0, 0));
        for simd in simds() {
            let [out, _, _] = blurred(&kern, [&src, &src, &src], &[(0, 100)], simd);
            assert_eq!(out, src);
        }
    }

    /// The blur of pixel `x` as the kernel defines it, one pixel alone: the taps in
    /// order, each weight times its (edge-extended) pixel, summed from zero.
    fn one_pixel(kern: &BoxKernel, src: &[f32], x: usize) -> f32 {
        let n = src.len() as isize;
        let mut acc = 0.0f32;
        for k in 0..kern.taps() {
            let j = (x as isize + kern.lo + k as isize).clamp(0, n - 1) as usize;
            acc += kern.weights[k] * src[j];
        }
        acc
    }

    /// A row of runs, some constant (skipped) and the rest blurred, all in one call as the
    /// renderer makes it (the kernel's width dispatched once for the row, the edges
    /// extended as one block for a narrow kernel and pixel by pixel for a wide one): every
    /// pixel of every run that is not constant gets the bits of blurring it alone, and the
    /// constant runs' pixels that no group of eight reaches are left as they were.
    #[test]
    fn a_row_of_runs_blurred_in_one_call_has_the_bits_of_one_pixel_alone() {
        let mut lcg = crate::tests::lcg(0xB1A5_u64);
        let mut next = |n: usize| lcg(n as u64) as usize;
        for (n, w) in [
            (208, 3.84),
            (208, 0.7),
            (61, 9.3),
            (61, 17.5),
            (50, 40.0),
            (7, 2.2),
        ] {
            let src = [row(n, 3), row(n, 8), row(n, 1).into_iter().rev().collect()];
            let kern = BoxKernel::new(w).expect("few taps");
            for simd in simds() {
                for round in 0..12 {
                    let mut runs: Vec<crate::row::Run> = Vec::new();
                    let mut a = 0;
                    while a < n {
                        let b = (a + 1 + next([4, 12, 40][round % 3])).min(n);
                        let constant = (next(3) == 0).then_some([0.5f32; 3]);
                        runs.push((a, b, constant));
                        a = b;
                    }
                    let mut rows: [Vec<f32>; 3] = std::array::from_fn(|ch| {
                        let mut r = vec![f32::NAN; BoxKernel::ROW_OFFSET + n + BoxKernel::ROW_TAIL];
                        r[BoxKernel::ROW_OFFSET..BoxKernel::ROW_OFFSET + n]
                            .copy_from_slice(&src[ch]);
                        r
                    });
                    let mut out: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; n]);
                    let [r0, r1, r2] = &mut rows;
                    let [o0, o1, o2] = &mut out;
                    blur_pieces(
                        &kern,
                        [&mut r0[..], &mut r1[..], &mut r2[..]],
                        n,
                        &runs,
                        [&mut o0[..], &mut o1[..], &mut o2[..]],
                        simd,
                    );
                    for &(a, b, constant) in &runs {
                        for (ch, (out, src)) in out.iter().zip(&src).enumerate() {
                            for (x, got) in out.iter().enumerate().take(b).skip(a) {
                                let want = one_pixel(&kern, src, x);
                                if constant.is_some() {
                                    // written only by a group that reaches into the run
                                    assert!(got.is_nan() || got.to_bits() == want.to_bits());
                                    continue;
                                }
                                assert_eq!(
                                    got.to_bits(),
                                    want.to_bits(),
                                    "n {n} w {w} run {a}..{b} x {x} ch {ch} {simd:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The blur toned in the same pass (where the CPU has AVX2) gives every pixel of
    /// every channel the bits of the separate passes without the vector unit (the blur
    /// into rows of signal, then the tone mapping with noise of those over the same
    /// runs), for rows of random runs (constant ones and blurred ones, as
    /// `blurred_runs` makes them), narrow and wide kernels, slow ramps and jumps.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_blur_toned_in_one_pass_equals_the_two_passes() {
        let Some(simd) = pulp::x86::V3::try_new() else {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        };
        let mut tone = ToneLut::new();
        tone_lut(&mut tone, 0.01, 0.004, 1.0);
        let mut lcg = crate::tests::lcg(0x70_4E5B_u64);
        let mut next = |n: usize| lcg(n as u64) as usize;
        for (n, w) in [
            (208, 3.84),
            (208, 0.7),
            (64, 9.3),
            (61, 17.5),
            (50, 40.0),
            (8, 2.2),
        ] {
            let kern = BoxKernel::new(w).expect("few taps");
            for round in 0..16 {
                let src: [Vec<f32>; 3] = std::array::from_fn(|ch| {
                    if round % 2 == 0 {
                        row(n, 3 + ch as u32)
                    } else {
                        (0..n).map(|_| next(1000) as f32 / 800.0 - 0.1).collect()
                    }
                });
                let noise: [Vec<f32>; 3] = std::array::from_fn(|_| {
                    (0..n).map(|_| next(600) as f32 / 100.0 - 3.0).collect()
                });
                let mut runs: Vec<crate::row::Run> = Vec::new();
                let mut a = 0;
                while a < n {
                    let b = (a + 1 + next([4, 12, 40][round % 3])).min(n);
                    let constant =
                        (next(3) == 0).then(|| [0.3, 0.5, 0.01].map(|k| k * (1 + next(3)) as f32));
                    runs.push((a, b, constant));
                    a = b;
                }
                let fresh = |src: &[Vec<f32>; 3]| -> [Vec<f32>; 3] {
                    std::array::from_fn(|ch| {
                        let mut r = vec![f32::NAN; BoxKernel::ROW_OFFSET + n + BoxKernel::ROW_TAIL];
                        r[BoxKernel::ROW_OFFSET..BoxKernel::ROW_OFFSET + n]
                            .copy_from_slice(&src[ch]);
                        r
                    })
                };
                // the two passes, portable
                let mut rows = fresh(&src);
                let mut blurred: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; n]);
                {
                    let [r0, r1, r2] = &mut rows;
                    let [b0, b1, b2] = &mut blurred;
                    blur_pieces(
                        &kern,
                        [&mut r0[..], &mut r1[..], &mut r2[..]],
                        n,
                        &runs,
                        [&mut b0[..], &mut b1[..], &mut b2[..]],
                        None,
                    );
                }
                let mut want: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; n]);
                for (ch, want) in want.iter_mut().enumerate() {
                    let (s, noise) = (&blurred[ch], &noise[ch]);
                    crate::row::tone_runs(s, noise, &tone, want, &runs, ch, None);
                }
                // one pass
                let mut rows = fresh(&src);
                let mut got: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; n]);
                {
                    let [r0, r1, r2] = &mut rows;
                    let [g0, g1, g2] = &mut got;
                    blur_tone(
                        &kern,
                        [&mut r0[..], &mut r1[..], &mut r2[..]],
                        n,
                        &runs,
                        [&noise[0], &noise[1], &noise[2]],
                        &tone,
                        [&mut g0[..], &mut g1[..], &mut g2[..]],
                        simd,
                    );
                }
                for (ch, (got, want)) in got.iter().zip(&want).enumerate() {
                    for (x, (g, v)) in got.iter().zip(want).enumerate() {
                        assert_eq!(
                            g.to_bits(),
                            v.to_bits(),
                            "n {n} w {w} round {round} x {x} ch {ch}"
                        );
                    }
                }
            }
        }
    }

    /// Blurring three channels in pieces of every length, eight pixels at a time with the
    /// overshoot past a piece's end and the last group moved back, read in place from
    /// rows extended at their edges, gives every pixel of every piece in every channel the
    /// bits of blurring it alone; for kernels of every width the renderer unrolls and
    /// wider, with and without AVX2.
    #[test]
    fn pieces_blurred_eight_at_a_time_have_the_bits_of_one_pixel_alone() {
        let mut cases = vec![(208, 0.7), (208, 3.84), (37, 9.5), (7, 2.2), (320, 47.0)];
        cases.extend((1..=20).map(|k| (61, k as f64 * 0.93)));
        for (n, w) in cases {
            let src = [row(n, 7), row(n, 11), row(n, 2).into_iter().rev().collect()];
            let kern = BoxKernel::new(w).expect("few taps");
            for simd in simds() {
                for len in [1, 3, 8, 11, 30] {
                    let mut a = 0;
                    while a < n {
                        let b = (a + len).min(n);
                        let out = blurred(&kern, [&src[0], &src[1], &src[2]], &[(a, b)], simd);
                        for ch in 0..3 {
                            for (x, got) in out[ch].iter().enumerate().take(b).skip(a) {
                                let want = one_pixel(&kern, &src[ch], x);
                                assert_eq!(
                                    got.to_bits(),
                                    want.to_bits(),
                                    "n {n} w {w} {a}..{b} x {x} ch {ch} {simd:?}"
                                );
                            }
                        }
                        a = b + len / 2;
                    }
                }
            }
        }
    }
}
