//! The white SPL ball for the scan-line detector (white with black patches, on a field
//! whose lines and goals are white too). The rules are in the module docs of
//! [`crate::scanlines`]; this file holds the geometry. Nothing here allocates.
//!
//! The ball's pixels are its white and the unclassified pixels of its patches and its
//! blurred or shaded edge (*ball pixels*: white or unclassified). A ball sitting on the
//! carpet at a given image position has a known size there: the centre's ray meets the
//! plane at the ball's radius, and the ball's angular radius at that distance is
//! `asin(r / D)`. So each seed (a white run on a scan column below the horizon) is grown
//! to a disc of that size and tested.

use crate::colour::ColourClass;
use crate::segment::Segmenter;
use camera::{CameraModel, Horizon};
use glam::{DVec2, DVec3};

/// One measured ball.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct BallFix {
    /// The ball's centre on the ground, robot frame.
    pub centre: DVec2,
    /// Image position of its centre (pixel coordinates).
    pub px: DVec2,
    /// Its predicted radius in the image there, pixels.
    pub rho: f64,
    /// Score of the disc test and the size cross-check, in `(0, 1]`.
    pub quality: f64,
}

/// Most seeds tested per frame.
const MAX_SEEDS: usize = 400;
/// Fewest white pixels a seed run has.
const SEED_MIN: usize = 2;
/// Shortest predicted radius (pixels) of a ball the detector looks for.
const MIN_RHO_PX: f64 = 2.4;
/// Share of ball pixels inside the disc a ball needs. Only the rim's mixed pixels and
/// the centring error let carpet into a ball's disc (at least 0.93 over the 653 discs
/// `tests/white_ball.rs` accepts on balls); where two lines cross, their edge pixels,
/// partly covered and so unclassified, are ball pixels too, and a disc there reaches
/// 0.80 (it was 0.8 while far lines were drawn without their partly covered pixels).
const MIN_BALL_SHARE: f64 = 0.9;
/// Share of white pixels inside the disc a ball needs.
const MIN_WHITE_SHARE: f64 = 0.1;
/// Share of white pixels inside the disc a ball too small to show its patches (radius
/// under [`PATCH_RHO_PX`]) needs: then a junction of lines too thin to be classified
/// (their pixels partly covered, unclassified) with a few white pixels where they
/// overlap looks like a ball in every other count (measured 16 % white at 6.4 m), and
/// only the white tells a ball (sharp, 60–75 % white at 5–6 m). A ball that far blurred
/// by a turning head (11–25 % white) is not reported.
const MIN_SMALL_WHITE_SHARE: f64 = 0.4;
/// Share of unclassified pixels (its black patches) inside the disc a ball needs, once
/// its radius is at least [`PATCH_RHO_PX`].
const MIN_PATCH_SHARE: f64 = 0.04;
/// Radius in pixels from which the patches must show.
const PATCH_RHO_PX: f64 = 3.0;
/// Share of green among the classified pixels of the ring around the disc a ball needs.
const MIN_RING_GREEN: f64 = 0.5;
/// Relative disagreement of the apparent size with the size the range predicts at which
/// the size check halves the quality.
const SIZE_TOLERANCE: f64 = 0.25;
/// Apparent sizes outside this ratio of the predicted one are not a ball.
const SIZE_RATIO: (f64, f64) = (0.7, 1.35);

/// Columns of the size check, as offsets from the centre in radii.
const PROFILE: [f64; 5] = [-0.75, -0.4, 0.0, 0.4, 0.75];

/// Rows of the blur estimate, as offsets from the centre in radii.
const BLUR_ROWS: [f64; 5] = [-0.5, -0.25, 0.0, 0.25, 0.5];

/// Whether a class can be part of the ball's image.
#[inline]
fn ballish(c: ColourClass) -> bool {
    matches!(c, ColourClass::White | ColourClass::None)
}

/// [`ballish`] of a class id (`ColourClass::from_id`: ids past the classes are `None`;
/// `tests::ballish_id_is_ballish`).
#[inline]
fn ballish_id(id: u8) -> bool {
    const G: u8 = ColourClass::Green as u8;
    const Y: u8 = ColourClass::Yellow as u8;
    const B: u8 = ColourClass::SkyBlue as u8;
    const O: u8 = ColourClass::Orange as u8;
    !matches!(id, G | Y | B | O)
}

/// The ball whose centre is seen at image point `px`: its centre on the ground (robot
/// frame) and its radius in the image, pixels. `None` when the ray does not meet the
/// plane at the ball's radius in front of the camera.
fn disc_at(camera: &CameraModel, r: f64, px: DVec2) -> Option<(DVec2, f64)> {
    let g = camera.pixel_to_plane(px, r)?;
    let c = g.extend(r);
    let cam = camera.position_in_robot();
    let d = c - cam;
    let dist = d.length();
    if dist <= r * 1.01 {
        return None;
    }
    // the image points of the sphere's top and bottom as seen from the camera: the
    // centre ± r along the direction perpendicular to the ray in the vertical plane
    let n = d / dist;
    let side = n.cross(DVec3::Z);
    let up = if side.length_squared() > 1e-12 {
        side.normalize().cross(n)
    } else {
        DVec3::X
    };
    let a = camera.project_robot(c + up * r)?;
    let b = camera.project_robot(c - up * r)?;
    let rho = (a - b).length() / 2.0;
    rho.is_finite().then_some((g, rho))
}

