//! Goal posts for the scan-line detector (SPL goals: two cylindrical posts under a
//! crossbar, in the goal's colour): candidates on the rows just below the horizon, each
//! post's position from its foot through the camera model, cross-checked with its top
//! (the implied height) and its apparent width; a goal from two posts of one colour,
//! cross-checked with the known post spacing, or from one post and the crossbar's
//! direction. The module docs of [`crate::scanlines`] state the rules; this file holds
//! the geometry. Nothing here allocates.

use crate::colour::ColourClass;
use crate::segment::Segmenter;
use camera::CameraModel;
use glam::{DVec2, DVec3};

/// What the post detector knows of the goals from the field map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PostGeometry {
    /// Height of a post's top (= the crossbar's top), metres.
    pub height_m: f64,
    /// Post radius, metres.
    pub radius_m: f64,
    /// Distance between the two posts' centres, metres.
    pub spacing_m: f64,
}

/// One measured post.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct PostFix {
    /// The post's centre on the ground, robot frame.
    pub centre: DVec2,
    /// Image column of the post's axis (pixel coordinates).
    pub u: f64,
    /// Agreement of the cross-checks in `(0, 1]` (1 when they agree exactly).
    pub agreement: f64,
    /// The post touches the image's left or right border (its axis is a guess).
    pub cut: bool,
    /// Its span on the reference row, first and last column.
    pub span: (usize, usize),
    /// Its top row, when inside the image.
    pub top: Option<usize>,
    /// Its foot and top were both seen (the implied height was checked).
    pub checked: bool,
}

/// Accepted ratio of a post's implied height to the post height.
pub(super) const HEIGHT_RATIO: (f64, f64) = (0.75, 1.25);

/// Relative height disagreement at which the height check halves the agreement.
const HEIGHT_TOLERANCE: f64 = 0.04;
/// Pixels a post's measured span may be narrower / wider than predicted before the width
/// check counts it: horizontal motion blur (the head sweeping) mixes a post's edge
/// pixels with the background, and the mixed pixels are not classified.
const WIDTH_SLACK_PX: (f64, f64) = (6.0, 2.0);
/// Width disagreement beyond the slack, relative to the predicted width, at which the
/// width check halves the agreement.
const WIDTH_TOLERANCE: f64 = 0.35;
/// Relative spacing disagreement at which the spacing check halves a goal's agreement.
pub(super) const SPACING_TOLERANCE: f64 = 0.12;
/// Accepted ratio of two posts' measured spacing to the goal's post spacing for them to
/// be one goal.
pub(super) const SPACING_RATIO: (f64, f64) = (0.8, 1.25);
/// Agreement factor of a range that no second measurement could check.
const UNCHECKED: f64 = 0.6;

/// `1 / (1 + (x / tol)²)`: 1 at agreement, ½ at `x = tol`.
pub(super) fn agreement(x: f64, tol: f64) -> f64 {
    1.0 / (1.0 + (x / tol) * (x / tol))
}

/// Tangent of the elevation of the ray through image point `(u, v)`.
fn tan_elevation(camera: &CameraModel, u: f64, v: f64) -> f64 {
    let r = camera.pixel_ray(DVec2::new(u, v));
    r.z / r.truncate().length().max(1e-9)
}

/// A stretch of a post colour on the rows just below the horizon: first and last
/// column, and the first of those rows it was seen on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(super) struct Span {
    /// First column.
    pub l: usize,
    /// Last column.
    pub r: usize,
    /// Row.
    pub v: usize,
}

/// Rows below the horizon scanned pixel by pixel for posts.
const HORIZON_ROWS: usize = 3;

