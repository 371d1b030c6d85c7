//! Exact area coverage of image-space polygons, for the field lines: per pixel the share
//! of its square that the polygons cover (their union where they overlap fully; summed,
//! then clamped to 1, where only their edges overlap), however thin a polygon is. A
//! point-sampled fill (and a supersampled one, below its sample spacing) loses a line
//! thinner than a pixel wherever it passes between the samples, which breaks far lines
//! into dashes.
//!
//! The method is the signed-area accumulation of font rasterisers (as in Raph Levien's
//! font-rs): every polygon edge adds, in each pixel row it crosses, the area it sweeps to
//! its right as differences into an accumulation row, so that the running sum of a row is
//! the coverage of each pixel. Each row is summed on its own (its stride holds the two
//! cells right of the image an edge at the right border writes into).

use glam::DVec2;

/// Coverage accumulation for a frame of `w × h` pixels.
#[derive(Debug, Default)]
pub(super) struct Coverage {
    w: usize,
    h: usize,
    /// Accumulated differences, row stride `w + 2`.
    acc: Vec<f32>,
    /// Per row, the cells `span.0..span.1` edges wrote into (empty: none).
    span: Vec<(usize, usize)>,
    /// Per row, the bytes `written.0..written.1` of the output the last
    /// [`finish`](Self::finish) wrote (outside them the output row is zero).
    written: Vec<(usize, usize)>,
    poly: Vec<DVec2>,
    tmp: Vec<DVec2>,
}

impl Coverage {
    /// For frames of `w × h` pixels, empty.
    pub fn new(w: usize, h: usize) -> Coverage {
        Coverage {
            w,
            h,
            acc: vec![0.0; (w + 2) * h],
            span: vec![(usize::MAX, 0); h],
            written: vec![(0, 0); h],
            poly: Vec::with_capacity(16),
            tmp: Vec::with_capacity(16),
        }
    }

    /// Adds one polygon (image coordinates, pixel `(u, v)` the square `[u, u+1) × [v, v+1)`,
    /// any orientation), clipped to the image.
    #[inline(always)]
    pub fn add(&mut self, pts: &[DVec2]) {
        self.poly.clear();
        self.poly.extend_from_slice(pts);
        crate::geom::clip_to(
            &mut self.poly,
            &mut self.tmp,
            [0.0, self.w as f64],
            [0.0, self.h as f64],
        );
        let n = self.poly.len();
        if n < 3 {
            return;
        }
        let mut area2 = 0.0;
        for i in 0..n {
            let (p, q) = (self.poly[i], self.poly[(i + 1) % n]);
            area2 += p.x * q.y - q.x * p.y;
        }
        if area2.is_nan() || area2 == 0.0 {
            return;
        }
        // with y down, a positive-area polygon runs clockwise on screen; its inside is
        // right of edges going down: the sign that makes the inside +1
        let sign = if area2 > 0.0 { 1.0 } else { -1.0 };
        for i in 0..n {
            let (p, q) = (self.poly[i], self.poly[(i + 1) % n]);
            self.edge(p, q, sign);
        }
    }

