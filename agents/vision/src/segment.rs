//! Segmentation: a frame through the look-up table into a class buffer, the region
//! clean-up, and per-class statistics.
//!
//! Clean-up: a pixel of class c is kept when at least `k` of its 8 neighbours (the 3 × 3
//! square, neighbours outside the image count as not c) are of class c; otherwise it
//! becomes `None` and counts as *removed* for c. The default [`DEFAULT_CLEANUP_K`] = 2
//! removes isolated pixels and isolated pairs but keeps one-pixel-wide lines (a thin
//! vertical or horizontal line has two neighbours of its class).

use crate::colour::{ColourClass, Lut, N_CLASSES};
use camera::Frame;

/// Default clean-up neighbour count.
pub const DEFAULT_CLEANUP_K: u8 = 2;

/// The clean-up parameter, read by the front end and by the detectors that segment.
pub const CLEANUP_K: field::params::Int = field::params::Int::new(
    "cleanup_k",
    DEFAULT_CLEANUP_K as i64,
    0..=8,
    "",
    "segmentation clean-up: a pixel needs this many of its 8 neighbours of its colour",
);

/// Statistics of one class in the cleaned image (pixel centres at `x + 0.5`, `y + 0.5`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClassStats {
    /// Pixels kept.
    pub count: u32,
    /// Pixels of this class removed by the clean-up.
    pub removed: u32,
    /// Mean x of kept pixels (0 when none).
    pub mean_x: f64,
    /// Mean y of kept pixels (0 when none).
    pub mean_y: f64,
    /// Standard deviation (population) of x of kept pixels.
    pub sigma_x: f64,
    /// Standard deviation (population) of y of kept pixels.
    pub sigma_y: f64,
}

impl ClassStats {
    /// Share of this class's classified pixels that survived the clean-up (1 when none).
    pub fn kept_share(&self) -> f64 {
        let all = self.count + self.removed;
        if all == 0 {
            1.0
        } else {
            self.count as f64 / all as f64
        }
    }
}

/// Reusable segmentation buffers for frames of one size.
#[derive(Debug, Clone)]
pub struct Segmenter {
    width: usize,
    height: usize,
    raw: Vec<u8>,
    cleaned: Vec<u8>,
    stats: [ClassStats; N_CLASSES],
    k: u8,
}

impl Segmenter {
    /// Buffers for `width × height` frames with clean-up neighbour count `k` (0 disables
    /// the clean-up; values above 8 remove everything).
    pub fn new(width: u32, height: u32, k: u8) -> Segmenter {
        let n = width as usize * height as usize;
        Segmenter {
            width: width as usize,
            height: height as usize,
            raw: vec![0; n],
            cleaned: vec![0; n],
            stats: [ClassStats::default(); N_CLASSES],
            k,
        }
    }

    /// Buffers holding `cleaned` as both the raw and the cleaned class ids (statistics
    /// zero), for tests of the code that reads a segmentation.
    #[cfg(test)]
    pub(crate) fn from_cleaned(width: usize, height: usize, cleaned: Vec<u8>) -> Segmenter {
        assert_eq!(cleaned.len(), width * height, "one id per pixel");
        Segmenter {
            width,
            height,
            raw: cleaned.clone(),
            cleaned,
            stats: [ClassStats::default(); N_CLASSES],
            k: DEFAULT_CLEANUP_K,
        }
    }

    /// Width of the buffers.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the buffers.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Classifies, cleans and measures a frame. A frame of another size resizes the
    /// buffers (the only allocation; none for frames of the same size).
    pub fn segment(&mut self, frame: &Frame, lut: &Lut) {
        if frame.width as usize != self.width || frame.height as usize != self.height {
            *self = Segmenter::new(frame.width, frame.height, self.k);
        }
        self.classify(frame, lut);
        self.clean_and_measure();
    }

    /// [`segment`](Self::segment) with the classification done row by row by
    /// `classify_row(y, pixels, ids)` (3 bytes per pixel in, one id per pixel out), for
    /// tables that differ across the image ([`crate::calibration::LocalLight`]).
    pub fn segment_rows(
        &mut self,
        frame: &Frame,
        mut classify_row: impl FnMut(usize, &[u8], &mut [u8]),
    ) {
        if frame.width as usize != self.width || frame.height as usize != self.height {
            *self = Segmenter::new(frame.width, frame.height, self.k);
        }
        let w = self.width;
        for (y, ids) in self
            .raw
            .chunks_exact_mut(w.max(1))
            .enumerate()
            .take(self.height)
        {
            classify_row(y, &frame.data[3 * w * y..3 * w * (y + 1)], ids);
        }
        self.clean_and_measure();
    }

