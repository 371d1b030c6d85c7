//! The surface-id rasteriser: tiny-skia 0.12's fill of a path without anti-aliasing
//! (non-zero winding rule, `Transform::identity()`, a solid paint in `BlendMode::Source`),
//! ported for what the renderer fills — closed polygons of line segments — and writing a
//! `u16` surface id per covered pixel instead of an RGBA colour.
//!
//! Same pixels as tiny-skia, step for step: the path's bounds and the painter's
//! rejections (a path of nearly zero width or height, or too big for its fixed-point
//! maths), the conservative integer bounds that decide whether the path lies inside the
//! frame, else each segment clipped to the frame (above and below dropped, left and right
//! turned into vertical segments on the frame's sides, in single and double precision
//! as tiny-skia does it), the line edges in 26.6 and 16.16 fixed point with vertical
//! edges combined, sorted by first row and x, and the scanline walk over the linked list
//! of active edges (a pixel is covered where the winding number of its row's span is
//! non-zero, the span ends rounded from the edges' 16.16 x). What the port drops is what
//! the renderer never uses: curves, anti-aliasing, masks, shaders, blending, transforms
//! and the tiling of frames wider or taller than 8191 pixels (camera presets are at
//! most 4096). `rasteriser_matches_tiny_skia` in the tests fills random polygons both ways
//! and compares every pixel.

/// No link (tiny-skia's `None` of `Option<u32>`).
const NONE: u32 = u32::MAX;
/// tiny-skia's `SCALAR_NEARLY_ZERO`.
const NEARLY_ZERO: f32 = 1.0 / (1 << 12) as f32;
/// tiny-skia's limit of `is_too_big_for_math`: a quarter of `f32::MAX`.
const TOO_BIG: f32 = 3.402_823_5e38 * 0.25;
/// tiny-skia's `CONSERVATIVE_ROUND_BIAS`: 0.5 + 1.5 / 64.
const ROUND_BIAS: f64 = 0.5 + 1.5 / 64.0;

/// A line edge (tiny-skia's `LineEdge`): its x at the current row (16.16 fixed point),
/// change per row, first and last row, winding (±1), and its links in the list of edges.
#[derive(Debug, Clone, Copy)]
struct Edge {
    prev: u32,
    next: u32,
    x: i32,
    dx: i32,
    first_y: i32,
    last_y: i32,
    winding: i8,
}

/// Reusable buffers of the rasteriser: the path being built (points and the end of each
/// closed contour), the edges of a fill, and which rows of the frame no fill has written
/// yet.
#[derive(Debug, Default)]
pub(crate) struct Raster {
    pts: Vec<[f32; 2]>,
    ends: Vec<usize>,
    edges: Vec<Edge>,
    /// Per row of the frame between [`Raster::begin_frame`] and [`Raster::end_frame`]:
    /// whether its ids are still last frame's (its first span clears the rest of it).
    stale: Vec<bool>,
}

impl Raster {
    /// Starts a frame of `h` rows whose ids are last frame's: each row is cleared to 0 by
    /// the first span a fill writes into it (everything but the span) or, if none does, by
    /// [`Raster::end_frame`], as if the frame had been cleared first, without writing the
    /// pixels of a row's first span twice.
    pub fn begin_frame(&mut self, h: u32) {
        self.stale.clear();
        self.stale.resize(h as usize, true);
    }

    /// Ends a frame begun by [`Raster::begin_frame`]: the rows no fill wrote are cleared
    /// to 0 (`ids`: rows of `w` ids).
    pub fn end_frame(&mut self, ids: &mut [u16], w: u32) {
        let w = w as usize;
        for (row, stale) in ids.chunks_exact_mut(w.max(1)).zip(&mut self.stale) {
            if std::mem::take(stale) {
                row.fill(0);
            }
        }
        self.stale.clear();
    }

    /// Starts a new path.
    pub fn clear(&mut self) {
        self.pts.clear();
        self.ends.clear();
    }

    /// Adds a closed contour through `pts` (as `move_to`, `line_to`…, `close`).
    pub fn contour(&mut self, pts: impl IntoIterator<Item = [f32; 2]>) {
        let start = self.pts.len();
        self.pts.extend(pts);
        if self.pts.len() > start {
            self.ends.push(self.pts.len());
        }
    }

