//! `markov` and `iqe-markov`: grid Markov localization (thesis ch. 5.1.1, eq. 5.1–5.3).

use super::Scan;
use super::particles::Motion;
use crate::sensor::SensorModel;
use crate::{Context, Estimate, Localizer};
use field::{ParamError, Percepts, Pose2, QualityClass, wrap_angle};
use std::f64::consts::{PI, TAU};

/// Which update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variant {
    /// Eq. 5.2.
    Standard,
    /// Eq. 5.3.
    Iqe,
}

/// Heading bins.
const NB: usize = 8;
const BIN: f64 = TAU / NB as f64;
const GATE_SQ: f64 = 80.0;

/// Grid Markov localization over the whole carpet.
///
/// **State.** `cell_m` (20 cm) square cells covering the carpet × 8 heading bins of 45°
/// (30 × 20 × 8 = 4800 states on the 6 × 4 m carpet), uniform initial belief (global
/// localization; the start pose is not used).
///
/// **Prediction** (eq. 5.1, P(l′) = Σ p(l′|l, a) P(l)) with precomputed kernels per heading
/// bin: the odometry step is rotated into each bin's direction and added to that bin's
/// *residual*, a sub-cell offset kept in ±½ cell: the whole bin is shifted by whole cells
/// when the residual passes half a cell, and states represent cell centre + residual, so
/// slow walking (≈ 1 cm per frame) is integrated exactly instead of rounded away. Rotation
/// accumulates the same way in one heading residual (bins rotate by one when it passes
/// ±22.5°). The Gaussian motion noise (σ as `mcl`: share of the step plus a per-frame
/// floor) is applied as 3-tap binomial kernels `[a, 1 − 2a, a]` with `a = σ²/(2·size²)`
/// along x, y (reflecting at the carpet edge) and θ (circular): repeated small kernels
/// compose to the Gaussian with the summed variance. Mass leaving the carpet piles up in
/// the edge cells (the robot cannot leave it), so mass is conserved exactly; approximation:
/// mass moved between bins by heading noise takes the residual of its new bin.
///
/// **Update** (eq. 5.2, P(l) ∝ p(z|l) P(l)): the shared sensor model at each state
/// (cell centre + residual, bin centre + heading residual), with range and bearing to each
/// landmark precomputed per cell and corrected to first order for the residual. The grid
/// cannot tell poses apart more finely than its spacing, so the model's σ are widened by
/// the discretisation (σ_r² + cell²/12, σ_b² + 45°²/12); with the unwidened 0.1 rad bearing σ
/// a true heading 20° from the nearest bin centre would score as an outlier everywhere.
/// Normalised; then mixed with `uniform_floor` of the uniform distribution so no state
/// reaches 0 (recovery stays possible after a kidnap). Frames without landmark percepts do
/// not update (for `iqe-markov` too: a high-quality frame that sees nothing says nothing).
///
/// **IQE** (`iqe-markov`, eq. 5.3) with the frame's quality class Q and blend B
/// (`blend`): Q = high: P = (1 − B)·π + B·ν; Q = low: P = (1 − B)·π + B·P⁻; Q = medium or
/// unknown: P = π — where π = normalised p(z|l)·P⁻ (the standard posterior), ν =
/// normalised p(z|l) (vision alone) and P⁻ the predicted belief. Each term is normalised
/// before blending so B is a share of probability mass: the literal formula adds an
/// unnormalised likelihood to a probability, and its effective blend would depend on the
/// likelihood's scale. B's default 0.5 is a placeholder until the documented sweep.
///
/// **Estimate.** The best state and its 3 × 3 × 3 neighbourhood (x, y within the bin,
/// circular in θ). With `peak_fit` (default true) each axis is refined by the vertex of
/// the parabola through the log-belief of the best state and its two neighbours (the
/// mean of the Gaussian through them, at most ½ cell from the centre); otherwise the
/// weighted mean of the neighbourhood (circular for θ). The weighted mean collapses to
/// the cell centre as soon as the belief is sharper than a cell, which repeated exact
/// percepts at 30 Hz make it; the parabola does not. Covariance: the weighted covariance
/// of the neighbourhood plus the discretisation variance (size²/12 per axis); confidence:
/// the mass of the neighbourhood.
///
/// | key | default | unit | meaning |
/// |---|---|---|---|
/// | `cell_m` | 0.2 | m | cell size |
/// | `uniform_floor` | 1e-9 | share | uniform mass mixed in after each update |
/// | `peak_fit` | true | – | parabolic sub-cell refinement (else weighted mean) |
/// | `blend` | 0.5 | – | (`iqe-markov`) B of eq. 5.3 |
/// | `motion_sigma_rel` | 0.1 | m/m | translation noise per metre of step |
/// | `motion_sigma_m` | 0.01 | m | translation noise floor per frame |
/// | `motion_sigma_theta_rel` | 0.1 | rad/rad | heading noise per radian turned |
/// | `motion_sigma_theta_per_m` | 0.2 | rad/m | heading noise per metre walked |
/// | `motion_sigma_theta_deg` | 1.0 | ° | heading noise floor per frame |
/// | `sensor_*` | see [`crate::sensor::SensorModel::from_params`] | | sensor model (before widening) |
pub(crate) struct Markov {
    name: &'static str,
    variant: Variant,
    blend: f64,
    floor: f64,
    peak_fit: bool,
    motion: Motion,
    scan: Scan,
    nx: usize,
    ny: usize,
    cell: f64,
    x0: f64,
    y0: f64,
    nl: usize,
    landmarks: Vec<field::Landmark>,
    /// Per cell and landmark: range, cos α, sin α, α (α = world direction to it).
    table: Vec<[f64; 4]>,
    p: Vec<f64>,
    scratch: Vec<f64>,
    lik: Vec<f64>,
    res: [[f64; 2]; NB],
    rho: f64,
}

