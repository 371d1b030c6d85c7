//! Row kernels of the light model, written over structure-of-arrays rows (one `f32` slice
//! per channel) as plain loops without gathers or branches where possible, so that the
//! compiler vectorises them: the per-pixel ground illuminance, the tone mapping with noise,
//! and the BT.601 conversion into interleaved 8-bit pixels.
//!
//! Every kernel computes, per pixel, exactly the operations of the scalar formulation in
//! the crate's module doc, in the same order (bit-identical results); only the loop
//! structure differs.

use crate::light;

/// Per-row geometry of the pixel rays for the ground illuminance: the ray of column `u`
/// is `d0 − dl·u` (field frame, camera centre `c`), the illuminance at its ground point
/// `max(floor, a·x + b·y + c)` with `(x, y)` clamped to the carpet `±(hx, hy)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GroundRays {
    /// Ray of column 0.
    pub d0: [f32; 3],
    /// Change of the ray per column (subtracted).
    pub dl: [f32; 3],
    /// Camera centre.
    pub c: [f32; 3],
    /// Carpet half extents.
    pub half: [f32; 2],
    /// Linear illuminance coefficients `(a, b, c)` and the floor.
    pub lin: (f32, f32, f32, f32),
}

/// `x` clamped to `[lo, hi]` (as `f32::clamp` for every input, NaN included), written as
/// two selects so that loops over it vectorise.
#[inline(always)]
fn clampf(x: f32, lo: f32, hi: f32) -> f32 {
    let x = if x < lo { lo } else { x };
    if x > hi { hi } else { x }
}

/// `a.max(b)` for a non-NaN `b` (what `f32::max` returns for every `a`, NaN included).
#[inline(always)]
fn maxf(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// `v.clamp(0.0, 255.0) as u8` (truncation; NaN gives 0) without the saturating float to
/// integer conversion, which does not vectorise: after the clamp, `v + 2²³` holds
/// `round(v)` (ties to even) exactly in its low mantissa bits, one less where that rounded
/// up.
#[inline(always)]
fn trunc_byte(v: f32) -> u32 {
    const MAGIC: f32 = 8_388_608.0; // 2^23
    let v = maxf(v, 0.0); // NaN → 0
    let v = if v < 255.0 { v } else { 255.0 };
    let a = v + MAGIC;
    let up = u32::from(a - MAGIC > v);
    a.to_bits() - MAGIC.to_bits() - up
}

/// Pixels per chunk of the span kernels.
pub(crate) const LANES: usize = 8;

/// Padding the light kernels' row buffers need past the row's last pixel: they fill a span
/// rounded up to whole chunks ([`padded`]).
pub(crate) const SPAN_PAD: usize = LANES;

/// The pixels the light kernels fill for the span `a..b`: from `a`, the span's length
/// rounded up to a multiple of [`LANES`], so that the compiler's vector loop covers it
/// whole and its scalar tail never runs. The pixels past `b` get their own light of the
/// kernel's surface; the caller fills the runs of a row from its left, each over what the
/// one before it wrote past its end.
#[inline(always)]
fn padded(a: usize, b: usize) -> core::ops::Range<usize> {
    a..a + b.saturating_sub(a).next_multiple_of(LANES)
}

/// Column `a` as the light kernels count it: an `i32` (a row is narrower than 2²⁴ pixels,
/// so that every column and its `f32` are exact, as from a `u32`; the signed conversion
/// is one vector instruction, the unsigned one six).
#[inline(always)]
fn column(a: usize) -> i32 {
    a.min(1 << 24) as i32
}

/// Fills pixels `a..b` of the rows `r`, `g`, `b` with the surface signal `s` times the
/// illuminance at each pixel's ground point (far along the ray at or above the horizon);
/// also the pixels up to [`padded`]'s end, so the rows must hold `b + SPAN_PAD` pixels.
#[inline(always)]
pub(crate) fn ground_light(
    rays: &GroundRays,
    a: usize,
    b: usize,
    s: [f32; 3],
    r: &mut [f32],
    g: &mut [f32],
    bl: &mut [f32],
) {
    let p = padded(a, b);
    let (r, g, bl) = (&mut r[p.clone()], &mut g[p.clone()], &mut bl[p]);
    let n = r.len().min(g.len()).min(bl.len());
    let (r, g, bl) = (&mut r[..n], &mut g[..n], &mut bl[..n]);
    let base = column(a);
    for i in 0..n {
        let e = ground_illuminance(rays, (base + i as i32) as f32);
        r[i] = s[0] * e;
        g[i] = s[1] * e;
        bl[i] = s[2] * e;
    }
}

/// The illuminance at the ground point of column `u`'s ray (far along it at or above the
/// horizon), clamped to the carpet: the one formula of [`ground_light`] and [`mix`].
#[inline(always)]
fn ground_illuminance(rays: &GroundRays, u: f32) -> f32 {
    let [d0x, d0y, d0z] = rays.d0;
    let [dlx, dly, dlz] = rays.dl;
    let [cx, cy, cz] = rays.c;
    let [hx, hy] = rays.half;
    let (ga, gb, gc, gfloor) = rays.lin;
    let dx = d0x - dlx * u;
    let dy = d0y - dly * u;
    let dz = d0z - dlz * u;
    let t = if dz < -1e-6 { -cz / dz } else { 1e6 };
    let x = clampf(cx + dx * t, -hx, hx);
    let y = clampf(cy + dy * t, -hy, hy);
    maxf(ga * x + gb * y + gc, gfloor)
}

/// The vector unit the row kernels use beyond what the compiler emits from plain loops:
/// on x86-64 with AVX2 the `pulp` token of [`crate::Renderer::shade_rows`] (its in-register
/// permute serves the tone LUT's window look-up); elsewhere there is none.
#[cfg(target_arch = "x86_64")]
pub(crate) type Simd = pulp::x86::V3;
/// The vector unit the row kernels use beyond plain loops: none on this architecture.
#[cfg(not(target_arch = "x86_64"))]
#[derive(Debug, Clone, Copy)]
pub(crate) enum Simd {}

/// Runs `op` in a function of its own compiled for AVX2 (`pulp`'s `vectorize`, called from
/// here, a function that is never inlined and has no target features, so that the
/// compiled operation cannot be inlined into its caller either): a row kernel's loop gets
/// the registers to itself, whatever the code around its call site.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
pub(crate) fn isolated<F: pulp::NullaryFnOnce>(simd: Simd, op: F) -> F::Output {
    simd.vectorize(op)
}

/// An upright face's light: the vertical plane through `q` along the horizontal unit
/// vector `axis`, and how far along it (from `q`) a lit point may lie.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlaneLight {
    /// A point of the plane (the object's base centre), field frame.
    pub q: [f32; 2],
    /// Horizontal unit vector along the plane.
    pub axis: [f32; 2],
    /// Half width: the lit point stays within this distance of `q`.
    pub half: f32,
}