    /// Fills the path's interior (non-zero winding) with `id` in `ids`, a `w` × `h` frame
    /// of rows of `w` ids: the pixels tiny-skia's `fill_path` would paint.
    #[inline(always)]
    pub fn fill(&mut self, ids: &mut [u16], w: u32, h: u32, id: u16) {
        // PathBuilder::finish: a path of one point, or with a non-finite one, is none
        if self.pts.len() < 2 || ids.len() < w as usize * h as usize || w == 0 || h == 0 {
            return;
        }
        let (mut l, mut t) = (f32::INFINITY, f32::INFINITY);
        let (mut r, mut b) = (f32::NEG_INFINITY, f32::NEG_INFINITY);
        for &[x, y] in &self.pts {
            if !(x.is_finite() && y.is_finite()) {
                return;
            }
            l = l.min(x);
            r = r.max(x);
            t = t.min(y);
            b = b.max(y);
        }
        if !(r - l).is_finite() || !(b - t).is_finite() {
            return;
        }
        // the painter: empty paths and horizontal or vertical lines are not filled, nor
        // paths too big for the fixed-point maths
        if (r - l).abs() <= NEARLY_ZERO || (b - t).abs() <= NEARLY_ZERO {
            return;
        }
        if !(l >= -TOO_BIG && t >= -TOO_BIG && r <= TOO_BIG && b <= TOO_BIG) {
            return;
        }
        // scan::path::fill_path: conservative integer bounds
        let down = |v: f32| saturate_i32((f64::from(v) - ROUND_BIAS).ceil());
        let up = |v: f32| saturate_i32((f64::from(v) + ROUND_BIAS).floor());
        let (il, it, ir, ib) = (down(l), down(t), up(r), up(b));
        let (Some(iw), Some(ih)) = (ir.checked_sub(il), ib.checked_sub(it)) else {
            return;
        };
        if iw <= 0 || ih <= 0 {
            return;
        }
        let (wi, hi) = (w as i32, h as i32);
        let contained = il >= 0 && it >= 0 && ir <= wi && ib <= hi;
        // fill_path_impl
        self.edges.clear();
        let clip = [0.0, 0.0, w as f32, h as f32];
        for c in 0..self.ends.len() {
            let start = if c == 0 { 0 } else { self.ends[c - 1] };
            let end = self.ends[c];
            for i in start..end {
                let p0 = self.pts[i];
                let p1 = self.pts[if i + 1 == end { start } else { i + 1 }];
                if contained {
                    push_line(&mut self.edges, p0, p1);
                } else {
                    let mut out = [[0.0f32; 2]; 4];
                    let n = clip_line([p0, p1], clip, &mut out);
                    for k in 1..n {
                        push_line(&mut self.edges, out[k - 1], out[k]);
                    }
                }
            }
        }
        if self.edges.len() < 2 {
            return;
        }
        // a stable sort by first row, then x
        self.edges.sort_by(|a, b| {
            if a.first_y == b.first_y {
                a.x.cmp(&b.x)
            } else {
                a.first_y.cmp(&b.first_y)
            }
        });
        for (i, e) in self.edges.iter_mut().enumerate() {
            e.prev = i as u32;
            e.next = i as u32 + 2;
        }
        let sentinel = |prev, next, x, first_y| Edge {
            prev,
            next,
            x,
            dx: 0,
            first_y,
            last_y: 0,
            winding: 0,
        };
        self.edges.insert(0, sentinel(NONE, 1, i32::MIN, i32::MIN));
        let last = self.edges.len() as u32 - 1;
        self.edges.push(sentinel(last, NONE, 0, i32::MAX));
        let (mut start_y, mut stop_y) = (it, ib);
        if !contained && start_y < 0 {
            start_y = 0;
        }
        if !contained && stop_y > hi {
            stop_y = hi;
        }
        let (Ok(start_y), Ok(stop_y)) = (u32::try_from(start_y), u32::try_from(stop_y)) else {
            return;
        };
        let spans = Spans {
            ids,
            stale: &mut self.stale,
            w,
            h,
            id,
        };
        walk_edges(&mut self.edges, start_y, stop_y, w, spans);
    }
}

/// `f64` to `i32`, saturating (tiny-skia's `i32::saturate_from`; NaN gives 0 as `as`
/// does).
fn saturate_i32(v: f64) -> i32 {
    v as i32
}

/// `value << shift` in 32 bits, wrapping (tiny-skia's `left_shift`).
fn left_shift(value: i32, shift: u32) -> i32 {
    ((value as u32) << shift) as i32
}

/// 26.6 rounding to an integer.
fn fdot6_round(n: i32) -> i32 {
    n.wrapping_add(32) >> 6
}

