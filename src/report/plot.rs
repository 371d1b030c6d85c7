//! Plots of a comparison's runs, as PNG and SVG (plotters): position error over time with
//! event markers (the thesis's fig. 6.5 and 6.6), true and estimated trajectories on the
//! field, and detection-error histograms.
//!
//! Text is laid out and rasterised with the bundled DejaVu Sans (`assets/fonts/`), so
//! plotting needs no system fonts and gives the same pixels on every machine; in SVG the
//! text stays text (`font-family="sans-serif"`).

use field::{FieldMap, Material};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The bundled font (DejaVu Sans 2.37, Bitstream Vera licence: `assets/fonts/`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing the plot `{title}`: {message}")]
pub struct PlotError {
    /// The plot's title.
    pub title: String,
    /// What went wrong.
    pub message: String,
}

/// One named line: `(x, y)` points in drawing order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// A scripted event, drawn as a vertical marker.
#[derive(Debug, Clone, PartialEq)]
pub struct EventMarker {
    /// Time, seconds.
    pub t_s: f64,
    /// Event name (`kidnap`, `push`, ...).
    pub name: String,
}

/// Something that can be drawn onto any plotters backend.
pub trait Figure {
    /// Title (also in error messages).
    fn title(&self) -> &str;
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the figure onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for family in ["sans-serif", "serif", "monospace"] {
            // the font is compiled in: it parses, or the build is broken
            if plotters::style::register_font(family, FontStyle::Normal, FONT).is_err() {
                panic!("the bundled font does not parse");
            }
        }
    });
}

fn fail(fig: &impl Figure, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        title: fig.title().to_string(),
        message: e.to_string(),
    }
}

/// Draws `fig` into RGB8 pixels: `(width, height, pixels)`.
pub fn rgb(fig: &impl Figure) -> Result<(u32, u32, Vec<u8>), PlotError> {
    register_font();
    let (w, h) = fig.size();
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        fig.draw(&root).map_err(|e| fail(fig, e))?;
        root.present().map_err(|e| fail(fig, e))?;
    }
    Ok((w, h, buf))
}

/// Draws `fig` as a PNG file's bytes.
pub fn png(fig: &impl Figure) -> Result<Vec<u8>, PlotError> {
    let (w, h, pixels) = rgb(fig)?;
    encode_png(w, h, &pixels).map_err(|e| fail(fig, e))
}

/// RGB8 pixels as PNG bytes.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::High);
        let mut w = enc.write_header()?;
        w.write_image_data(rgb)?;
    }
    Ok(bytes)
}

/// Draws `fig` as an SVG document.
pub fn svg(fig: &impl Figure) -> Result<String, PlotError> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|e| fail(fig, e))?;
        root.present().map_err(|e| fail(fig, e))?;
    }
    Ok(s)
}

/// Line colour of the `i`-th series.
pub fn colour(i: usize) -> RGBColor {
    // Palette99 starts with a pale yellow: pick from a fixed list of distinct colours
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

fn e2s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Smallest and largest finite value (`None` when there is none).
fn finite_range(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    v.filter(|x| x.is_finite()).fold(None, |acc, x| match acc {
        None => Some((x, x)),
        Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
    })
}

/// Position error over time for several localizers, with vertical markers at events.
#[derive(Debug, Clone)]
pub struct ErrorOverTime {
    /// Title.
    pub title: String,
    /// One series per localizer: `(t_s, pos_err_m)`.
    pub series: Vec<Series>,
    /// Events.
    pub events: Vec<EventMarker>,
}

impl Figure for ErrorOverTime {
    fn title(&self) -> &str {
        &self.title
    }
    fn size(&self) -> (u32, u32) {
        (960, 420)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let t_max = finite_range(all().map(|p| p.0))
            .map_or(1.0, |r| r.1)
            .max(1e-3);
        let e_max = finite_range(all().map(|p| p.1))
            .map_or(1.0, |r| r.1)
            .max(0.05)
            * 1.08;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_max, 0.0..e_max)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc("position error [m]")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e2s)?;
        for ev in &self.events {
            let grey = RGBColor(110, 110, 110);
            chart
                .draw_series(DashedLineSeries::new(
                    [(ev.t_s, 0.0), (ev.t_s, e_max)],
                    6,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(e2s)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    ev.name.clone(),
                    (ev.t_s, e_max),
                    ("sans-serif", 12).into_font().color(&grey),
                )))
                .map_err(e2s)?;
        }
        for (i, s) in self.series.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied().filter(|p| p.1.is_finite()),
                    c.stroke_width(1),
                ))
                .map_err(e2s)?
                .label(s.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        if !self.series.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}

