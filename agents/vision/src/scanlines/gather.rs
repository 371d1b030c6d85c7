//! The scan columns of a row-major class image, each made contiguous (the run lists read
//! them top down): column `k`, at `x = step / 2 + k · step`, goes to
//! `columns[k * h..(k + 1) * h]`.
//!
//! With steps 4 (the scan lines' default) and 2 (the white ball's seed columns) on
//! x86-64 with AVX2, blocks of 8 rows × 32 / step columns are transposed in registers
//! (per row one 32-byte load whose bytes step / 2, step / 2 + step, … are the block's
//! columns; then 8 × 8 byte transposes by unpacks; one 8-byte store per column); the
//! rows and columns left over, and every other step, go byte by byte. Both give the same
//! bytes (`tests::the_blocks_are_the_bytes`).

/// Fills `columns` (length `n · h`, `n` the number of scan columns) from `cleaned`
/// (`w × h`, row-major).
pub(super) fn gather(cleaned: &[u8], w: usize, h: usize, step: usize, columns: &mut [u8]) {
    let n = w.saturating_sub(step / 2).div_ceil(step);
    debug_assert_eq!(columns.len(), n * h, "one byte per row and scan column");
    if n == 0 || h == 0 {
        return;
    }
    let (rows, cols) = blocks(cleaned, w, h, step, columns);
    bytes(cleaned, w, h, step, n, (rows, cols), columns);
}

/// The part the register transpose did: rows `0..rows` of columns `0..cols`.
fn blocks(cleaned: &[u8], w: usize, h: usize, step: usize, columns: &mut [u8]) -> (usize, usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(done) = x86::blocks(cleaned, w, h, step, columns) {
        return done;
    }
    let _ = (cleaned, w, h, step, columns);
    (0, 0)
}