/// 26.6 quotient as 16.16.
fn fdot6_div(a: i32, b: i32) -> i32 {
    if i16::try_from(a).is_ok() {
        left_shift(a, 16) / b
    } else {
        let v = (((a as i64) as u64) << 16) as i64 / i64::from(b);
        v.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
    }
}

/// 16.16 product.
fn fdot16_mul(a: i32, b: i32) -> i32 {
    ((i64::from(a) * i64::from(b)) >> 16) as i32
}

/// The line edge from `p0` to `p1` (tiny-skia's `LineEdge::new` without a shift), or none
/// for a line that covers no row's centre.
#[inline(always)]
fn line_edge(p0: [f32; 2], p1: [f32; 2]) -> Option<Edge> {
    let scale = 64.0f32;
    let mut x0 = (p0[0] * scale) as i32;
    let mut y0 = (p0[1] * scale) as i32;
    let mut x1 = (p1[0] * scale) as i32;
    let mut y1 = (p1[1] * scale) as i32;
    let mut winding = 1;
    if y0 > y1 {
        std::mem::swap(&mut x0, &mut x1);
        std::mem::swap(&mut y0, &mut y1);
        winding = -1;
    }
    let top = fdot6_round(y0);
    let bottom = fdot6_round(y1);
    if top == bottom {
        return None;
    }
    let slope = fdot6_div(x1.wrapping_sub(x0), y1.wrapping_sub(y0));
    let dy = left_shift(top, 6).wrapping_add(32).wrapping_sub(y0);
    Some(Edge {
        prev: NONE,
        next: NONE,
        x: left_shift(x0.wrapping_add(fdot16_mul(slope, dy)), 10),
        dx: slope,
        first_y: top,
        last_y: bottom - 1,
        winding,
    })
}

/// How a vertical edge combines with the one before it (tiny-skia's `Combine`).
enum Combine {
    No,
    Partial,
    Total,
}

/// tiny-skia's `combine_vertical` of a vertical `edge` with the `last` edge pushed.
fn combine_vertical(edge: &Edge, last: &mut Edge) -> Combine {
    if last.dx != 0 || edge.x != last.x {
        return Combine::No;
    }
    if edge.winding == last.winding {
        return if edge.last_y + 1 == last.first_y {
            last.first_y = edge.first_y;
            Combine::Partial
        } else if edge.first_y == last.last_y + 1 {
            last.last_y = edge.last_y;
            Combine::Partial
        } else {
            Combine::No
        };
    }
    if edge.first_y == last.first_y {
        return if edge.last_y == last.last_y {
            Combine::Total
        } else if edge.last_y < last.last_y {
            last.first_y = edge.last_y + 1;
            Combine::Partial
        } else {
            last.first_y = last.last_y + 1;
            last.last_y = edge.last_y;
            last.winding = edge.winding;
            Combine::Partial
        };
    }
    if edge.last_y == last.last_y {
        if edge.first_y > last.first_y {
            last.last_y = edge.first_y - 1;
        } else {
            last.last_y = last.first_y - 1;
            last.first_y = edge.first_y;
            last.winding = edge.winding;
        }
        return Combine::Partial;
    }
    Combine::No
}

/// tiny-skia's `BasicEdgeBuilder::push_line`.
#[inline(always)]
fn push_line(edges: &mut Vec<Edge>, p0: [f32; 2], p1: [f32; 2]) {
    let Some(edge) = line_edge(p0, p1) else {
        return;
    };
    let combine = match edges.last_mut() {
        Some(last) if edge.dx == 0 => combine_vertical(&edge, last),
        _ => Combine::No,
    };
    match combine {
        Combine::Total => {
            edges.pop();
        }
        Combine::Partial => {}
        Combine::No => edges.push(edge),
    }
}