/// Fills pixels `a..b` of the rows `r`, `g`, `b` with the surface signal `s` times the
/// illuminance where each pixel's ray meets the face's plane `pl` (the point moved along
/// the plane to within `pl.half` of `pl.q`; a ray parallel to the plane or meeting it
/// behind the camera: at `pl.q`), clamped to the carpet; also the pixels up to
/// [`padded`]'s end, as [`ground_light`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plane_light(
    rays: &GroundRays,
    pl: &PlaneLight,
    a: usize,
    b: usize,
    s: [f32; 3],
    r: &mut [f32],
    g: &mut [f32],
    bl: &mut [f32],
) {
    let [d0x, d0y, _] = rays.d0;
    let [dlx, dly, _] = rays.dl;
    let [cx, cy, _] = rays.c;
    let [hx, hy] = rays.half;
    let (ga, gb, gc, gfloor) = rays.lin;
    let [qx, qy] = pl.q;
    let [ax, ay] = pl.axis;
    let (nx, ny) = (-ay, ax);
    // the plane: n · (p − q) = 0; the ray c + t·d meets it at t = n · (q − c) / (n · d)
    let k = nx * (qx - cx) + ny * (qy - cy);
    let half = pl.half;
    let p = padded(a, b);
    let (r, g, bl) = (&mut r[p.clone()], &mut g[p.clone()], &mut bl[p]);
    let n = r.len().min(g.len()).min(bl.len());
    let (r, g, bl) = (&mut r[..n], &mut g[..n], &mut bl[..n]);
    let base = column(a);
    for i in 0..n {
        let u = (base + i as i32) as f32;
        let dx = d0x - dlx * u;
        let dy = d0y - dly * u;
        let den = nx * dx + ny * dy;
        let t = k / den;
        let along = ax * (cx + dx * t - qx) + ay * (cy + dy * t - qy);
        // t > 0 is false for NaN (a parallel ray through q) as for a hit behind
        let along = if t > 0.0 && t < 1e6 { along } else { 0.0 };
        let along = clampf(along, -half, half);
        let x = clampf(qx + ax * along, -hx, hx);
        let y = clampf(qy + ay * along, -hy, hy);
        let e = maxf(ga * x + gb * y + gc, gfloor);
        r[i] = s[0] * e;
        g[i] = s[1] * e;
        bl[i] = s[2] * e;
    }
}

/// Fills pixels `a..b` of the rows `r`, `g`, `b` with the mix of the ground signal `su`
/// and the lines' `sl` by each pixel's line coverage `cov` (255 = all line), then
/// multiplies them by the illuminance at each pixel's ground point where `rays` is given;
/// also the pixels up to [`padded`]'s end, as [`ground_light`] (from `cov` there, which
/// must hold `b + SPAN_PAD` pixels too).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn mix(
    su: [f32; 3],
    sl: [f32; 3],
    cov: &[u8],
    rays: Option<&GroundRays>,
    a: usize,
    b: usize,
    r: &mut [f32],
    g: &mut [f32],
    bl: &mut [f32],
) {
    let p = padded(a, b);
    let (cov, r, g, bl) = (
        &cov[p.clone()],
        &mut r[p.clone()],
        &mut g[p.clone()],
        &mut bl[p],
    );
    let n = cov.len().min(r.len()).min(g.len()).min(bl.len());
    let (cov, r, g, bl) = (&cov[..n], &mut r[..n], &mut g[..n], &mut bl[..n]);
    let d = [sl[0] - su[0], sl[1] - su[1], sl[2] - su[2]];
    for i in 0..n {
        let t = f32::from(cov[i]) * (1.0 / 255.0);
        r[i] = su[0] + d[0] * t;
        g[i] = su[1] + d[1] * t;
        bl[i] = su[2] + d[2] * t;
    }
    if let Some(rays) = rays {
        let base = column(a);
        for i in 0..n {
            let e = ground_illuminance(rays, (base + i as i32) as f32);
            r[i] *= e;
            g[i] *= e;
            bl[i] *= e;
        }
    }
}