/// The post candidates of `class`: every stretch of `class` pixels on the
/// [`HORIZON_ROWS`] rows just below the horizon `hz` (stretches of different rows that
/// overlap are one), at most `out.len()`, left to right. A post crosses the horizon while
/// the camera is lower than its top; field lines lie on the ground and the crossbar
/// above the horizon, and every column is looked at, so a thin or blurred post between
/// two scan lines is not missed. Returns how many were found.
pub(super) fn find(
    seg: &Segmenter,
    class: ColourClass,
    hz: &camera::Horizon,
    out: &mut [Span],
) -> usize {
    let (w, h) = (seg.width(), seg.height());
    let cl = seg.cleaned();
    let id = class as u8;
    let cap = out.len();
    let slope = (hz.v_right - hz.v_left) / w as f64;
    // the pixel row k below the horizon's at column u (None outside the image)
    let row_at = |u: usize, k: usize| -> Option<usize> {
        let vf = hz.v_left + slope * (u as f64 + 0.5);
        let v = libm::floor(vf) + k as f64;
        (0.0..h as f64).contains(&v).then_some(v as usize)
    };
    let mut n = 0;
    for k in 1..=HORIZON_ROWS {
        // in chunks along which the row does not change (the whole width when the
        // horizon is level), a tight pass over that row
        let mut u = 0;
        while u < w {
            let mut end = w;
            let v = row_at(u, k);
            while end - u > 1 && row_at(end - 1, k) != v {
                end = u + (end - u) / 2;
            }
            let Some(v) = v else {
                u = end;
                continue;
            };
            let row = &cl[v * w..(v + 1) * w];
            while u < end {
                if row[u] != id {
                    u += 1;
                    continue;
                }
                let l = u;
                while u + 1 < w && row[u + 1] == id {
                    u += 1;
                }
                let r = u;
                u += 1;
                match out[..n].iter_mut().find(|s| s.l <= r + 1 && l <= s.r + 1) {
                    Some(s) => {
                        s.l = s.l.min(l);
                        s.r = s.r.max(r);
                    }
                    None if n < cap => {
                        out[n] = Span { l, r, v };
                        n += 1;
                    }
                    None => {}
                }
            }
        }
    }
    out[..n].sort_by_key(|s| s.l);
    n
}

/// The horizontal span `(first, last)` of `class` pixels on row `v` through column `u`
/// (which must be of `class`).
fn span(seg: &Segmenter, class: ColourClass, u: usize, v: usize) -> (usize, usize) {
    wide_span(seg, u, v, |c| c == class)
}

/// The stretch of pixels of row `v` through column `u` whose classes satisfy `keep`.
fn wide_span(
    seg: &Segmenter,
    u: usize,
    v: usize,
    keep: impl Fn(ColourClass) -> bool,
) -> (usize, usize) {
    let w = seg.width();
    let (mut l, mut r) = (u, u);
    while l > 0 && keep(seg.class_at(l - 1, v)) {
        l -= 1;
    }
    while r + 1 < w && keep(seg.class_at(r + 1, v)) {
        r += 1;
    }
    (l, r)
}

/// Where a post's pixels end below, in column `u` from row `v` down: the last row of
/// `class` before another class (unclassified pixels bridged).
fn run_bottom(seg: &Segmenter, class: ColourClass, u: usize, v: usize) -> usize {
    let mut bottom = v;
    for y in v + 1..seg.height() {
        match seg.class_at(u, y) {
            c if c == class => bottom = y,
            ColourClass::None => {}
            _ => break,
        }
    }
    bottom
}

/// Where a post's pixels end above, in column `u` from row `v` up (as [`run_bottom`]).
fn run_top(seg: &Segmenter, class: ColourClass, u: usize, v: usize) -> usize {
    let mut top = v;
    for y in (0..v).rev() {
        match seg.class_at(u, y) {
            c if c == class => top = y,
            ColourClass::None => {}
            _ => break,
        }
    }
    top
}

