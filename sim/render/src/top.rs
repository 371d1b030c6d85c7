//! The field from above: true pose, estimate, other robots and the ball (`--view top`).

use super::Scene;
use field::{Footprint, GoalKind, Material, Pose2};
use glam::DVec2;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

/// A top-down RGB image.
pub struct TopView {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// RGB8, row-major.
    pub rgb: Vec<u8>,
}

/// Linear reflectance → 8-bit gamma-encoded colour for the top view (nominal light).
fn colour(albedo: [f32; 3]) -> Color {
    let e = |c: f32| (libm::powf(c.clamp(0.0, 1.0), 1.0 / 2.2) * 255.0 + 0.5) as u8;
    Color::from_rgba8(e(albedo[0]), e(albedo[1]), e(albedo[2]), 255)
}

/// Draws the scene from above at `px_per_m`, with the robot's true pose and, if given, the
/// estimate.
///
/// The image covers the carpet plus the border up to the walls (or 0.3 m if there are
/// none), field +x to the right and +y up. The true pose is a white-rimmed black disc
/// with a heading line; the estimate is a magenta ring with a magenta heading line.
/// Allocates (it is not on the hot path).
pub fn render_top_view(
    scene: &Scene<'_>,
    px_per_m: f64,
    truth: &Pose2,
    estimate: Option<&Pose2>,
) -> TopView {
    let f = scene.field;
    let s = if px_per_m.is_finite() && px_per_m > 0.0 {
        px_per_m.min(2000.0)
    } else {
        50.0
    };
    let margin = if f.wall_distance_m > 0.0 {
        f.wall_distance_m
    } else {
        0.3
    };
    let half = f.carpet_half_extent() + DVec2::splat(margin);
    let width = ((2.0 * half.x * s).ceil() as u32).clamp(1, 8192);
    let height = ((2.0 * half.y * s).ceil() as u32).clamp(1, 8192);
    let mut pm = Pixmap::new(width, height).expect("top view size");
    pm.fill(colour(f.border_material.albedo()));
    // field frame (metres) → pixels
    let tr = Transform::from_row(
        s as f32,
        0.0,
        0.0,
        -s as f32,
        (half.x * s) as f32,
        (half.y * s) as f32,
    );
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let mut fill_poly = |pm: &mut Pixmap, pts: &[DVec2], c: Color| {
        let mut pb = PathBuilder::new();
        for (i, p) in pts.iter().enumerate() {
            if i == 0 {
                pb.move_to(p.x as f32, p.y as f32);
            } else {
                pb.line_to(p.x as f32, p.y as f32);
            }
        }
        pb.close();
        if let Some(path) = pb.finish() {
            paint.set_color(c);
            pm.fill_path(&path, &paint, FillRule::Winding, tr, None);
        }
    };
    let rect = |c: DVec2, h: DVec2| {
        [
            c + DVec2::new(h.x, h.y),
            c + DVec2::new(-h.x, h.y),
            c + DVec2::new(-h.x, -h.y),
            c + DVec2::new(h.x, -h.y),
        ]
    };
    let ch = f.carpet_half_extent();
    fill_poly(
        &mut pm,
        &rect(DVec2::ZERO, ch),
        colour(Material::Carpet.albedo()),
    );
    let line = colour(Material::Line.albedo());
    let w = f.line_width_m;
    let strip = |a: DVec2, b: DVec2, w: f64| {
        let d = (b - a).normalize_or_zero() * (w / 2.0);
        let n = d.perp();
        [a - d - n, b + d - n, b + d + n, a - d + n]
    };
    for l in f.lines() {
        fill_poly(&mut pm, &strip(l.from, l.to, w), line);
    }
    let (cc, r) = f.centre_circle();
    let ring = |rad: f64| -> Vec<DVec2> {
        (0..64)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 64.0;
                cc + DVec2::new(libm::cos(a), libm::sin(a)) * rad
            })
            .collect()
    };
    if r > 0.0 {
        fill_poly(&mut pm, &ring(r + w / 2.0), line);
        fill_poly(
            &mut pm,
            &ring((r - w / 2.0).max(0.0)),
            colour(Material::Carpet.albedo()),
        );
    }
    for m in f.penalty_marks() {
        let d = DVec2::new(0.05, 0.0);
        fill_poly(&mut pm, &strip(m - d, m + d, w), line);
        fill_poly(&mut pm, &strip(m - d.perp(), m + d.perp(), w), line);
    }
    // goals
    let g = &f.goal;
    let gx = -f.own_goal_line_x();
    let d = g.post_diameter_m;
    for (sx, mat) in [(-1.0, f.own_goal_material), (1.0, f.opp_goal_material)] {
        let c = colour(mat.albedo());
        match g.kind {
            GoalKind::Box => {
                let xb = sx * (gx + g.depth_m);
                let xm = sx * (gx + g.depth_m / 2.0);
                fill_poly(
                    &mut pm,
                    &rect(
                        DVec2::new(xb, 0.0),
                        DVec2::new(d / 2.0, g.post_centre_y_m + d / 2.0),
                    ),
                    c,
                );
                for y in [g.post_centre_y_m, -g.post_centre_y_m] {
                    fill_poly(
                        &mut pm,
                        &rect(DVec2::new(xm, y), DVec2::new(g.depth_m / 2.0, d / 2.0)),
                        c,
                    );
                }
            }
            GoalKind::Posts => {
                fill_poly(
                    &mut pm,
                    &rect(
                        DVec2::new(sx * gx, 0.0),
                        DVec2::new(d / 4.0, g.post_centre_y_m),
                    ),
                    c,
                );
                for y in [g.post_centre_y_m, -g.post_centre_y_m] {
                    let c0 = DVec2::new(sx * gx, y);
                    let pts: Vec<DVec2> = ring(d / 2.0).iter().map(|p| *p - cc + c0).collect();
                    fill_poly(&mut pm, &pts, c);
                }
            }
        }
    }
    let disc =
        |c0: DVec2, rad: f64| -> Vec<DVec2> { ring(rad).iter().map(|p| *p - cc + c0).collect() };
    for b in &f.beacons {
        let c0 = DVec2::new(b.x_m, b.y_m);
        // concentric rings: the top band outermost
        let n = b.bands.len().max(1) as f64;
        for (i, &(mat, _)) in b.bands.iter().rev().enumerate() {
            let rad = b.diameter_m / 2.0 * (1.0 - i as f64 / n).max(0.2) * 1.5;
            fill_poly(&mut pm, &disc(c0, rad), colour(mat.albedo()));
        }
    }
    for p in scene.clutter.iter().chain(scene.occluders.iter()) {
        let (a, b) = (DVec2::from(p.from_m), DVec2::from(p.to_m));
        fill_poly(&mut pm, &strip(a, b, 0.03), colour(p.material.albedo()));
    }
    for r in scene.robots {
        let c = colour(r.material.albedo());
        match r.footprint {
            Footprint::Box { length_m, width_m } => {
                let hd = r.pose.heading();
                let pts: Vec<DVec2> = rect(DVec2::ZERO, DVec2::new(length_m / 2.0, width_m / 2.0))
                    .iter()
                    .map(|p| r.pose.position() + hd * p.x + hd.perp() * p.y)
                    .collect();
                fill_poly(&mut pm, &pts, c);
            }
            Footprint::Circle { diameter_m } => {
                fill_poly(&mut pm, &disc(r.pose.position(), diameter_m / 2.0), c)
            }
        }
    }
    if let Some(ball) = scene.ball {
        let rad = (f.ball_diameter_m / 2.0).max(1.5 / s);
        fill_poly(
            &mut pm,
            &disc(ball.truncate(), rad),
            colour(f.ball_material.albedo()),
        );
    }
    // markers: radius 0.12 m (at least 4 px), heading line 0.3 m
    let mr = 0.12f64.max(4.0 / s);
    let heading =
        |p: &Pose2, len: f64| strip(p.position(), p.position() + p.heading() * len, 2.5 / s);
    let white = Color::from_rgba8(255, 255, 255, 255);
    let black = Color::from_rgba8(0, 0, 0, 255);
    let magenta = Color::from_rgba8(255, 0, 255, 255);
    fill_poly(&mut pm, &disc(truth.position(), mr), white);
    fill_poly(&mut pm, &disc(truth.position(), mr * 0.75), black);
    fill_poly(&mut pm, &heading(truth, 2.5 * mr), white);
    if let Some(e) = estimate
        && e.is_finite()
    {
        {
            let mut ring_pts = disc(e.position(), mr);
            let mut inner = disc(e.position(), mr * 0.7);
            inner.reverse();
            // ring: outer contour then reversed inner contour (winding cancels inside)
            let mut pb = PathBuilder::new();
            for contour in [&mut ring_pts, &mut inner] {
                for (i, p) in contour.iter().enumerate() {
                    if i == 0 {
                        pb.move_to(p.x as f32, p.y as f32);
                    } else {
                        pb.line_to(p.x as f32, p.y as f32);
                    }
                }
                pb.close();
            }
            if let Some(path) = pb.finish() {
                let mut p = Paint {
                    anti_alias: true,
                    ..Paint::default()
                };
                p.set_color(magenta);
                pm.fill_path(&path, &p, FillRule::Winding, tr, None);
            }
            fill_poly(&mut pm, &heading(e, 2.5 * mr), magenta);
        }
    }
    // opaque everywhere: premultiplied == straight RGB
    let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
    for px in pm.data().chunks_exact(4) {
        rgb.extend_from_slice(&px[..3]);
    }
    TopView { width, height, rgb }
}
