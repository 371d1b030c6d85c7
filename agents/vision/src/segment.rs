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

    /// Classifies every pixel into the raw class buffer.
    pub fn classify(&mut self, frame: &Frame, lut: &Lut) {
        let n = self.width * self.height;
        for (dst, px) in self.raw[..n]
            .iter_mut()
            .zip(frame.data[..n * 3].chunks_exact(3))
        {
            *dst = lut.id([px[0], px[1], px[2]]);
        }
    }

    /// The clean-up and the statistics over the raw buffer (see the module docs).
    pub fn clean_and_measure(&mut self) {
        let (w, h) = (self.width, self.height);
        let k = self.k;
        let n = w * h;
        let raw = &self.raw[..n];
        let cleaned = &mut self.cleaned[..n];
        // clean-up: interior rows through three row slices (no bounds checks in the inner
        // loop), border pixels the slow way
        for y in 0..h {
            let out = &mut cleaned[y * w..(y + 1) * w];
            if k == 0 {
                out.copy_from_slice(&raw[y * w..(y + 1) * w]);
                continue;
            }
            if y == 0 || y + 1 == h || w < 3 {
                for (x, o) in out.iter_mut().enumerate() {
                    let c = raw[y * w + x];
                    *o = if c != 0 && Self::border_same(raw, w, h, x, y, c) >= k {
                        c
                    } else {
                        0
                    };
                }
                continue;
            }
            let r0 = &raw[(y - 1) * w..y * w];
            let r1 = &raw[y * w..(y + 1) * w];
            let r2 = &raw[(y + 1) * w..(y + 2) * w];
            // equal-length slices so the loop vectorises
            let m = w - 2;
            let (a0, a1, a2) = (&r0[..m], &r0[1..m + 1], &r0[2..m + 2]);
            let (b0, cc, b2) = (&r1[..m], &r1[1..m + 1], &r1[2..m + 2]);
            let (d0, d1, d2) = (&r2[..m], &r2[1..m + 1], &r2[2..m + 2]);
            let o = &mut out[1..m + 1];
            for i in 0..m {
                let c = cc[i];
                let same = (a0[i] == c) as u8
                    + (a1[i] == c) as u8
                    + (a2[i] == c) as u8
                    + (b0[i] == c) as u8
                    + (b2[i] == c) as u8
                    + (d0[i] == c) as u8
                    + (d1[i] == c) as u8
                    + (d2[i] == c) as u8;
                o[i] = if same >= k { c } else { 0 };
            }
            for x in [0, w - 1] {
                let c = r1[x];
                out[x] = if c != 0 && Self::border_same(raw, w, h, x, y, c) >= k {
                    c
                } else {
                    0
                };
            }
        }
        // statistics of the kept pixels; removed = classified − kept
        let mut raw_count = [0u32; N_CLASSES];
        let mut start = 0usize;
        while start < n {
            let c = raw[start];
            let len = raw[start..]
                .iter()
                .position(|&v| v != c)
                .unwrap_or(n - start);
            raw_count[c as usize % N_CLASSES] += len as u32;
            start += len;
        }
        // per row, runs of one class contribute in closed form (few runs per row)
        let mut sums = [[0u64; 5]; N_CLASSES]; // count, Σx, Σy, Σx², Σy²
        let s1 = |n: u64| n * n.saturating_sub(1) / 2; // Σ 0..n
        let s2 = |n: u64| n.saturating_sub(1) * n * (2 * n).saturating_sub(1) / 6; // Σ i², 0..n
        for y in 0..h {
            let row = &cleaned[y * w..(y + 1) * w];
            let yy = y as u64;
            let mut start = 0usize;
            while start < w {
                let c = row[start];
                let len = row[start..]
                    .iter()
                    .position(|&v| v != c)
                    .unwrap_or(w - start);
                let end = start + len;
                if c != 0 {
                    let (a, b) = (start as u64, end as u64);
                    let n = b - a;
                    let s = &mut sums[c as usize % N_CLASSES];
                    s[0] += n;
                    s[1] += s1(b) - s1(a);
                    s[2] += n * yy;
                    s[3] += s2(b) - s2(a);
                    s[4] += n * yy * yy;
                }
                start = end;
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

    /// Neighbours of class `c` of a pixel on the image border (outside counts as not c).
    fn border_same(raw: &[u8], w: usize, h: usize, x: usize, y: usize, c: u8) -> u8 {
        let mut same = 0u8;
        for yy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
            for xx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                if (xx, yy) != (x, y) && raw[yy * w + xx] == c {
                    same += 1;
                }
            }
        }
        same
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