impl Markov {
    /// Builds the grid (parameters in the struct docs).
    pub fn new(ctx: &Context<'_>, variant: Variant) -> Result<Markov, ParamError> {
        let name = match variant {
            Variant::Standard => "markov",
            Variant::Iqe => "iqe-markov",
        };
        let pr = ctx.params;
        let cell = pr.f64("cell_m", 0.2, 0.02, 5.0)?;
        let floor = pr.f64("uniform_floor", 1e-9, 0.0, 0.5)?;
        let peak_fit = pr.bool("peak_fit", true)?;
        let blend = if variant == Variant::Iqe {
            pr.f64("blend", 0.5, 0.0, 1.0)?
        } else {
            0.0
        };
        let motion = Motion::from_params(ctx)?;
        let base = SensorModel::from_params(pr)?;
        let model = SensorModel {
            range_sigma_m: (base.range_sigma_m * base.range_sigma_m + cell * cell / 12.0).sqrt(),
            bearing_sigma_rad: (base.bearing_sigma_rad * base.bearing_sigma_rad + BIN * BIN / 12.0)
                .sqrt(),
            ..base
        };
        let half = ctx.field.carpet_half_extent();
        let nx = ((2.0 * half.x / cell - 1e-9).ceil() as usize).max(1);
        let ny = ((2.0 * half.y / cell - 1e-9).ceil() as usize).max(1);
        let x0 = -(nx as f64) * cell / 2.0;
        let y0 = -(ny as f64) * cell / 2.0;
        let nl = ctx.landmarks.len();
        let mut table = Vec::with_capacity(nx * ny * nl);
        for iy in 0..ny {
            for ix in 0..nx {
                let cx = x0 + (ix as f64 + 0.5) * cell;
                let cy = y0 + (iy as f64 + 0.5) * cell;
                for l in ctx.landmarks {
                    let (dx, dy) = (l.position.x - cx, l.position.y - cy);
                    let r = (dx * dx + dy * dy).sqrt();
                    let a = libm::atan2(dy, dx);
                    table.push([r, libm::cos(a), libm::sin(a), a]);
                }
            }
        }
        let n = nx * ny * NB;
        Ok(Markov {
            name,
            variant,
            blend,
            floor,
            peak_fit,
            motion,
            scan: Scan::new(model),
            nx,
            ny,
            cell,
            x0,
            y0,
            nl,
            landmarks: ctx.landmarks.to_vec(),
            table,
            p: vec![1.0 / n as f64; n],
            scratch: vec![0.0; n],
            lik: vec![0.0; n],
            res: [[0.0; 2]; NB],
            rho: 0.0,
        })
    }

