//! Summed-area tables (integral images) of one colour class's mask: the number of pixels
//! of the class inside any axis-aligned rectangle in four look-ups.
//!
//! The table covers only the bounding box of the class's pixels (found with byte
//! searches, one per row); rectangles are clipped to that box, which is exact because no
//! pixel of the class lies outside it. A goal filling a fifth of the frame costs a fifth of
//! a full-frame table.

/// The integral image of one class mask over the class's bounding box: cell `(x, y)` =
/// pixels of the class in `[bx, bx + x) × [by, by + y)`.
#[derive(Debug, Clone, Default)]
pub struct Integral {
    /// Image size.
    w: usize,
    h: usize,
    /// Bounding box `[bx0, bx1) × [by0, by1)` of the class's pixels (empty: all 0).
    bx0: usize,
    by0: usize,
    bx1: usize,
    by1: usize,
    sums: Vec<u32>,
}

/// Chunk width of the byte searches.
const CHUNK: usize = 32;

/// Whether `class` occurs in `chunk` (at most [`CHUNK`] bytes): a full chunk is compared
/// as a whole, without branches, in vector registers (`memchr`'s set-up cost more than
/// its search on 32 bytes).
#[inline]
fn has(chunk: &[u8], class: u8) -> bool {
    match <&[u8; CHUNK]>::try_from(chunk) {
        Ok(full) => full.iter().fold(0u8, |any, &c| any | u8::from(c == class)) != 0,
        Err(_) => chunk.contains(&class),
    }
}

impl Integral {
    /// Rebuilds the table for class id `class` over a row-major class buffer of
    /// `w × h` (reallocates only when the box outgrows the buffer).
    pub fn build(&mut self, classes: &[u8], w: usize, h: usize, class: u8) {
        self.w = w;
        self.h = h;
        let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
        for y in 0..h {
            let row = &classes[y * w..(y + 1) * w];
            let Some(first) = row.chunks(CHUNK).position(|c| has(c, class)) else {
                continue;
            };
            let last = row
                .chunks(CHUNK)
                .rposition(|c| has(c, class))
                .unwrap_or(first);
            let a = first * CHUNK;
            let b = ((last + 1) * CHUNK).min(w);
            let lo = a + row[a..b].iter().position(|&c| c == class).unwrap_or(0);
            let hi = a + row[a..b].iter().rposition(|&c| c == class).unwrap_or(0) + 1;
            x0 = x0.min(lo);
            x1 = x1.max(hi);
            y0 = y0.min(y);
            y1 = y + 1;
        }
        if x1 <= x0 || y1 <= y0 {
            self.bx0 = 0;
            self.bx1 = 0;
            self.by0 = 0;
            self.by1 = 0;
            self.sums.clear();
            return;
        }
        let (bw, bh) = (x1 - x0, y1 - y0);
        let stride = bw + 1;
        let n = stride * (bh + 1);
        // every cell but the first row is written below: no need to zero the rest
        if self.sums.len() != n {
            self.sums.resize(n, 0);
        }
        self.sums[..stride].fill(0);
        (self.bx0, self.bx1, self.by0, self.by1) = (x0, x1, y0, y1);
        for yy in 0..bh {
            let y = y0 + yy;
            let row = &classes[y * w + x0..y * w + x1];
            let (above, here) = self.sums[yy * stride..(yy + 2) * stride].split_at_mut(stride);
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
        self.bx0 = 0;
        self.bx1 = 0;
        self.by0 = 0;
        self.by1 = 0;
        self.sums.clear();
    }

    /// Pixels of the class in `[x0, x1) × [y0, y1)` (image coordinates; an empty or
    /// inverted rectangle counts 0).
    #[inline]
    pub fn rect(&self, x0: i32, y0: i32, x1: i32, y1: i32) -> u32 {
        // `max` then `min` is `clamp` (the box is never inverted) without its check
        let cx = |x: i32| (x.max(0) as usize).max(self.bx0).min(self.bx1) - self.bx0;
        let cy = |y: i32| (y.max(0) as usize).max(self.by0).min(self.by1) - self.by0;
        let (x0, x1, y0, y1) = (cx(x0), cx(x1), cy(y0), cy(y1));
        if x1 <= x0 || y1 <= y0 {
            return 0;
        }
        let s = self.bx1 - self.bx0 + 1;
        let a = self.sums[y1 * s + x1] + self.sums[y0 * s + x0];
        a - self.sums[y0 * s + x1] - self.sums[y1 * s + x0]
    }

    /// Pixels of the class in the whole image.
    pub fn total(&self) -> u32 {
        self.sums.last().copied().unwrap_or(0)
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
