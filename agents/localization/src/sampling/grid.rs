//! `markov`, `iqe-markov` and `markov-ga-grid`: grid Markov localization (thesis ch.
//! 5.1.1, eq. 5.1–5.3) and its sensor model built from a GA detector's population (ch.
//! 5.1.2, Algorithm 2).

use super::Scan;
use super::particles::Motion;
use crate::fastmath::{exp_neg_half, exp_neg_half_bits, exp_table};
use crate::sensor::{SensorModel, could_be};
use crate::{Belief, Estimate, Localizer, RobotSetup, RobotView};
use field::params::{Choice, Flag, Real};
use field::{Landmark, ObjectKind, ParamError, Percept, Percepts, Pose2, QualityClass, wrap_angle};
use std::f64::consts::{PI, TAU};

/// Which update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variant {
    /// Eq. 5.2.
    Standard,
    /// Eq. 5.3.
    Iqe,
    /// Eq. 5.2 with Algorithm 2's occupation grid for percepts that carry a population.
    GaGrid,
}

/// Heading bins.
const NB: usize = 8;
/// `iqe-markov`'s default `b_low` (eq. 5.3's low-quality branch; struct docs).
const DEFAULT_B_LOW: f64 = 1.0;
/// `iqe-markov`'s default `b_high` (eq. 5.3's high-quality branch).
const DEFAULT_B_HIGH: f64 = 0.1;
const BIN: f64 = TAU / NB as f64;
const GATE_SQ: f64 = 80.0;
/// The variance of a heading uniform over one bin: what a state knows of its heading
/// before any bearing has been seen (`heading = "tracked"`), and the discretisation
/// variance of the thesis form.
const V0: f64 = BIN * BIN / 12.0;
/// The smallest heading variance a tracked state holds, rad² (0.01°)²: keeps the Kalman
/// step's divisions finite.
const V_MIN: f64 = 3.0e-8;
/// The largest heading variance a tracked state holds: two bins' worth.
const V_MAX: f64 = 4.0 * BIN * BIN;

/// How a state's heading is represented within its bin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Heading {
    /// Per state (cell and bin): a Gaussian heading offset from the bin's centre, its mean
    /// and variance estimated from the bearings the state has seen (struct docs).
    Tracked,
    /// The thesis's form: every state at its bin's centre plus one heading residual shared
    /// by all states, which only odometry moves.
    Thesis,
}

/// How `markov-ga-grid` reads the θ gene of a goal individual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ThetaUse {
    /// Ignored: the individual constrains a ring (range) and the heading (bearing).
    Off,
    /// θ turns the direction from the goal to the robot (camera) into the goal's outward
    /// normal (towards the field), counter-clockwise: the vision crate's GA detectors'
    /// convention (`Placement::from_view`), so the viewing angle is −θ.
    Normal,
    /// θ is the viewing angle itself: the direction from the goal to the robot relative to
    /// the goal's outward normal, counter-clockwise.
    View,
}

/// Algorithm 2's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GaParams {
    max_radius_m: f64,
    min_radius_m: f64,
    theta: ThetaUse,
}

/// One GA individual, prepared: the range and bearing it implies (from the robot's
/// centre), its viewing angle when θ is used, its fitness and 1 / its disc radius.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ind {
    r: f64,
    b: f64,
    psi: f64,
    f: f64,
    inv_rad: f64,
}

/// One percept with a population, prepared.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GaObs {
    /// Individuals `inds[first..end]`.
    first: usize,
    end: usize,
    /// Candidate landmarks `cand[cfirst..cend]` (landmark index, implied-point mode).
    cfirst: usize,
    cend: usize,
}

/// A frame's populations, prepared (buffers reused).
#[derive(Debug, Clone, Default)]
struct GaScan {
    obs: Vec<GaObs>,
    inds: Vec<Ind>,
    /// (landmark index, whether θ places the individual at a point).
    cand: Vec<(usize, bool)>,
    /// Per individual, for the heading bin being evaluated: wrapped bearing + heading.
    bb: Vec<f64>,
    /// Per individual and candidate (point mode): the implied robot position.
    pts: Vec<[f64; 2]>,
}

impl GaScan {
    fn load(&mut self, percepts: &Percepts, landmarks: &[Landmark], ga: &GaParams) {
        self.obs.clear();
        self.inds.clear();
        self.cand.clear();
        for p in percepts.landmarks().filter(|p| !p.population.is_empty()) {
            if !(p.range_m.is_finite() && p.bearing_rad.is_finite()) {
                continue;
            }
            // the anchor: the fittest individual is the one the percept reports
            let mut anchor: Option<&field::GaIndividual> = None;
            for g in &p.population {
                let finite = g.d_m.is_finite() && g.alpha_rad.is_finite() && g.fitness.is_finite();
                if finite && anchor.is_none_or(|a| g.fitness > a.fitness) {
                    anchor = Some(g);
                }
            }
            let Some(a) = anchor else { continue };
            let cfirst = self.cand.len();
            for (i, l) in landmarks.iter().enumerate() {
                if could_be(p, l) {
                    let point = ga.theta != ThetaUse::Off
                        && p.kind == ObjectKind::Goal
                        && matches!(l.kind, field::LandmarkKind::Goal { .. });
                    self.cand.push((i, point));
                }
            }
            if self.cand.len() == cfirst {
                continue;
            }
            let first = self.inds.len();
            for g in &p.population {
                if !(g.d_m.is_finite() && g.alpha_rad.is_finite() && g.fitness.is_finite()) {
                    continue;
                }
                let f = g.fitness.clamp(0.0, 1.0);
                if f <= 0.0 {
                    continue;
                }
                let r = (p.range_m + (g.d_m - a.d_m)).max(0.0);
                let b = p.bearing_rad + (g.alpha_rad - a.alpha_rad);
                let th = if g.theta_rad.is_finite() {
                    g.theta_rad
                } else {
                    0.0
                };
                let psi = match ga.theta {
                    ThetaUse::Off => 0.0,
                    ThetaUse::Normal => -th,
                    ThetaUse::View => th,
                };
                let rad = (ga.max_radius_m * f).max(ga.min_radius_m);
                self.inds.push(Ind {
                    r,
                    b,
                    psi,
                    f,
                    inv_rad: 1.0 / rad,
                });
            }
            if self.inds.len() == first {
                self.cand.truncate(cfirst);
                continue;
            }
            self.obs.push(GaObs {
                first,
                end: self.inds.len(),
                cfirst,
                cend: self.cand.len(),
            });
        }
        self.bb.resize(self.inds.len(), 0.0);
        self.pts.clear();
        for o in &self.obs {
            for ind in &self.inds[o.first..o.end] {
                for &(li, point) in &self.cand[o.cfirst..o.cend] {
                    let l = landmarks[li].position;
                    self.pts.push(if point {
                        // outward normal of the goal: towards the field centre
                        let phi = if l.x < 0.0 { 0.0 } else { PI } + ind.psi;
                        [l.x + ind.r * libm::cos(phi), l.y + ind.r * libm::sin(phi)]
                    } else {
                        [f64::NAN, f64::NAN]
                    });
                }
            }
        }
    }
}

/// Wraps an angle known to be within a few turns of `(−π, π]`.
#[inline(always)]
fn wrap1(a: f64) -> f64 {
    let a = if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    };
    if a > PI || a <= -PI { wrap_angle(a) } else { a }
}

/// Per cell and landmark: range, cos α, sin α, α (α = world direction to the landmark)
/// and 1 / range (0 closer than 1 µm).
type Entry = [f64; 5];

/// The Gaussian range/bearing match of one landmark at one state: `e` the cell's table
/// entry, `(ddx, ddy)` the state's residual, `bb` the measured bearing plus the state's
/// heading (wrapped).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gauss(
    e: &Entry,
    range: f64,
    inv_sr: f64,
    bb: f64,
    inv_sb: f64,
    ddx: f64,
    ddy: f64,
    t: &[f64],
) -> f64 {
    let [r0, ca, sa, a0, ir0] = *e;
    let r = r0 - (ca * ddx + sa * ddy);
    let er = (range - r) * inv_sr;
    let e2 = er * er;
    if e2 > GATE_SQ {
        return 0.0;
    }
    let alpha = a0 + (sa * ddx - ca * ddy) * ir0;
    let eb = wrap1(bb - alpha) * inv_sb;
    exp_neg_half(t, e2 + eb * eb)
}

/// The axis of a blur pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Heading,
}

/// One bin's slab `src` shifted by whole cells into `dst`, piling up at the edges: the
/// source cells are added into the zeroed `dst` row by row, each row's cells in order, as
/// a plain loop over every cell with clamped targets does (so an edge cell's pile is summed
/// in that order), but each row in three runs: the columns that pile into the first
/// column, those that move one to one (a vector loop), those that pile into the last.
#[inline(always)]
fn shift_slab(src: &[f64], dst: &mut [f64], nx: usize, ny: usize, kx: i64, ky: i64) {
    let (nxi, nyi) = (nx as i64, ny as i64);
    dst.fill(0.0);
    // source columns [0, a) land in column 0, [a, b) in column ix + kx, [b, nx) in nx − 1
    let a = (1 - kx).clamp(0, nxi);
    let b = (nxi - 1 - kx).clamp(a, nxi);
    let (ta, tb) = ((a + kx) as usize, (b + kx) as usize);
    let (a, b) = (a as usize, b as usize);
    for iy in 0..ny {
        let ty = (iy as i64 + ky).clamp(0, nyi - 1) as usize;
        let s = &src[iy * nx..(iy + 1) * nx];
        let d = &mut dst[ty * nx..(ty + 1) * nx];
        for &v in &s[..a] {
            d[0] += v;
        }
        if b > a {
            for (d, &v) in d[ta..tb].iter_mut().zip(&s[a..b]) {
                *d += v;
            }
        }
        for &v in &s[b..] {
            d[nx - 1] += v;
        }
    }
}

/// One 3-tap pass along x of every row of every bin, reflecting at the ends (mass that
/// would leave stays in the edge cell): every cell first as an inner one, its neighbours
/// at ±1 in the flat array (one vector loop over all rows), then each row's two end cells
/// again with the reflection (their value from the first pass is overwritten; every cell
/// ends up with the same operations as in a loop row by row).
#[inline(always)]
fn blur_x(src: &[f64], dst: &mut [f64], nx: usize, _ny: usize, a: f64) {
    let k = 1.0 - 2.0 * a;
    let n = src.len().min(dst.len());
    if nx == 1 {
        dst[..n].copy_from_slice(&src[..n]);
        return;
    }
    if n < 3 {
        blur_x_ends(src, dst, nx, k, a);
        return;
    }
    let (l, m, r) = (&src[..n - 2], &src[1..n - 1], &src[2..n]);
    for (((d, &l), &m), &r) in dst[1..n - 1].iter_mut().zip(l).zip(m).zip(r) {
        *d = k * m + a * (l + r);
    }
    blur_x_ends(src, dst, nx, k, a);
}