/// The foot below a post's pixels ending at row `bottom` of column `u`: the first
/// classified row below (unclassified rows between are the post's blurred or shaded
/// foot), when it is carpet (or a line, below a post that is not white). `None` when
/// something else is below, or the image ends first. An unclassified row between whose
/// stretch reaches well beyond the post's last row (its pixels of `class` and its
/// blurred edges) is a line too thin to be classified running under the post (a distant
/// goal line, partly covering its pixels): the post stands there, and that row is the
/// foot, as a classified line's first row is below a coloured post.
fn foot_below(seg: &Segmenter, class: ColourClass, u: usize, bottom: usize) -> Option<usize> {
    let post = |c: ColourClass| c == class || c == ColourClass::None;
    let (l0, r0) = wide_span(seg, u, bottom, post);
    let tol = (0.3 * (r0 + 1 - l0) as f64).max(2.0);
    let mut first = None;
    for v in bottom + 1..seg.height() {
        if seg.class_at(u, v) != ColourClass::None {
            first = Some(v);
            break;
        }
        let (l, r) = wide_span(seg, u, v, |c| c == ColourClass::None);
        if (l as f64) < l0 as f64 - tol || (r as f64) > r0 as f64 + tol {
            return Some(v);
        }
    }
    let first = first?;
    match seg.class_at(u, first) {
        ColourClass::Green => Some(first),
        ColourClass::White if class != ColourClass::White => Some(first),
        _ => None,
    }
}

/// A white post's foot where its run goes on into a line below it: the first row below
/// `v_ref` (at least two rows in a row) whose white span through column `u` is much
/// narrower than the post's span `(l0, r0)` at `v_ref` (a line running away from the
/// camera) or reaches well beyond it (a line crossing under the post).
fn foot_by_width(seg: &Segmenter, u: usize, v_ref: usize, l0: usize, r0: usize) -> Option<usize> {
    let w0 = (r0 + 1 - l0) as f64;
    let tol = (0.3 * w0).max(2.0);
    let mut first: Option<usize> = None;
    for v in v_ref + 1..seg.height() {
        if seg.class_at(u, v) != ColourClass::White {
            return None;
        }
        let (l, r) = span(seg, ColourClass::White, u, v);
        let wide = (l as f64) < l0 as f64 - tol || (r as f64) > r0 as f64 + tol;
        let narrow = ((r + 1 - l) as f64) < 0.6 * w0;
        if wide || narrow {
            match first {
                Some(f) if v == f + 1 => return Some(f),
                _ => first = Some(v),
            }
        } else {
            first = None;
        }
    }
    None
}