/// The segment `src` clipped to `clip` = `[left, top, right, bottom]` as tiny-skia's
/// `line_clipper::clip` does it for scan conversion (parts above or below dropped, parts
/// left or right of the clip turned into vertical segments on its sides, the original
/// direction kept): its points in `out`, returns how many (0, or 2 ..= 4).
#[inline(always)]
fn clip_line(src: [[f32; 2]; 2], clip: [f32; 4], out: &mut [[f32; 2]; 4]) -> usize {
    let [left, top, right, bottom] = clip;
    let (mut i0, mut i1) = if src[0][1] < src[1][1] {
        (0, 1)
    } else {
        (1, 0)
    };
    if src[i1][1] <= top || src[i0][1] >= bottom {
        return 0;
    }
    let mut tmp = src;
    if src[i0][1] < top {
        tmp[i0] = [sect_with_horizontal(&src, top), top];
    }
    if tmp[i1][1] > bottom {
        tmp[i1] = [sect_with_horizontal(&src, bottom), bottom];
    }
    let mut storage = [[0.0f32; 2]; 4];
    let mut count = 1;
    let mut reverse;
    if src[0][0] < src[1][0] {
        (i0, i1, reverse) = (0, 1, false);
    } else {
        (i0, i1, reverse) = (1, 0, true);
    }
    let result: &[[f32; 2]] = if tmp[i1][0] <= left {
        tmp[0][0] = left;
        tmp[1][0] = left;
        reverse = false;
        &tmp
    } else if tmp[i0][0] >= right {
        tmp[0][0] = right;
        tmp[1][0] = right;
        reverse = false;
        &tmp
    } else {
        let mut k = 0;
        if tmp[i0][0] < left {
            storage[k] = [left, tmp[i0][1]];
            k += 1;
            storage[k] = [left, sect_clamp_with_vertical(&tmp, left)];
        } else {
            storage[k] = tmp[i0];
        }
        k += 1;
        if tmp[i1][0] > right {
            storage[k] = [right, sect_clamp_with_vertical(&tmp, right)];
            k += 1;
            storage[k] = [right, tmp[i1][1]];
        } else {
            storage[k] = tmp[i1];
        }
        count = k;
        &storage
    };
    if reverse {
        for i in 0..=count {
            out[count - i] = result[i];
        }
    } else {
        out[..=count].copy_from_slice(&result[..=count]);
    }
    count + 1
}

/// x where the segment meets the row line at `y` (double precision, pinned to the
/// segment's x range; a nearly horizontal segment: the mean of its ends' x).
fn sect_with_horizontal(src: &[[f32; 2]; 2], y: f32) -> f32 {
    let dy = src[1][1] - src[0][1];
    if dy.abs() <= NEARLY_ZERO {
        (src[0][0] + src[1][0]) * 0.5
    } else {
        let (x0, y0) = (f64::from(src[0][0]), f64::from(src[0][1]));
        let (x1, y1) = (f64::from(src[1][0]), f64::from(src[1][1]));
        let v = x0 + (f64::from(y) - y0) * (x1 - x0) / (y1 - y0);
        pin_unsorted_f64(v, x0, x1) as f32
    }
}

/// y where the segment meets the column line at `x`, pinned to its y range.
fn sect_clamp_with_vertical(src: &[[f32; 2]; 2], x: f32) -> f32 {
    let dx = src[1][0] - src[0][0];
    let y = if dx.abs() <= NEARLY_ZERO {
        (src[0][1] + src[1][1]) * 0.5
    } else {
        let (x0, y0) = (f64::from(src[0][0]), f64::from(src[0][1]));
        let (x1, y1) = (f64::from(src[1][0]), f64::from(src[1][1]));
        (y0 + (f64::from(x) - x0) * (y1 - y0) / (x1 - x0)) as f32
    };
    let (lo, hi) = if src[1][1] < src[0][1] {
        (src[1][1], src[0][1])
    } else {
        (src[0][1], src[1][1])
    };
    if y < lo {
        lo
    } else if y > hi {
        hi
    } else {
        y
    }
}

/// `value` pinned to the range of two unsorted limits.
fn pin_unsorted_f64(value: f64, a: f64, b: f64) -> f64 {
    let (lo, hi) = if b < a { (b, a) } else { (a, b) };
    if value < lo {
        lo
    } else if value > hi {
        hi
    } else {
        value
    }
}

/// Where a fill writes its spans: the frame's ids (`w` × `h`), the rows still to be
/// cleared ([`Raster::begin_frame`]; none outside a frame) and the id.
struct Spans<'a> {
    ids: &'a mut [u16],
    stale: &'a mut [bool],
    w: u32,
    h: u32,
    id: u16,
}