/// Tone mapping with noise for one channel of constant signal `s`: [`tone_row`] with one
/// LUT read for the whole run (the same bits as one read per pixel). With `simd`, eight
/// pixels at a time where the run has eight, the last chunk moved back to end with the
/// run (it recomputes pixels of the run); else, and in a shorter run, one pixel at a time.
#[inline(always)]
pub(crate) fn tone_const(
    s: f32,
    noise: &[f32],
    tone: &light::ToneLut,
    out: &mut [f32],
    simd: Option<Simd>,
) {
    let i = light::lut_index(s);
    let (gv, gs) = (tone.v[i], tone.s[i]);
    let n = noise.len().min(out.len());
    let (noise, out) = (&noise[..n], &mut out[..n]);
    match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) if n >= LANES => {
            let m = n - n % LANES;
            for (n8, o8) in noise[..m]
                .chunks_exact(LANES)
                .zip(out[..m].chunks_exact_mut(LANES))
            {
                tone_const_chunk(simd, gv, gs, n8, o8);
            }
            if m < n {
                let r = n - LANES..n;
                tone_const_chunk(simd, gv, gs, &noise[r.clone()], &mut out[r]);
            }
        }
        _ => {
            for (o, &n) in out.iter_mut().zip(noise) {
                *o = clampf(gv + gs * n, 0.0, 1.0);
            }
        }
    }
}

/// Eight pixels of [`tone_const`] in AVX2 registers: `clampf(gv + gs · n, 0, 1)` with the
/// clamps as [`tone_chunk`] does them.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn tone_const_chunk(simd: Simd, gv: f32, gs: f32, n8: &[f32], o8: &mut [f32]) {
    use core::arch::x86_64::__m256;
    let (Ok(n8), Ok(o8)) = (<&[f32; 8]>::try_from(n8), <&mut [f32; 8]>::try_from(o8)) else {
        return;
    };
    let avx = simd.avx;
    let n: __m256 = pulp::cast(*n8);
    let x = avx._mm256_add_ps(
        avx._mm256_set1_ps(gv),
        avx._mm256_mul_ps(avx._mm256_set1_ps(gs), n),
    );
    let x = avx._mm256_max_ps(avx._mm256_set1_ps(0.0), x);
    let x = avx._mm256_min_ps(avx._mm256_set1_ps(1.0), x);
    *o8 = pulp::cast(x);
}

/// Tone mapping with noise of the pixels `a..b` of one channel's row `s` into `out`
/// (with the row's `noise`): [`tone_row`]'s bits, with `simd` eight pixels at a time
/// ([`tone_chunk`]) over the whole span, its last chunk moved back to end at `b` where
/// the span has eight pixels, else the one chunk from `a`, or, where that would pass the
/// row's end, the row's last eight pixels. So it may also write up to seven pixels of
/// `out` on either side of the span (within the row) with the tone mapping of `s` there:
/// the caller tones the spans of a row in order from its left and the runs of constant
/// signal (which [`tone_const`] gives the same bits) after them, so that every pixel ends
/// up with its own value. Without `simd` (or in a row narrower than eight): [`tone_row`]
/// over the span alone.
#[inline(always)]
pub(crate) fn tone_span(
    s: &[f32],
    noise: &[f32],
    tone: &light::ToneLut,
    out: &mut [f32],
    (a, b): (usize, usize),
    simd: Option<Simd>,
) {
    let n = s.len().min(noise.len()).min(out.len());
    let b = b.min(n);
    if a >= b {
        return;
    }
    match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) if n >= LANES => {
            let m = (b - a) - (b - a) % LANES;
            let r = a..a + m;
            let chunks = s[r.clone()]
                .chunks_exact(LANES)
                .zip(noise[r.clone()].chunks_exact(LANES))
                .zip(out[r].chunks_exact_mut(LANES));
            for ((s8, n8), o8) in chunks {
                tone_chunk(simd, s8, n8, tone, o8);
            }
            if a + m < b {
                // the tail: the span's last eight pixels, or in a span shorter than that,
                // eight from its start or ending at the row's end
                let x = if m > 0 { b - LANES } else { a.min(n - LANES) };
                let r = x..x + LANES;
                tone_chunk(simd, &s[r.clone()], &noise[r.clone()], tone, &mut out[r]);
            }
        }
        _ => tone_row(&s[a..b], &noise[a..b], tone, &mut out[a..b], simd),
    }
}

/// A run of one surface in a row: pixels `a..b` and, where it is constant, its signal per
/// channel.
pub(crate) type Run = (usize, usize, Option<[f32; 3]>);

/// Tone mapping with noise of channel `ch` of a row of runs (consecutive, from the row's
/// left) into `out`: `s` the row's signal (read only where a run is not constant). The
/// runs of non-constant signal first, neighbouring ones as one span of [`tone_span`], from
/// the row's left (a span may rewrite up to seven pixels on either side: those of spans
/// before it with their own bits, those of constant runs with whatever `s` holds there),
/// then every constant run with [`tone_const`] over them: every pixel gets the bits of
/// [`tone_row`] on it alone.
#[inline(always)]
pub(crate) fn tone_runs(
    s: &[f32],
    noise: &[f32],
    tone: &light::ToneLut,
    out: &mut [f32],
    runs: &[Run],
    ch: usize,
    simd: Option<Simd>,
) {
    let mut span: Option<(usize, usize)> = None;
    for &(a, b, constant) in runs {
        match (constant, span) {
            (None, Some((sa, sb))) if sb == a => span = Some((sa, b)),
            (None, _) => {
                if let Some(sp) = span {
                    tone_span(s, noise, tone, out, sp, simd);
                }
                span = Some((a, b));
            }
            (Some(_), _) => {}
        }
    }
    if let Some(sp) = span {
        tone_span(s, noise, tone, out, sp, simd);
    }
    for &(a, b, constant) in runs {
        if let (Some(k), Some(n), Some(o)) = (constant, noise.get(a..b), out.get_mut(a..b)) {
            tone_const(k[ch.min(2)], n, tone, o, simd);
        }
    }
}