/// The centre row `v` of a ball in column `u` whose top edge (`sign = 1`) or bottom edge
/// (`sign = -1`) is at row edge `e`: solves `v = e + sign · ρ(v)`.
fn centre_from_edge(camera: &CameraModel, r: f64, u: f64, e: f64, sign: f64) -> Option<f64> {
    let mut v = e + sign * 3.0;
    for _ in 0..6 {
        let (_, rho) = disc_at(camera, r, DVec2::new(u, v))?;
        v = e + sign * rho;
    }
    Some(v)
}

/// Counts of the classes in a disc and in the ring around it.
#[derive(Debug, Clone, Copy, Default)]
struct DiscCounts {
    n: u32,
    white: u32,
    none: u32,
    /// Unclassified pixels with white above and below them in their column (a patch:
    /// the mixed edge pixels of a line or of the ball itself have not).
    patch: u32,
    ring_green: u32,
    ring_classified: u32,
    /// Sums of the ball pixels' centres inside the disc (their centroid).
    sx: f64,
    sy: f64,
}

/// Whether the unclassified pixel `(x, y)` has white within `reach` rows above and
/// below it in its column (horizontal motion blur leaves that order alone).
#[cfg(test)]
fn enclosed(seg: &Segmenter, x: usize, y: usize, reach: usize) -> bool {
    let h = seg.height();
    let white = |yy: &usize| seg.class_at(x, *yy) == ColourClass::White;
    (y.saturating_sub(reach)..y).rev().any(|yy| white(&yy))
        && (y + 1..(y + 1 + reach).min(h)).any(|yy| white(&yy))
}

/// [`enclosed`] on the cleaned class ids `ids` (row-major, `w` wide, `h` high).
#[inline]
fn enclosed_ids(ids: &[u8], w: usize, h: usize, x: usize, y: usize, reach: usize) -> bool {
    const WHITE: u8 = ColourClass::White as u8;
    (y.saturating_sub(reach)..y)
        .rev()
        .any(|yy| ids[yy * w + x] == WHITE)
        && (y + 1..(y + 1 + reach).min(h)).any(|yy| ids[yy * w + x] == WHITE)
}

/// The largest `q` with `q.sqrt() <= r` (`-∞` when no `q ≥ 0` has it: `r` negative or
/// NaN). `sqrt` is correctly rounded and so monotone, so for every `q ≥ 0`
/// `q.sqrt() <= r` exactly when `q <= sq_limit(r)`, and `q.sqrt() > r` exactly when
/// `q > sq_limit(r)` (both false for a NaN `q`): a distance test without the root
/// (`tests::sq_limit_is_the_root_test`).
fn sq_limit(r: f64) -> f64 {
    if r.is_nan() || r < 0.0 {
        return f64::NEG_INFINITY;
    }
    if r == f64::INFINITY {
        return f64::INFINITY;
    }
    let mut t = r * r;
    while t > 0.0 && t.sqrt() > r {
        t = t.next_down();
    }
    while t.next_up().sqrt() <= r {
        t = t.next_up();
    }
    t
}

/// The pixels `x` in `lo..hi` of a row whose squared distance `q(x) = dx² + dy2` (`dx =
/// x + 0.5 − cx`, evaluated as [`count_disc`] does) is at most `t`, as a range (empty
/// when none). `q` falls and then rises along the row (its rounding is monotone in
/// `|dx|`, which is least at `x = ⌊cx⌋`), so those pixels are one interval: its ends are
/// estimated from the root and then moved pixel by pixel by the exact test.
#[inline(always)]
fn row_interval(lo: i64, hi: i64, cx: f64, dy2: f64, t: f64) -> std::ops::Range<i64> {
    let inside = |x: i64| {
        let dx = x as f64 + 0.5 - cx;
        dx * dx + dy2 <= t
    };
    // the ends the root gives; they are the interval's when each end is inside and its
    // outer neighbour is not (or is off the row)
    let half = (t - dy2).max(0.0).sqrt();
    // (`floor` and `ceil` are calls on the baseline x86-64 target; an estimate needs
    // neither: a truncation off by one only costs the walk)
    let a = (((cx - 0.5 - half) as i64) + 1).max(lo);
    let b = ((cx - 0.5 + half) as i64).min(hi - 1);
    if a <= b
        && inside(a)
        && inside(b)
        && (a == lo || !inside(a - 1))
        && (b == hi - 1 || !inside(b + 1))
    {
        return a..b + 1;
    }
    row_interval_walk(lo, hi, cx, dy2, t)
}

/// [`row_interval`] from the pixel nearest to the centre outwards, for the rows where
/// the root's ends were off (or the interval is empty).
fn row_interval_walk(lo: i64, hi: i64, cx: f64, dy2: f64, t: f64) -> std::ops::Range<i64> {
    if lo >= hi {
        return lo..lo;
    }
    let inside = |x: i64| {
        let dx = x as f64 + 0.5 - cx;
        dx * dx + dy2 <= t
    };
    let xm = (cx.floor() as i64).clamp(lo, hi - 1);
    if !inside(xm) {
        return lo..lo;
    }
    let (mut a, mut b) = (xm, xm);
    while a > lo && inside(a - 1) {
        a -= 1;
    }
    while b + 1 < hi && inside(b + 1) {
        b += 1;
    }
    a..b + 1
}