/// The end cells of every row of [`blur_x`] (`nx ≥ 2`).
#[inline(always)]
fn blur_x_ends(src: &[f64], dst: &mut [f64], nx: usize, k: f64, a: f64) {
    for (src, dst) in src.chunks_exact(nx).zip(dst.chunks_exact_mut(nx)) {
        dst[0] = k * src[0] + a * (src[0] + src[1]);
        dst[nx - 1] = k * src[nx - 1] + a * (src[nx - 2] + src[nx - 1]);
    }
}

/// One 3-tap pass along y (whole rows at a time), reflecting at the ends: per bin the
/// first row, the inner rows as one flat vector loop (neighbours at ±nx), the last row.
#[inline(always)]
fn blur_y(src: &[f64], dst: &mut [f64], nx: usize, ny: usize, a: f64) {
    let s = nx * ny;
    let k = 1.0 - 2.0 * a;
    let row = |out: &mut [f64], row: &[f64], up: &[f64], dn: &[f64]| {
        for (((o, &r), &u), &d) in out.iter_mut().zip(row).zip(up).zip(dn) {
            *o = k * r + a * (u + d);
        }
    };
    for b in 0..NB {
        let src = &src[b * s..(b + 1) * s];
        let dst = &mut dst[b * s..(b + 1) * s];
        if ny == 1 {
            row(dst, src, src, src);
            continue;
        }
        row(&mut dst[..nx], &src[..nx], &src[..nx], &src[nx..2 * nx]);
        if ny > 2 {
            let inner = &mut dst[nx..(ny - 1) * nx];
            row(
                inner,
                &src[nx..(ny - 1) * nx],
                &src[..(ny - 2) * nx],
                &src[2 * nx..],
            );
        }
        let last = (ny - 1) * nx;
        row(
            &mut dst[last..],
            &src[last..],
            &src[last - nx..last],
            &src[last..],
        );
    }
}

/// One 3-tap pass across the heading bins (circular).
#[inline(always)]
fn blur_heading(src: &[f64], dst: &mut [f64], nx: usize, ny: usize, a: f64) {
    let s = nx * ny;
    let k = 1.0 - 2.0 * a;
    for b in 0..NB {
        let (bl, br) = ((b + NB - 1) % NB, (b + 1) % NB);
        let (pl, p0, pr) = (
            &src[bl * s..(bl + 1) * s],
            &src[b * s..(b + 1) * s],
            &src[br * s..(br + 1) * s],
        );
        let out = &mut dst[b * s..(b + 1) * s];
        for c in 0..s {
            out[c] = k * p0[c] + a * (pl[c] + pr[c]);
        }
    }
}

/// The heading noise's mixing ([`Markov::heading_noise`]) of the belief and its two
/// moments at once: per state `out = (1 − 2·a₀)·x₀ + a_l·x_l + a_r·x_r`, with `a` the
/// shares each state moves to each neighbouring bin and l, r the bins on either side
/// (circular).
#[inline(always)]
fn mix_headings(src: [&[f64]; 3], out: [&mut [f64]; 3], a: &[f64], s: usize) {
    let [p, m1, m2] = src;
    let [op, o1, o2] = out;
    for b in 0..NB {
        let (bl, br) = ((b + NB - 1) % NB, (b + 1) % NB);
        let r = |k: usize| k * s..(k + 1) * s;
        let (a0, al, ar) = (&a[r(b)], &a[r(bl)], &a[r(br)]);
        let (p0, pl, pr) = (&p[r(b)], &p[r(bl)], &p[r(br)]);
        let (x0, xl, xr) = (&m1[r(b)], &m1[r(bl)], &m1[r(br)]);
        let (y0, yl, yr) = (&m2[r(b)], &m2[r(bl)], &m2[r(br)]);
        let (op, o1, o2) = (&mut op[r(b)], &mut o1[r(b)], &mut o2[r(b)]);
        for c in 0..s {
            let (k0, al, ar) = (1.0 - 2.0 * a0[c], al[c], ar[c]);
            op[c] = k0 * p0[c] + al * pl[c] + ar * pr[c];
            o1[c] = k0 * x0[c] + al * xl[c] + ar * xr[c];
            o2[c] = k0 * y0[c] + al * yl[c] + ar * yr[c];
        }
    }
}

/// Wraps an angle within two turns of `(−π, π]` without branches (vector code).
#[inline(always)]
fn wrap2(a: f64) -> f64 {
    let a = if a > PI { a - TAU } else { a };
    let a = if a <= -PI { a + TAU } else { a };
    let a = if a > PI { a - TAU } else { a };
    if a <= -PI { a + TAU } else { a }
}

/// [`gauss`] over one bin's states with their own headings (`heading = "tracked"`), a
/// branch-free loop that vectorises: `tab` the landmark's table entries of the bin's
/// cells, `bb` the measured bearing plus the bin's heading, `d` the states' heading
/// offsets, `t` their `1 / (σ_b² + v)`. Writes the match into `bm` and the bearing error
/// (heading too large by e ⇒ e) into `be`: with `FIRST` (the percept's first candidate)
/// everywhere, otherwise where the match beats the best so far `prev` (its match and
/// error), the rest from `prev`. Matches whose squared normalised error reaches
/// [`GATE_SQ`] are 0.
///
/// The outputs are never the inputs and are stored at every state: a select stored back
/// to where one of its values was loaded from (`bm = if take { m } else { bm }`, or the
/// loop-invariant `first || m > bm` this had) is compiled to masked loads and stores
/// (`vmaskmovpd`), slow on some processors (on this AMD one the update took about a
/// fifth longer with them).
///
/// Two passes, the geometry (the squared normalised error into `bm`, the bearing error
/// into `be`, or into the scratch `eq` when `prev` is read) and then the Gaussian and
/// the choice, each with a short dependency chain, so that the processor overlaps many
/// states (in one pass the chain through the wrap and the polynomial was the bound).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn track_column<const FIRST: bool>(
    tab: [&[f64]; 5],
    range: f64,
    inv_sr: f64,
    bb: f64,
    ddx: f64,
    ddy: f64,
    d: &[f64],
    t: &[f64],
    prev: (&[f64], &[f64]),
    (bm, be): (&mut [f64], &mut [f64]),
    eq: &mut [f64],
) {
    let [r0s, cas, sas, a0s, ir0s] = tab;
    let n = d.len();
    let (r0s, cas, sas, a0s, ir0s) = (&r0s[..n], &cas[..n], &sas[..n], &a0s[..n], &ir0s[..n]);
    let (t, bm, be) = (&t[..n], &mut bm[..n], &mut be[..n]);
    let (pm, pe) = if FIRST {
        (&prev.0[..0], &prev.1[..0])
    } else {
        (&prev.0[..n], &prev.1[..n])
    };
    let eq = if FIRST { &mut eq[..0] } else { &mut eq[..n] };
    for c in 0..n {
        let (r0, ca, sa, a0, ir0) = (r0s[c], cas[c], sas[c], a0s[c], ir0s[c]);
        let (d, t) = (d[c], t[c]);
        let r = r0 - (ca * ddx + sa * ddy);
        let er = (range - r) * inv_sr;
        let alpha = a0 + (sa * ddx - ca * ddy) * ir0;
        let eb = wrap2(bb + d - alpha);
        bm[c] = er * er + eb * eb * t;
        if FIRST {
            be[c] = eb;
        } else {
            eq[c] = eb;
        }
    }
    for m in bm.iter_mut() {
        let x = *m;
        *m = if x < GATE_SQ {
            exp_neg_half_bits(x)
        } else {
            0.0
        };
    }
    if !FIRST {
        keep_better(bm, be, (pm, pe), eq);
    }
}

/// A later candidate's matches `bm` (with their bearing errors `eq`) against the best so
/// far `(pm, pe)`: where the candidate's match is larger it is kept with its error, else
/// the best so far (`bm ← if bm > pm { bm } else { pm }`, `be ← if bm > pm { eq } else
/// { pe }`), in its own pass after the Gaussians. With AVX2 as compares and blends in
/// vector registers ([`keep_better_avx2`]): in one loop with the Gaussians the compiler
/// turned the select of two loaded errors into a choice of the address to load from,
/// which kept that loop scalar, with a branch per state for the gate (the markov update
/// with several candidates per percept, spl-2020's white goals, spent half its time
/// there).
#[inline(always)]
fn keep_better(bm: &mut [f64], be: &mut [f64], (pm, pe): (&[f64], &[f64]), eq: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::fastmath::widest_level() >= crate::fastmath::Level::V3
        && let Some(simd) = pulp::x86::V3::try_new()
    {
        return simd.vectorize(
            #[inline(always)]
            || keep_better_avx2(simd, bm, be, (pm, pe), eq),
        );
    }
    keep_better_portable(bm, be, (pm, pe), eq);
}

/// [`keep_better`] one state at a time (the reference the vector form is tested on, and
/// the path without AVX2).
#[inline(always)]
fn keep_better_portable(bm: &mut [f64], be: &mut [f64], (pm, pe): (&[f64], &[f64]), eq: &[f64]) {
    let n = bm.len();
    let (be, pm, pe, eq) = (&mut be[..n], &pm[..n], &pe[..n], &eq[..n]);
    for c in 0..n {
        let take = bm[c] > pm[c];
        bm[c] = if take { bm[c] } else { pm[c] };
        be[c] = if take { eq[c] } else { pe[c] };
    }
}

/// [`keep_better`] with AVX2, four states per step (an ordered greater-than compare,
/// false for NaN as Rust's `>`, and two blends); the tail as the portable form.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn keep_better_avx2(
    simd: pulp::x86::V3,
    bm: &mut [f64],
    be: &mut [f64],
    (pm, pe): (&[f64], &[f64]),
    eq: &[f64],
) {
    use core::arch::x86_64::{__m256d, _CMP_GT_OQ};
    let avx = simd.avx;
    let n = bm.len();
    let (be, pm, pe, eq) = (&mut be[..n], &pm[..n], &pe[..n], &eq[..n]);
    let whole = n - n % 4;
    let (bq, _) = bm[..whole].as_chunks_mut::<4>();
    let (eq4, _) = be[..whole].as_chunks_mut::<4>();
    let (pmq, _) = pm[..whole].as_chunks::<4>();
    let (peq, _) = pe[..whole].as_chunks::<4>();
    let (qq, _) = eq[..whole].as_chunks::<4>();
    for ((((b4, e4), pm4), pe4), q4) in bq.iter_mut().zip(eq4).zip(pmq).zip(peq).zip(qq) {
        let m: __m256d = pulp::cast(*b4);
        let p: __m256d = pulp::cast(*pm4);
        let take = avx._mm256_cmp_pd::<_CMP_GT_OQ>(m, p);
        let e = avx._mm256_blendv_pd(pulp::cast(*pe4), pulp::cast(*q4), take);
        *b4 = pulp::cast(avx._mm256_blendv_pd(p, m, take));
        *e4 = pulp::cast(e);
    }
    keep_better_portable(
        &mut bm[whole..],
        &mut be[whole..],
        (&pm[whole..], &pe[whole..]),
        &eq[whole..],
    );
}