impl Spans<'_> {
    /// Fills `width` pixels of row `y` from `x` with the id (tiny-skia's `blit_h`; kept
    /// inside the frame, where tiny-skia would have panicked instead), the rest of the row
    /// with 0 if this is the first span written into it this frame.
    #[inline(always)]
    fn blit_h(&mut self, x: u32, y: u32, width: u32) {
        let (w, h) = (self.w, self.h);
        if y >= h || x >= w {
            return;
        }
        let row = &mut self.ids[y as usize * w as usize..(y as usize + 1) * w as usize];
        let (x, end) = (
            x as usize,
            (x as usize).saturating_add(width as usize).min(w as usize),
        );
        if let Some(stale) = self.stale.get_mut(y as usize)
            && std::mem::take(stale)
        {
            row[..x].fill(0);
            row[end..].fill(0);
        }
        row[x..end].fill(self.id);
    }
}

/// tiny-skia's `walk_edges` for the non-zero winding rule over the linked list `edges`
/// (head and tail sentinels included), rows `start_y..stop_y`.
#[inline(always)]
fn walk_edges(edges: &mut [Edge], start_y: u32, stop_y: u32, right_clip: u32, mut spans: Spans) {
    let mut curr_y = start_y;
    loop {
        let mut wind = 0i32;
        let mut left = 0u32;
        let mut prev_x = edges[0].x;
        let mut curr = edges[0].next as usize;
        while edges[curr].first_y <= curr_y as i32 {
            let x = (edges[curr].x.wrapping_add(1 << 15) >> 16) as u32;
            if wind == 0 {
                left = x;
            }
            wind += i32::from(edges[curr].winding);
            if wind == 0 {
                let width = x.wrapping_sub(left);
                if width != 0 {
                    spans.blit_h(left, curr_y, width);
                }
            }
            let next = edges[curr].next;
            if edges[curr].last_y == curr_y as i32 {
                remove_edge(curr, edges);
            } else {
                let new_x = edges[curr].x.wrapping_add(edges[curr].dx);
                edges[curr].x = new_x;
                if new_x < prev_x {
                    backward_insert_edge_based_on_x(curr, edges);
                } else {
                    prev_x = new_x;
                }
            }
            curr = next as usize;
        }
        if wind != 0 {
            let width = right_clip.wrapping_sub(left);
            if width != 0 {
                spans.blit_h(left, curr_y, width);
            }
        }
        curr_y += 1;
        if curr_y >= stop_y {
            break;
        }
        // (the call returns at once unless an edge starts in this row)
        if edges[curr].first_y == curr_y as i32 {
            insert_new_edges(curr, curr_y as i32, edges);
        }
    }
}

fn remove_edge(curr: usize, edges: &mut [Edge]) {
    let (prev, next) = (edges[curr].prev, edges[curr].next);
    edges[prev as usize].next = next;
    edges[next as usize].prev = prev;
}

fn backward_insert_edge_based_on_x(curr: usize, edges: &mut [Edge]) {
    let x = edges[curr].x;
    let mut prev = edges[curr].prev as usize;
    while prev != 0 {
        if edges[prev].x > x {
            prev = edges[prev].prev as usize;
        } else {
            break;
        }
    }
    let next = edges[prev].next as usize;
    if next != curr {
        remove_edge(curr, edges);
        insert_edge_after(curr, prev, edges);
    }
}

fn insert_edge_after(curr: usize, after: usize, edges: &mut [Edge]) {
    edges[curr].prev = after as u32;
    edges[curr].next = edges[after].next;
    let after_next = edges[after].next as usize;
    edges[after_next].prev = curr as u32;
    edges[after].next = curr as u32;
}

fn backward_insert_start(mut prev: usize, x: i32, edges: &[Edge]) -> usize {
    while edges[prev].prev != NONE {
        prev = edges[prev].prev as usize;
        if edges[prev].x <= x {
            break;
        }
    }
    prev
}