/// The class counts of the disc of radius `rho` about `c` and of the ring around it
/// (pixel centres at `x + 0.5`, `y + 0.5`): a pixel at distance `d` from `c` is in the
/// disc when `d <= rho`, in the ring when `ring_in < d <= ring_out`. The distances are
/// compared squared against [`sq_limit`]s, the same decisions as comparing the roots,
/// and per row the disc, the ring's inner edge and its outer edge are each one
/// interval ([`row_interval`]); the disc's pixels are visited row by row, left to
/// right, so the centroid's sums are the same sums in the same order
/// (`tests::count_disc_is_the_reference`). The class ids are the segmenter's (0–5).
fn count_disc(seg: &Segmenter, c: DVec2, rho: f64) -> DiscCounts {
    const WHITE: u8 = ColourClass::White as u8;
    const GREEN: u8 = ColourClass::Green as u8;
    const NONE: u8 = ColourClass::None as u8;
    let (wu, hu) = (seg.width(), seg.height());
    let (w, h) = (wu as i64, hu as i64);
    let ids = seg.cleaned();
    let ring_in = rho * 1.3 + 1.0;
    let ring_out = ring_in + (0.5 * rho).max(2.0);
    let (t_disc, t_in, t_out) = (sq_limit(rho), sq_limit(ring_in), sq_limit(ring_out));
    let mut k = DiscCounts::default();
    // a patch spans up to about 0.7 of the ball's radius
    let reach = (0.7 * rho).ceil().max(3.0) as usize;
    let (x0, x1) = (
        (c.x - ring_out).floor() as i64,
        (c.x + ring_out).ceil() as i64,
    );
    let (y0, y1) = (
        (c.y - ring_out).floor() as i64,
        (c.y + ring_out).ceil() as i64,
    );
    // the disc lies inside the ring's inner edge, which lies inside its outer edge
    let nested = t_disc <= t_in && t_in <= t_out;
    let (lo, hi) = (x0.max(0), x1.min(w));
    if lo >= hi {
        return k;
    }
    for y in y0.max(0)..y1.min(h) {
        let dy = y as f64 + 0.5 - c.y;
        let dy2 = dy * dy;
        let yu = y as usize;
        let row = &ids[yu * wu..(yu + 1) * wu];
        if !nested {
            for x in lo..hi {
                let dx = x as f64 + 0.5 - c.x;
                let q = dx * dx + dy2;
                let cl = row[x as usize];
                if q <= t_disc {
                    k.n += 1;
                    match cl {
                        WHITE => k.white += 1,
                        NONE => {
                            k.none += 1;
                            if enclosed_ids(ids, wu, hu, x as usize, yu, reach) {
                                k.patch += 1;
                            }
                        }
                        _ => continue,
                    }
                    k.sx += x as f64 + 0.5;
                    k.sy += y as f64 + 0.5;
                } else if q > t_in && q <= t_out && cl != NONE {
                    k.ring_classified += 1;
                    if cl == GREEN {
                        k.ring_green += 1;
                    }
                }
            }
            continue;
        }
        let disc = row_interval(lo, hi, c.x, dy2, t_disc);
        let inner = row_interval(lo, hi, c.x, dy2, t_in);
        let outer = row_interval(lo, hi, c.x, dy2, t_out);
        k.n += (disc.end - disc.start) as u32;
        let yc = y as f64 + 0.5;
        let xs = disc.start as usize;
        for (j, &cl) in row[xs..disc.end as usize].iter().enumerate() {
            let x = xs + j;
            match cl {
                WHITE => k.white += 1,
                NONE => {
                    k.none += 1;
                    if enclosed_ids(ids, wu, hu, x, yu, reach) {
                        k.patch += 1;
                    }
                }
                _ => continue,
            }
            k.sx += x as f64 + 0.5;
            k.sy += yc;
        }
        // the ring: the outer interval less the inner one (which holds the disc)
        let (ia, ib) = if inner.is_empty() {
            (outer.end, outer.end)
        } else {
            (inner.start, inner.end)
        };
        for part in [outer.start..ia, ib..outer.end] {
            for &cl in &row[part.start as usize..part.end as usize] {
                k.ring_classified += u32::from(cl != NONE);
                k.ring_green += u32::from(cl == GREEN);
            }
        }
    }
    k
}

/// The rows `top..=bottom` of the stretch of ball pixels through `(u, v)` in column `u`,
/// not above row `v_min`, and whether each end is an edge against another class (not the
/// image border or `v_min`).
fn column_stretch(seg: &Segmenter, u: usize, v: usize, v_min: usize) -> (usize, usize, bool, bool) {
    let h = seg.height();
    let mut top = v;
    while top > v_min && ballish(seg.class_at(u, top - 1)) {
        top -= 1;
    }
    let mut bottom = v;
    while bottom + 1 < h && ballish(seg.class_at(u, bottom + 1)) {
        bottom += 1;
    }
    (top, bottom, top > v_min, bottom + 1 < h)
}