/// Tone mapping with noise of the three channels of a row: `s` the signal rows, `noise`
/// their noise, `out` the gamma rows; with `runs`, [`tone_runs`] over them, else
/// [`tone_row`] over the whole rows. With `simd`, in a function of its own compiled for
/// AVX2 ([`isolated`]).
#[inline(always)]
pub(crate) fn tone_rows(
    s: [&[f32]; 3],
    noise: [&[f32]; 3],
    tone: &light::ToneLut,
    out: [&mut [f32]; 3],
    runs: Option<&[Run]>,
    simd: Option<Simd>,
) {
    let op = ToneRows {
        s,
        noise,
        tone,
        out,
        runs,
        simd,
    };
    match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) => isolated(simd, op),
        #[cfg(not(target_arch = "x86_64"))]
        Some(never) => match never {},
        None => pulp::NullaryFnOnce::call(op),
    }
}

/// [`tone_rows`] as an operation for [`isolated`].
struct ToneRows<'a> {
    s: [&'a [f32]; 3],
    noise: [&'a [f32]; 3],
    tone: &'a light::ToneLut,
    out: [&'a mut [f32]; 3],
    runs: Option<&'a [Run]>,
    simd: Option<Simd>,
}

impl pulp::NullaryFnOnce for ToneRows<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let ToneRows {
            s,
            noise,
            tone,
            out,
            runs,
            simd,
        } = self;
        for (ch, ((s, noise), out)) in s.into_iter().zip(noise).zip(out).enumerate() {
            match runs {
                Some(runs) => tone_runs(s, noise, tone, out, runs, ch, simd),
                None => tone_row(s, noise, tone, out, simd),
            }
        }
    }
}

/// The LUT entries of eight bin indices (each `< LUT_SIZE`), one read per index and table
/// (the index masked to the table's power-of-two size, which keeps every index below it
/// and needs no bounds check).
#[inline(always)]
fn lut_scalar(idx: &[u32; 8], tone: &light::ToneLut) -> ([f32; 8], [f32; 8]) {
    let (mut v, mut s) = ([0.0f32; 8], [0.0f32; 8]);
    for ((v, s), &i) in v.iter_mut().zip(&mut s).zip(idx) {
        let i = i as usize & (light::LUT_SIZE - 1);
        *v = tone.v[i];
        *s = tone.s[i];
    }
    (v, s)
}

/// Eight pixels of [`tone_row`] in AVX2 registers: the bin indices as [`light::lut_index`]
/// computes them (the same selects, as `max`/`min` with the operands in the order that
/// keeps its results for NaN and −0.0), the table reads as one window of eight neighbouring
/// entries per table permuted in registers where every index lies in the window that
/// starts at the smaller of the first and the last index (in a row of slowly varying
/// signal, the common case), else one scalar read per index, and the noise and clamps
/// as `clampf` does them (`max(0, x)` keeps x for NaN and −0.0 as `x < 0 ? 0 : x` does).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn tone_chunk(simd: Simd, s8: &[f32], n8: &[f32], tone: &light::ToneLut, o8: &mut [f32]) {
    let (Ok(s8), Ok(n8), Ok(o8)) = (
        <&[f32; 8]>::try_from(s8),
        <&[f32; 8]>::try_from(n8),
        <&mut [f32; 8]>::try_from(o8),
    ) else {
        return;
    };
    tone8(simd, s8, n8, tone, o8);
}

/// [`tone_chunk`] of eight pixels as arrays.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn tone8(
    simd: Simd,
    s8: &[f32; 8],
    n8: &[f32; 8],
    tone: &light::ToneLut,
    o8: &mut [f32; 8],
) {
    use core::arch::x86_64::{__m256, __m256i};
    let (avx, avx2) = (simd.avx, simd.avx2);
    let s: __m256 = pulp::cast(*s8);
    let s = avx._mm256_max_ps(s, avx._mm256_set1_ps(light::LUT_FLOOR));
    let s = avx._mm256_min_ps(s, avx._mm256_set1_ps(1.0));
    let bits = avx2._mm256_srli_epi32::<{ light::LUT_SHIFT as i32 }>(avx._mm256_castps_si256(s));
    // the clamped signal's bin is in 0..LUT_LEN already: lut_index's mask (< LUT_SIZE)
    // changes nothing here
    let idx = avx2._mm256_sub_epi32(bits, avx._mm256_set1_epi32(light::LUT_OFFSET as i32));
    // the smaller of the first and the last index, in lane 0 (then in every lane)
    let last = avx2._mm256_permutevar8x32_epi32(idx, avx._mm256_set1_epi32(7));
    let low = avx2._mm256_min_epu32(idx, last);
    let base = avx2._mm256_cvtsi256_si32(low) as u32;
    let rel: __m256i = avx2._mm256_sub_epi32(
        idx,
        avx2._mm256_broadcastd_epi32(avx._mm256_castsi256_si128(low)),
    );
    // every lane in 0..8: no bit above the lowest three (a negative lane has them all);
    // base < LUT_SIZE (the mask changes nothing but shows it), so the window lies in the
    // tables (TONE_LEN = LUT_SIZE + 8)
    let b = base as usize & (light::LUT_SIZE - 1);
    let window = (avx._mm256_testz_si256(rel, avx._mm256_set1_epi32(!7)) != 0)
        .then(|| {
            let wv: [f32; 8] = tone.v.get(b..b + 8)?.try_into().ok()?;
            let ws: [f32; 8] = tone.s.get(b..b + 8)?.try_into().ok()?;
            Some((wv, ws))
        })
        .flatten();
    let (gv, gs): (__m256, __m256) = match window {
        Some((wv, ws)) => (
            avx2._mm256_permutevar8x32_ps(pulp::cast(wv), rel),
            avx2._mm256_permutevar8x32_ps(pulp::cast(ws), rel),
        ),
        None => {
            let (v, s) = lut_scalar(&pulp::cast(idx), tone);
            (pulp::cast(v), pulp::cast(s))
        }
    };
    let x = avx._mm256_add_ps(gv, avx._mm256_mul_ps(gs, pulp::cast(*n8)));
    let x = avx._mm256_max_ps(avx._mm256_set1_ps(0.0), x);
    let x = avx._mm256_min_ps(avx._mm256_set1_ps(1.0), x);
    *o8 = pulp::cast(x);
}