fn insert_new_edges(mut new: usize, curr_y: i32, edges: &mut [Edge]) {
    if edges[new].first_y != curr_y {
        return;
    }
    let prev = edges[new].prev as usize;
    if edges[prev].x <= edges[new].x {
        return;
    }
    let mut start = backward_insert_start(prev, edges[new].x, edges);
    loop {
        let next = edges[new].next as usize;
        let mut keep = false;
        loop {
            let after = edges[start].next as usize;
            if after == new {
                keep = true;
                break;
            }
            if edges[after].x >= edges[new].x {
                break;
            }
            start = after;
        }
        if !keep {
            remove_edge(new, edges);
            insert_edge_after(new, start, edges);
        }
        start = new;
        new = next;
        if edges[new].first_y != curr_y {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    use tiny_skia::{BlendMode, Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

    /// Frames painted over the last frame's ids, each row cleared by its first span (or
    /// at the end of the frame), equal frames painted into a cleared buffer: random
    /// polygons, some frames with none, some with only a few rows or columns touched.
    #[test]
    fn rows_cleared_by_their_first_span_equal_a_cleared_frame() {
        let mut rng = ChaCha8Rng::seed_from_u64(16);
        let (w, h) = (64u32, 48u32);
        let mut raster = Raster::default();
        let mut reused = vec![0u16; (w * h) as usize];
        for frame in 0..300 {
            let mut cleared = vec![0u16; (w * h) as usize];
            let polys: Vec<(Vec<[f32; 2]>, u16)> = (0..frame % 5)
                .map(|i| {
                    let spread = [3.0, 20.0, 80.0][(frame + i) % 3];
                    let (cx, cy) = (
                        rng.random_range(-0.3..1.3) * w as f32,
                        rng.random_range(-0.3..1.3) * h as f32,
                    );
                    let pts = (0..rng.random_range(3..7))
                        .map(|_| {
                            [
                                cx + rng.random_range(-1.0..1.0) * spread,
                                cy + rng.random_range(-1.0..1.0) * spread,
                            ]
                        })
                        .collect();
                    (pts, 1 + (frame * 7 + i) as u16)
                })
                .collect();
            raster.begin_frame(h);
            for (pts, id) in &polys {
                raster.clear();
                raster.contour(pts.iter().copied());
                raster.fill(&mut reused, w, h, *id);
            }
            raster.end_frame(&mut reused, w);
            for (pts, id) in &polys {
                raster.clear();
                raster.contour(pts.iter().copied());
                raster.fill(&mut cleared, w, h, *id);
            }
            assert_eq!(reused, cleared, "frame {frame}");
        }
    }

    /// Random polygons (some convex, some not, some reaching far beyond the frame, some
    /// tiny, some with vertical and horizontal edges, several per path) filled by tiny-skia
    /// and by the port: the same pixels, every time.
    #[test]
    fn rasteriser_matches_tiny_skia() {
        let mut rng = ChaCha8Rng::seed_from_u64(15);
        let mut raster = Raster::default();
        for (w, h) in [(208u32, 160u32), (320, 240), (17, 9)] {
            let mut pixmap = Pixmap::new(w, h).unwrap();
            let mut ids = vec![0u16; (w * h) as usize];
            for case in 0..4000 {
                pixmap.fill(Color::from_rgba8(0, 0, 0, 255));
                ids.fill(0);
                let mut pb = PathBuilder::new();
                raster.clear();
                let contours = 1 + case % 3;
                for _ in 0..contours {
                    let n = rng.random_range(3..9);
                    let spread = [2.0, 20.0, 200.0, 2000.0][case % 4];
                    let (cx, cy) = (
                        rng.random_range(-0.5..1.5) * w as f64,
                        rng.random_range(-0.5..1.5) * h as f64,
                    );
                    let mut pts: Vec<[f32; 2]> = (0..n)
                        .map(|_| {
                            [
                                (cx + rng.random_range(-1.0..1.0) * spread) as f32,
                                (cy + rng.random_range(-1.0..1.0) * spread) as f32,
                            ]
                        })
                        .collect();
                    if case % 5 == 0 {
                        // snap to half pixels: vertical and horizontal edges, exact ties
                        for p in &mut pts {
                            p[0] = (p[0] * 2.0).round() / 2.0;
                            p[1] = (p[1] * 2.0).round() / 2.0;
                        }
                    }
                    for (i, p) in pts.iter().enumerate() {
                        if i == 0 {
                            pb.move_to(p[0], p[1]);
                        } else {
                            pb.line_to(p[0], p[1]);
                        }
                    }
                    pb.close();
                    raster.contour(pts.iter().copied());
                }
                let id = 1 + (case % 700) as u16;
                if let Some(path) = pb.finish() {
                    let [lo, hi] = id.to_le_bytes();
                    let mut paint = Paint {
                        anti_alias: false,
                        blend_mode: BlendMode::Source,
                        ..Paint::default()
                    };
                    paint.set_color_rgba8(lo, hi, 0, 255);
                    pixmap.fill_path(
                        &path,
                        &paint,
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                }
                raster.fill(&mut ids, w, h, id);
                for (i, (px, &got)) in pixmap.data().chunks_exact(4).zip(&ids).enumerate() {
                    let want = u16::from_le_bytes([px[0], px[1]]);
                    assert_eq!(got, want, "{w}x{h} case {case}: pixel {i}");
                }
            }
        }
    }
}