/// The columns `left..=right` of the stretch of ball pixels through `(u, v)` in row `v`,
/// at most `reach` pixels either side, and whether both ends are edges.
fn row_stretch(seg: &Segmenter, u: usize, v: usize, reach: usize) -> (usize, usize, bool) {
    let w = seg.width();
    let mut l = u;
    while l > 0 && u - l < reach && ballish(seg.class_at(l - 1, v)) {
        l -= 1;
    }
    let mut r = u;
    while r + 1 < w && r - u < reach && ballish(seg.class_at(r + 1, v)) {
        r += 1;
    }
    let edges = l > 0 && r + 1 < w && u - l < reach && r - u < reach;
    (l, r, edges)
}

/// The ball's centre row (`vertical`) or column from the midpoints of its chords: the
/// stretches of ball pixels in the columns (rows) within 0.8 ρ of `c`, those whose ends
/// are both edges and whose length is within 0.7–1.35 × the chord there (± 2 px; rows:
/// up to 2 ρ longer, motion blur) — the mean of the midpoints within 1 px of their
/// median. `None` with fewer than three such chords.
fn chord_centre(
    seg: &Segmenter,
    c: DVec2,
    rho: f64,
    vertical: bool,
    v_min: &dyn Fn(usize) -> usize,
) -> Option<f64> {
    let (w, h) = (seg.width(), seg.height());
    let mut mids = [0.0f64; 64];
    let mut n = 0;
    let (along, across, lim_along, lim_across) = if vertical {
        (c.x, c.y, w, h)
    } else {
        (c.y, c.x, h, w)
    };
    let lo = (along - 0.8 * rho).ceil().max(0.0) as usize;
    let hi = ((along + 0.8 * rho).floor().max(0.0) as usize).min(lim_along.saturating_sub(1));
    let k = (across.floor().max(0.0) as usize).min(lim_across - 1);
    for i in lo..=hi {
        if n == mids.len() {
            break;
        }
        let (x, y) = if vertical { (i, k) } else { (k, i) };
        if !ballish(seg.class_at(x, y)) {
            continue;
        }
        let d = i as f64 + 0.5 - along;
        let chord = 2.0 * (rho * rho - d * d).max(0.0).sqrt();
        let (a, b, edges) = if vertical {
            let (t, b, te, be) = column_stretch(seg, x, y, v_min(x));
            (t, b, te && be)
        } else {
            row_stretch(seg, x, y, (3.0 * rho).ceil() as usize + 2)
        };
        let len = (b + 1 - a) as f64;
        let longest = if vertical {
            SIZE_RATIO.1 * chord + 2.0
        } else {
            chord + 2.0 * rho + 2.0
        };
        if edges && len >= SIZE_RATIO.0 * chord - 2.0 && len <= longest {
            mids[n] = (a + b + 1) as f64 / 2.0;
            n += 1;
        }
    }
    if n < 3 {
        return None;
    }
    let m = &mut mids[..n];
    m.sort_by(f64::total_cmp);
    let median = m[n / 2];
    let (sum, cnt) = m
        .iter()
        .filter(|x| (*x - median).abs() <= 1.0)
        .fold((0.0, 0u32), |(s, k), x| (s + x, k + 1));
    Some(sum / f64::from(cnt))
}

