//! Summed-area tables (integral images) of one colour class's mask: the number of pixels
//! of the class inside any axis-aligned rectangle in four look-ups.

/// The integral image of one class mask, `(width + 1) × (height + 1)` cells, cell
/// `(x, y)` = pixels of the class in `[0, x) × [0, y)`.
#[derive(Debug, Clone, Default)]
pub struct Integral {
    w: usize,
    h: usize,
    sums: Vec<u32>,
}

impl Integral {
    /// Rebuilds the table for class id `class` over a row-major class buffer of
    /// `w × h` (resizes only when the size changes).
    pub fn build(&mut self, classes: &[u8], w: usize, h: usize, class: u8) {
        let stride = w + 1;
        let n = stride * (h + 1);
        if self.sums.len() != n {
            self.sums.clear();
            self.sums.resize(n, 0);
        }
        self.w = w;
        self.h = h;
        self.sums[..stride].fill(0);
        for y in 0..h {
            let row = &classes[y * w..(y + 1) * w];
            let (above, here) = self.sums[y * stride..(y + 2) * stride].split_at_mut(stride);
            here[0] = 0;
            let mut run = 0u32;
            for ((o, a), &c) in here[1..].iter_mut().zip(&above[1..]).zip(row) {
                run += (c == class) as u32;
                *o = *a + run;
            }
        }
    }

    /// Empties the table: every count 0 (an image of size 0 × 0).
    pub fn clear(&mut self) {
        self.w = 0;
        self.h = 0;
        self.sums.clear();
    }

    /// Pixels of the class in `[x0, x1) × [y0, y1)` (bounds clamped to the image; an
    /// empty or inverted rectangle counts 0).
    #[inline]
    pub fn rect(&self, x0: i32, y0: i32, x1: i32, y1: i32) -> u32 {
        let cx = |x: i32| x.clamp(0, self.w as i32) as usize;
        let cy = |y: i32| y.clamp(0, self.h as i32) as usize;
        let (x0, x1, y0, y1) = (cx(x0), cx(x1), cy(y0), cy(y1));
        if x1 <= x0 || y1 <= y0 {
            return 0;
        }
        let s = self.w + 1;
        let a = self.sums[y1 * s + x1] + self.sums[y0 * s + x0];
        a - self.sums[y0 * s + x1] - self.sums[y1 * s + x0]
    }

    /// Pixels of the class in the whole image.
    pub fn total(&self) -> u32 {
        if self.sums.is_empty() {
            0
        } else {
            self.sums[self.sums.len() - 1]
        }
    }

    /// Width of the image the table was built for.
    pub fn width(&self) -> usize {
        self.w
    }

    /// Height of the image the table was built for.
    pub fn height(&self) -> usize {
        self.h
    }
}