    /// One edge from `p` to `q` (inside the image), weighted by `sign`.
    #[inline(always)]
    fn edge(&mut self, p: DVec2, q: DVec2, sign: f32) {
        let (p0x, p0y, p1x, p1y) = (p.x as f32, p.y as f32, q.x as f32, q.y as f32);
        if (p0y - p1y).abs() <= f32::EPSILON {
            return;
        }
        let (dir, x0, y0, x1, y1) = if p0y < p1y {
            (sign, p0x, p0y, p1x, p1y)
        } else {
            (-sign, p1x, p1y, p0x, p0y)
        };
        let dxdy = (x1 - x0) / (y1 - y0);
        let stride = self.w + 2;
        let last = stride - 1;
        let (ya, yb) = (y0.max(0.0) as usize, (y1.ceil() as usize).min(self.h));
        let mut x = x0 + (ya as f32 - y0).max(0.0) * dxdy;
        for y in ya..yb {
            let row = &mut self.acc[y * stride..(y + 1) * stride];
            let dy = ((y + 1) as f32).min(y1) - (y as f32).max(y0);
            if dy <= 0.0 {
                continue;
            }
            let xnext = x + dxdy * dy;
            let d = dy * dir;
            let (xa, xb) = if x < xnext { (x, xnext) } else { (xnext, x) };
            let (xa, xb) = (xa.max(0.0), xb.max(0.0));
            let xaf = xa.floor();
            let xai = (xaf as usize).min(last - 1);
            let xbc = xb.ceil();
            let xbi = (xbc as usize).min(last);
            let span = &mut self.span[y];
            *span = (span.0.min(xai), span.1.max(xbi + 1));
            if xbi <= xai + 1 {
                // within one pixel column: the area right of the edge's mean x
                let xm = (0.5 * (x + xnext) - xaf).clamp(0.0, 1.0);
                row[xai] += d - d * xm;
                row[xai + 1] += d * xm;
            } else {
                // across columns: the swept area as a linear ramp between xa and xb
                let s = 1.0 / (xb - xa);
                let xaf1 = xa - xaf;
                let a0 = 0.5 * s * (1.0 - xaf1) * (1.0 - xaf1);
                let xbf = xb - xbc + 1.0;
                let am = 0.5 * s * xbf * xbf;
                row[xai] += d * a0;
                if xbi == xai + 2 {
                    row[xai + 1] += d * (1.0 - a0 - am);
                } else {
                    let a1 = s * (1.5 - xaf1);
                    row[xai + 1] += d * (a1 - a0);
                    for cell in &mut row[xai + 2..xbi - 1] {
                        *cell += d * s;
                    }
                    let a2 = a1 + (xbi - xai - 3) as f32 * s;
                    row[xbi - 1] += d * (1.0 - a2 - am);
                }
                row[xbi] += d * am;
            }
            x = xnext;
        }
    }

    /// The bytes `a..b` of row `y` of the output the last [`finish`](Self::finish) wrote:
    /// outside them the row is zero (`a >= b`: all of it).
    pub fn row_span(&self, y: usize) -> (usize, usize) {
        self.written.get(y).copied().unwrap_or((0, 0))
    }

    /// Writes the coverage as bytes (0 = none, 255 = all) into `out` (`w × h`, row-major)
    /// and empties the accumulation for the next frame. Rows nothing touched are zero.
    ///
    /// `out` must be the buffer the previous call wrote (or all zero): only the bytes this
    /// call or the last one wrote are stored (the rest of `out` is zero already), so a frame
    /// costs what its lines cover, not the whole mask.
    #[inline(always)]
    pub fn finish(&mut self, out: &mut [u8]) {
        let (w, stride) = (self.w, self.w + 2);
        for (y, (span, written)) in self.span.iter_mut().zip(&mut self.written).enumerate() {
            // left of the first cell written the sum is 0; right of the last, back to 0
            // (within rounding) for polygons inside the image
            let (s0, s1) = (span.0.min(stride), span.1.min(stride));
            *span = (usize::MAX, 0);
            let out_row = &mut out[y * w..(y + 1) * w];
            let (p0, p1) = std::mem::take(written);
            if s0 >= s1 {
                out_row[p0..p1].fill(0);
                continue;
            }
            let row = &mut self.acc[y * stride..(y + 1) * stride];
            let (a, b) = (s0.min(w), s1.min(w));
            // last frame's bytes outside this one's: back to zero
            out_row[p0.min(a)..p1.min(a)].fill(0);
            out_row[p0.max(b)..p1.max(b)].fill(0);
            *written = (a, b);
            // the running sum in place (serial), then the bytes (vectorised)
            let mut sum = 0.0f32;
            for c in &mut row[a..b] {
                sum += *c;
                *c = sum;
            }
            for (o, &c) in out_row[a..b].iter_mut().zip(&row[a..b]) {
                *o = coverage_byte(c);
            }
            row[s0..s1].fill(0.0);
        }
    }
}