/// Tests the ball hypothesis grown from the stretch `top..=bottom` of ball pixels in
/// column `u` (with whether each end is an edge against another class); `tested` gets
/// the disc that was tested, if it got that far.
fn test_seed(
    seg: &Segmenter,
    camera: &CameraModel,
    r: f64,
    hz: Option<&Horizon>,
    u: usize,
    (top, bottom, top_edge, bottom_edge): (usize, usize, bool, bool),
    tested: &mut Option<(DVec2, f64)>,
) -> Option<BallFix> {
    let (w, h) = (seg.width(), seg.height());
    let v_min = |u: usize| v_min(hz, u, w, h);
    let uf = u as f64 + 0.5;
    // white crossing the horizon is a post or a robot, never the ball
    if !top_edge && top > 0 {
        return None;
    }
    // a stretch much shorter than the ball would be there (a line crossing the column)
    let (_, rho0) = disc_at(camera, r, DVec2::new(uf, (top + bottom + 1) as f64 / 2.0))?;
    if top_edge && bottom_edge && ((bottom + 1 - top) as f64) < 0.35 * 2.0 * rho0 {
        return None;
    }
    // the centre row from each edge that is one; both: their mean when they agree
    let from_top = top_edge
        .then(|| centre_from_edge(camera, r, uf, top as f64, 1.0))
        .flatten();
    let from_bottom = bottom_edge
        .then(|| centre_from_edge(camera, r, uf, (bottom + 1) as f64, -1.0))
        .flatten();
    let vc = match (from_top, from_bottom) {
        (Some(a), Some(b)) => {
            let (_, rho) = disc_at(camera, r, DVec2::new(uf, (a + b) / 2.0))?;
            if (a - b).abs() <= (0.4 * rho).max(1.5) {
                (a + b) / 2.0
            } else if (bottom + 1 - top) as f64 > 2.0 * rho {
                // longer than a ball: merged with a line above or below; the disc test
                // decides, from the top edge first (a ball standing on a line)
                a
            } else {
                // shorter: the column passes the ball off its centre; the row fixes it
                (top + bottom + 1) as f64 / 2.0
            }
        }
        (Some(a), None) => a,
        (None, Some(b)) => b,
        (None, None) => return None,
    };
    let (_, rho) = disc_at(camera, r, DVec2::new(uf, vc))?;
    if rho < MIN_RHO_PX {
        return None;
    }
    // the centre column from the row through the centre
    let vr = (vc.floor().max(0.0) as usize).min(h - 1);
    let mut c = DVec2::new(uf, vc);
    if ballish(seg.class_at(u, vr)) {
        let (l, rr, edges) = row_stretch(seg, u, vr, (3.0 * rho).ceil() as usize + 2);
        if edges {
            c.x = (l + rr + 1) as f64 / 2.0;
        }
    }
    // refine: the centroid of the ball pixels inside the disc, three times
    let mut rho = rho;
    for _ in 0..3 {
        let k = count_disc(seg, c, rho);
        let m = (k.white + k.none) as f64;
        if m < 1.0 {
            return None;
        }
        c = DVec2::new(k.sx / m, k.sy / m);
        rho = disc_at(camera, r, c)?.1;
    }
    // then the chords: the midpoints of the columns' and rows' stretches of ball pixels
    // (a line entering the disc pulls the centroid, but moves only the few chords it
    // merges with, and those are left out)
    for _ in 0..2 {
        if let Some(y) = chord_centre(seg, c, rho, true, &v_min) {
            c.y = y;
        }
        if let Some(x) = chord_centre(seg, c, rho, false, &v_min) {
            c.x = x;
        }
        rho = disc_at(camera, r, c)?.1;
    }
    let (centre, rho) = disc_at(camera, r, c)?;
    if rho < MIN_RHO_PX {
        return None;
    }
    *tested = Some((c, rho));
    let k = count_disc(seg, c, rho);
    let n = f64::from(k.n.max(1));
    let ball_share = f64::from(k.white + k.none) / n;
    let white_share = f64::from(k.white) / n;
    let patch_share = f64::from(k.patch) / n;
    let ring_green = f64::from(k.ring_green) / f64::from(k.ring_classified.max(1));
    if ball_share < MIN_BALL_SHARE
        || white_share < MIN_WHITE_SHARE
        || (rho >= PATCH_RHO_PX && patch_share < MIN_PATCH_SHARE)
        || (rho < PATCH_RHO_PX && white_share < MIN_SMALL_WHITE_SHARE)
        || k.ring_classified == 0
        || ring_green < MIN_RING_GREEN
    {
        return None;
    }
    // the apparent size, column by column: the height of the ball's pixels in five
    // columns across it against the chord the range predicts there (vertical extents:
    // horizontal motion blur leaves them alone); a column that runs on into a line above
    // or below proves nothing, one much shorter or longer than its chord is not a ball
    let vcr = (c.y.floor().max(0.0) as usize).min(h - 1);
    // horizontal blur smears the ball into a rounded bar: a column at dx from the centre
    // then sees the chord at dx − blur/2; the blur is what rows near the centre are wider
    // than the ball's chord there, the least of them (a line running into a row only
    // widens it; none when every row runs on into lines)
    let ucr = (c.x.floor().max(0.0) as usize).min(w - 1);
    let mut blur = f64::INFINITY;
    for f in BLUR_ROWS {
        let y = c.y + f * rho;
        if y < 0.0 || y >= h as f64 {
            continue;
        }
        let yi = y.floor() as usize;
        if !ballish(seg.class_at(ucr, yi)) {
            continue;
        }
        let (l, rr, edges) = row_stretch(seg, ucr, yi, (3.0 * rho).ceil() as usize + 2);
        if edges {
            let dy = yi as f64 + 0.5 - c.y;
            let chord = 2.0 * (rho * rho - dy * dy).max(0.0).sqrt();
            blur = blur.min((rr + 1 - l) as f64 - chord);
        }
    }
    let blur = if blur.is_finite() {
        blur.clamp(0.0, 2.0 * rho)
    } else {
        0.0
    };
    let (mut ok, mut bad, mut ratio_sum) = (0u32, 0u32, 0.0);
    for f in PROFILE {
        let x = c.x + f * rho;
        if x < 0.0 || x >= w as f64 {
            continue;
        }
        let xi = x.floor() as usize;
        let dx = ((xi as f64 + 0.5 - c.x).abs() - blur / 2.0).max(0.0);
        let chord = 2.0 * (rho * rho - dx * dx).max(0.0).sqrt();
        if !ballish(seg.class_at(xi, vcr)) {
            bad += 1;
            continue;
        }
        let (t, b, te, be) = column_stretch(seg, xi, vcr, v_min(xi));
        if !(te && be) {
            continue;
        }
        let ratio = (b + 1 - t) as f64 / chord.max(1.0);
        let slack = 2.0 / chord.max(1.0);
        if ratio < SIZE_RATIO.0 - slack || ratio > SIZE_RATIO.1 + slack {
            bad += 1;
        } else {
            ok += 1;
            ratio_sum += ratio;
        }
    }
    if ok < 2 || bad > 0 {
        return None;
    }
    let size_q = super::posts::agreement(ratio_sum / f64::from(ok) - 1.0, SIZE_TOLERANCE)
        * f64::from(ok)
        / f64::from(ok + bad);
    // a disc cut by the image border: its centroid is pulled inwards
    let cut = c.x - rho < 0.0 || c.x + rho > w as f64 || c.y + rho > h as f64;
    let q = ball_share * ring_green.min(1.0) * size_q * if cut { 0.5 } else { 1.0 };
    Some(BallFix {
        centre,
        px: c,
        rho,
        quality: q,
    })
}

