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

/// Fills `r`, `g`, `b` (columns `u0..u0 + r.len()`) with the surface signal `s` times the
/// illuminance at each pixel's ground point (far along the ray at or above the horizon).
#[inline(always)]
pub(crate) fn ground_light(
    rays: &GroundRays,
    u0: usize,
    s: [f32; 3],
    r: &mut [f32],
    g: &mut [f32],
    b: &mut [f32],
) {
    let n = r.len().min(g.len()).min(b.len());
    let (r, g, b) = (&mut r[..n], &mut g[..n], &mut b[..n]);
    let base = u0 as u32;
    for i in 0..n {
        let e = ground_illuminance(rays, (base + i as u32) as f32);
        r[i] = s[0] * e;
        g[i] = s[1] * e;
        b[i] = s[2] * e;
    }
}

/// The illuminance at the ground point of column `u`'s ray (far along it at or above the
/// horizon), clamped to the carpet: the one formula of [`ground_light`] and
/// [`ground_scale`].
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

/// Multiplies `r`, `g`, `b` (columns `u0..u0 + r.len()`) by the illuminance at each
/// pixel's ground point: [`ground_light`] over a per-pixel signal.
#[inline(always)]
pub(crate) fn ground_scale(
    rays: &GroundRays,
    u0: usize,
    r: &mut [f32],
    g: &mut [f32],
    b: &mut [f32],
) {
    let n = r.len().min(g.len()).min(b.len());
    let (r, g, b) = (&mut r[..n], &mut g[..n], &mut b[..n]);
    let base = u0 as u32;
    for i in 0..n {
        let e = ground_illuminance(rays, (base + i as u32) as f32);
        r[i] *= e;
        g[i] *= e;
        b[i] *= e;
    }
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

/// Fills `r`, `g`, `b` (columns `u0..u0 + r.len()`) with the surface signal `s` times the
/// illuminance where each pixel's ray meets the face's plane `pl` (the point moved along
/// the plane to within `pl.half` of `pl.q`; a ray parallel to the plane or meeting it
/// behind the camera: at `pl.q`), clamped to the carpet.
#[inline(always)]
pub(crate) fn plane_light(
    rays: &GroundRays,
    pl: &PlaneLight,
    u0: usize,
    s: [f32; 3],
    r: &mut [f32],
    g: &mut [f32],
    b: &mut [f32],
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
    let n = r.len().min(g.len()).min(b.len());
    let (r, g, b) = (&mut r[..n], &mut g[..n], &mut b[..n]);
    let base = u0 as u32;
    for i in 0..n {
        let u = (base + i as u32) as f32;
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
        b[i] = s[2] * e;
    }
}

/// Fills `r`, `g`, `b` with the mix of the ground signal `su` and the lines' `sl` by each
/// pixel's line coverage `cov` (255 = all line).
#[inline(always)]
pub(crate) fn mix(
    su: [f32; 3],
    sl: [f32; 3],
    cov: &[u8],
    r: &mut [f32],
    g: &mut [f32],
    b: &mut [f32],
) {
    let n = cov.len().min(r.len()).min(g.len()).min(b.len());
    let (cov, r, g, b) = (&cov[..n], &mut r[..n], &mut g[..n], &mut b[..n]);
    let d = [sl[0] - su[0], sl[1] - su[1], sl[2] - su[2]];
    for i in 0..n {
        let a = f32::from(cov[i]) * (1.0 / 255.0);
        r[i] = su[0] + d[0] * a;
        g[i] = su[1] + d[1] * a;
        b[i] = su[2] + d[2] * a;
    }
}

/// Tone mapping with noise for one channel of constant signal `s`: [`tone_row`] with one
/// LUT read for the whole run (the same bits as one read per pixel).
#[inline(always)]
pub(crate) fn tone_const(s: f32, noise: &[f32], tone: &light::ToneLut, out: &mut [f32]) {
    let i = light::lut_index(s);
    let (gv, gs) = (tone.v[i], tone.s[i]);
    for (o, &n) in out.iter_mut().zip(noise) {
        *o = clampf(gv + gs * n, 0.0, 1.0);
    }
}

/// The LUT entries of eight bin indices (each `< LUT_SIZE`), one read per index and table.
#[inline(always)]
fn lut_scalar(idx: &[u32; 8], tone: &light::ToneLut) -> ([f32; 8], [f32; 8]) {
    let (mut v, mut s) = ([0.0f32; 8], [0.0f32; 8]);
    for ((v, s), &i) in v.iter_mut().zip(&mut s).zip(idx) {
        *v = tone.v[i as usize];
        *s = tone.s[i as usize];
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
    use core::arch::x86_64::{__m256, __m256i};
    let (Ok(s8), Ok(n8), Ok(o8)) = (
        <&[f32; 8]>::try_from(s8),
        <&[f32; 8]>::try_from(n8),
        <&mut [f32; 8]>::try_from(o8),
    ) else {
        return;
    };
    let (avx, avx2) = (simd.avx, simd.avx2);
    let s: __m256 = pulp::cast(*s8);
    let s = avx._mm256_max_ps(s, avx._mm256_set1_ps(light::LUT_FLOOR));
    let s = avx._mm256_min_ps(s, avx._mm256_set1_ps(1.0));
    let bits = avx2._mm256_srli_epi32::<{ light::LUT_SHIFT as i32 }>(avx._mm256_castps_si256(s));
    let idx = avx2._mm256_and_si256(
        avx2._mm256_sub_epi32(bits, avx._mm256_set1_epi32(light::LUT_OFFSET as i32)),
        avx._mm256_set1_epi32((light::LUT_SIZE - 1) as i32),
    );
    let i0 = avx2._mm256_extract_epi32::<0>(idx) as u32;
    let i7 = avx2._mm256_extract_epi32::<7>(idx) as u32;
    let base = i0.min(i7);
    let rel: __m256i = avx2._mm256_sub_epi32(idx, avx._mm256_set1_epi32(base as i32));
    // every lane in 0..8: no bit above the lowest three (a negative lane has them all);
    // base < LUT_SIZE, so the window lies in the tables (TONE_LEN = LUT_SIZE + 8)
    let b = base as usize;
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
            let m = [my, mb, mr];
            let chunks = r
                .chunks_exact(8)
                .zip(g.chunks_exact(8))
                .zip(b.chunks_exact(8))
                .zip(out.chunks_exact_mut(24));
            for (((r8, g8), b8), o24) in chunks {
                convert_chunk(simd, &m, r8, g8, b8, o24);
            }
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
