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
fn enclosed(seg: &Segmenter, x: usize, y: usize, reach: usize) -> bool {
    let h = seg.height();
    let white = |yy: &usize| seg.class_at(x, *yy) == ColourClass::White;
    (y.saturating_sub(reach)..y).rev().any(|yy| white(&yy))
        && (y + 1..(y + 1 + reach).min(h)).any(|yy| white(&yy))
}

fn count_disc(seg: &Segmenter, c: DVec2, rho: f64) -> DiscCounts {
    let (w, h) = (seg.width() as i64, seg.height() as i64);
    let ring_in = rho * 1.3 + 1.0;
    let ring_out = ring_in + (0.5 * rho).max(2.0);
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

/// The best white ball in the segmentation (module docs), if any: every stretch of ball
/// pixels with some white on every other scan column below the horizon is a seed (at
/// most [`MAX_SEEDS`] per frame, none inside a ball already found).
pub(super) fn find(
    seg: &Segmenter,
    camera: &CameraModel,
    radius_m: f64,
    hz: Option<&Horizon>,
    step: usize,
) -> Option<BallFix> {
    let (w, h) = (seg.width(), seg.height());
    let step = (step / 2).max(1);
    let mut best: Option<BallFix> = None;
    // the discs tested so far (a seed inside one is not tested again)
    let mut discs = [(DVec2::ZERO, 0.0); 16];
    let mut n_discs = 0usize;
    let mut n_seeds = 0usize;
    let mut u = step / 2;
    'columns: while u < w {
        let v0 = v_min(hz, u, w, h);
        let mut v = v0;
        while v < h {
            if !ballish(seg.class_at(u, v)) {
                v += 1;
                continue;
            }
            let (top, bottom, te, be) = column_stretch(seg, u, v, v0);
            let white = (top..=bottom)
                .filter(|&y| seg.class_at(u, y) == ColourClass::White)
                .count();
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
    }
    best
}