/// The first row below the horizon in column `u`.
fn v_min(hz: Option<&Horizon>, u: usize, w: usize, h: usize) -> usize {
    hz.map_or(0, |hz| {
        (hz.v_at(u as f64 + 0.5, w as f64).ceil().max(0.0) as usize).min(h)
    })
}

/// Reused buffers of [`find`]: its seed columns, each contiguous, and their per-row
/// bit masks.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    columns: Vec<u8>,
    ballish: Vec<u32>,
    white: Vec<u32>,
}

/// The best white ball in the segmentation (module docs), if any: every stretch of ball
/// pixels with some white on every other scan column below the horizon is a seed (at
/// most [`MAX_SEEDS`] per frame, none inside a ball already found). The seed columns are
/// gathered ([`super::gather`]) and walked by their bit masks ([`column_masks`],
/// [`next_stretch`]): the same stretches, top down, as pixel by pixel.
pub(super) fn find(
    seg: &Segmenter,
    camera: &CameraModel,
    radius_m: f64,
    hz: Option<&Horizon>,
    step: usize,
    scratch: &mut Scratch,
) -> Option<BallFix> {
    let (w, h) = (seg.width(), seg.height());
    let step = (step / 2).max(1);
    let n = w.saturating_sub(step / 2).div_ceil(step);
    let words = h.div_ceil(32);
    scratch.columns.resize(n * h, 0);
    scratch.ballish.resize(words, 0);
    scratch.white.resize(words, 0);
    super::gather::gather(seg.cleaned(), w, h, step, &mut scratch.columns);
    let mut best: Option<BallFix> = None;
    // the discs tested so far (a seed inside one is not tested again)
    let mut discs = [(DVec2::ZERO, 0.0); 16];
    let mut n_discs = 0usize;
    let mut n_seeds = 0usize;
    let mut u = step / 2;
    let mut k = 0;
    'columns: while u < w {
        let v0 = v_min(hz, u, w, h);
        column_masks(
            &scratch.columns[k * h..(k + 1) * h],
            &mut scratch.ballish,
            &mut scratch.white,
        );
        let mut v = v0;
        // the stretch of ball pixels from the first one at or below `v` down, and its
        // white pixels: as `column_stretch(seg, u, top, v0)` (`top` is `v0`, or the
        // pixel above it is not a ball pixel)
        while let Some((top, bottom, white)) = next_stretch(&scratch.ballish, &scratch.white, h, v)
        {
            let (te, be) = (top > v0, bottom + 1 < h);
            debug_assert_eq!((top, bottom, te, be), column_stretch(seg, u, top, v0));
            let mid = DVec2::new(u as f64 + 0.5, (top + bottom + 1) as f64 / 2.0);
            let seen = discs[..n_discs]
                .iter()
                .any(|&(c, rho)| (c - mid).length() <= rho);
            if white >= SEED_MIN && !seen {
                if n_seeds == MAX_SEEDS {
                    break 'columns;
                }
                n_seeds += 1;
                let mut tested = None;
                let stretch = (top, bottom, te, be);
                let fix = test_seed(seg, camera, radius_m, hz, u, stretch, &mut tested);
                if let Some(d) = tested {
                    discs[n_discs % discs.len()] = d;
                    n_discs = (n_discs + 1).min(discs.len());
                }
                if let Some(f) = fix
                    && best.is_none_or(|b| f.quality > b.quality)
                {
                    best = Some(f);
                }
            }
            v = bottom + 1;
        }
        u += step;
        k += 1;
    }
    best
}

/// Per row of a column's class ids `col` (top down), bit `v % 32` of word `v / 32`: in
/// `ballish` whether it is a ball pixel ([`ballish_id`]), in `white` whether it is white
/// (bits past the column's end clear in both). 32 rows at a time in AVX2 registers where
/// the CPU has them (`tests::the_vector_masks_are_the_scalar_ones`).
fn column_masks(col: &[u8], ballish: &mut [u32], white: &mut [u32]) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        crate::simd::avx2(
            simd,
            #[inline(always)]
            || x86::column_masks(simd, col, ballish, white),
        );
        return;
    }
    column_masks_scalar(col, ballish, white);
}

