//! The scan columns of a row-major class image, each made contiguous (the run lists read
//! them top down): column `k`, at `x = step / 2 + k · step`, goes to
//! `columns[k * h..(k + 1) * h]`.
//!
//! With the default step of 4 on x86-64 with AVX2, blocks of 8 rows × 8 columns are
//! transposed in registers (per row one 32-byte load whose bytes 2, 6, …, 30 are the
//! block's 8 columns; then an 8 × 8 byte transpose by unpacks; one 8-byte store per
//! column); the rows and columns left over, and every other step, go byte by byte. Both
//! give the same bytes (`tests::the_blocks_are_the_bytes`).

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
    if step == 4
        && let Some(done) = x86::blocks4(cleaned, w, h, columns)
    {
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

    /// Step 4: rows in blocks of 8, columns in blocks of 8 while the block's 32 bytes lie
    /// in the row; returns (rows, columns) done, `None` without AVX2.
    pub(super) fn blocks4(
        cleaned: &[u8],
        w: usize,
        h: usize,
        columns: &mut [u8],
    ) -> Option<(usize, usize)> {
        let simd = V3::try_new()?;
        let (rb, cb) = (h / 8, w / 32);
        if rb == 0 || cb == 0 {
            return Some((0, 0));
        }
        simd.vectorize(|| {
            for (b, block) in cleaned.chunks_exact(8 * w).take(rb).enumerate() {
                // the block's 8 rows as 32-byte chunks, `cb` each
                let rows: [&[[u8; 32]]; 8] = std::array::from_fn(|r| {
                    let (c, _) = block[r * w..(r + 1) * w].as_chunks::<32>();
                    &c[..cb]
                });
                (0..cb).for_each(|j| {
                    let block = std::array::from_fn(|r| rows[r][j]);
                    transpose(simd, block, j, h, 8 * b, columns);
                });
            }
        });
        Some((8 * rb, 8 * cb))
    }

    /// Columns `8j..8j + 8` of rows `v..v + 8` from those rows' bytes `32j..32j + 32`
    /// (the columns are bytes 2, 6, …, 30 of them).
    #[inline(always)]
    fn transpose(simd: V3, rows: [[u8; 32]; 8], j: usize, h: usize, v: usize, out: &mut [u8]) {
        let (avx, avx2, sse2) = (simd.avx, simd.avx2, simd.sse2);
        // per 16-byte lane, bytes 2, 6, 10, 14 to the lane's first dword; then the two
        // lanes' first dwords to the low 8 bytes
        let pick = avx._mm256_setr_epi8(
            2, 6, 10, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 2, 6, 10, 14, -1, -1, -1,
            -1, -1, -1, -1, -1, -1, -1, -1, -1,
        );
        let join = avx._mm256_setr_epi32(0, 4, 1, 1, 1, 1, 1, 1);
        let row = |r: usize| -> __m128i {
            let s = avx2._mm256_shuffle_epi8(pulp::cast(rows[r]), pick);
            avx._mm256_castsi256_si128(avx2._mm256_permutevar8x32_epi32(s, join))
        };
        // the 8 × 8 byte transpose: byte pairs, then 16-bit pairs, then 32-bit pairs
        let a0 = sse2._mm_unpacklo_epi8(row(0), row(1));
        let a1 = sse2._mm_unpacklo_epi8(row(2), row(3));
        let a2 = sse2._mm_unpacklo_epi8(row(4), row(5));
        let a3 = sse2._mm_unpacklo_epi8(row(6), row(7));
        let b0 = sse2._mm_unpacklo_epi16(a0, a1);
        let b1 = sse2._mm_unpackhi_epi16(a0, a1);
        let b2 = sse2._mm_unpacklo_epi16(a2, a3);
        let b3 = sse2._mm_unpackhi_epi16(a2, a3);
        let cols = [
            sse2._mm_unpacklo_epi32(b0, b2),
            sse2._mm_unpackhi_epi32(b0, b2),
            sse2._mm_unpacklo_epi32(b1, b3),
            sse2._mm_unpackhi_epi32(b1, b3),
        ];
        for (p, c) in cols.into_iter().enumerate() {
            let q: [u64; 2] = pulp::cast(c);
            for (half, word) in q.into_iter().enumerate() {
                let at = (8 * j + 2 * p + half) * h + v;
                out[at..at + 8].copy_from_slice(&word.to_le_bytes());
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
            for step in [1usize, 3, 4, 5, 8] {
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