    /// Classifies every pixel into the raw class buffer ([`Lut::classify`]).
    pub fn classify(&mut self, frame: &Frame, lut: &Lut) {
        let n = self.width * self.height;
        lut.classify(&frame.data[..n * 3], &mut self.raw[..n]);
    }

    /// The clean-up and the statistics over the raw buffer (see the module docs).
    ///
    /// One pass over the rows' runs of equal class: a run's pixels are kept or removed by
    /// the rule of the module docs, but with `k ≤ 2` only a run's two end pixels (and runs
    /// shorter than 3) need their neighbours counted, since an interior pixel already has
    /// its left and right neighbour. The statistics come from the runs in closed form,
    /// corrected pixel by pixel for the (few) removed pixels.
    pub fn clean_and_measure(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            crate::simd::avx2(
                simd,
                #[inline(always)]
                || {
                    self.clean_with(
                        #[inline(always)]
                        |row, a| x86::run_end(simd, row, a),
                    )
                },
            );
            return;
        }
        self.clean_with(run_end);
    }

    /// [`clean_and_measure`](Self::clean_and_measure) with the run ends of `run_end`.
    #[inline(always)]
    fn clean_with(&mut self, run_end: impl Fn(&[u8], usize) -> usize) {
        let (w, h) = (self.width, self.height);
        let k = self.k;
        let n = w * h;
        let raw = &self.raw[..n];
        let cleaned = &mut self.cleaned[..n];
        cleaned.copy_from_slice(raw);
        let mut raw_count = [0u32; N_CLASSES];
        let mut sums = [[0u64; 5]; N_CLASSES]; // count, Σx, Σy, Σx², Σy² of kept pixels
        let s1 = |n: u64| n * n.saturating_sub(1) / 2; // Σ 0..n
        let s2 = |n: u64| n.saturating_sub(1) * n * (2 * n).saturating_sub(1) / 6; // Σ i², 0..n
        for y in 0..h {
            let row = &raw[y * w..(y + 1) * w];
            let above = (y > 0).then(|| &raw[(y - 1) * w..y * w]);
            let below = (y + 1 < h).then(|| &raw[(y + 1) * w..(y + 2) * w]);
            let out = &mut cleaned[y * w..(y + 1) * w];
            let yy = y as u64;
            let mut a = 0usize;
            while a < w {
                let c = row[a];
                let b = run_end(row, a);
                let len = (b - a) as u64;
                raw_count[c as usize % N_CLASSES] += len as u32;
                if c != 0 {
                    let s = &mut sums[c as usize % N_CLASSES];
                    let (au, bu) = (a as u64, b as u64);
                    s[0] += len;
                    s[1] += s1(bu) - s1(au);
                    s[2] += len * yy;
                    s[3] += s2(bu) - s2(au);
                    s[4] += len * yy * yy;
                    if k > 0 {
                        let run = Run { a, b, c, y: yy };
                        let rows = (above, below);
                        if k <= 2 && b - a >= 3 {
                            check(a, run, k, rows, out, s);
                            check(b - 1, run, k, rows, out, s);
                        } else {
                            (a..b).for_each(|x| check(x, run, k, rows, out, s));
                        }
                    }
                }
                a = b;
            }
        }
        for (c, st) in self.stats.iter_mut().enumerate() {
            let s = sums[c];
            let n = s[0] as f64;
            *st = ClassStats {
                count: s[0] as u32,
                removed: raw_count[c].saturating_sub(s[0] as u32),
                ..ClassStats::default()
            };
            if c == 0 {
                // `None` is not a class: no clean-up share, statistics of the rest
                st.removed = 0;
                st.count = 0;
                continue;
            }
            if s[0] > 0 {
                let mx = s[1] as f64 / n;
                let my = s[2] as f64 / n;
                st.mean_x = mx + 0.5;
                st.mean_y = my + 0.5;
                st.sigma_x = (s[3] as f64 / n - mx * mx).max(0.0).sqrt();
                st.sigma_y = (s[4] as f64 / n - my * my).max(0.0).sqrt();
            }
        }
    }

    /// The class ids before the clean-up, row-major.
    pub fn raw(&self) -> &[u8] {
        &self.raw
    }

    /// The class ids after the clean-up, row-major.
    pub fn cleaned(&self) -> &[u8] {
        &self.cleaned
    }

    /// The cleaned class of pixel (x, y).
    #[inline]
    pub fn class_at(&self, x: usize, y: usize) -> ColourClass {
        ColourClass::from_id(self.cleaned[y * self.width + x])
    }

    /// Statistics of a class after the last [`segment`](Self::segment).
    pub fn stats(&self, c: ColourClass) -> &ClassStats {
        &self.stats[c as usize]
    }

    /// Statistics of every class by id.
    pub fn all_stats(&self) -> &[ClassStats; N_CLASSES] {
        &self.stats
    }
}