/// [`column_masks`] row by row.
fn column_masks_scalar(col: &[u8], ballish: &mut [u32], white: &mut [u32]) {
    const WHITE: u8 = ColourClass::White as u8;
    ballish.fill(0);
    white.fill(0);
    for (v, &id) in col.iter().enumerate() {
        ballish[v / 32] |= u32::from(ballish_id(id)) << (v % 32);
        white[v / 32] |= u32::from(id == WHITE) << (v % 32);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::ColourClass;
    use pulp::x86::V3;

    /// [`super::column_masks`]: per 32 rows, the ids equal to each class that is not a
    /// ball pixel (green, yellow, sky-blue, orange) and to white, as move masks; a last
    /// partial chunk is padded with green (neither).
    #[inline(always)]
    pub(super) fn column_masks(simd: V3, col: &[u8], ballish: &mut [u32], white: &mut [u32]) {
        let (avx, avx2) = (simd.avx, simd.avx2);
        let id = |c: ColourClass| avx._mm256_set1_epi8(c as u8 as i8);
        let (g, y, b, o, wh) = (
            id(ColourClass::Green),
            id(ColourClass::Yellow),
            id(ColourClass::SkyBlue),
            id(ColourClass::Orange),
            id(ColourClass::White),
        );
        let (chunks, rest) = col.as_chunks::<32>();
        let mut pad = [ColourClass::Green as u8; 32];
        pad[..rest.len()].copy_from_slice(rest);
        let last = (!rest.is_empty()).then_some(&pad);
        for (k, c) in chunks.iter().chain(last).enumerate() {
            let x = pulp::cast(*c);
            let not = avx2._mm256_or_si256(
                avx2._mm256_or_si256(avx2._mm256_cmpeq_epi8(x, g), avx2._mm256_cmpeq_epi8(x, y)),
                avx2._mm256_or_si256(avx2._mm256_cmpeq_epi8(x, b), avx2._mm256_cmpeq_epi8(x, o)),
            );
            ballish[k] = !(avx2._mm256_movemask_epi8(not) as u32);
            white[k] = avx2._mm256_movemask_epi8(avx2._mm256_cmpeq_epi8(x, wh)) as u32;
        }
    }
}

/// The first bit at or after `from` of `words` (bit `i % 32` of word `i / 32`) that is
/// set, or with `clear` clear.
#[inline]
fn first_bit(words: &[u32], from: usize, clear: bool) -> Option<usize> {
    let flip = if clear { u32::MAX } else { 0 };
    let mut k = from / 32;
    let mut bits = (*words.get(k)? ^ flip) & (u32::MAX << (from % 32));
    while bits == 0 {
        k += 1;
        bits = *words.get(k)? ^ flip;
    }
    Some(32 * k + bits.trailing_zeros() as usize)
}

/// The first stretch of ball pixels at or below row `v` of a column of height `h` whose
/// [`column_masks`] are `ballish` and `white`: its top, its bottom (the last ball pixel
/// before a pixel that is not one or the column's end) and its white pixels.
fn next_stretch(
    ballish: &[u32],
    white: &[u32],
    h: usize,
    v: usize,
) -> Option<(usize, usize, usize)> {
    if v >= h {
        return None;
    }
    let top = first_bit(ballish, v, false)?;
    let end = first_bit(ballish, top, true).map_or(h, |e| e.min(h));
    // the white pixels of rows top..end
    let mut n = 0;
    for (k, &wk) in white
        .iter()
        .enumerate()
        .take(end.div_ceil(32))
        .skip(top / 32)
    {
        let lo = top.max(32 * k) - 32 * k;
        let hi = end.min(32 * k + 32) - 32 * k;
        let range = (u32::MAX << lo) & (u32::MAX >> (32 - hi));
        n += (wk & range).count_ones() as usize;
    }
    Some((top, end - 1, n))
}

#[cfg(test)]
mod tests {
    use super::{
        ColourClass, DVec2, DiscCounts, Segmenter, ballish, ballish_id, column_masks,
        column_masks_scalar, count_disc, enclosed, next_stretch, sq_limit,
    };
    use rand::{RngExt, SeedableRng};

    /// `count_disc` as it was: every pixel's distance by its root.
    fn reference(seg: &Segmenter, c: DVec2, rho: f64) -> DiscCounts {
        let (w, h) = (seg.width() as i64, seg.height() as i64);
        let ring_in = rho * 1.3 + 1.0;
        let ring_out = ring_in + (0.5 * rho).max(2.0);
        let mut k = DiscCounts::default();
        let reach = (0.7 * rho).ceil().max(3.0) as usize;
        let (x0, x1) = (
            (c.x - ring_out).floor() as i64,
            (c.x + ring_out).ceil() as i64,
        );
        let (y0, y1) = (
            (c.y - ring_out).floor() as i64,
            (c.y + ring_out).ceil() as i64,
        );
        for y in y0.max(0)..y1.min(h) {
            let dy = y as f64 + 0.5 - c.y;
            for x in x0.max(0)..x1.min(w) {
                let dx = x as f64 + 0.5 - c.x;
                let d = (dx * dx + dy * dy).sqrt();
                let cl = seg.class_at(x as usize, y as usize);
                if d <= rho {
                    k.n += 1;
                    match cl {
                        ColourClass::White => k.white += 1,
                        ColourClass::None => {
                            k.none += 1;
                            if enclosed(seg, x as usize, y as usize, reach) {
                                k.patch += 1;
                            }
                        }
                        _ => continue,
                    }
                    k.sx += x as f64 + 0.5;
                    k.sy += y as f64 + 0.5;
                } else if d > ring_in && d <= ring_out && cl != ColourClass::None {
                    k.ring_classified += 1;
                    if cl == ColourClass::Green {
                        k.ring_green += 1;
                    }
                }
            }
        }
        k
    }

    /// The stretches of a column pixel by pixel (the walk `find` did before the masks).
    fn stretches_reference(col: &[u8], v0: usize) -> Vec<(usize, usize, usize)> {
        let h = col.len();
        let mut out = Vec::new();
        let mut v = v0;
        while v < h {
            if !ballish_id(col[v]) {
                v += 1;
                continue;
            }
            let top = v;
            let mut bottom = v;
            let mut white = usize::from(col[v] == ColourClass::White as u8);
            while bottom + 1 < h && ballish_id(col[bottom + 1]) {
                bottom += 1;
                white += usize::from(col[bottom] == ColourClass::White as u8);
            }
            out.push((top, bottom, white));
            v = bottom + 1;
        }
        out
    }

    #[test]
    fn the_stretches_are_the_pixel_by_pixel_ones() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for h in [1usize, 5, 31, 32, 33, 64, 100, 160, 240] {
            for _ in 0..200 {
                // runs of random class and length (ids past the classes count as none)
                let mut col = Vec::with_capacity(h);
                while col.len() < h {
                    let id = if rng.random_range(0..30) == 0 {
                        9
                    } else {
                        rng.random_range(0..6)
                    };
                    let len = rng.random_range(1..20);
                    col.extend(std::iter::repeat_n(id, len));
                }
                col.truncate(h);
                let words = h.div_ceil(32);
                let (mut b, mut w) = (vec![0u32; words], vec![0u32; words]);
                let (mut bs, mut ws) = (vec![0u32; words], vec![0u32; words]);
                column_masks(&col, &mut b, &mut w);
                column_masks_scalar(&col, &mut bs, &mut ws);
                assert_eq!((&b, &w), (&bs, &ws), "masks, h {h}");
                let v0 = rng.random_range(0..=h);
                let mut got = Vec::new();
                let mut v = v0;
                while let Some(s) = next_stretch(&b, &w, h, v) {
                    got.push(s);
                    v = s.1 + 1;
                }
                assert_eq!(got, stretches_reference(&col, v0), "h {h} v0 {v0}");
            }
        }
    }

    #[test]
    fn ballish_id_is_ballish() {
        for id in 0..=255u8 {
            assert_eq!(ballish_id(id), ballish(ColourClass::from_id(id)), "id {id}");
        }
    }

    #[test]
    fn sq_limit_is_the_root_test() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut rs: Vec<f64> = vec![0.0, -0.0, 1.0, 2.0, 2.4, 3.0, 0.5, 1e-300, 1e300, f64::MAX];
        rs.extend((0..20_000).map(|_| rng.random_range(0.0..80.0)));
        rs.extend((0..2_000).map(|i| f64::from(i) / 8.0));
        for r in rs {
            let t = sq_limit(r);
            // sqrt is monotone: the test at t and at the next double decides every q
            assert!(t.sqrt() <= r, "r {r}: sqrt({t}) > r");
            assert!(t.next_up().sqrt() > r, "r {r}: sqrt(next({t})) <= r");
        }
        assert_eq!(sq_limit(-1.0), f64::NEG_INFINITY);
        assert_eq!(sq_limit(f64::NAN), f64::NEG_INFINITY);
        assert_eq!(sq_limit(f64::INFINITY), f64::INFINITY);
    }

    fn same(a: &DiscCounts, b: &DiscCounts) -> bool {
        (
            a.n,
            a.white,
            a.none,
            a.patch,
            a.ring_green,
            a.ring_classified,
        ) == (
            b.n,
            b.white,
            b.none,
            b.patch,
            b.ring_green,
            b.ring_classified,
        ) && a.sx.to_bits() == b.sx.to_bits()
            && a.sy.to_bits() == b.sy.to_bits()
    }

    #[test]
    fn count_disc_is_the_reference() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for (w, h) in [(320usize, 240usize), (208, 160), (17, 9)] {
            // blobs of white and unclassified on green, with lines and noise
            let ids: Vec<u8> = (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f64, (i / w) as f64);
                    let blob = (libm::sin(x * 0.21) + libm::cos(y * 0.17)) > 0.9;
                    match rng.random_range(0..10) {
                        0 => rng.random_range(0..6),
                        _ if blob => [0, 2, 2][rng.random_range(0..3)],
                        _ => 1,
                    }
                })
                .collect();
            let seg = Segmenter::from_cleaned(w, h, ids);
            for _ in 0..3_000 {
                let c = DVec2::new(
                    rng.random_range(-30.0..w as f64 + 30.0),
                    rng.random_range(-30.0..h as f64 + 30.0),
                );
                // on and near half-pixel grid points too, where roots tie
                let c = if rng.random_range(0..3) == 0 {
                    DVec2::new(c.x.round() + 0.5, c.y.round())
                } else {
                    c
                };
                let rho = match rng.random_range(0..4) {
                    0 => f64::from(rng.random_range(1..40)) / 2.0,
                    _ => rng.random_range(0.5..40.0),
                };
                let (a, b) = (count_disc(&seg, c, rho), reference(&seg, c, rho));
                assert!(same(&a, &b), "c {c} rho {rho}: {a:?} vs {b:?}");
            }
        }
    }
}