/// Tone mapping with noise for one channel: `clamp(Γ(s) + σ_Γ(s) · n, 0, 1)` with `Γ`, `σ_Γ`
/// from the LUT bin of `clamp(s, 0, 1)`. Eight pixels at a time: the bin indices and the
/// arithmetic are vector operations; the table reads are one window of eight entries per
/// table where the eight bins fall into one (with `simd`), else scalar.
#[inline(always)]
pub(crate) fn tone_row(
    s: &[f32],
    noise: &[f32],
    tone: &light::ToneLut,
    out: &mut [f32],
    simd: Option<Simd>,
) {
    let n = s.len().min(noise.len()).min(out.len());
    let (s, noise, out) = (&s[..n], &noise[..n], &mut out[..n]);
    let one = |s: f32, n: f32| {
        let i = light::lut_index(s);
        clampf(tone.v[i] + tone.s[i] * n, 0.0, 1.0)
    };
    let mut sc = s.chunks_exact(8);
    let mut nc = noise.chunks_exact(8);
    let mut oc = out.chunks_exact_mut(8);
    for ((s8, n8), o8) in (&mut sc).zip(&mut nc).zip(&mut oc) {
        match simd {
            #[cfg(target_arch = "x86_64")]
            Some(simd) => tone_chunk(simd, s8, n8, tone, o8),
            #[cfg(not(target_arch = "x86_64"))]
            Some(never) => match never {},
            None => {
                let mut idx = [0u32; 8];
                for (i, &s) in idx.iter_mut().zip(s8) {
                    *i = light::lut_index(s) as u32;
                }
                let (gv, gs) = lut_scalar(&idx, tone);
                for (((o, &v), &sg), &n) in o8.iter_mut().zip(&gv).zip(&gs).zip(n8) {
                    *o = clampf(v + sg * n, 0.0, 1.0);
                }
            }
        }
    }
    for ((o, &s), &n) in oc
        .into_remainder()
        .iter_mut()
        .zip(sc.remainder())
        .zip(nc.remainder())
    {
        *o = one(s, n);
    }
}

/// The affine rows of the BT.601 conversion of [`convert_row`] (luma, Cb, Cr), each
/// `[r, g, b, offset]` with the rounding offset (+0.5) folded in.
#[inline(always)]
fn bt601_rows(cs: camera::ColourSpace) -> [[f32; 4]; 3] {
    let (ys, cs_, y0) = match cs {
        camera::ColourSpace::YCbCr => (219.0f32, 224.0f32, 16.0f32),
        camera::ColourSpace::Yuv => (255.0, 255.0, 0.0),
    };
    const KR: f32 = 0.299;
    const KG: f32 = 0.587;
    const KB: f32 = 0.114;
    const PB: f32 = 0.564_334_1;
    const PR: f32 = 0.713_266_3;
    [
        [ys * KR, ys * KG, ys * KB, y0 + 0.5],
        [-cs_ * PB * KR, -cs_ * PB * KG, cs_ * PB * (1.0 - KB), 128.5],
        [cs_ * PR * (1.0 - KR), -cs_ * PR * KG, -cs_ * PR * KB, 128.5],
    ]
}

/// Eight pixels of [`convert_row`] in AVX2 registers: per channel the affine map in the
/// scalar loop's order (`((m0·r + m1·g) + m2·b) + m3`), the clamp to `[0, 255]` as
/// [`trunc_byte`] does it (`max(v, 0)` sends NaN and −0.0 to 0 as `v > 0 ? v : 0` does,
/// `min(v, 255)` is `v < 255 ? v : 255`), the truncation by the truncating convert (exact
/// on `[0, 255]`), and the three bytes of each pixel moved together by one byte shuffle
/// and one permute into the 24 bytes of `o24`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn convert_chunk(
    simd: Simd,
    m: &[[f32; 4]; 3],
    r8: &[f32],
    g8: &[f32],
    b8: &[f32],
    o24: &mut [u8],
) {
    use core::arch::x86_64::__m256;
    let (Ok(r8), Ok(g8), Ok(b8), Ok(o24)) = (
        <&[f32; 8]>::try_from(r8),
        <&[f32; 8]>::try_from(g8),
        <&[f32; 8]>::try_from(b8),
        <&mut [u8; 24]>::try_from(o24),
    ) else {
        return;
    };
    let (avx, avx2) = (simd.avx, simd.avx2);
    let (r, g, b): (__m256, __m256, __m256) = (pulp::cast(*r8), pulp::cast(*g8), pulp::cast(*b8));
    let y = bt601_chunk(simd, &m[0], r, g, b);
    let cb = bt601_chunk(simd, &m[1], r, g, b);
    let cr = bt601_chunk(simd, &m[2], r, g, b);
    let packed = avx2._mm256_or_si256(
        avx2._mm256_or_si256(y, avx2._mm256_slli_epi32::<8>(cb)),
        avx2._mm256_slli_epi32::<16>(cr),
    );
    // per 128-bit lane: the low three bytes of its four pixels into its first 12 bytes
    const Z: i8 = -128;
    let shuffle = avx._mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, Z, Z, Z, Z, //
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, Z, Z, Z, Z,
    );
    let bytes = avx2._mm256_shuffle_epi8(packed, shuffle);
    // the two lanes' 12 bytes next to each other
    let bytes =
        avx2._mm256_permutevar8x32_epi32(bytes, avx._mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7));
    let all: [u8; 32] = pulp::cast(bytes);
    o24.copy_from_slice(&all[..24]);
}