/// One percept's likelihood and Kalman step over one bin's states (`heading =
/// "tracked"`, [`Markov`]'s update): the columns `(lik, d, v, t, f, bm, be)` of
/// [`Track`] and the bin's best match and bearing error. `TF`: also the states' next
/// precision `t` and scale `f` from the new variance (skipped after the frame's last
/// percept when nothing reads them).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn kalman_column<const TF: bool>(
    (lik, d, v, t, f, bm, be): (
        &mut [f64],
        &mut [f64],
        &mut [f64],
        &mut [f64],
        &mut [f64],
        &[f64],
        &[f64],
    ),
    qf: f64,
    floor: f64,
    sb2: f64,
) {
    let n = lik.len();
    let (d, v, t, f) = (&mut d[..n], &mut v[..n], &mut t[..n], &mut f[..n]);
    let (bm, be) = (&bm[..n], &be[..n]);
    for c in 0..n {
        let (m, e) = (bm[c], be[c]);
        let qm = qf * f[c] * m;
        let lv = floor + qm;
        lik[c] *= lv;
        let resp = if lv > 0.0 { qm / lv } else { 0.0 };
        let k = 1.0 / (sb2 + resp * v[c]);
        let dd = d[c] - resp * v[c] * e * k;
        let vv = (v[c] * sb2 * k).clamp(V_MIN, V_MAX);
        d[c] = dd.clamp(-BIN / 2.0, BIN / 2.0);
        v[c] = vv;
        if TF {
            let ti = 1.0 / (sb2 + vv);
            t[c] = ti;
            f[c] = (sb2 * ti).sqrt();
        }
    }
}

/// The index of the first largest element of `p` (0 when `p[0]` is NaN or `p` is empty;
/// NaN elements never win): the loop `best = i where p[i] > p[best]` in eight interleaved
/// lanes (element i in lane i mod 8, each lane starting from `p[0]` at index 0), then the
/// lanes' maximum at the smallest index that holds it, then the tail in order — the same
/// index as the plain loop, without its branch per element.
#[inline(always)]
fn first_max(p: &[f64]) -> usize {
    const L: usize = 8;
    let Some(&p0) = p.first() else {
        return 0;
    };
    if p0.is_nan() {
        return 0;
    }
    let mut val = [p0; L];
    let mut at = [0u64; L];
    let chunks = p.chunks_exact(L);
    let rest = chunks.remainder();
    for (ci, ch) in chunks.enumerate() {
        for k in 0..L {
            let v = ch[k];
            let gt = v > val[k];
            val[k] = if gt { v } else { val[k] };
            at[k] = if gt { (ci * L + k) as u64 } else { at[k] };
        }
    }
    let mut m = val[0];
    for &v in &val[1..] {
        if v > m {
            m = v;
        }
    }
    let mut best = usize::MAX;
    for k in 0..L {
        if val[k] == m {
            best = best.min(at[k] as usize);
        }
    }
    let base = p.len() - rest.len();
    for (j, &v) in rest.iter().enumerate() {
        if v > m {
            m = v;
            best = base + j;
        }
    }
    best
}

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
/// ±22.5°; states' own offsets from it: *heading within a bin* below). The Gaussian motion noise (the shared model, as `mcl`; its two translation
/// axes' variances averaged into one isotropic variance, since one kernel serves every
/// heading bin) is applied as separable 3-tap binomial kernels `[a, 1 − 2a, a]` with
/// `a = σ²/(2·size²)` along x, y (reflecting at the carpet edge) and θ (circular): repeated
/// small kernels compose to the Gaussian with the summed variance. Mass leaving the carpet
/// piles up in the edge cells (the robot cannot leave it), so mass is conserved exactly;
/// approximation: mass moved between bins by heading noise takes the residual of its new
/// bin.
///
/// **Update** (eq. 5.2, P(l) ∝ p(z|l) P(l)): the shared sensor model at each state
/// (cell centre + residual, bin centre + heading residual), with range and bearing to each
/// landmark precomputed per cell and corrected to first order for the residual (the
/// Gaussian through [`crate::fastmath`]). The grid cannot tell poses apart more finely
/// than its spacing, so the model's σ are widened by the discretisation (σ_r² + cell²/12,
/// σ_b² + 45°²/12; tracked, σ_b² + the state's heading variance); with the unwidened 0.1 rad bearing σ a true heading 20° from the
/// nearest bin centre would score as an outlier everywhere. Normalised; then mixed with
/// `uniform_floor` of the uniform distribution so no state reaches 0 (recovery stays
/// possible after a kidnap). Frames without landmark percepts do not update (for
/// `iqe-markov` too: a high-quality frame that sees nothing says nothing).
///
/// **IQE** (`iqe-markov`, eq. 5.3) with the frame's quality class Q and one weight per
/// branch, `b_high` (B_h) and `b_low` (B_l). `form = "normalised"` (default): Q = high:
/// P = (1 − B_h)·π + B_h·ν; Q = low: P = (1 − B_l)·π + B_l·P⁻; Q = medium or unknown:
/// P = π — where π = normalised p(z|l)·P⁻ (the standard posterior), ν = normalised p(z|l)
/// (vision alone) and P⁻ the predicted belief, each normalised before blending so B is a
/// share of probability mass. `form = "literal"`: the thesis's formula as written, on
/// the unnormalised terms, normalised after: Q = high: P ∝ p(z|l)·P⁻·(1 − B_h) + B_h·p(z|l);
/// Q = low: P ∝ p(z|l)·P⁻·(1 − B_l) + B_l·P⁻. There p(z|l) is the sensor model's product
/// over the frame's percepts of `floor + (1 − floor)·q·m` (at most 1, a perfect match)
/// and P⁻ a probability over all states, so the literal high branch is vision alone for
/// any B_h well above 1/states, and the literal low branch tempers the likelihood towards
/// 1 (P⁻ times `(1 − B_l)·p(z|l) + B_l`): its effective blend depends on the likelihood's
/// scale, which is why the normalised form is the default. The defaults were chosen by a
/// sweep on training tours and are reported on held-out tours (`examples/iqe_sweep.rs`,
/// `docs/experiments.md`, section Localization); `b_low = b_high = 0` is `markov`.
///
/// **Occupation grid from a GA population** (`markov-ga-grid`, Algorithm 2, methods §3.4).
/// A percept whose `population` is non-empty is scored by its individuals instead of the
/// Gaussian: individual j (genes d, α, θ, fitness F_j) implies the range and bearing
/// `r_j = range + (d_j − d_a)`, `b_j = bearing + (α_j − α_a)` relative to the fittest
/// individual a, which is the one the percept reports (the genes are camera-relative; the
/// detector converted a's to the robot's centre, and the others are converted by their
/// offset from it). Each individual draws a disc of radius `R_j = max(ga_max_radius_m ·
/// F_j, ga_min_radius_m)` whose value falls linearly from F_j at its centre to 0 at R_j —
/// the centre is the location the individual implies: with `ga_theta` off, every point at
/// distance r_j from the landmark (a ring, Algorithm 2 without θ); with θ, the one point
/// the goal's viewing angle fixes (`normal`: θ turns the goal-to-robot direction into
/// the goal's outward normal, the convention of the vision crate's GA detectors, so the
/// angle is −θ; `view`: θ is that angle). A state's heading must agree with b_j: the disc
/// value is multiplied by the Gaussian of the bearing error (widened σ as above). The
/// percept's p(z|l) is `floor + (1 − floor)·min(1, m)` with m the mean of the
/// individuals' values (so a population that agrees at fitness F scores F, like a
/// Gaussian percept of quality F; a wrong, low-fitness detection weighs little — the
/// point of fig. 5.4/5.5), maximised over the candidate landmarks. Percepts without a
/// population use the Gaussian model; the update is eq. 5.2.
///
/// **Heading within a bin** (`heading`). In the thesis's form (`"thesis"`) every state
/// sits at its bin's centre plus the one shared heading residual above, which only
/// odometry moves: what the robot sees can never correct a heading error inside a bin, so
/// a robot whose heading is 20° off the lattice (a start at 20°, a kidnap that turns it by
/// 20° + k·45°) is scored 20° off everywhere and dead-reckons along a wrong direction
/// (the nominal tour started at 20°: 0.60 m MAE instead of 0.06 m). The default
/// (`"tracked"`) gives each state (cell and bin) its own Gaussian heading offset δ from
/// the bin's heading, |δ| ≤ 22.5°, with variance v: a Rao-Blackwellised grid, stored as the
/// moments `p·δ` and `p·(δ² + v)` beside the belief so that every linear step on the belief
/// (shift, x/y blur, bin rotation, IQE blend, uniform floor, normalisation) carries them
/// exactly (mixing states moment-matches their Gaussians). The uniform belief starts at
/// δ = 0, v = 45°²/12 (a bin's own variance); the uniform floor's mass likewise.
/// *Prediction*: each bin moves along its heading plus its mass-weighted mean δ
/// (one residual per bin, as above; states whose δ differs from the bin's mean move
/// along the mean: the approximation). Heading noise q adds to every state's v; where v
/// then exceeds 45°²/12, the excess moves mass to the two neighbouring bins, a share
/// a = excess/(2·45°²) each (at most ¼ per frame), which keeps the mixture's variance:
/// for a uniform belief this is exactly the thesis's kernel. *Update*: each state is
/// scored at its own heading with the bearing σ² widened by its v instead of by the bin
/// (the Gaussian of the bearing error marginalised over the state's heading, scale
/// √(σ_b²/(σ_b² + v)) included), then each state's δ, v take one Kalman step from the
/// frame's bearing errors e_i at the state, each weighted by its percept's inlier
/// responsibility r_i = q·m/(floor + q·m): v′ = 1/(1/v + Σr_i/σ_b²),
/// δ′ = δ − v′·Σr_i·e_i/σ_b² (clamped to the bin). The frame's percepts are scored with the
/// prior v (not one after another), which overstates how much several percepts of one
/// frame disagree with a state whose δ is still wrong by a common offset; it matters for
/// the first frames of a fresh hypothesis only, while v is large. `markov-ga-grid` scores
/// a population's individuals the same way, and its value-weighted mean bearing error
/// counts as one measurement of the Kalman step. The tracked loops run compiled for AVX2
/// where the CPU has it ([`crate::fastmath::vectorized`]: the same bits either way), with
/// the table-free Gaussian.
///
/// **Estimate.** The best state and its 3 × 3 × 3 neighbourhood (x, y within the bin,
/// circular in θ). By default the weighted mean of the neighbourhood (circular for θ), as
/// the issue asks; with `peak_fit` each axis is refined instead by the vertex of the
/// parabola through the log-belief of the best state and its two neighbours (at most ½
/// cell from the centre; tracked, the heading is the best state's own). States are at
/// their own headings (tracked). Covariance: the weighted covariance of the neighbourhood
/// plus the discretisation variance (size²/12 per axis; in θ, tracked, the states' mean
/// v instead); confidence: the mass of the neighbourhood.
///
/// **Penalties.** When the robot is told it is unpenalized (`RobotView::game_state`
/// turns from `Penalized` to `Playing`: a penalty with `announced = true`), the belief is
/// set to the two spots the rules allow (`field::penalty_return_spots`: the default
/// return spot on the left and on the right touchline, facing the field): half the mass
/// on the state (cell, heading bin) holding each spot, nothing elsewhere; tracked, each
/// with its heading offset from the bin's heading and a heading σ of
/// [`SPOT_HEADING_SIGMA_DEG`]. Prediction and the update spread and weigh it from there.
/// An unannounced penalty changes nothing (the return is a kidnap to the grid).
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
pub(crate) struct Markov {
    name: &'static str,
    variant: Variant,
    b_low: f64,
    b_high: f64,
    literal: bool,
    floor: f64,
    peak_fit: bool,
    ga: GaParams,
    motion: Motion,
    scan: Scan,
    ga_scan: GaScan,
    nx: usize,
    ny: usize,
    cell: f64,
    x0: f64,
    y0: f64,
    landmarks: Vec<Landmark>,
    /// Per landmark, per cell: [`Entry`] (landmark-major, so one percept's loop over the
    /// cells reads one contiguous run).
    table: Vec<Entry>,
    exp: &'static [f64],
    p: Vec<f64>,
    scratch: Vec<f64>,
    lik: Vec<f64>,
    res: [[f64; 2]; NB],
    rho: f64,
    heading_model: Heading,
    /// The per-state heading moments and the update's per-state buffers
    /// (`heading = "tracked"`; empty in the thesis form).
    tr: Track,
    /// Watches the game state for the end of a penalty the robot is told of.
    watch: robot::PenaltyWatch,
    /// Where the rules put a robot back from a penalty.
    spots: [Pose2; 2],
}