/// True and estimated trajectories drawn on the field.
#[derive(Debug, Clone)]
pub struct Trajectories {
    /// Title.
    pub title: String,
    /// The field (lines, goals, beacons); `None`: plain axes.
    pub field: Option<FieldMap>,
    /// Ground truth: one series, or one per localizer when they differ (closed loop).
    pub truth: Vec<Series>,
    /// Estimates, one per localizer, `(x_m, y_m)`.
    pub estimates: Vec<Series>,
}

impl Trajectories {
    /// The plotted extent `(x_lo, x_hi, y_lo, y_hi)`, metres: the carpet plus a margin,
    /// grown to hold every point.
    fn extent(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = match &self.field {
            Some(f) => {
                let h = f.carpet_half_extent();
                (-h.x - 0.2, h.x + 0.2, -h.y - 0.2, h.y + 0.2)
            }
            None => (-1.0, 1.0, -1.0, 1.0),
        };
        let pts = || {
            self.truth
                .iter()
                .chain(&self.estimates)
                .flat_map(|s| &s.points)
        };
        if let Some((lo, hi)) = finite_range(pts().map(|p| p.0)) {
            x0 = x0.min(lo - 0.1);
            x1 = x1.max(hi + 0.1);
        }
        if let Some((lo, hi)) = finite_range(pts().map(|p| p.1)) {
            y0 = y0.min(lo - 0.1);
            y1 = y1.max(hi + 0.1);
        }
        (x0, x1, y0, y1)
    }
}

fn material_colour(m: Material) -> RGBColor {
    let a = m.albedo();
    // gamma-encoded as the top view does
    let c = |v: f32| (libm::powf(v.clamp(0.0, 1.0), 1.0 / 2.2) * 255.0 + 0.5) as u8;
    RGBColor(c(a[0]), c(a[1]), c(a[2]))
}

impl Figure for Trajectories {
    fn title(&self) -> &str {
        &self.title
    }
    fn size(&self) -> (u32, u32) {
        let (x0, x1, y0, y1) = self.extent();
        // plot area at equal scale in x and y, plus the label areas and legend
        let w = 760.0;
        let h = (w - 80.0) * (y1 - y0) / (x1 - x0) + 90.0;
        (w as u32, (h.clamp(200.0, 1200.0)) as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let (x0, x1, y0, y1) = self.extent();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .draw()
            .map_err(e2s)?;
        if let Some(f) = &self.field {
            draw_field(&mut chart, f)?;
        }
        let single_truth = self.truth.len() == 1;
        for (i, s) in self.truth.iter().enumerate() {
            let c = if single_truth { BLACK } else { colour(i) };
            let style = if single_truth {
                c.stroke_width(2)
            } else {
                c.mix(0.55).stroke_width(3)
            };
            let label = if single_truth {
                "ground truth".to_string()
            } else {
                format!("truth ({})", s.name)
            };
            // a kidnap teleports the robot: no line across the field for it
            let parts = jump_free_parts(&s.points, TRUTH_JUMP_M);
            chart
                .draw_series(
                    parts
                        .into_iter()
                        .map(|part| PathElement::new(part.to_vec(), style)),
                )
                .map_err(e2s)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        }
        for (i, s) in self.estimates.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(
                    s.points
                        .iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite()),
                    c.stroke_width(1),
                ))
                .map_err(e2s)?
                .label(s.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        if let Some(start) = self.truth.first().and_then(|s| s.points.first()) {
            chart
                .draw_series(std::iter::once(Circle::new(*start, 5, BLACK.filled())))
                .map_err(e2s)?;
        }
        if !(self.truth.is_empty() && self.estimates.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}

/// A step of the true pose longer than this between two frames is a teleport (kidnap),
/// metres: robots walk well under 1 m/s, so at 30 Hz a frame's step is a few centimetres.
pub const TRUTH_JUMP_M: f64 = 0.3;

/// `points` cut where two consecutive points are more than `max_step` apart.
pub fn jump_free_parts(points: &[(f64, f64)], max_step: f64) -> Vec<&[(f64, f64)]> {
    let mut parts = Vec::new();
    let mut start = 0;
    for i in 1..points.len() {
        let (a, b) = (points[i - 1], points[i]);
        if libm::hypot(b.0 - a.0, b.1 - a.1) > max_step {
            parts.push(&points[start..i]);
            start = i;
        }
    }
    if start < points.len() {
        parts.push(&points[start..]);
    }
    parts
}

type Chart2<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The carpet, lines, centre circle, goals and beacons of `f`.
fn draw_field<DB: DrawingBackend>(chart: &mut Chart2<'_, DB>, f: &FieldMap) -> Result<(), String> {
    let h = f.carpet_half_extent();
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(-h.x, -h.y), (h.x, h.y)],
            RGBColor(196, 226, 190).filled(),
        )))
        .map_err(e2s)?;
    let line = RGBColor(255, 255, 255).stroke_width(2);
    chart
        .draw_series(
            f.lines()
                .into_iter()
                .map(|l| PathElement::new(vec![(l.from.x, l.from.y), (l.to.x, l.to.y)], line)),
        )
        .map_err(e2s)?;
    let (c, r) = f.centre_circle();
    if r > 0.0 {
        let n = 72;
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                (c.x + r * libm::cos(a), c.y + r * libm::sin(a))
            })
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(pts, line)))
            .map_err(e2s)?;
    }
    // goals: the area behind each goal line between the posts, in the goal's colour
    let gx = f.field_length_m / 2.0;
    let gy = f.goal.post_centre_y_m;
    let depth = f.goal.depth_m.max(0.05);
    // the own goal is at negative x
    for (sign, m) in [(-1.0, f.own_goal_material), (1.0, f.opp_goal_material)] {
        let (a, b) = (sign * gx, sign * (gx + depth));
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a.min(b), -gy), (a.max(b), gy)],
                material_colour(m).filled(),
            )))
            .map_err(e2s)?;
    }
    for b in &f.beacons {
        let top = b.bands.first().map_or(Material::Carpet, |x| x.0);
        let bottom = b.bands.last().map_or(top, |x| x.0);
        chart
            .draw_series([
                Circle::new((b.x_m, b.y_m), 7, material_colour(bottom).filled()),
                Circle::new((b.x_m, b.y_m), 4, material_colour(top).filled()),
            ])
            .map_err(e2s)?;
    }
    Ok(())
}