/// Measures the post seen as `sp` on the rows below the horizon: its axis from the
/// span's middle, its distance from the foot's elevation (from the top's when the foot is
/// out of view, from its apparent width when both are), the implied height and the
/// apparent width as cross-checks. `None` when its pixels through the horizon rows are
/// shorter than `min_run`, no distance can be had, or the implied height is outside
/// [`HEIGHT_RATIO`].
pub(super) fn measure(
    seg: &Segmenter,
    camera: &CameraModel,
    cam: DVec3,
    geo: &PostGeometry,
    class: ColourClass,
    sp: &Span,
    min_run: usize,
) -> Option<PostFix> {
    let w = seg.width();
    // the span's column with the most pixels of `class` from the horizon rows down (to
    // another class), the middle one on ties: a blurred thin post breaks up
    let mid = (sp.l + sp.r) / 2;
    let (mut col, mut v_ref, mut most) = (mid, sp.v, 0);
    for u in sp.l..=sp.r {
        let (mut n, mut first) = (0, None);
        for v in sp.v..seg.height() {
            match seg.class_at(u, v) {
                x if x == class => {
                    n += 1;
                    first.get_or_insert(v);
                }
                ColourClass::None => {}
                _ => break,
            }
        }
        if let Some(v) = first
            && (n > most || (n == most && u.abs_diff(mid) < col.abs_diff(mid)))
        {
            (col, v_ref, most) = (u, v, n);
        }
    }
    if most == 0 {
        return None;
    }
    let (l, r) = (sp.l, sp.r);
    let cut = l == 0 || r + 1 >= w;
    let u_axis = (l + r + 1) as f64 / 2.0;
    let u_col = col as f64 + 0.5;
    let top = run_top(seg, class, col, v_ref);
    let bottom = run_bottom(seg, class, col, v_ref);
    if bottom + 1 - top < min_run {
        return None;
    }
    let foot_end = foot_below(seg, class, col, bottom);
    let foot_width = if class == ColourClass::White {
        let (l0, r0) = span(seg, class, col, v_ref);
        foot_by_width(seg, col, v_ref, l0, r0)
    } else {
        None
    };
    let top_edge = (top > 0).then_some(top as f64);
    let a_t = geo.height_m - cam.z;
    let a_f = -cam.z;
    // inverse horizontal distance from the foot (else the top), and the implied height
    // ratio when both are seen
    let solve = |foot: Option<usize>| -> Option<(f64, Option<f64>)> {
        let e_t = top_edge
            .filter(|_| a_t > 0.05)
            .map(|v| tan_elevation(camera, u_col, v));
        let e_f = foot.map(|v| tan_elevation(camera, u_col, v as f64));
        let (s, ratio) = match (e_t, e_f) {
            // the foot ranges (the top's edge is the less sharp one: the head's motion
            // blur mixes a thin post's top with the crossbar and the background), the
            // top checks the height
            (Some(t), Some(f)) if f < 0.0 => (f / a_f, Some(cam.z * (1.0 - t / f) / geo.height_m)),
            (Some(t), None) => (t / a_t, None),
            (_, Some(f)) => (f / a_f, None),
            (None, None) => return None,
        };
        (s > 1e-6).then_some((s, ratio))
    };
    // the foot where the run ends, or where a white post's run goes on into a line:
    // whichever implies the height nearer the post's
    let off = |ratio: Option<f64>| ratio.map_or(f64::INFINITY, |x: f64| (x - 1.0).abs());
    let mut best: Option<(f64, Option<f64>, Option<usize>)> = None;
    for foot in [foot_end, foot_width].into_iter().flatten() {
        if let Some((s, ratio)) = solve(Some(foot))
            && best.is_none_or(|b| off(ratio) < off(b.1))
        {
            best = Some((s, ratio, Some(foot)));
        }
    }
    let v_mid = (top + bottom + 1) as f64 / 2.0;
    let dir = camera
        .pixel_ray(DVec2::new(u_axis, v_mid))
        .truncate()
        .normalize_or_zero();
    let (centre, ratio, width_only) = match best.or_else(|| solve(None).map(|(s, x)| (s, x, None)))
    {
        Some((s, ratio, _)) => (
            cam.truncate() + dir * (1.0 / s + geo.radius_m),
            ratio,
            false,
        ),
        // both ends out of the image (a post close by): from its apparent width alone
        None if !cut => {
            let ray = |u: f64| {
                camera
                    .pixel_ray(DVec2::new(u, v_ref as f64 + 0.5))
                    .truncate()
                    .normalize_or_zero()
            };
            let half = 0.5 * ray(l as f64).angle_to(ray((r + 1) as f64)).abs();
            let sin = libm::sin(half);
            if sin <= 1e-6 {
                return None;
            }
            (cam.truncate() + dir * (geo.radius_m / sin), None, true)
        }
        None => return None,
    };
    if let Some(x) = ratio
        && !(HEIGHT_RATIO.0..=HEIGHT_RATIO.1).contains(&x)
    {
        return None;
    }
    let d = (centre - cam.truncate()).length() - geo.radius_m;
    // the width the post should have at that distance, at the reference row's height
    let z_ref = cam.z + tan_elevation(camera, u_axis, v_ref as f64 + 0.5) * d;
    let side = dir.perp() * geo.radius_m;
    let width = match (
        camera.project_robot((centre + side).extend(z_ref)),
        camera.project_robot((centre - side).extend(z_ref)),
    ) {
        (Some(a), Some(b)) if !cut && !width_only => {
            let predicted = (a.x - b.x).abs().max(1.0);
            let excess = (r + 1 - l) as f64 - predicted;
            // motion blur narrows the classified span by a few pixels
            let off = if excess > 0.0 {
                (excess - WIDTH_SLACK_PX.1).max(0.0)
            } else {
                (-excess - WIDTH_SLACK_PX.0).max(0.0)
            };
            agreement(off / predicted, WIDTH_TOLERANCE)
        }
        _ => 1.0,
    };
    let height = match ratio {
        Some(x) => agreement(x - 1.0, HEIGHT_TOLERANCE),
        None if width_only => UNCHECKED * UNCHECKED,
        None => UNCHECKED,
    };
    Some(PostFix {
        centre,
        u: u_axis,
        agreement: height * width,
        cut,
        span: (l, r),
        top: top_edge.map(|_| top),
        checked: ratio.is_some(),
    })
}