/// Byte by byte, every (row, column) outside rows `0..rows` × columns `0..cols`.
fn bytes(
    cleaned: &[u8],
    w: usize,
    h: usize,
    step: usize,
    n: usize,
    (rows, cols): (usize, usize),
    columns: &mut [u8],
) {
    for (v, row) in cleaned.chunks_exact(w).take(h).enumerate() {
        let first = if v < rows { cols } else { 0 };
        if first >= n {
            continue;
        }
        let xs = row[step / 2 + first * step..].iter().step_by(step);
        for (k, &id) in (first..n).zip(xs) {
            columns[k * h + v] = id;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use core::arch::x86_64::__m128i;
    use pulp::x86::V3;

    /// Steps 2 and 4: rows in blocks of 8, columns in blocks of 32 / `step` while the
    /// block's 32 bytes lie in the row; returns (rows, columns) done, `None` for other
    /// steps or without AVX2.
    pub(super) fn blocks(
        cleaned: &[u8],
        w: usize,
        h: usize,
        step: usize,
        columns: &mut [u8],
    ) -> Option<(usize, usize)> {
        if step != 2 && step != 4 {
            return None;
        }
        let simd = V3::try_new()?;
        let (rb, cb) = (h / 8, w / 32);
        if rb == 0 || cb == 0 {
            return Some((0, 0));
        }
        crate::simd::avx2(
            simd,
            #[inline(always)]
            || blocks_v3(simd, cleaned, w, h, step, (rb, cb), columns),
        );
        Some((8 * rb, 32 / step * cb))
    }

    /// [`blocks`] inside the AVX2 region: `rb` blocks of rows, `cb` chunks per row.
    #[inline(always)]
    fn blocks_v3(
        simd: V3,
        cleaned: &[u8],
        w: usize,
        h: usize,
        step: usize,
        (rb, cb): (usize, usize),
        columns: &mut [u8],
    ) {
        let per = 32 / step;
        for (b, block) in cleaned.chunks_exact(8 * w).take(rb).enumerate() {
            // the block's 8 rows as 32-byte chunks, `cb` each
            let rows: [&[[u8; 32]]; 8] =
                std::array::from_fn(|r| &block[r * w..(r + 1) * w].as_chunks::<32>().0[..cb]);
            #[allow(clippy::needless_range_loop)] // `j` indexes all 8 rows
            for j in 0..cb {
                let chunk = [
                    rows[0][j], rows[1][j], rows[2][j], rows[3][j], rows[4][j], rows[5][j],
                    rows[6][j], rows[7][j],
                ];
                // column `per · j + c` of rows 8b.. starts at `base + c · h`
                let base = per * j * h + 8 * b;
                let picked = pick(simd, chunk, step);
                store(transpose(simd, picked, false), columns, base, h);
                if step == 2 {
                    store(transpose(simd, picked, true), columns, base + 8 * h, h);
                }
            }
        }
    }

    /// Per row, its columns of the chunk (bytes `step / 2 + step · i`) in the low bytes:
    /// per 16-byte lane the lane's columns to its first 8 / `step` · 2 bytes, then the two
    /// lanes' to the low 16 (step 2: columns 0–7, then 8–15) or 8 (step 4) bytes.
    #[inline(always)]
    fn pick(simd: V3, rows: [[u8; 32]; 8], step: usize) -> [__m128i; 8] {
        let (avx, avx2) = (simd.avx, simd.avx2);
        let (shuffle, join) = if step == 4 {
            (
                avx._mm256_setr_epi8(
                    2, 6, 10, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 2, 6, 10, 14, -1,
                    -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
                ),
                avx._mm256_setr_epi32(0, 4, 1, 1, 1, 1, 1, 1),
            )
        } else {
            (
                avx._mm256_setr_epi8(
                    1, 3, 5, 7, 9, 11, 13, 15, -1, -1, -1, -1, -1, -1, -1, -1, 1, 3, 5, 7, 9, 11,
                    13, 15, -1, -1, -1, -1, -1, -1, -1, -1,
                ),
                avx._mm256_setr_epi32(0, 1, 4, 5, 2, 2, 2, 2),
            )
        };
        let mut out = [avx._mm256_castsi256_si128(shuffle); 8];
        for (o, r) in out.iter_mut().zip(rows) {
            let s = avx2._mm256_shuffle_epi8(pulp::cast(r), shuffle);
            *o = avx._mm256_castsi256_si128(avx2._mm256_permutevar8x32_epi32(s, join));
        }
        out
    }

    /// The 8 × 8 byte transpose of the rows' low (or, `high`, high) 8 bytes: byte pairs,
    /// then 16-bit pairs, then 32-bit pairs; each result holds two columns, 8 rows each.
    #[inline(always)]
    fn transpose(simd: V3, r: [__m128i; 8], high: bool) -> [__m128i; 4] {
        let sse2 = simd.sse2;
        let pair = |a, b| {
            if high {
                sse2._mm_unpackhi_epi8(a, b)
            } else {
                sse2._mm_unpacklo_epi8(a, b)
            }
        };
        let (a0, a1, a2, a3) = (
            pair(r[0], r[1]),
            pair(r[2], r[3]),
            pair(r[4], r[5]),
            pair(r[6], r[7]),
        );
        let b0 = sse2._mm_unpacklo_epi16(a0, a1);
        let b1 = sse2._mm_unpackhi_epi16(a0, a1);
        let b2 = sse2._mm_unpacklo_epi16(a2, a3);
        let b3 = sse2._mm_unpackhi_epi16(a2, a3);
        [
            sse2._mm_unpacklo_epi32(b0, b2),
            sse2._mm_unpackhi_epi32(b0, b2),
            sse2._mm_unpacklo_epi32(b1, b3),
            sse2._mm_unpackhi_epi32(b1, b3),
        ]
    }

    /// Column `c` (0–7) of the transpose's 8 rows to `out[base + c · h..][..8]`.
    #[inline(always)]
    fn store(cols: [__m128i; 4], out: &mut [u8], base: usize, h: usize) {
        for (p, c) in cols.into_iter().enumerate() {
            let q: [u64; 2] = pulp::cast(c);
            for (half, word) in q.into_iter().enumerate() {
                let a = base + (2 * p + half) * h;
                out[a..a + 8].copy_from_slice(&word.to_le_bytes());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{bytes, gather};
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_blocks_are_the_bytes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (w, h) in [
            (320usize, 240usize),
            (208, 160),
            (64, 8),
            (63, 17),
            (100, 7),
            (31, 9),
            (1, 1),
        ] {
            for step in [1usize, 2, 3, 4, 5, 8] {
                let img: Vec<u8> = (0..w * h).map(|_| rng.random()).collect();
                let n = w.saturating_sub(step / 2).div_ceil(step);
                let mut want = vec![0u8; n * h];
                bytes(&img, w, h, step, n, (0, 0), &mut want);
                // the reference itself, pixel by pixel
                for k in 0..n {
                    for v in 0..h {
                        assert_eq!(want[k * h + v], img[v * w + step / 2 + k * step]);
                    }
                }
                let mut got = vec![0xAAu8; n * h];
                gather(&img, w, h, step, &mut got);
                assert_eq!(got, want, "{w} x {h}, step {step}");
            }
        }
    }
}