/// Heading σ of a penalty-return spot in the tracked grid, degrees (the particle
/// filters' default start spread).
pub(crate) const SPOT_HEADING_SIGMA_DEG: f64 = 5.0;

/// Per state (index as [`Markov::p`]), `heading = "tracked"`: the heading offset δ from
/// the bin's heading and its variance v, stored as the moments `p·δ` and `p·(δ² + v)`
/// so that every linear operation on the belief (shift, blur, rotation, mixing,
/// normalisation) applies to them unchanged; and the update's buffers.
#[derive(Debug, Clone, Default)]
struct Track {
    /// The bearing σ² of the sensor model, not widened by the bin (rad²).
    sb2: f64,
    /// `p·δ`.
    m1: Vec<f64>,
    /// `p·(δ² + v)`.
    m2: Vec<f64>,
    /// The update's δ and v: before, then after the frame's bearings.
    d: Vec<f64>,
    v: Vec<f64>,
    /// `1 / (σ_b² + v)` and `√(σ_b² / (σ_b² + v))`: the marginal's precision and the
    /// Gaussian's scale.
    t: Vec<f64>,
    f: Vec<f64>,
    /// Σ rᵢ and Σ rᵢ·eᵢ over the frame's percepts (r the percept's inlier
    /// responsibility, e its bearing error at the state).
    w: Vec<f64>,
    we: Vec<f64>,
    /// Per state, the share of its mass the heading noise moves to each neighbouring bin.
    a: Vec<f64>,
    /// The per-cell landmark table as columns: landmark-major, then the five fields of
    /// [`Entry`], then the cells (so the update's loops read contiguous runs).
    cols: Vec<f64>,
    /// One bin's best match and its bearing error, per cell (one percept at a time),
    /// twice: the best so far and the next (`track_column`).
    bm: Vec<f64>,
    be: Vec<f64>,
    /// Scratch of `track_column`: one bin's bearing errors against the candidate.
    eq: Vec<f64>,
    /// The heading noise's outputs for the two moments (the belief's is `Markov::scratch`).
    s1: Vec<f64>,
    s2: Vec<f64>,
}

impl Track {
    fn new(n: usize, sb2: f64) -> Track {
        let u = 1.0 / n as f64;
        Track {
            cols: Vec::new(),
            bm: vec![0.0; 2 * (n / NB)],
            be: vec![0.0; 2 * (n / NB)],
            eq: vec![0.0; n / NB],
            sb2,
            m1: vec![0.0; n],
            m2: vec![u * V0; n],
            d: vec![0.0; n],
            v: vec![V0; n],
            t: vec![0.0; n],
            f: vec![0.0; n],
            w: vec![0.0; n],
            we: vec![0.0; n],
            a: vec![0.0; n],
            s1: vec![0.0; n],
            s2: vec![0.0; n],
        }
    }

    /// Sets (`keep` = 0) or adds to (`keep` = 1) the moments those of mass `p` at the
    /// update's δ and v (`self.d`, `self.v`).
    #[inline(always)]
    fn moments_from(&mut self, p: &[f64], keep: f64) {
        for ((((m1, m2), &p), &d), &v) in self
            .m1
            .iter_mut()
            .zip(self.m2.iter_mut())
            .zip(p)
            .zip(&self.d)
            .zip(&self.v)
        {
            *m1 = keep * *m1 + p * d;
            *m2 = keep * *m2 + p * (d * d + v);
        }
    }

    /// δ and v of a state of mass `p` from its moments.
    #[inline(always)]
    fn offset(p: f64, m1: f64, m2: f64) -> (f64, f64) {
        // branch-free (vector code): a massless state holds the prior
        let pos = p > 0.0;
        let ip = 1.0 / if pos { p } else { 1.0 };
        let d = (m1 * ip).clamp(-BIN / 2.0, BIN / 2.0);
        let v = (m2 * ip - d * d).clamp(V_MIN, V_MAX);
        if pos { (d, v) } else { (0.0, V0) }
    }
}