/// The whole chunks of [`convert_row`] as a call of their own (`pulp`'s `vectorize`).
#[cfg(target_arch = "x86_64")]
struct ConvertChunks<'a> {
    simd: Simd,
    m: [[f32; 4]; 3],
    rgb: [&'a [f32]; 3],
    out: &'a mut [u8],
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for ConvertChunks<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let ConvertChunks {
            simd,
            m,
            rgb: [r, g, b],
            out,
        } = self;
        let chunks = r
            .chunks_exact(8)
            .zip(g.chunks_exact(8))
            .zip(b.chunks_exact(8))
            .zip(out.chunks_exact_mut(24));
        for (((r8, g8), b8), o24) in chunks {
            convert_chunk(simd, &m, r8, g8, b8, o24);
        }
    }
}

/// One channel of [`convert_chunk`]: the affine map `m` of eight pixels, clamped to
/// `[0, 255]` and truncated to integers.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn bt601_chunk(
    simd: Simd,
    m: &[f32; 4],
    r: core::arch::x86_64::__m256,
    g: core::arch::x86_64::__m256,
    b: core::arch::x86_64::__m256,
) -> core::arch::x86_64::__m256i {
    let avx = simd.avx;
    let v = avx._mm256_add_ps(
        avx._mm256_mul_ps(avx._mm256_set1_ps(m[0]), r),
        avx._mm256_mul_ps(avx._mm256_set1_ps(m[1]), g),
    );
    let v = avx._mm256_add_ps(v, avx._mm256_mul_ps(avx._mm256_set1_ps(m[2]), b));
    let v = avx._mm256_add_ps(v, avx._mm256_set1_ps(m[3]));
    let v = avx._mm256_max_ps(v, avx._mm256_set1_ps(0.0));
    let v = avx._mm256_min_ps(v, avx._mm256_set1_ps(255.0));
    avx._mm256_cvttps_epi32(v)
}