    fn slab(&self) -> usize {
        self.nx * self.ny
    }

    fn heading(&self, b: usize) -> f64 {
        wrap_angle(b as f64 * BIN + self.rho)
    }

    /// Shifts bin `b` by whole cells, piling up at the edges.
    fn shift(&mut self, b: usize, kx: i64, ky: i64) {
        let (nx, ny, s) = (self.nx as i64, self.ny as i64, self.slab());
        let src = &self.p[b * s..(b + 1) * s];
        let dst = &mut self.scratch[b * s..(b + 1) * s];
        dst.fill(0.0);
        for iy in 0..ny {
            let ty = (iy + ky).clamp(0, ny - 1);
            for ix in 0..nx {
                let tx = (ix + kx).clamp(0, nx - 1);
                dst[(ty * nx + tx) as usize] += src[(iy * nx + ix) as usize];
            }
        }
        self.p[b * s..(b + 1) * s].copy_from_slice(&self.scratch[b * s..(b + 1) * s]);
    }

    /// One 3-tap pass along x (`stride` 1, `len` nx) or y (`stride` nx, `len` ny) of
    /// every bin, `p` → `scratch`, reflecting at the edges.
    fn blur_axis(&mut self, a: f64, along_x: bool) {
        let (nx, ny) = (self.nx, self.ny);
        let (len, stride) = if along_x { (nx, 1) } else { (ny, nx) };
        let k = 1.0 - 2.0 * a;
        for b in 0..NB {
            let base = b * nx * ny;
            let others = if along_x { ny } else { nx };
            for o in 0..others {
                let start = base + if along_x { o * nx } else { o };
                for i in 0..len {
                    let idx = start + i * stride;
                    let mut v = k * self.p[idx];
                    v += if i > 0 {
                        a * self.p[idx - stride]
                    } else {
                        a * self.p[idx]
                    };
                    v += if i + 1 < len {
                        a * self.p[idx + stride]
                    } else {
                        a * self.p[idx]
                    };
                    self.scratch[idx] = v;
                }
            }
        }
        std::mem::swap(&mut self.p, &mut self.scratch);
    }

    fn blur_heading(&mut self, a: f64) {
        let s = self.slab();
        let k = 1.0 - 2.0 * a;
        for b in 0..NB {
            let (bl, br) = ((b + NB - 1) % NB, (b + 1) % NB);
            for c in 0..s {
                self.scratch[b * s + c] =
                    k * self.p[b * s + c] + a * (self.p[bl * s + c] + self.p[br * s + c]);
            }
        }
        std::mem::swap(&mut self.p, &mut self.scratch);
    }

    fn blur(&mut self, var: f64, size: f64, f: fn(&mut Markov, f64)) {
        let a_total = var / (2.0 * size * size);
        if a_total.is_nan() || a_total <= 1e-15 {
            return;
        }
        let passes = (a_total / 0.25).ceil().clamp(1.0, 64.0);
        let a = (a_total / passes).min(0.25);
        for _ in 0..passes as usize {
            f(self, a);
        }
    }