impl Markov {
    /// Builds the grid (parameters in the struct docs).
    pub fn new(ctx: &RobotSetup<'_>, variant: Variant) -> Result<Markov, ParamError> {
        let name = match variant {
            Variant::Standard => "markov",
            Variant::Iqe => "iqe-markov",
            Variant::GaGrid => "markov-ga-grid",
        };
        let pr = ctx.params;
        let cell = pr.real(Real::new(
            "cell_m",
            0.2,
            0.02..=5.0,
            "m",
            "edge length of a grid cell",
        ))?;
        let floor = pr.real(Real::new(
            "uniform_floor",
            1e-9,
            0.0..=0.5,
            "",
            "share of uniform mass mixed in after each update",
        ))?;
        let peak_fit = pr.flag(Flag::new(
            "peak_fit",
            false,
            "estimate by parabolic sub-cell refinement instead of the weighted mean",
        ))?;
        let heading_model = match pr.choice(Choice::new(
            "heading",
            &["tracked", "thesis"],
            "heading within a bin: estimated per state from the bearings seen (mean and \
             variance), or the thesis's one residual shared by all states (odometry only)",
        ))? {
            "thesis" => Heading::Thesis,
            _ => Heading::Tracked,
        };
        let (b_low, b_high, literal) = if variant == Variant::Iqe {
            let b_low = pr.real(Real::new(
                "b_low",
                DEFAULT_B_LOW,
                0.0..=1.0,
                "",
                "B of eq. 5.3's low-quality branch (trust odometry): the prediction's share",
            ))?;
            let b_high = pr.real(Real::new(
                "b_high",
                DEFAULT_B_HIGH,
                0.0..=1.0,
                "",
                "B of eq. 5.3's high-quality branch (trust vision): vision alone's share",
            ))?;
            let literal = pr.choice(Choice::new(
                "form",
                &["normalised", "literal"],
                "eq. 5.3 on normalised terms (B a share of probability mass) or as written \
                 (unnormalised likelihood and belief, normalised after)",
            ))? == "literal";
            (b_low, b_high, literal)
        } else {
            (0.0, 0.0, false)
        };
        let ga = if variant == Variant::GaGrid {
            GaParams {
                max_radius_m: pr.real(Real::new(
                    "ga_max_radius_m",
                    1.0,
                    0.01..=10.0,
                    "m",
                    "MaxR: radius of an individual's disc at fitness 1",
                ))?,
                min_radius_m: pr.real(Real::new(
                    "ga_min_radius_m",
                    0.25,
                    0.01..=10.0,
                    "m",
                    "floor of a disc's radius (the grid must see the disc)",
                ))?,
                theta: match pr.choice(Choice::new(
                    "ga_theta",
                    &["off", "normal", "view"],
                    "how a goal's θ gene is read: unused, the goal's outward normal, the view angle",
                ))? {
                    "normal" => ThetaUse::Normal,
                    "view" => ThetaUse::View,
                    _ => ThetaUse::Off,
                },
            }
        } else {
            GaParams {
                max_radius_m: 1.0,
                min_radius_m: 0.25,
                theta: ThetaUse::Off,
            }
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
        let mut table = Vec::with_capacity(nx * ny * ctx.landmarks.len());
        for l in ctx.landmarks {
            for iy in 0..ny {
                for ix in 0..nx {
                    let cx = x0 + (ix as f64 + 0.5) * cell;
                    let cy = y0 + (iy as f64 + 0.5) * cell;
                    let (dx, dy) = (l.position.x - cx, l.position.y - cy);
                    let r = (dx * dx + dy * dy).sqrt();
                    let a = libm::atan2(dy, dx);
                    let ir = if r > 1e-6 { 1.0 / r } else { 0.0 };
                    table.push([r, libm::cos(a), libm::sin(a), a, ir]);
                }
            }
        }
        let n = nx * ny * NB;
        let tr = match heading_model {
            Heading::Tracked => {
                let mut tr = Track::new(n, base.bearing_sigma_rad * base.bearing_sigma_rad);
                let s = nx * ny;
                tr.cols = vec![0.0; table.len() * 5];
                for (li, run) in table.chunks_exact(s).enumerate() {
                    for (c, e) in run.iter().enumerate() {
                        for (f, &v) in e.iter().enumerate() {
                            tr.cols[li * 5 * s + f * s + c] = v;
                        }
                    }
                }
                tr
            }
            Heading::Thesis => Track::default(),
        };
        Ok(Markov {
            name,
            variant,
            b_low,
            b_high,
            literal,
            floor,
            peak_fit,
            ga,
            motion,
            scan: Scan::new(model),
            ga_scan: GaScan::default(),
            nx,
            ny,
            cell,
            x0,
            y0,
            landmarks: ctx.landmarks.to_vec(),
            table,
            exp: exp_table(),
            p: vec![1.0 / n as f64; n],
            scratch: vec![0.0; n],
            lik: vec![0.0; n],
            res: [[0.0; 2]; NB],
            rho: 0.0,
            heading_model,
            tr,
            watch: robot::PenaltyWatch::default(),
            spots: field::penalty_return_spots(ctx.field),
        })
    }

    /// The belief on `spots` only, equal shares (struct docs, **Penalties**).
    fn set_spots(&mut self, spots: &[Pose2]) {
        let (s, nx, ny) = (self.slab(), self.nx, self.ny);
        let tracked = self.heading_model == Heading::Tracked;
        self.p.fill(0.0);
        if tracked {
            self.tr.m1.fill(0.0);
            self.tr.m2.fill(0.0);
        }
        let w = 1.0 / spots.len() as f64;
        let v = SPOT_HEADING_SIGMA_DEG.to_radians().powi(2);
        for spot in spots {
            let b = ((wrap_angle(spot.theta - self.rho) / BIN).round() as i64).rem_euclid(NB as i64)
                as usize;
            let cell = |c: f64, c0: f64, res: f64, n: usize| {
                (((c - c0 - res) / self.cell).floor().max(0.0) as usize).min(n - 1)
            };
            let ix = cell(spot.x, self.x0, self.res[b][0], nx);
            let iy = cell(spot.y, self.y0, self.res[b][1], ny);
            let i = b * s + iy * nx + ix;
            self.p[i] += w;
            if tracked {
                let d = wrap_angle(spot.theta - self.heading(b)).clamp(-BIN / 2.0, BIN / 2.0);
                self.tr.m1[i] += w * d;
                self.tr.m2[i] += w * (d * d + v);
            }
        }
    }

    fn slab(&self) -> usize {
        self.nx * self.ny
    }

    fn heading(&self, b: usize) -> f64 {
        wrap_angle(b as f64 * BIN + self.rho)
    }

    /// Shifts bin `b` by whole cells, piling up at the edges (the belief and, tracked,
    /// the heading moments).
    #[inline(always)]
    fn shift(&mut self, b: usize, kx: i64, ky: i64) {
        let (nx, ny, s) = (self.nx, self.ny, self.slab());
        let r = b * s..(b + 1) * s;
        shift_slab(
            &self.p[r.clone()],
            &mut self.scratch[r.clone()],
            nx,
            ny,
            kx,
            ky,
        );
        self.p[r.clone()].copy_from_slice(&self.scratch[r.clone()]);
        if self.heading_model == Heading::Tracked {
            for m in [&mut self.tr.m1, &mut self.tr.m2] {
                shift_slab(&m[r.clone()], &mut self.scratch[r.clone()], nx, ny, kx, ky);
                m[r.clone()].copy_from_slice(&self.scratch[r.clone()]);
            }
        }
    }

    /// Applies the linear map `f` (source → destination) to the belief and, tracked, to
    /// the heading moments.
    #[inline(always)]
    fn apply(&mut self, f: impl Fn(&[f64], &mut [f64])) {
        f(&self.p, &mut self.scratch);
        std::mem::swap(&mut self.p, &mut self.scratch);
        if self.heading_model == Heading::Tracked {
            f(&self.tr.m1, &mut self.scratch);
            std::mem::swap(&mut self.tr.m1, &mut self.scratch);
            f(&self.tr.m2, &mut self.scratch);
            std::mem::swap(&mut self.tr.m2, &mut self.scratch);
        }
    }

    /// The 3-tap kernels of variance `var` (in units of `size`²) as repeated passes of `f`.
    #[inline(always)]
    fn blur(&mut self, var: f64, size: f64, axis: Axis) {
        let a_total = var / (2.0 * size * size);
        if a_total.is_nan() || a_total <= 1e-15 {
            return;
        }
        let passes = (a_total / 0.25).ceil().clamp(1.0, 64.0);
        let a = (a_total / passes).min(0.25);
        let (nx, ny) = (self.nx, self.ny);
        for _ in 0..passes as usize {
            self.apply(
                #[inline(always)]
                |src, dst| match axis {
                    Axis::X => blur_x(src, dst, nx, ny, a),
                    Axis::Y => blur_y(src, dst, nx, ny, a),
                    Axis::Heading => blur_heading(src, dst, nx, ny, a),
                },
            );
        }
    }

    /// Heading noise of variance `q` (rad²), `heading = "tracked"`: every state's heading
    /// variance grows by `q`; where it then exceeds [`V0`] (a bin's own uniform variance),
    /// the excess moves mass to the two neighbouring bins, a share `a` each with
    /// `2·a·BIN² = excess` (at most ¼ per frame; the rest stays in the state's variance for
    /// the next frame), so the mixture's variance is kept. A belief whose states all hold
    /// `V0` (the uniform start) is blurred exactly as the thesis form blurs it.
    #[inline(always)]
    fn heading_noise(&mut self, q: f64) {
        if q.is_nan() || q <= 0.0 {
            return;
        }
        let s = self.slab();
        let tr = &mut self.tr;
        let two_bin2 = 2.0 * BIN * BIN;
        for (((&p, &m1), m2), a) in self
            .p
            .iter()
            .zip(&tr.m1)
            .zip(tr.m2.iter_mut())
            .zip(tr.a.iter_mut())
        {
            let m2q = *m2 + p * q;
            let (_, v) = Track::offset(p, m1, m2q);
            let share = ((v - V0) / two_bin2).clamp(0.0, 0.25);
            *m2 = m2q - two_bin2 * share * p;
            *a = share;
        }
        if crate::fastmath::max(&tr.a) <= 0.0 {
            return;
        }
        // the belief and both moments in one pass (the shares loaded once for the three)
        let n = self.p.len();
        tr.s1.resize(n, 0.0);
        tr.s2.resize(n, 0.0);
        mix_headings(
            [&self.p, &tr.m1, &tr.m2],
            [&mut self.scratch, &mut tr.s1, &mut tr.s2],
            &tr.a,
            s,
        );
        std::mem::swap(&mut self.p, &mut self.scratch);
        std::mem::swap(&mut tr.m1, &mut tr.s1);
        std::mem::swap(&mut tr.m2, &mut tr.s2);
    }

    #[inline(always)]
    fn normalise(&mut self) {
        let tracked = self.heading_model == Heading::Tracked;
        let s: f64 = if tracked {
            crate::fastmath::sum(&self.p)
        } else {
            self.p.iter().sum()
        };
        if s > 0.0 && s.is_finite() {
            let inv = 1.0 / s;
            for v in &mut self.p {
                *v *= inv;
            }
            if tracked {
                for v in &mut self.tr.m1 {
                    *v *= inv;
                }
                for v in &mut self.tr.m2 {
                    *v *= inv;
                }
            }
        } else {
            let u = 1.0 / self.p.len() as f64;
            self.p.fill(u);
            if tracked {
                self.tr.m1.fill(0.0);
                self.tr.m2.fill(u * V0);
            }
        }
    }

    /// Loads the frame's percepts: for `markov-ga-grid` those with a population into the
    /// GA scan, the rest into the Gaussian scan. False when neither holds anything.
    fn load(&mut self, percepts: &Percepts) {
        if self.variant == Variant::GaGrid {
            self.scan
                .load_where(percepts, &self.landmarks, |p: &Percept| {
                    p.population.is_empty()
                });
            self.ga_scan.load(percepts, &self.landmarks, &self.ga);
        } else {
            self.scan.load(percepts, &self.landmarks);
            self.ga_scan.obs.clear();
        }
    }

    /// Fills `lik` with p(z|state); false without usable percepts.
    #[inline(always)]
    fn likelihoods(&mut self) -> bool {
        if self.scan.is_empty() && self.ga_scan.obs.is_empty() {
            return false;
        }
        self.lik.fill(1.0);
        if self.scan.model.range_only {
            self.range_only_likelihoods();
            return true;
        }
        if self.heading_model == Heading::Tracked {
            self.tracked_likelihoods();
            return true;
        }
        let s = self.slab();
        let floor = self.scan.model.outlier;
        let inv_sb = 1.0 / self.scan.model.bearing_sigma_rad;
        let t = self.exp;
        for o in &self.scan.obs {
            let qf = (1.0 - floor) * o.q;
            let cands = &self.scan.cand[o.first..o.end];
            for b in 0..NB {
                let bb = wrap1(o.bearing + self.heading(b));
                let [ddx, ddy] = self.res[b];
                let lik = &mut self.lik[b * s..(b + 1) * s];
                if let [(_, li)] = cands {
                    let tab = &self.table[li * s..(li + 1) * s];
                    for (l, e) in lik.iter_mut().zip(tab) {
                        let m = gauss(e, o.range, o.inv_sr, bb, inv_sb, ddx, ddy, t);
                        *l *= floor + qf * m;
                    }
                } else {
                    for (c, l) in lik.iter_mut().enumerate() {
                        let mut best = 0.0f64;
                        for &(_, li) in cands {
                            let e = &self.table[li * s + c];
                            let m = gauss(e, o.range, o.inv_sr, bb, inv_sb, ddx, ddy, t);
                            if m > best {
                                best = m;
                            }
                        }
                        *l *= floor + qf * best;
                    }
                }
            }
        }
        if !self.ga_scan.obs.is_empty() {
            self.ga_likelihoods::<false>(floor, inv_sb);
        }
        true
    }

    /// [`Markov::likelihoods`] with `sensor_model = "range-only"`: each percept's range
    /// Gaussian at each state's position (the cell centre moved by its bin's residual), no
    /// bearing. With `heading = "tracked"` the states' heading offsets and variances stay
    /// as the prediction left them (no bearing, no Kalman step). The GA populations of
    /// `markov-ga-grid` keep Algorithm 2's discs, which place the robot from d and α as
    /// the thesis defines them.
    fn range_only_likelihoods(&mut self) {
        let s = self.slab();
        let floor = self.scan.model.outlier;
        let t = self.exp;
        let tracked = self.heading_model == Heading::Tracked;
        if tracked {
            let tr = &mut self.tr;
            for ((((&p, &m1), &m2), d), v) in self
                .p
                .iter()
                .zip(&tr.m1)
                .zip(&tr.m2)
                .zip(tr.d.iter_mut())
                .zip(tr.v.iter_mut())
            {
                (*d, *v) = Track::offset(p, m1, m2);
            }
        }
        for o in &self.scan.obs {
            let qf = (1.0 - floor) * o.q;
            let cands = &self.scan.cand[o.first..o.end];
            for b in 0..NB {
                let [ddx, ddy] = self.res[b];
                let lik = &mut self.lik[b * s..(b + 1) * s];
                for (c, l) in lik.iter_mut().enumerate() {
                    let mut best = 0.0f64;
                    for &(_, li) in cands {
                        let [r0, ca, sa, _, _] = self.table[li * s + c];
                        let er = (o.range - (r0 - (ca * ddx + sa * ddy))) * o.inv_sr;
                        let e2 = er * er;
                        let m = if e2 > GATE_SQ {
                            0.0
                        } else {
                            exp_neg_half(t, e2)
                        };
                        if m > best {
                            best = m;
                        }
                    }
                    *l *= floor + qf * best;
                }
            }
        }
        if !self.ga_scan.obs.is_empty() {
            if tracked {
                for (w, we) in self.tr.w.iter_mut().zip(self.tr.we.iter_mut()) {
                    *w = 0.0;
                    *we = 0.0;
                }
                for (t, (f, &v)) in self
                    .tr
                    .t
                    .iter_mut()
                    .zip(self.tr.f.iter_mut().zip(&self.tr.v))
                {
                    let ti = 1.0 / (self.tr.sb2 + v);
                    *t = ti;
                    *f = (self.tr.sb2 * ti).sqrt();
                }
                self.ga_tracked(floor);
            } else {
                let inv_sb = 1.0 / self.scan.model.bearing_sigma_rad;
                self.ga_likelihoods::<false>(floor, inv_sb);
            }
        }
    }

    /// [`Markov::likelihoods`] with `heading = "tracked"` (struct docs): each state is
    /// scored at its own heading, with the bearing σ² widened by its heading variance
    /// (the Gaussian of the bearing error marginalised over the state's heading), and the
    /// frame's bearing errors, weighted by each percept's inlier responsibility, give the
    /// states' heading offsets and variances after the frame (one Kalman step per state,
    /// in `tr.d`, `tr.v`).
    #[inline(always)]
    fn tracked_likelihoods(&mut self) {
        let s = self.slab();
        let floor = self.scan.model.outlier;
        let heading: [f64; NB] = std::array::from_fn(|b| self.heading(b));
        let tr = &mut self.tr;
        let sb2 = tr.sb2;
        for ((((((((&p, &m1), &m2), d), v), t), f), w), we) in self
            .p
            .iter()
            .zip(&tr.m1)
            .zip(&tr.m2)
            .zip(tr.d.iter_mut())
            .zip(tr.v.iter_mut())
            .zip(tr.t.iter_mut())
            .zip(tr.f.iter_mut())
            .zip(tr.w.iter_mut())
            .zip(tr.we.iter_mut())
        {
            let (dd, vv) = Track::offset(p, m1, m2);
            let ti = 1.0 / (sb2 + vv);
            *d = dd;
            *v = vv;
            *t = ti;
            *f = (sb2 * ti).sqrt();
            *w = 0.0;
            *we = 0.0;
        }
        let ga = !self.ga_scan.obs.is_empty();
        let n_obs = self.scan.obs.len();
        for (oi, o) in self.scan.obs.iter().enumerate() {
            let qf = (1.0 - floor) * o.q;
            let cands = &self.scan.cand[o.first..o.end];
            for (b, &hb) in heading.iter().enumerate() {
                let bb = wrap1(o.bearing + hb);
                let [ddx, ddy] = self.res[b];
                let r = b * s..(b + 1) * s;
                let (d, tt) = (&tr.d[r.clone()], &tr.t[r.clone()]);
                // the best so far alternates between the two halves of bm and be
                let (bm0, bm1) = tr.bm.split_at_mut(s);
                let (be0, be1) = tr.be.split_at_mut(s);
                let mut cur = 0;
                for (k, &(_, li)) in cands.iter().enumerate() {
                    let base = li * 5 * s;
                    let tab: [&[f64]; 5] =
                        std::array::from_fn(|f| &tr.cols[base + f * s..base + (f + 1) * s]);
                    let (range, inv_sr) = (o.range, o.inv_sr);
                    let ((pm, pe), out) = if cur == 0 {
                        ((&*bm0, &*be0), (&mut *bm1, &mut *be1))
                    } else {
                        ((&*bm1, &*be1), (&mut *bm0, &mut *be0))
                    };
                    if k == 0 {
                        track_column::<true>(
                            tab,
                            range,
                            inv_sr,
                            bb,
                            ddx,
                            ddy,
                            d,
                            tt,
                            (pm, pe),
                            out,
                            &mut tr.eq,
                        );
                    } else {
                        track_column::<false>(
                            tab,
                            range,
                            inv_sr,
                            bb,
                            ddx,
                            ddy,
                            d,
                            tt,
                            (pm, pe),
                            out,
                            &mut tr.eq,
                        );
                    }
                    cur = 1 - cur;
                }
                let (bm, be) = if cur == 0 {
                    (&*bm0, &*be0)
                } else {
                    (&*bm1, &*be1)
                };
                // the percept's likelihood, then its Kalman step on each state's heading
                // (prior N(δ, v), measurement e + ε ~ N(0, σ_b²) weighted by the inlier
                // responsibility r): v′ = v·σ_b²/(σ_b² + r·v), δ′ = δ − r·v·e/(σ_b² + r·v);
                // the next percept's precision and scale from v′ (not after the last
                // percept unless the populations read them: a division and a square root
                // per state saved, nothing else reads them)
                let cols = (
                    &mut self.lik[r.clone()],
                    &mut tr.d[r.clone()],
                    &mut tr.v[r.clone()],
                    &mut tr.t[r.clone()],
                    &mut tr.f[r.clone()],
                    bm,
                    be,
                );
                if oi + 1 == n_obs && !ga {
                    kalman_column::<false>(cols, qf, floor, sb2);
                } else {
                    kalman_column::<true>(cols, qf, floor, sb2);
                }
            }
        }
        if self.ga_scan.obs.is_empty() {
            return;
        }
        self.ga_tracked(floor);
    }

    /// The GA populations' part of [`Markov::tracked_likelihoods`]: their occupation grid
    /// and the Kalman step of the states' headings (the per-state buffers `d`, `v`, `t`,
    /// `f` set, `w`, `we` zeroed).
    #[inline(always)]
    fn ga_tracked(&mut self, floor: f64) {
        let sb2 = self.tr.sb2;
        self.ga_likelihoods::<true>(floor, 0.0);
        // the populations' Kalman step, as the percepts' above but for all of them at
        // once (Σ r = w, Σ r·e = we): v′ = 1 / (1/v + w/σ_b²), δ′ = δ − v′·we/σ_b²
        let tr = &mut self.tr;
        for (((d, v), &w), &we) in tr.d.iter_mut().zip(tr.v.iter_mut()).zip(&tr.w).zip(&tr.we) {
            let k = 1.0 / (sb2 + w * *v);
            let dd = *d - *v * we * k;
            let vv = *v * sb2 * k;
            *d = dd.clamp(-BIN / 2.0, BIN / 2.0);
            *v = vv.clamp(V_MIN, V_MAX);
        }
    }

    /// Multiplies `lik` by Algorithm 2's occupation grid of the frame's populations
    /// (struct docs), accumulated in `scratch`.
    ///
    /// `TRACKED` (`heading = "tracked"`): each state is scored at its own heading with its
    /// widened σ (`inv_sb` unused), and each population's bearing errors, weighted by the
    /// individuals' values, count as one bearing of the state's Kalman step, weighted by
    /// the population's responsibility.
    #[inline(always)]
    fn ga_likelihoods<const TRACKED: bool>(&mut self, floor: f64, inv_sb: f64) {
        let (nx, s) = (self.nx, self.slab());
        let t = self.exp;
        let ga = &mut self.ga_scan;
        let grid = &mut self.scratch;
        let tr = &mut self.tr;
        grid.fill(0.0);
        let mut pt_base = 0;
        for o in &ga.obs {
            let n_ind = o.end - o.first;
            let n_cand = o.cend - o.cfirst;
            let inv_n = 1.0 / n_ind as f64;
            let inds = &ga.inds[o.first..o.end];
            let cands = &ga.cand[o.cfirst..o.cend];
            let pts = &ga.pts[pt_base..pt_base + n_ind * n_cand];
            pt_base += n_ind * n_cand;
            for b in 0..NB {
                let th = wrap_angle(b as f64 * BIN + self.rho);
                for (bb, ind) in ga.bb.iter_mut().zip(inds) {
                    *bb = wrap1(ind.b + th);
                }
                let bbs = &ga.bb[..n_ind];
                let [ddx, ddy] = self.res[b];
                let out = &mut grid[b * s..(b + 1) * s];
                for (c, g) in out.iter_mut().enumerate() {
                    let x = self.x0 + ((c % nx) as f64 + 0.5) * self.cell + ddx;
                    let y = self.y0 + ((c / nx) as f64 + 0.5) * self.cell + ddy;
                    let mut best = 0.0f64;
                    let mut best_e = 0.0;
                    let i = b * s + c;
                    let (dl, tt) = if TRACKED {
                        (tr.d[i], tr.t[i])
                    } else {
                        (0.0, 0.0)
                    };
                    for (k, &(li, point)) in cands.iter().enumerate() {
                        let [r0, ca, sa, a0, ir0] = self.table[li * s + c];
                        let r = r0 - (ca * ddx + sa * ddy);
                        let alpha = a0 + (sa * ddx - ca * ddy) * ir0;
                        let mut acc = 0.0;
                        let mut acc_e = 0.0;
                        for (j, ind) in inds.iter().enumerate() {
                            let dist = if point {
                                let [px, py] = pts[j * n_cand + k];
                                let (dx, dy) = (x - px, y - py);
                                (dx * dx + dy * dy).sqrt()
                            } else {
                                (ind.r - r).abs()
                            };
                            let cone = 1.0 - dist * ind.inv_rad;
                            if cone <= 0.0 {
                                continue;
                            }
                            if TRACKED {
                                let e = wrap1(bbs[j] + dl - alpha);
                                let v = ind.f * cone * exp_neg_half(t, e * e * tt);
                                acc += v;
                                acc_e += v * e;
                            } else {
                                let eb = wrap1(bbs[j] - alpha) * inv_sb;
                                acc += ind.f * cone * exp_neg_half(t, eb * eb);
                            }
                        }
                        let m = acc * inv_n;
                        if m > best {
                            best = m;
                            best_e = if acc > 0.0 { acc_e / acc } else { 0.0 };
                        }
                    }
                    if TRACKED {
                        best *= tr.f[i];
                        if best > 0.0 {
                            let qm = (1.0 - floor) * best.min(1.0);
                            let resp = qm / (floor + qm);
                            tr.w[i] += resp;
                            tr.we[i] += resp * best_e;
                        }
                    }
                    *g += best;
                }
            }
        }
        // one occupation grid for all the frame's populations: their mean
        let inv_k = 1.0 / ga.obs.len() as f64;
        for (l, &g) in self.lik.iter_mut().zip(grid.iter()) {
            *l *= floor + (1.0 - floor) * (g * inv_k).min(1.0);
        }
    }

    /// Position and heading of a state (tracked: with its own heading offset).
    fn state_pose(&self, b: usize, ix: usize, iy: usize) -> (f64, f64, f64) {
        (
            self.x0 + (ix as f64 + 0.5) * self.cell + self.res[b][0],
            self.y0 + (iy as f64 + 0.5) * self.cell + self.res[b][1],
            match self.heading_model {
                Heading::Thesis => self.heading(b),
                Heading::Tracked => {
                    self.heading(b) + self.offset(b * self.slab() + iy * self.nx + ix).0
                }
            },
        )
    }

    /// Heading offset and variance of state `i` (the thesis form: the bin's centre and
    /// the variance of a bin).
    fn offset(&self, i: usize) -> (f64, f64) {
        match self.heading_model {
            Heading::Thesis => (0.0, V0),
            Heading::Tracked => Track::offset(self.p[i], self.tr.m1[i], self.tr.m2[i]),
        }
    }

    /// The mass-weighted mean heading offset of bin `b` (tracked).
    #[inline(always)]
    fn bin_offset(&self, b: usize) -> f64 {
        let r = b * self.slab()..(b + 1) * self.slab();
        let m = crate::fastmath::sum(&self.p[r.clone()]);
        let m1 = crate::fastmath::sum(&self.tr.m1[r]);
        if m > 0.0 {
            (m1 / m).clamp(-BIN / 2.0, BIN / 2.0)
        } else {
            0.0
        }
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

/// The bodies of [`Localizer::predict`] and [`Localizer::update`], inlined into the
/// vector-compiled wrappers of the tracked form.
impl Markov {
    #[inline(always)]
    fn predict_impl(&mut self, odo: &Pose2) {
        if !odo.is_finite() {
            return;
        }
        let tracked = self.heading_model == Heading::Tracked;
        for b in 0..NB {
            // tracked: the bin moves along its mass's mean heading
            let th = if tracked {
                self.heading(b) + self.bin_offset(b)
            } else {
                self.heading(b)
            };
            let (s, c) = libm::sincos(th);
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
            if tracked {
                self.tr.m1.rotate_right(k * s);
                self.tr.m2.rotate_right(k * s);
            }
            self.res.rotate_right(k);
            self.rho -= kb * BIN;
        }
        let [sx, sy, sth] = self.motion.sigmas(odo);
        // one isotropic kernel for every heading bin (the blur is separable in the field's
        // x and y, the noise is along the robot's axes): the mean of the two axes'
        // variances, which keeps the step's total variance
        let var_t = (sx * sx + sy * sy) / 2.0;
        let cell = self.cell;
        self.blur(var_t, cell, Axis::X);
        self.blur(var_t, cell, Axis::Y);
        if tracked {
            self.heading_noise(sth * sth);
        } else {
            self.blur(sth * sth, BIN, Axis::Heading);
        }
        self.normalise();
    }

    #[inline(always)]
    fn update_impl(&mut self, percepts: &Percepts) {
        self.load(percepts);
        if !self.likelihoods() {
            return;
        }
        let q = percepts.quality.as_ref().map(|q| q.class);
        // π = normalised p·P⁻ (into scratch)
        let mut s_post = 0.0;
        for ((sc, &l), &p) in self.scratch.iter_mut().zip(&self.lik).zip(&self.p) {
            let v = l * p;
            *sc = v;
            s_post += v;
        }
        if !(s_post > 0.0 && s_post.is_finite()) {
            return;
        }
        let inv_post = 1.0 / s_post;
        // the literal form blends the unnormalised terms (normalised after)
        let ip = if self.literal { 1.0 } else { inv_post };
        let tracked = self.heading_model == Heading::Tracked;
        match (self.variant, q) {
            (Variant::Iqe, Some(QualityClass::High)) if self.b_high > 0.0 => {
                let b = self.b_high;
                let inv_lik = if self.literal {
                    1.0
                } else {
                    let s_lik: f64 = self.lik.iter().sum();
                    if s_lik > 0.0 { 1.0 / s_lik } else { 0.0 }
                };
                for ((p, &sc), &l) in self.p.iter_mut().zip(&self.scratch).zip(&self.lik) {
                    *p = (1.0 - b) * sc * ip + b * l * inv_lik;
                }
                if tracked {
                    self.tr.moments_from(&self.p, 0.0);
                }
                if self.literal {
                    self.normalise();
                }
            }
            (Variant::Iqe, Some(QualityClass::Low)) if self.b_low > 0.0 => {
                let b = self.b_low;
                if tracked {
                    // the prediction's share keeps its heading moments
                    for m in [&mut self.tr.m1, &mut self.tr.m2] {
                        for v in m.iter_mut() {
                            *v *= b;
                        }
                    }
                    for (l, &sc) in self.lik.iter_mut().zip(&self.scratch) {
                        *l = (1.0 - b) * sc * ip;
                    }
                    self.tr.moments_from(&self.lik, 1.0);
                }
                for (p, &sc) in self.p.iter_mut().zip(&self.scratch) {
                    *p = (1.0 - b) * sc * ip + b * *p;
                }
                if self.literal {
                    self.normalise();
                }
            }
            _ => {
                for (p, &sc) in self.p.iter_mut().zip(&self.scratch) {
                    *p = sc * inv_post;
                }
                if tracked {
                    self.tr.moments_from(&self.p, 0.0);
                }
            }
        }
        if self.floor > 0.0 {
            let u = self.floor / self.p.len() as f64;
            let keep = 1.0 - self.floor;
            for v in &mut self.p {
                *v = keep * *v + u;
            }
            if tracked {
                // the uniform share: offset 0, the variance of a bin
                for (m1, m2) in self.tr.m1.iter_mut().zip(self.tr.m2.iter_mut()) {
                    *m1 *= keep;
                    *m2 = keep * *m2 + u * V0;
                }
            }
        }
        self.normalise();
    }
}

impl Localizer for Markov {
    fn name(&self) -> &'static str {
        self.name
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        if self.watch.unpenalized(view) {
            let spots = self.spots;
            self.set_spots(&spots);
        }
    }

    fn predict(&mut self, odo: &Pose2) {
        match self.heading_model {
            Heading::Thesis => self.predict_impl(odo),
            Heading::Tracked => crate::fastmath::vectorized(
                #[inline(always)]
                || self.predict_impl(odo),
            ),
        }
    }

    fn update(&mut self, percepts: &Percepts) {
        match self.heading_model {
            Heading::Thesis => self.update_impl(percepts),
            Heading::Tracked => crate::fastmath::vectorized(
                #[inline(always)]
                || self.update_impl(percepts),
            ),
        }
    }

    /// Every state (cell centre and heading, as `state_pose` places them) with
    /// its probability, heading bin by bin, rows of cells from the lowest y.
    fn belief(&self) -> Belief {
        let s = self.slab();
        let samples = self
            .p
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let (b, c) = (i / s, i % s);
                let (x, y, th) = self.state_pose(b, c % self.nx, c / self.nx);
                (Pose2::new(x, y, th), w)
            })
            .collect();
        Belief {
            samples,
            hypotheses: Vec::new(),
        }
    }