/// BT.601 conversion of one row of gamma-encoded R'G'B' in `[0, 1]` into interleaved
/// 8-bit channels: the matrix and ranges of [`camera::ColourSpace::from_rgb`], written as
/// one affine map per channel over structure-of-arrays input. `packed` is scratch of the
/// row's length (the three bytes of each pixel packed into a `u32`). With `simd`, eight
/// pixels at a time in AVX2 registers ([`convert_chunk`], the same bits), the rest as
/// without.
#[inline(always)]
pub(crate) fn convert_row(
    cs: camera::ColourSpace,
    r: &[f32],
    g: &[f32],
    b: &[f32],
    packed: &mut [u32],
    out: &mut [u8],
    simd: Option<Simd>,
) {
    let [my, mb, mr] = bt601_rows(cs);
    let q = |v: f32| trunc_byte(v);
    let n = r
        .len()
        .min(g.len())
        .min(b.len())
        .min(packed.len())
        .min(out.len() / 3);
    let (r, g, b, packed, out) = (
        &r[..n],
        &g[..n],
        &b[..n],
        &mut packed[..n],
        &mut out[..3 * n],
    );
    let done = match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) => {
            simd.vectorize(ConvertChunks {
                simd,
                m: [my, mb, mr],
                rgb: [r, g, b],
                out,
            });
            n - n % 8
        }
        #[cfg(not(target_arch = "x86_64"))]
        Some(never) => match never {},
        None => 0,
    };
    let (r, g, b, packed, out) = (
        &r[done..],
        &g[done..],
        &b[done..],
        &mut packed[done..],
        &mut out[3 * done..],
    );
    for i in 0..r.len() {
        let (r, g, b) = (r[i], g[i], b[i]);
        let y = q(my[0] * r + my[1] * g + my[2] * b + my[3]);
        let cb = q(mb[0] * r + mb[1] * g + mb[2] * b + mb[3]);
        let cr = q(mr[0] * r + mr[1] * g + mr[2] * b + mr[3]);
        packed[i] = y | (cb << 8) | (cr << 16);
    }
    // four pixels (their low three bytes) into three little-endian words, then the rest
    // one pixel at a time
    let mut oc = out.chunks_exact_mut(12);
    let mut pc = packed.chunks_exact(4);
    for (o, p) in (&mut oc).zip(&mut pc) {
        let words = [
            p[0] | (p[1] << 24),
            (p[1] >> 8) | (p[2] << 16),
            (p[2] >> 16) | (p[3] << 8),
        ];
        for (o, w) in o.chunks_exact_mut(4).zip(words) {
            o.copy_from_slice(&w.to_le_bytes());
        }
    }
    for (o, &p) in oc.into_remainder().chunks_exact_mut(3).zip(pc.remainder()) {
        o.copy_from_slice(&p.to_le_bytes()[..3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values around every integer and half-integer of the byte range, the clamps' edges,
    /// NaN and infinities.
    fn probes() -> Vec<f32> {
        let mut v = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            1e-30,
            -1e-30,
        ];
        for k in -2..260 {
            for base in [k as f32, k as f32 + 0.5] {
                v.push(base);
                v.push(f32::from_bits(base.to_bits().wrapping_add(1)));
                v.push(f32::from_bits(base.to_bits().wrapping_sub(1)));
            }
        }
        v.extend((0..100_000).map(|i| i as f32 * 0.002_611 - 3.0));
        v
    }

    /// A small deterministic generator for the tests' rows (xorshift64*).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() >> 33) as usize % n.max(1)
        }
        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Consecutive runs from 0 to `w`, each 1 to `max` pixels long.
    fn partition(rng: &mut Lcg, w: usize, max: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut a = 0;
        while a < w {
            let b = (a + 1 + rng.below(max)).min(w);
            out.push((a, b));
            a = b;
        }
        out
    }

    /// The light kernels count columns as `i32`: every column of a row (below 2²⁴) has the
    /// same `f32` as from the `u32` they were counted as before.
    #[test]
    fn signed_columns_convert_as_unsigned_ones() {
        for u in 0..=(1u32 << 24) {
            let c = column(u as usize);
            assert_eq!((c as f32).to_bits(), (u as f32).to_bits(), "{u}");
        }
    }

    /// A frame's ray geometry with a light gradient, for the light kernels.
    fn rays() -> GroundRays {
        GroundRays {
            d0: [0.93, 0.41, -0.12],
            dl: [0.0011, -0.0047, -0.0003],
            c: [-2.0, 0.8, 0.27],
            half: [2.7, 1.8],
            lin: (0.041, 0.033, 1.0, 0.05),
        }
    }

    /// The light kernels fill a span rounded up to whole chunks: a row's runs filled from
    /// its left, each over what the one before it wrote past its end, leave every pixel
    /// with the bits of its own run's kernel on that pixel alone; in rows of every width
    /// around a chunk's, with runs of every kind and length.
    #[test]
    fn light_spans_filled_in_order_have_each_pixel_s_own_bits() {
        let rays = rays();
        let pl = PlaneLight {
            q: [-1.1, 0.55],
            axis: [0.6, -0.8],
            half: 0.12,
        };
        let (su, sl) = ([0.11f32, 0.31, 0.07], [0.62f32, 0.6, 0.58]);
        let mut rng = Lcg(0x5EED_1234_5678_9ABC);
        // kind 0: ground, 1: plane, 2: mix, 3: mix times the ground light, 4: constant
        // (writes nothing, as in an unblurred row)
        let fill = |kind: usize, a: usize, b: usize, cov: &[u8], rows: &mut [Vec<f32>; 3]| {
            let [r, g, bl] = rows;
            match kind {
                0 => ground_light(&rays, a, b, su, r, g, bl),
                1 => plane_light(&rays, &pl, a, b, su, r, g, bl),
                2 => mix(su, sl, cov, None, a, b, r, g, bl),
                3 => mix(su, sl, cov, Some(&rays), a, b, r, g, bl),
                _ => {}
            }
        };
        for w in [1, 7, 8, 9, 13, 16, 17, 208, 320] {
            for round in 0..20 {
                let runs = partition(&mut rng, w, if round % 2 == 0 { 5 } else { 40 });
                let kinds: Vec<usize> = runs.iter().map(|_| rng.below(5)).collect();
                let mut cov = vec![0u8; w + SPAN_PAD];
                for c in cov.iter_mut().take(w) {
                    *c = rng.below(256) as u8;
                }
                let mut rows: [Vec<f32>; 3] = std::array::from_fn(|_| vec![f32::NAN; w + SPAN_PAD]);
                for (&(a, b), &kind) in runs.iter().zip(&kinds) {
                    fill(kind, a, b, &cov, &mut rows);
                }
                for (&(a, b), &kind) in runs.iter().zip(&kinds) {
                    if kind == 4 {
                        continue;
                    }
                    for u in a..b {
                        let mut alone: [Vec<f32>; 3] =
                            std::array::from_fn(|_| vec![f32::NAN; w + SPAN_PAD]);
                        fill(kind, u, u + 1, &cov, &mut alone);
                        for ch in 0..3 {
                            assert_eq!(
                                rows[ch][u].to_bits(),
                                alone[ch][u].to_bits(),
                                "w {w} kind {kind} run {a}..{b} pixel {u} channel {ch}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The tone mapping of a row of runs, its spans of non-constant signal eight pixels
    /// at a time with tails that reach into their neighbours and its constant runs over
    /// them, gives every pixel the bits of [`tone_row`] on that pixel alone (without the
    /// vector unit), whatever the signal row holds at the constant runs (NaN, huge,
    /// negative); in rows of every width around a chunk's, with and without AVX2.
    #[test]
    fn tone_runs_give_every_pixel_the_bits_of_tone_row_alone() {
        let mut tone = light::ToneLut::new();
        light::tone_lut(&mut tone, 0.01, 0.004, 1.0);
        let mut rng = Lcg(0xC0FF_EE00_D15E_A5E5);
        #[cfg(target_arch = "x86_64")]
        let simds = [None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        let simds: [Option<Simd>; 1] = [None];
        let garbage = [f32::NAN, 1e30, -5.0, f32::INFINITY, -0.0];
        for w in [1, 7, 8, 9, 15, 16, 23, 208, 320] {
            for round in 0..30 {
                let max = [3, 9, 40][round % 3];
                let runs: Vec<Run> = partition(&mut rng, w, max)
                    .into_iter()
                    .map(|(a, b)| {
                        let k = [rng.unit() * 1.2 - 0.1, rng.unit(), rng.unit() * 0.01];
                        (a, b, (rng.below(3) == 0).then_some(k))
                    })
                    .collect();
                let mut s = vec![0.0f32; w];
                let slope = 0.002 * rng.unit();
                let base = rng.unit();
                for &(a, b, constant) in &runs {
                    for (u, v) in s.iter_mut().enumerate().take(b).skip(a) {
                        *v = match constant {
                            Some(_) => garbage[rng.below(garbage.len())],
                            // slow ramps (windows hit) and jumps (they miss)
                            None if round % 2 == 0 => base + slope * u as f32,
                            None => rng.unit() * 1.2 - 0.1,
                        };
                    }
                }
                let noise: Vec<f32> = (0..w).map(|_| rng.unit() * 6.0 - 3.0).collect();
                for simd in simds {
                    for ch in 0..3 {
                        let mut out = vec![f32::NAN; w];
                        tone_runs(&s, &noise, &tone, &mut out, &runs, ch, simd);
                        for &(a, b, constant) in &runs {
                            for u in a..b {
                                let sig = constant.map_or(s[u], |k| k[ch]);
                                let mut one = [0.0];
                                tone_row(&[sig], &noise[u..=u], &tone, &mut one, None);
                                assert_eq!(
                                    out[u].to_bits(),
                                    one[0].to_bits(),
                                    "w {w} round {round} run {a}..{b} pixel {u} ch {ch} {simd:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn trunc_byte_equals_the_saturating_cast_after_a_clamp() {
        for v in probes() {
            assert_eq!(trunc_byte(v), v.clamp(0.0, 255.0) as i32 as u32, "{v:e}");
        }
    }

    #[test]
    fn lut_index_equals_the_clamped_integer_formula() {
        // the formula the index had before it was made branch-free
        let reference = |s: f32| {
            let s = s.clamp(0.0, 1.0);
            let i = (s.to_bits() >> 16) as i32 - ((127 - 16) << 7) + 1;
            i.clamp(0, light::LUT_LEN as i32 - 1) as usize
        };
        // (−0.0 excepted: the old formula sent it to the white bin, see below)
        let probes = probes().into_iter().map(|v| v / 256.0);
        for v in probes.filter(|v| !v.is_nan() && v.to_bits() != (-0.0f32).to_bits()) {
            assert_eq!(light::lut_index(v), reference(v), "{v:e}");
        }
        for e in -30..2 {
            for m in [1.0f32, 1.3, 1.999] {
                let v = libm::ldexpf(m, e);
                assert_eq!(light::lut_index(v), reference(v), "{v:e}");
            }
        }
        assert_eq!(light::lut_index(f32::NAN), 0);
    }

    /// A signal of −0.0 is black: `f32::clamp` keeps −0.0, whose sign bit made the old
    /// integer formula read the white bin.
    #[test]
    fn negative_zero_signal_is_black() {
        assert_eq!(light::lut_index(-0.0), 0);
        assert_eq!(light::lut_index(0.0), 0);
    }

    /// The vector tone row (window look-ups where the CPU has AVX2, scalar reads
    /// elsewhere) gives the bits of its scalar tail, one pixel at a time, on a fast-varying
    /// signal (windows miss) and a slow ramp with its bin steps (windows hit).
    #[test]
    fn vector_tone_row_equals_its_scalar_tail() {
        let mut tone = light::ToneLut::new();
        light::tone_lut(&mut tone, 0.01, 0.004, 1.0);
        let fast: Vec<f32> = (0..203)
            .map(|i| libm::sinf(i as f32 * 0.37).abs() * 1.2 - 0.1)
            .collect();
        let slow: Vec<f32> = (0..203).map(|i| 0.02 + 0.0031 * i as f32).collect();
        let down: Vec<f32> = slow.iter().rev().copied().collect();
        let noise: Vec<f32> = (0..203).map(|i| libm::cosf(i as f32 * 1.7) * 2.0).collect();
        #[cfg(target_arch = "x86_64")]
        let simds = [None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        let simds: [Option<Simd>; 1] = [None];
        for simd in simds {
            for s in [&fast, &slow, &down] {
                let mut whole = vec![0.0; 203];
                tone_row(s, &noise, &tone, &mut whole, simd);
                // one pixel at a time: every call takes the scalar remainder path
                for i in 0..203 {
                    let mut one = [0.0];
                    tone_row(&s[i..=i], &noise[i..=i], &tone, &mut one, None);
                    assert_eq!(one[0].to_bits(), whole[i].to_bits(), "pixel {i}");
                }
            }
        }
    }

    /// The vector conversion (where the CPU has AVX2) gives the bytes of the scalar one on
    /// rows of every length around a chunk's, over values in and beyond `[0, 1]`, NaN and
    /// infinities included, in both colour spaces.
    #[test]
    fn vector_conversion_equals_the_scalar_one() {
        #[cfg(target_arch = "x86_64")]
        let Some(simd) = pulp::x86::V3::try_new() else {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        };
        #[cfg(not(target_arch = "x86_64"))]
        let simd: Simd = return;
        let probes = probes();
        let at = |k: usize| probes[k % probes.len()] / 255.0;
        for cs in [camera::ColourSpace::YCbCr, camera::ColourSpace::Yuv] {
            for n in [0, 1, 7, 8, 9, 15, 16, 17, 208, 333] {
                for start in (0..probes.len()).step_by(9_973) {
                    let r: Vec<f32> = (0..n).map(|i| at(start + i)).collect();
                    let g: Vec<f32> = (0..n).map(|i| at(start + 3 * i + 1)).collect();
                    let b: Vec<f32> = (0..n).map(|i| at(start + 7 * i + 2)).collect();
                    let mut packed = vec![0u32; n];
                    let (mut want, mut got) = (vec![0u8; 3 * n], vec![1u8; 3 * n]);
                    convert_row(cs, &r, &g, &b, &mut packed, &mut want, None);
                    convert_row(cs, &r, &g, &b, &mut packed, &mut got, Some(simd));
                    assert_eq!(want, got, "{cs:?}, {n} pixels from probe {start}");
                }
            }
        }
    }
}