/// A histogram of values, stacked by group (e.g. detection distance errors by object
/// class).
#[derive(Debug, Clone)]
pub struct Histogram {
    /// Title.
    pub title: String,
    /// x-axis description.
    pub x_desc: String,
    /// Groups, stacked in this order; `Series::points` holds `(value, _)`.
    pub groups: Vec<Series>,
    /// Number of bins.
    pub bins: usize,
}

/// Bins of a [`Histogram`]: `(lo, hi)` of the range and the counts per group and bin.
/// The range spans the 1st to 99th percentile of all values (values outside are counted
/// in the edge bins), so that one wild outlier does not squash the distribution.
pub fn bin_counts(groups: &[Series], bins: usize) -> (f64, f64, Vec<Vec<u64>>) {
    let bins = bins.max(1);
    let mut all: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.points.iter().map(|p| p.0))
        .filter(|v| v.is_finite())
        .collect();
    all.sort_by(f64::total_cmp);
    let (mut lo, mut hi) = if all.is_empty() {
        (-1.0, 1.0)
    } else {
        let q = |p: f64| all[((all.len() - 1) as f64 * p).round() as usize];
        (q(0.01), q(0.99))
    };
    if hi - lo < 1e-6 {
        lo -= 0.05;
        hi += 0.05;
    }
    let width = (hi - lo) / bins as f64;
    let counts = groups
        .iter()
        .map(|g| {
            let mut c = vec![0u64; bins];
            for v in g.points.iter().map(|p| p.0).filter(|v| v.is_finite()) {
                let k = ((v - lo) / width).floor().clamp(0.0, (bins - 1) as f64) as usize;
                c[k] += 1;
            }
            c
        })
        .collect();
    (lo, hi, counts)
}