    fn estimate(&self) -> Estimate {
        let s = self.slab();
        let best = crate::fastmath::vectorized(
            #[inline(always)]
            || first_max(&self.p),
        );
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
            // tracked: the state's own heading is the refined one
            let ot = match self.heading_model {
                Heading::Tracked => 0.0,
                Heading::Thesis => parabola(
                    ln(self.p[idx((bb + NB - 1) % NB, bx, by)]),
                    l0,
                    ln(self.p[idx((bb + 1) % NB, bx, by)]),
                ),
            };
            ex = cx + ox * self.cell;
            ey = cy + oy * self.cell;
            et = ct + ot * BIN;
        }
        let mut cov = [[0.0; 3]; 3];
        // the heading's own variance: the bin's (thesis) or the states' (tracked)
        let mut var_th = V0;
        if m > 0.0 {
            let mut vm = 0.0;
            for &(b, ix, iy, w) in &members[..k] {
                let (px, py, pt) = self.state_pose(b, ix, iy);
                let d = [px - ex, py - ey, field::angle_diff(pt, et)];
                for (a, row) in cov.iter_mut().enumerate() {
                    for (c2, v) in row.iter_mut().enumerate() {
                        *v += w * d[a] * d[c2] / m;
                    }
                }
                vm += w * self.offset(idx(b, ix, iy)).1;
            }
            if self.heading_model == Heading::Tracked {
                var_th = vm / m;
            }
        }
        cov[0][0] += self.cell * self.cell / 12.0;
        cov[1][1] += self.cell * self.cell / 12.0;
        cov[2][2] += var_th;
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
    //! absurd, with or without a GA population, with absurd genes), for every update rule,
    //! every quality class, every reading of the θ gene and both heading forms.
    use super::*;
    use field::{FieldMap, FrameQuality, GaIndividual, Material, ObjectKind, ParamValue, Params};
    use proptest::prelude::*;