/// The line polygons in the image, from [`crate::geom::Geometry::image_polys`].
impl crate::geom::PolySink for Coverage {
    #[inline(always)]
    fn poly(&mut self, pts: &[DVec2], _area2: f64) {
        self.add(pts);
    }
}

/// A running coverage sum as a byte: `|c|` clamped to 1, times 255, rounded half up, i.e.
/// `(v · 255 + 0.5) as u8`. That value `x` lies in `[0.5, 255.5]` (the clamp takes NaN to
/// 1), where [`floor_small`] truncates it as `as u8` does, in lanes the compiler vectorises.
#[inline(always)]
fn coverage_byte(c: f32) -> u8 {
    let v = c.abs();
    let v = if v < 1.0 { v } else { 1.0 };
    floor_small(v * 255.0 + 0.5)
}

/// `x as u8` for `x` in `[0, 256)`, without the saturating
/// conversion (which the compiler does one lane at a time): `x + 2²³` rounds `x` to the
/// nearest integer in the low mantissa bits (exactly: the sum's spacing is 1), and one is
/// taken off where that rounded up. `floor_small_is_the_saturating_cast` checks every
/// `f32` in `[0.5, 255.5]`.
#[inline(always)]
fn floor_small(x: f32) -> u8 {
    let r = (x + 8_388_608.0).to_bits() as i32 - 0x4b00_0000;
    (r - i32::from(r as f32 > x)) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cover(w: usize, h: usize, polys: &[&[DVec2]]) -> Vec<f64> {
        let mut c = Coverage::new(w, h);
        for p in polys {
            c.add(p);
        }
        let mut out = vec![0u8; w * h];
        c.finish(&mut out);
        out.iter().map(|&b| f64::from(b) / 255.0).collect()
    }

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    /// The coverage sums to the polygon's area (within the byte rounding), in either
    /// orientation, for a sliver a tenth of a pixel thick: every column it crosses is
    /// covered by about a tenth.
    #[test]
    fn coverage_is_the_area_even_for_a_sliver() {
        let sliver = [v(1.0, 5.3), v(30.0, 7.9), v(30.0, 8.0), v(1.0, 5.4)];
        for poly in [sliver.to_vec(), sliver.iter().rev().copied().collect()] {
            let c = cover(32, 12, &[&poly]);
            let total: f64 = c.iter().sum();
            assert!((total - 29.0 * 0.1).abs() < 0.1, "{total}");
            for u in 2..29 {
                let col: f64 = (0..12).map(|r| c[r * 32 + u]).sum();
                assert!((col - 0.1).abs() < 0.03, "column {u}: {col}");
            }
        }
    }

    /// The truncation equals the saturating `as u8` for every `f32` in `[0.5, 255.5]`,
    /// the range of `v · 255 + 0.5` for `v` in `[0, 1]`; and the whole byte conversion
    /// equals the former one on a sample of sums (either sign, beyond 1, NaN, infinities).
    #[test]
    fn floor_small_is_the_saturating_cast() {
        for bits in 0.5f32.to_bits()..=255.5f32.to_bits() {
            let x = f32::from_bits(bits);
            assert_eq!(floor_small(x), x as u8, "{x:e}");
        }
        let reference = |c: f32| {
            let v = c.abs();
            let v = if v < 1.0 { v } else { 1.0 };
            (v * 255.0 + 0.5) as u8
        };
        let one = 1.0f32.to_bits();
        let sums = (0..=one).step_by(97).chain([one + 1, 2.0f32.to_bits()]);
        for c in sums.map(f32::from_bits).chain([f32::INFINITY, f32::NAN]) {
            for c in [c, -c] {
                assert_eq!(coverage_byte(c), reference(c), "{c:e}");
            }
        }
    }

    /// Frames that cover different pixels: each frame's mask equals a fresh one's (the
    /// bytes a former frame wrote and this one does not are zero again).
    /// Every row of the mask is zero outside the bytes [`Coverage::row_span`] says the
    /// last finish wrote, frame after frame (a row's span shrinking, moving and emptying).
    #[test]
    fn mask_rows_are_zero_outside_their_span() {
        let (w, h) = (37, 23);
        let mut c = Coverage::new(w, h);
        let mut out = vec![0u8; w * h];
        let frames: [&[&[DVec2]]; 4] = [
            &[&[v(2.0, 1.0), v(30.5, 3.0), v(29.0, 12.2), v(3.3, 9.0)]],
            &[&[v(20.0, 5.0), v(22.0, 5.0), v(22.0, 20.0), v(20.0, 20.0)]],
            &[],
            &[
                &[v(-5.0, -5.0), v(10.0, 0.5), v(4.0, 30.0)],
                &[v(33.0, 2.0), v(36.9, 2.0), v(36.9, 2.4)],
            ],
        ];
        let mut touched = 0;
        for polys in frames {
            for p in polys {
                c.add(p);
            }
            c.finish(&mut out);
            for y in 0..h {
                let (a, b) = c.row_span(y);
                let row = &out[y * w..(y + 1) * w];
                for (x, &byte) in row.iter().enumerate() {
                    if byte != 0 {
                        assert!(a <= x && x < b, "row {y} pixel {x} outside {a}..{b}");
                        touched += 1;
                    }
                }
            }
        }
        assert!(touched > 100, "{touched}");
    }

    #[test]
    fn a_reused_mask_equals_a_fresh_one() {
        let frames: [&[DVec2]; 4] = [
            &[v(1.0, 1.0), v(30.0, 2.0), v(30.0, 9.0), v(1.0, 8.0)],
            &[v(10.0, 3.0), v(12.5, 3.0), v(12.5, 5.5), v(10.0, 5.5)],
            &[],
            &[v(-5.0, 6.0), v(40.0, 6.3), v(40.0, 6.5), v(-5.0, 6.2)],
        ];
        let mut reused = Coverage::new(32, 12);
        let mut out = vec![0u8; 32 * 12];
        for (i, poly) in frames.iter().enumerate() {
            if !poly.is_empty() {
                reused.add(poly);
            }
            reused.finish(&mut out);
            let mut fresh = Coverage::new(32, 12);
            if !poly.is_empty() {
                fresh.add(poly);
            }
            let mut want = vec![0u8; 32 * 12];
            fresh.finish(&mut want);
            assert_eq!(out, want, "frame {i}");
        }
    }

    /// A pixel-aligned square is exactly covered; a half-pixel offset halves its edges;
    /// polygons reaching beyond the image are clipped to it.
    #[test]
    fn squares_and_clipping() {
        let c = cover(
            8,
            8,
            &[&[v(2.0, 2.0), v(5.0, 2.0), v(5.0, 5.0), v(2.0, 5.0)]],
        );
        for y in 0..8 {
            for x in 0..8 {
                let want = if (2..5).contains(&x) && (2..5).contains(&y) {
                    1.0
                } else {
                    0.0
                };
                assert_eq!(c[y * 8 + x], want, "({x}, {y})");
            }
        }
        let c = cover(
            8,
            8,
            &[&[v(2.5, 2.0), v(5.5, 2.0), v(5.5, 5.0), v(2.5, 5.0)]],
        );
        assert!((c[2 * 8 + 2] - 0.5).abs() < 0.01 && (c[2 * 8 + 5] - 0.5).abs() < 0.01);
        assert_eq!(c[2 * 8 + 3], 1.0);
        let c = cover(
            8,
            8,
            &[&[v(-3.0, -3.0), v(20.0, -3.0), v(20.0, 20.0), v(-3.0, 20.0)]],
        );
        assert!(c.iter().all(|&x| x == 1.0));
        // a second frame starts empty
        let mut cov = Coverage::new(8, 8);
        cov.add(&[v(1.0, 1.0), v(3.0, 1.0), v(3.0, 3.0)]);
        let mut out = vec![0u8; 64];
        cov.finish(&mut out);
        cov.finish(&mut out);
        assert!(out.iter().all(|&b| b == 0));
    }
}