/// A run of class `c` in row `y`, pixels `a..b`.
#[derive(Clone, Copy)]
struct Run {
    a: usize,
    b: usize,
    c: u8,
    y: u64,
}

/// The clean-up rule for pixel `x` of `run` (the rows `above` and `below` it, when
/// there are): with fewer than `k` of its 8 neighbours of its class it is removed from
/// `out` and from the kept pixels' sums `s` (count, Σx, Σy, Σx², Σy²).
#[inline(always)]
fn check(
    x: usize,
    run: Run,
    k: u8,
    (above, below): (Option<&[u8]>, Option<&[u8]>),
    out: &mut [u8],
    s: &mut [u64; 5],
) {
    let Run { a, b, c, y } = run;
    let horiz = (x > a) as u8 + (x + 1 < b) as u8;
    if horiz >= k {
        return;
    }
    let lo = x.saturating_sub(1);
    let hi = (x + 1).min(out.len() - 1);
    let vert =
        |r: Option<&[u8]>| r.map_or(0u8, |r| r[lo..=hi].iter().map(|&v| (v == c) as u8).sum());
    if horiz + vert(above) + vert(below) < k {
        out[x] = 0;
        let xu = x as u64;
        s[0] -= 1;
        s[1] -= xu;
        s[2] -= y;
        s[3] -= xu * xu;
        s[4] -= y * y;
    }
}

/// End (exclusive) of the run of equal bytes that starts at `a`: eight bytes at a time.
#[inline]
pub(crate) fn run_end(row: &[u8], a: usize) -> usize {
    run_end_from(row, a + 1, row[a])
}

/// The first index from `j` on whose byte is not `c` (`row.len()` when none), eight bytes
/// at a time.
#[inline(always)]
fn run_end_from(row: &[u8], mut j: usize, c: u8) -> usize {
    let splat = u64::from_ne_bytes([c; 8]);
    while j + 8 <= row.len() {
        let chunk = u64::from_le_bytes(row[j..j + 8].try_into().expect("8 bytes"));
        let diff = chunk ^ splat;
        if diff != 0 {
            return j + (diff.trailing_zeros() / 8) as usize;
        }
        j += 8;
    }
    while j < row.len() && row[j] == c {
        j += 1;
    }
    j
}

/// [`run_end`] 32 bytes at a time in AVX2 registers (compare, move mask), without
/// `unsafe` of ours (see [`crate::colour`]'s kernels).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use pulp::x86::V3;

    /// [`super::run_end`] (`tests::the_vector_run_ends_are_the_scalar_ones`).
    #[inline(always)]
    pub(super) fn run_end(simd: V3, row: &[u8], a: usize) -> usize {
        let (avx, avx2) = (simd.avx, simd.avx2);
        let c = row[a];
        let splat = avx._mm256_set1_epi8(c as i8);
        let mut j = a + 1;
        while let Some(chunk) = row.get(j..j + 32) {
            let x: [u8; 32] = chunk.try_into().expect("32 bytes");
            let same = avx2._mm256_movemask_epi8(avx2._mm256_cmpeq_epi8(pulp::cast(x), splat));
            if same != -1 {
                return j + (!same).trailing_zeros() as usize;
            }
            j += 32;
        }
        super::run_end_from(row, j, c)
    }
}

#[cfg(test)]
mod tests {
    use super::run_end;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_vector_run_ends_are_the_scalar_ones() {
        #[cfg(target_arch = "x86_64")]
        let Some(simd) = pulp::x86::V3::try_new() else {
            return;
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for len in [1usize, 7, 8, 9, 31, 32, 33, 64, 100, 208, 320] {
            for _ in 0..20 {
                let mut row = Vec::with_capacity(len);
                while row.len() < len {
                    let id: u8 = rng.random_range(0..4);
                    row.extend(std::iter::repeat_n(id, rng.random_range(1..80)));
                }
                row.truncate(len);
                for a in 0..len {
                    // the reference: byte by byte
                    let want = a + 1 + row[a + 1..].iter().take_while(|&&x| x == row[a]).count();
                    assert_eq!(run_end(&row, a), want);
                    #[cfg(target_arch = "x86_64")]
                    assert_eq!(simd.vectorize(|| super::x86::run_end(simd, &row, a)), want);
                }
            }
        }
    }
}