    /// The estimate's best state the plain way: the first index whose value beats every
    /// earlier one.
    fn first_max_plain(p: &[f64]) -> usize {
        let mut best = 0;
        for (i, &v) in p.iter().enumerate() {
            if v > p[best] {
                best = i;
            }
        }
        best
    }

    /// The former forms of the motion passes (a plain loop over every cell with clamped
    /// targets, row-by-row blurs, the mixing one array at a time): the references the
    /// passes are pinned to bit for bit.
    fn shift_slab_plain(src: &[f64], dst: &mut [f64], nx: usize, ny: usize, kx: i64, ky: i64) {
        let (nx, ny) = (nx as i64, ny as i64);
        dst.fill(0.0);
        for iy in 0..ny {
            let ty = (iy + ky).clamp(0, ny - 1);
            for ix in 0..nx {
                let tx = (ix + kx).clamp(0, nx - 1);
                dst[(ty * nx + tx) as usize] += src[(iy * nx + ix) as usize];
            }
        }
    }

    fn blur_x_plain(src: &[f64], dst: &mut [f64], nx: usize, a: f64) {
        let k = 1.0 - 2.0 * a;
        for (src, dst) in src.chunks_exact(nx).zip(dst.chunks_exact_mut(nx)) {
            if nx == 1 {
                dst[0] = src[0];
                continue;
            }
            dst[0] = k * src[0] + a * (src[0] + src[1]);
            for i in 1..nx - 1 {
                dst[i] = k * src[i] + a * (src[i - 1] + src[i + 1]);
            }
            dst[nx - 1] = k * src[nx - 1] + a * (src[nx - 2] + src[nx - 1]);
        }
    }

    fn blur_y_plain(src: &[f64], dst: &mut [f64], nx: usize, ny: usize, a: f64) {
        let s = nx * ny;
        let k = 1.0 - 2.0 * a;
        for b in 0..NB {
            let src = &src[b * s..(b + 1) * s];
            let dst = &mut dst[b * s..(b + 1) * s];
            for iy in 0..ny {
                let (up, dn) = (iy.saturating_sub(1), (iy + 1).min(ny - 1));
                for i in 0..nx {
                    dst[iy * nx + i] =
                        k * src[iy * nx + i] + a * (src[up * nx + i] + src[dn * nx + i]);
                }
            }
        }
    }

    fn mix_plain(src: &[f64], out: &mut [f64], a: &[f64], s: usize) {
        for b in 0..NB {
            let (bl, br) = ((b + NB - 1) % NB, (b + 1) % NB);
            for c in 0..s {
                out[b * s + c] = (1.0 - 2.0 * a[b * s + c]) * src[b * s + c]
                    + a[bl * s + c] * src[bl * s + c]
                    + a[br * s + c] * src[br * s + c];
            }
        }
    }