/// Two posts of one goal: `(i, j, k)` for the pair of `fixes` whose spacing is nearest
/// the goal's (as a ratio within [`SPACING_RATIO`]), with `k` = known spacing / measured.
pub(super) fn best_pair(fixes: &[PostFix], geo: &PostGeometry) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for i in 0..fixes.len() {
        for j in i + 1..fixes.len() {
            if !(fixes[i].checked || fixes[j].checked) {
                continue;
            }
            let spacing = (fixes[i].centre - fixes[j].centre).length();
            if spacing <= 1e-6 {
                continue;
            }
            let ratio = spacing / geo.spacing_m;
            if !(SPACING_RATIO.0..=SPACING_RATIO.1).contains(&ratio) {
                continue;
            }
            let k = geo.spacing_m / spacing;
            if best.is_none_or(|b| libm::log(k).abs() < libm::log(b.2).abs()) {
                best = Some((i, j, k));
            }
        }
    }
    best
}

/// The goal's centre from one post and the crossbar leaving its top: the crossbar's top
/// edge is followed column by column away from the post (on the side where it leaves),
/// a straight line is fitted to it in the image, and its ends are projected to the plane
/// of the goal's top; the centre is half the post spacing from the post along that line.
/// Returns the centre and the visible crossbar's length as a share of half the spacing
/// (at most 1). `None` when no crossbar leaves the post's top inside the image.
pub(super) fn centre_from_crossbar(
    seg: &Segmenter,
    camera: &CameraModel,
    geo: &PostGeometry,
    class: ColourClass,
    fix: &PostFix,
    hz: f64,
) -> Option<(DVec2, f64)> {
    let top = fix.top?;
    let (w, h) = (seg.width() as isize, seg.height());
    let (l, r) = (fix.span.0 as isize, fix.span.1 as isize);
    // the crossbar's top row in column u near row `near`, with at least two rows of class
    let edge = |u: isize, near: usize| -> Option<usize> {
        let lo = near.saturating_sub(4);
        let hi = (near + 4).min(h - 2);
        (lo..=hi).find(|&v| {
            seg.class_at(u as usize, v) == class
                && seg.class_at(u as usize, v + 1) == class
                && (v == 0 || seg.class_at(u as usize, v - 1) != class)
        })
    };
    let mut best: Option<(DVec2, f64)> = None;
    for dirn in [1isize, -1] {
        // (u, v) samples of the top edge, pixel coordinates
        let (mut n, mut su, mut sv, mut suu, mut suv) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut first, mut last) = (None, None);
        let mut u = if dirn > 0 { r + 2 } else { l - 2 };
        let mut near = top;
        let mut misses = 0;
        while u >= 0 && u < w {
            match edge(u, near) {
                Some(v) if v > 0 && ((v + 1) as f64) < hz => {
                    let (x, y) = (u as f64 + 0.5, v as f64);
                    n += 1.0;
                    su += x;
                    sv += y;
                    suu += x * x;
                    suv += x * y;
                    first.get_or_insert(x);
                    last = Some(x);
                    near = v;
                    misses = 0;
                }
                _ => {
                    misses += 1;
                    if misses > 2 {
                        break;
                    }
                }
            }
            u += dirn;
        }
        let (Some(_), Some(u_far)) = (first, last) else {
            continue;
        };
        let det = n * suu - su * su;
        if n < 4.0 || det.abs() < 1e-9 {
            continue;
        }
        let slope = (n * suv - su * sv) / det;
        let icpt = (sv - slope * su) / n;
        let on_line = |x: f64| camera.pixel_to_plane(DVec2::new(x, icpt + slope * x), geo.height_m);
        let (Some(a), Some(b)) = (on_line(fix.u), on_line(u_far)) else {
            continue;
        };
        let along = b - a;
        let len = along.length();
        if len < 1e-6 {
            continue;
        }
        let share = (len / (0.5 * geo.spacing_m)).min(1.0);
        if best.is_none_or(|x| share > x.1) {
            best = Some((fix.centre + along / len * (0.5 * geo.spacing_m), share));
        }
    }
    best
}