impl Figure for Histogram {
    fn title(&self) -> &str {
        &self.title
    }
    fn size(&self) -> (u32, u32) {
        (720, 380)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        let (lo, hi, counts) = bin_counts(&self.groups, self.bins);
        let bins = counts.first().map_or(self.bins.max(1), Vec::len);
        let width = (hi - lo) / bins as f64;
        let totals: Vec<u64> = (0..bins)
            .map(|k| counts.iter().map(|c| c[k]).sum())
            .collect();
        let top = totals.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(56)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc("detections")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e2s)?;
        let mut base = vec![0u64; bins];
        for (gi, (g, c)) in self.groups.iter().zip(&counts).enumerate() {
            let col = colour(gi);
            let bars: Vec<Rectangle<(f64, f64)>> = (0..bins)
                .filter(|&k| c[k] > 0)
                .map(|k| {
                    let x = lo + k as f64 * width;
                    Rectangle::new(
                        [
                            (x + 0.04 * width, base[k] as f64),
                            (x + 0.96 * width, (base[k] + c[k]) as f64),
                        ],
                        col.filled(),
                    )
                })
                .collect();
            for k in 0..bins {
                base[k] += c[k];
            }
            chart
                .draw_series(bars)
                .map_err(e2s)?
                .label(format!("{} ({})", g.name, g.points.len()))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], col.filled()));
        }
        if !self.groups.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(name: &str, n: usize, f: impl Fn(f64) -> f64) -> Series {
        Series {
            name: name.into(),
            points: (0..n).map(|i| (i as f64 / 30.0, f(i as f64))).collect(),
        }
    }

    #[test]
    fn histogram_bins_count_every_value_once_and_clamp_outliers_into_the_edges() {
        let g = vec![
            Series {
                name: "a".into(),
                points: (0..100).map(|i| (i as f64 / 100.0, 0.0)).collect(),
            },
            Series {
                name: "b".into(),
                points: vec![(-50.0, 0.0), (50.0, 0.0), (f64::NAN, 0.0)],
            },
        ];
        let (lo, hi, c) = bin_counts(&g, 10);
        assert!(
            lo > -1.0 && hi < 2.0,
            "range {lo}..{hi} ignores the outliers"
        );
        assert_eq!(c[0].iter().sum::<u64>(), 100);
        assert_eq!(c[1], {
            let mut v = vec![0; 10];
            v[0] = 1;
            v[9] = 1;
            v
        });
    }

    #[test]
    fn truth_is_cut_at_teleports_only() {
        let pts = [
            (0.0, 0.0),
            (0.01, 0.0),
            (2.0, 1.0),
            (2.01, 1.0),
            (2.02, 1.0),
        ];
        let parts = jump_free_parts(&pts, TRUTH_JUMP_M);
        assert_eq!(parts, vec![&pts[..2], &pts[2..]]);
        assert_eq!(jump_free_parts(&pts[2..], TRUTH_JUMP_M).len(), 1);
        assert!(jump_free_parts(&[], TRUTH_JUMP_M).is_empty());
    }

    #[test]
    fn plots_render_to_png_and_svg_with_the_bundled_font() {
        let fig = ErrorOverTime {
            title: "kidnap-one / oracle".into(),
            series: vec![series("ekf", 90, |i| i / 90.0), series("mcl", 90, |_| 0.1)],
            events: vec![EventMarker {
                t_s: 1.5,
                name: "kidnap".into(),
            }],
        };
        let p = png(&fig).unwrap();
        assert_eq!(&p[1..4], b"PNG");
        let s = svg(&fig).unwrap();
        assert!(s.starts_with("<svg"), "{}", &s[..40.min(s.len())]);
        for text in ["kidnap", "ekf", "mcl", "position error [m]"] {
            assert!(s.contains(text), "the SVG lacks the text `{text}`");
        }
        // text is rasterised: the caption's row has dark pixels in the PNG version
        let (w, _, px) = rgb(&fig).unwrap();
        let dark = px[..w as usize * 3 * 30]
            .chunks(3)
            .filter(|c| c[0] < 100 && c[1] < 100 && c[2] < 100)
            .count();
        assert!(dark > 50, "{dark} dark pixels in the caption row");
        let t = Trajectories {
            title: "t".into(),
            field: Some(FieldMap::four_legged_2007()),
            truth: vec![series("truth", 50, |i| i / 100.0)],
            estimates: vec![series("ekf", 50, |i| -i / 100.0)],
        };
        assert_eq!(&png(&t).unwrap()[1..4], b"PNG");
        let h = Histogram {
            title: "h".into(),
            x_desc: "error [m]".into(),
            groups: vec![series("goal", 40, |i| i / 40.0)],
            bins: 20,
        };
        assert!(svg(&h).unwrap().contains("goal (40)"));
    }
}