    fn normalise(&mut self) {
        let s: f64 = self.p.iter().sum();
        if s > 0.0 && s.is_finite() {
            let inv = 1.0 / s;
            for v in &mut self.p {
                *v *= inv;
            }
        } else {
            let u = 1.0 / self.p.len() as f64;
            self.p.fill(u);
        }
    }

    /// Fills `lik` with p(z|state); false without usable percepts.
    fn likelihoods(&mut self) -> bool {
        if self.scan.is_empty() {
            return false;
        }
        let floor = self.scan.model.outlier;
        let inv_sb = 1.0 / self.scan.model.bearing_sigma_rad;
        let s = self.slab();
        for b in 0..NB {
            let th = self.heading(b);
            let [ddx, ddy] = self.res[b];
            for c in 0..s {
                let row = &self.table[c * self.nl..(c + 1) * self.nl];
                let mut lik = 1.0;
                for o in &self.scan.obs {
                    let mut best = 0.0f64;
                    for &(_, li) in &self.scan.cand[o.first..o.end] {
                        let [r0, ca, sa, a0] = row[li];
                        let r = r0 - (ca * ddx + sa * ddy);
                        let er = (o.range - r) * o.inv_sr;
                        let e2 = er * er;
                        if e2 > GATE_SQ {
                            continue;
                        }
                        let alpha = if r0 > 1e-6 {
                            a0 + (sa * ddx - ca * ddy) / r0
                        } else {
                            a0
                        };
                        let mut eb = o.bearing - alpha + th;
                        while eb > PI {
                            eb -= TAU;
                        }
                        while eb <= -PI {
                            eb += TAU;
                        }
                        let eb = eb * inv_sb;
                        let m = libm::exp(-0.5 * (e2 + eb * eb));
                        if m > best {
                            best = m;
                        }
                    }
                    lik *= floor + (1.0 - floor) * o.q * best;
                }
                self.lik[b * s + c] = lik;
            }
        }
        true
    }

    /// Position and heading of a state.
    fn state_pose(&self, b: usize, ix: usize, iy: usize) -> (f64, f64, f64) {
        (
            self.x0 + (ix as f64 + 0.5) * self.cell + self.res[b][0],
            self.y0 + (iy as f64 + 0.5) * self.cell + self.res[b][1],
            self.heading(b),
        )
    }

    #[cfg(test)]
    fn mass(&self) -> f64 {
        self.p.iter().sum()
    }
}