    #[test]
    fn vector_keep_better_is_the_portable_one_on_ties_zeros_and_nans() {
        let vals = [0.0, -0.0, 0.5, 0.5, 1.0, 1e-300, f64::NAN, 0.25, 3.0];
        for n in [0usize, 1, 3, 4, 5, 8, 17, 81] {
            let pick = |k: usize, salt: usize| vals[(k * 7 + salt * 3 + k / 5) % vals.len()];
            let bm0: Vec<f64> = (0..n).map(|k| pick(k, 1)).collect();
            let pm: Vec<f64> = (0..n).map(|k| pick(k, 2)).collect();
            let pe: Vec<f64> = (0..n).map(|k| k as f64 - 0.5).collect();
            let eq: Vec<f64> = (0..n).map(|k| -(k as f64) - 0.25).collect();
            let (mut bw, mut ew) = (bm0.clone(), vec![9.0; n]);
            keep_better_portable(&mut bw, &mut ew, (&pm, &pe), &eq);
            let (mut bg, mut eg) = (bm0.clone(), vec![9.0; n]);
            keep_better(&mut bg, &mut eg, (&pm, &pe), &eq);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&bg), bits(&bw), "matches, n = {n}");
            assert_eq!(bits(&eg), bits(&ew), "errors, n = {n}");
            // the plain select, as the update wrote it
            for k in 0..n {
                let take = bm0[k] > pm[k];
                assert_eq!(ew[k].to_bits(), if take { eq[k] } else { pe[k] }.to_bits());
            }
        }
    }

    /// Values as the moments hold them: both signs, signed zeros, tiny and large ones.
    fn cell_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -1.0f64..1.0,
            1 => Just(0.0),
            1 => Just(-0.0),
            1 => Just(1e-300),
            1 => -1e6f64..1e6,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn motion_passes_are_the_plain_loops_bit_for_bit(
            nx in 1usize..9,
            ny in 1usize..7,
            kx in -10i64..10,
            ky in -8i64..8,
            a in prop_oneof![0.0f64..0.25, Just(0.25), Just(0.0)],
            seed in proptest::collection::vec(cell_value(), 64),
            shares in proptest::collection::vec(0.0f64..0.25, 64),
        ) {
            let s = nx * ny;
            let n = s * NB;
            let v: Vec<f64> = (0..n).map(|i| seed[(i * 7 + i / 5) % 64]).collect();
            let sh: Vec<f64> = (0..n).map(|i| shares[(i * 3 + i / 7) % 64]).collect();
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let (mut want, mut got) = (vec![7.0; s], vec![7.0; s]);
            shift_slab_plain(&v[..s], &mut want, nx, ny, kx, ky);
            // the passes as the predict runs them (compiled for the widest vector unit)
            crate::fastmath::vectorized(|| shift_slab(&v[..s], &mut got, nx, ny, kx, ky));
            prop_assert_eq!(bits(&got), bits(&want), "shift {} {} {} {}", nx, ny, kx, ky);
            let (mut want, mut got) = (vec![7.0; n], vec![7.0; n]);
            blur_x_plain(&v, &mut want, nx, a);
            crate::fastmath::vectorized(|| blur_x(&v, &mut got, nx, ny, a));
            prop_assert_eq!(bits(&got), bits(&want), "blur x {} {}", nx, ny);
            blur_y_plain(&v, &mut want, nx, ny, a);
            crate::fastmath::vectorized(|| blur_y(&v, &mut got, nx, ny, a));
            prop_assert_eq!(bits(&got), bits(&want), "blur y {} {}", nx, ny);
            let w: Vec<f64> = v.iter().map(|x| x * 0.5 - 0.1).collect();
            let u: Vec<f64> = v.iter().map(|x| x.abs()).collect();
            let mut want = [vec![7.0; n], vec![7.0; n], vec![7.0; n]];
            for (src, out) in [&u, &v, &w].into_iter().zip(want.iter_mut()) {
                mix_plain(src, out, &sh, s);
            }
            let mut got = [vec![7.0; n], vec![7.0; n], vec![7.0; n]];
            let [g0, g1, g2] = &mut got;
            crate::fastmath::vectorized(|| mix_headings([&u, &v, &w], [g0, g1, g2], &sh, s));
            for (g, w) in got.iter().zip(&want) {
                prop_assert_eq!(bits(g), bits(w), "mix {} {}", nx, ny);
            }
        }
    }

    #[test]
    fn first_max_is_the_plain_loop_on_ties_signed_zeros_and_nans() {
        let cases: Vec<Vec<f64>> = vec![
            vec![],
            vec![0.5],
            vec![1.0; 19],
            vec![f64::NAN, 3.0, 4.0],
            vec![-0.0, 0.0, 0.0, -1.0],
            vec![-1.0, -0.0, 0.0, 0.0, -0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            (0..37).map(|i| ((i * 7) % 11) as f64).collect(),
            (0..40)
                .map(|i| if i % 9 == 3 { f64::NAN } else { (i % 5) as f64 })
                .collect(),
            (0..29).map(|i| if i == 27 { 9.0 } else { 1.0 }).collect(),
        ];
        for p in &cases {
            assert_eq!(first_max(p), first_max_plain(p), "{p:?}");
        }
    }

    proptest! {
        #[test]
        fn first_max_is_the_plain_loop(p in proptest::collection::vec(
            prop_oneof![0.0f64..1.0, Just(0.5), Just(-0.0), Just(f64::NAN)], 0..100)) {
            prop_assert_eq!(first_max(&p), first_max_plain(&p));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn grid_mass_stays_one_after_predict_and_update(
            items in proptest::collection::vec(
                (proptest::option::of(0u16..10), 0u8..3, -1.0f64..20.0, -10.0f64..10.0, 0.0f64..1.0,
                 proptest::collection::vec((-1.0f64..8.0, -4.0f64..4.0, -4.0f64..4.0, -0.5f64..1.5), 0..6)),
                0..5),
            steps in proptest::collection::vec((-0.5f64..0.5, -0.5f64..0.5, -4.0f64..4.0), 1..4),
            quality in proptest::option::of(0u8..3),
            variant in 0u8..3,
            theta in 0u8..3,
            thesis in proptest::bool::ANY,
        ) {
            let f = FieldMap::four_legged_2007();
            let lm = f.landmarks();
            let mut params = Params::new();
            let variant = [Variant::Standard, Variant::Iqe, Variant::GaGrid][variant as usize];
            if variant == Variant::GaGrid {
                let t = ["off", "normal", "view"][theta as usize];
                params.set("ga_theta", ParamValue::Str(t.into()));
            }
            if thesis {
                params.set("heading", ParamValue::Str("thesis".into()));
            }
            let ctx = robot::RobotSetup { field: &f, landmarks: &lm, camera: robot::example_camera(), frame_rate_hz: 30.0, start: Some(Pose2::IDENTITY), seed: robot::RobotSeed::from_root(1), params: &params };
            let mut g = Markov::new(&ctx, variant).unwrap();
            let mats = [Material::Yellow, Material::SkyBlue, Material::White];
            let kinds = [ObjectKind::Goal, ObjectKind::Post, ObjectKind::Beacon];
            let classes = [QualityClass::Low, QualityClass::Medium, QualityClass::High];
            let mut ps = Percepts {
                items: vec![],
                quality: quality.map(|q| FrameQuality { class: classes[q as usize], features: vec![] }),
            };
            for (id, k, r, b, q, pop) in items {
                ps.items.push(Percept {
                    kind: kinds[k as usize],
                    material: mats[k as usize],
                    landmark: id.map(field::LandmarkId),
                    range_m: r,
                    bearing_rad: b,
                    orientation_rad: None,
                    quality: q,
                    population: pop
                        .into_iter()
                        .map(|(d, a, t, fit)| GaIndividual {
                            d_m: d,
                            alpha_rad: a,
                            beta_rad: 0.0,
                            theta_rad: t,
                            fitness: fit,
                        })
                        .collect(),
                });
            }
            for (dx, dy, dt) in steps {
                g.predict(&Pose2::new(dx, dy, dt));
                prop_assert!((g.mass() - 1.0).abs() < 1e-9, "after predict {}", g.mass());
                g.update(&ps);
                prop_assert!((g.mass() - 1.0).abs() < 1e-9, "after update {}", g.mass());
                prop_assert!(g.p.iter().all(|v| v.is_finite() && *v >= 0.0));
                prop_assert!(g.estimate().pose.is_finite());
                // tracked: every state's heading moments are a Gaussian within its bin
                if !thesis {
                    for i in 0..g.p.len() {
                        let (m1, m2) = (g.tr.m1[i], g.tr.m2[i]);
                        prop_assert!(m1.is_finite() && m2.is_finite());
                        let (d, v) = g.offset(i);
                        prop_assert!(d.abs() <= BIN / 2.0 && (V_MIN..=V_MAX).contains(&v));
                    }
                }
            }
        }
    }

    /// A population of identical individuals at fitness F scores exactly like the ring
    /// and bearing it implies: highest where range and bearing match, and the peak value
    /// is F (so the occupation grid carries the detection's quality).
    #[test]
    fn agreeing_population_peaks_at_its_fitness_on_the_true_pose() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        // the thesis form: every state's heading is its bin's (tracked, the bearing's
        // Gaussian is also scaled by √(σ_b²/(σ_b² + v)), which is 1 only once v is small)
        let mut params = Params::new();
        params.set("heading", ParamValue::Str("thesis".into()));
        let ctx = robot::RobotSetup {
            field: &f,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::IDENTITY),
            seed: robot::RobotSeed::from_root(1),
            params: &params,
        };
        let mut g = Markov::new(&ctx, Variant::GaGrid).unwrap();
        // a cell centre, heading bin 0: the state (ix, iy, 0) is exactly this pose
        let (ix, iy) = (8usize, 12usize);
        let (px, py, _) = g.state_pose(0, ix, iy);
        let truth = Pose2::new(px, py, 0.0);
        let goal = lm
            .iter()
            .find(|l| l.position.x > 0.0 && matches!(l.kind, field::LandmarkKind::Goal { .. }))
            .unwrap();
        let (r, b) = truth.range_bearing_to(goal.position);
        let mut p = Percept::of_landmark(goal, r, b, true);
        p.population = vec![
            GaIndividual {
                d_m: 3.0,
                alpha_rad: 0.1,
                beta_rad: 0.0,
                theta_rad: 0.0,
                fitness: 0.7
            };
            12
        ];
        let ps = Percepts {
            items: vec![p],
            quality: None,
        };
        g.load(&ps);
        assert!(
            g.scan.is_empty(),
            "a percept with a population is not scored by the Gaussian"
        );
        assert!(g.likelihoods());
        let floor = g.scan.model.outlier;
        let at = g.lik[iy * g.nx + ix];
        assert!((at - (floor + (1.0 - floor) * 0.7)).abs() < 1e-12, "{at}");
        let max = g.lik.iter().cloned().fold(0.0, f64::max);
        assert!(at >= max - 1e-12);
        // far off the ring: the floor
        let far = g.lik[0];
        assert!((far - floor).abs() < 1e-12, "{far}");
    }

    /// With θ read as the viewing angle a goal individual fixes a point, not a ring: the
    /// same range on the other side of the goal's axis scores the floor.
    #[test]
    fn theta_as_viewing_angle_fixes_the_point_on_the_ring() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let mut params = Params::new();
        params.set("ga_theta", ParamValue::Str("view".into()));
        params.set("heading", ParamValue::Str("thesis".into()));
        let ctx = robot::RobotSetup {
            field: &f,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::IDENTITY),
            seed: robot::RobotSeed::from_root(1),
            params: &params,
        };
        let mut g = Markov::new(&ctx, Variant::GaGrid).unwrap();
        let goal = lm
            .iter()
            .find(|l| l.position.x > 0.0 && matches!(l.kind, field::LandmarkKind::Goal { .. }))
            .unwrap();
        let (ix, iy) = (15usize, 14usize);
        let (px, py, _) = g.state_pose(0, ix, iy);
        let truth = Pose2::new(px, py, 0.0);
        let (r, b) = truth.range_bearing_to(goal.position);
        // viewing angle: direction goal → robot against the outward normal (−x here)
        let psi = field::angle_diff(libm::atan2(py - goal.position.y, px - goal.position.x), PI);
        let mut p = Percept::of_landmark(goal, r, b, true);
        p.population = vec![GaIndividual {
            d_m: r,
            alpha_rad: b,
            beta_rad: 0.0,
            theta_rad: psi,
            fitness: 1.0,
        }];
        g.load(&Percepts {
            items: vec![p],
            quality: None,
        });
        assert!(g.likelihoods());
        let floor = g.scan.model.outlier;
        assert!((g.lik[iy * g.nx + ix] - 1.0).abs() < 1e-9);
        // the mirror cell across the goal's axis (y → −y) is on the same ring
        let my = g.ny - 1 - iy;
        assert!((g.lik[my * g.nx + ix] - floor).abs() < 1e-12);
    }
}
