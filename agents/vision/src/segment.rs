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
        let mut sums = [[0u64; 5]; N_CLASSES]; // count, Σx, Σy, Σx², Σy²
        let mut removed = [0u32; N_CLASSES];
        let k = self.k;
        for y in 0..h {
            let y0 = y.saturating_sub(1);
            let y1 = (y + 1).min(h - 1);
            for x in 0..w {
                let i = y * w + x;
                let c = self.raw[i];
                if c == 0 {
                    self.cleaned[i] = 0;
                    continue;
                }
                let keep = if k == 0 {
                    true
                } else {
                    let x0 = x.saturating_sub(1);
                    let x1 = (x + 1).min(w - 1);
                    let mut same = 0u8;
                    for yy in y0..=y1 {
                        let row = &self.raw[yy * w + x0..=yy * w + x1];
                        same += row.iter().filter(|&&v| v == c).count() as u8;
                    }
                    same > k
                };
                if keep {
                    self.cleaned[i] = c;
                    let s = &mut sums[c as usize];
                    let (xx, yy) = (x as u64, y as u64);
                    s[0] += 1;
                    s[1] += xx;
                    s[2] += yy;
                    s[3] += xx * xx;
                    s[4] += yy * yy;
                } else {
                    self.cleaned[i] = 0;
                    removed[c as usize] += 1;
                }
            }
        }
        for (c, st) in self.stats.iter_mut().enumerate() {
            let s = sums[c];
            let n = s[0] as f64;
            *st = ClassStats {
                count: s[0] as u32,
                removed: removed[c],
                ..ClassStats::default()
            };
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