/// Vertex offset (in steps, within ±½) of the parabola through three log-values.
fn parabola(lm: f64, l0: f64, lp: f64) -> f64 {
    let den = lm - 2.0 * l0 + lp;
    if den < 0.0 && den.is_finite() {
        (0.5 * (lm - lp) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

impl Localizer for Markov {
    fn name(&self) -> &'static str {
        self.name
    }

    fn predict(&mut self, odo: &Pose2) {
        if !odo.is_finite() {
            return;
        }
        for b in 0..NB {
            let (s, c) = libm::sincos(self.heading(b));
            self.res[b][0] += c * odo.x - s * odo.y;
            self.res[b][1] += s * odo.x + c * odo.y;
            let kx = (self.res[b][0] / self.cell).round();
            let ky = (self.res[b][1] / self.cell).round();
            if kx != 0.0 || ky != 0.0 {
                self.shift(b, kx as i64, ky as i64);
                self.res[b][0] -= kx * self.cell;
                self.res[b][1] -= ky * self.cell;
            }
        }
        self.rho += odo.theta;
        let kb = (self.rho / BIN).round();
        if kb != 0.0 {
            let k = (kb as i64).rem_euclid(NB as i64) as usize;
            let s = self.slab();
            // mass of bin b moves to bin b + k, with its residual
            self.p.rotate_right(k * s);
            self.res.rotate_right(k);
            self.rho -= kb * BIN;
        }
        let (st, sth) = self.motion.sigmas(odo);
        let cell = self.cell;
        self.blur(st * st, cell, |g, a| g.blur_axis(a, true));
        self.blur(st * st, cell, |g, a| g.blur_axis(a, false));
        self.blur(sth * sth, BIN, |g, a| g.blur_heading(a));
        self.normalise();
    }

    fn update(&mut self, percepts: &Percepts) {
        self.scan.load(percepts, &self.landmarks);
        if !self.likelihoods() {
            return;
        }
        let q = percepts.quality.as_ref().map(|q| q.class);
        // π = normalised p·P⁻ (into scratch)
        let mut s_post = 0.0;
        for i in 0..self.p.len() {
            let v = self.lik[i] * self.p[i];
            self.scratch[i] = v;
            s_post += v;
        }
        if !(s_post > 0.0 && s_post.is_finite()) {
            return;
        }
        let inv_post = 1.0 / s_post;
        let b = self.blend;
        match (self.variant, q) {
            (Variant::Iqe, Some(QualityClass::High)) => {
                let s_lik: f64 = self.lik.iter().sum();
                let inv_lik = if s_lik > 0.0 { 1.0 / s_lik } else { 0.0 };
                for i in 0..self.p.len() {
                    self.p[i] = (1.0 - b) * self.scratch[i] * inv_post + b * self.lik[i] * inv_lik;
                }
            }
            (Variant::Iqe, Some(QualityClass::Low)) => {
                for i in 0..self.p.len() {
                    self.p[i] = (1.0 - b) * self.scratch[i] * inv_post + b * self.p[i];
                }
            }
            _ => {
                for i in 0..self.p.len() {
                    self.p[i] = self.scratch[i] * inv_post;
                }
            }
        }
        if self.floor > 0.0 {
            let u = self.floor / self.p.len() as f64;
            for v in &mut self.p {
                *v = (1.0 - self.floor) * *v + u;
            }
        }
        self.normalise();
    }

    fn estimate(&self) -> Estimate {
        let s = self.slab();
        let mut best = 0;
        for (i, &v) in self.p.iter().enumerate() {
            if v > self.p[best] {
                best = i;
            }
        }
        let (bb, c) = (best / s, best % s);
        let (bx, by) = (c % self.nx, c / self.nx);
        let idx = |b: usize, ix: usize, iy: usize| b * s + iy * self.nx + ix;
        // neighbourhood
        let (mut m, mut x, mut y, mut cs, mut sn) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut members = [(0usize, 0usize, 0usize, 0.0f64); 27];
        let mut k = 0;
        for db in [NB - 1, 0, 1] {
            let b = (bb + db) % NB;
            for dy in -1i64..=1 {
                let iy = by as i64 + dy;
                if iy < 0 || iy >= self.ny as i64 {
                    continue;
                }
                for dx in -1i64..=1 {
                    let ix = bx as i64 + dx;
                    if ix < 0 || ix >= self.nx as i64 {
                        continue;
                    }
                    let (ix, iy) = (ix as usize, iy as usize);
                    let w = self.p[idx(b, ix, iy)];
                    let (px, py, pt) = self.state_pose(b, ix, iy);
                    m += w;
                    x += w * px;
                    y += w * py;
                    cs += w * libm::cos(pt);
                    sn += w * libm::sin(pt);
                    members[k] = (b, ix, iy, w);
                    k += 1;
                }
            }
        }
        let (mut ex, mut ey, mut et) = if m > 0.0 {
            (x / m, y / m, libm::atan2(sn, cs))
        } else {
            self.state_pose(bb, bx, by)
        };
        if self.peak_fit {
            let ln = |v: f64| libm::log(v.max(1e-300));
            let l0 = ln(self.p[best]);
            let (cx, cy, ct) = self.state_pose(bb, bx, by);
            let ox = if bx > 0 && bx + 1 < self.nx {
                parabola(
                    ln(self.p[idx(bb, bx - 1, by)]),
                    l0,
                    ln(self.p[idx(bb, bx + 1, by)]),
                )
            } else {
                0.0
            };
            let oy = if by > 0 && by + 1 < self.ny {
                parabola(
                    ln(self.p[idx(bb, bx, by - 1)]),
                    l0,
                    ln(self.p[idx(bb, bx, by + 1)]),
                )
            } else {
                0.0
            };
            let ot = parabola(
                ln(self.p[idx((bb + NB - 1) % NB, bx, by)]),
                l0,
                ln(self.p[idx((bb + 1) % NB, bx, by)]),
            );
            ex = cx + ox * self.cell;
            ey = cy + oy * self.cell;
            et = ct + ot * BIN;
        }
        let mut cov = [[0.0; 3]; 3];
        if m > 0.0 {
            for &(b, ix, iy, w) in &members[..k] {
                let (px, py, pt) = self.state_pose(b, ix, iy);
                let d = [px - ex, py - ey, field::angle_diff(pt, et)];
                for (a, row) in cov.iter_mut().enumerate() {
                    for (c2, v) in row.iter_mut().enumerate() {
                        *v += w * d[a] * d[c2] / m;
                    }
                }
            }
        }
        cov[0][0] += self.cell * self.cell / 12.0;
        cov[1][1] += self.cell * self.cell / 12.0;
        cov[2][2] += BIN * BIN / 12.0;
        Estimate {
            pose: Pose2::new(ex, ey, et),
            covariance: cov,
            confidence: m.clamp(0.0, 1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    //! The grid is a probability distribution: it must sum to 1 after every prediction and
    //! every update, whatever the motion and whatever the percepts (none, contradictory,
    //! absurd), for both update rules and every quality class.
    use super::*;
    use field::{Field, FrameQuality, Material, ObjectKind, Params, Percept};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn grid_mass_stays_one_after_predict_and_update(
            items in proptest::collection::vec(
                (proptest::option::of(0u16..10), 0u8..3, -1.0f64..20.0, -10.0f64..10.0, 0.0f64..1.0),
                0..5),
            steps in proptest::collection::vec((-0.5f64..0.5, -0.5f64..0.5, -4.0f64..4.0), 1..4),
            quality in proptest::option::of(0u8..3),
            iqe in any::<bool>(),
        ) {
            let f = Field::four_legged_2007();
            let lm = f.landmarks();
            let params = Params::new();
            let ctx = Context { field: &f, landmarks: &lm, start: Pose2::IDENTITY, seed: 1, params: &params };
            let mut g = Markov::new(&ctx, if iqe { Variant::Iqe } else { Variant::Standard }).unwrap();
            let mats = [Material::Yellow, Material::SkyBlue, Material::White];
            let kinds = [ObjectKind::Goal, ObjectKind::Post, ObjectKind::Beacon];
            let classes = [QualityClass::Low, QualityClass::Medium, QualityClass::High];
            let mut ps = Percepts {
                items: vec![],
                quality: quality.map(|q| FrameQuality { class: classes[q as usize], features: vec![] }),
            };
            for (id, k, r, b, q) in items {
                ps.items.push(Percept {
                    kind: kinds[k as usize],
                    material: mats[k as usize],
                    landmark: id.map(field::LandmarkId),
                    range_m: r,
                    bearing_rad: b,
                    orientation_rad: None,
                    quality: q,
                    population: vec![],
                });
            }
            for (dx, dy, dt) in steps {
                g.predict(&Pose2::new(dx, dy, dt));
                prop_assert!((g.mass() - 1.0).abs() < 1e-9, "after predict {}", g.mass());
                g.update(&ps);
                prop_assert!((g.mass() - 1.0).abs() < 1e-9, "after update {}", g.mass());
                prop_assert!(g.p.iter().all(|v| v.is_finite() && *v >= 0.0));
                prop_assert!(g.estimate().pose.is_finite());
            }
        }
    }
}
