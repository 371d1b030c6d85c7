//! The GA itself: initialisation, selection, crossover, mutation, the panmictic and the
//! cellular generation, restarts and hill climbing (see the parent module's docs).

use super::model::{GaObject, Placement, Projector, Raster, View};
use super::sat::Integral;
use super::{GaParams, GaVariant, Genes};
use crate::colour::N_CLASSES;
use crate::segment::ClassStats;
use camera::CameraModel;
use field::GaIndividual;
use glam::DVec2;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// One individual: genes `[d, α, β, θ]` and fitness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ind {
    pub g: [f64; 4],
    pub fit: f64,
}

/// Everything one object's GA run reads.
pub(super) struct Context<'a> {
    pub obj: &'a GaObject,
    pub camera: &'a CameraModel,
    pub sats: &'a [Integral; N_CLASSES],
    pub stats: &'a [ClassStats; N_CLASSES],
    pub params: &'a GaParams,
    pub variant: GaVariant,
    pub clone_prob: f64,
    /// Last recognised population: robot-frame ground point, depression, θ.
    pub clones: &'a [[f64; 4]],
}

/// Per-run constants derived from the context.
struct Setup {
    view: View,
    lo: [f64; 4],
    hi: [f64; 4],
    active: [usize; 4],
    n_active: usize,
    derived: bool,
    raster: Raster,
}

pub(super) fn raster(p: &GaParams) -> Raster {
    Raster {
        strip_px: p.strip_px,
        max_strips: p.max_strips,
    }
}

impl Setup {
    fn new(ctx: &Context) -> Setup {
        let p = ctx.params;
        let k = ctx.camera.intrinsics();
        let half_h = libm::atan(k.cx / k.fx);
        let half_v = libm::atan(k.cy / k.fy);
        let a = half_h + p.alpha_margin_rad;
        let b = half_v + p.beta_margin_rad;
        let th = std::f64::consts::FRAC_PI_2;
        let derived = p.derived_beta;
        let mut active = [0, 1, 0, 0];
        let mut n = 2;
        if !derived {
            active[n] = 2;
            n += 1;
        }
        if ctx.obj.has_theta() {
            active[n] = 3;
            n += 1;
        }
        Setup {
            view: View::of(ctx.camera),
            lo: [
                p.d_min_m,
                -a,
                -b,
                if ctx.obj.has_theta() { -th } else { 0.0 },
            ],
            hi: [p.d_max_m, a, b, if ctx.obj.has_theta() { th } else { 0.0 }],
            active,
            n_active: n,
            derived,
            raster: raster(p),
        }
    }

    #[inline]
    fn clamp(&self, g: &mut [f64; 4]) {
        for (i, x) in g.iter_mut().enumerate() {
            // `f64::clamp` (NaN stays NaN) without its check that lo <= hi, which holds
            let (lo, hi) = (self.lo[i], self.hi[i]);
            if *x < lo {
                *x = lo;
            }
            if *x > hi {
                *x = hi;
            }
        }
    }

    #[inline]
    fn genes(&self, g: &[f64; 4]) -> Genes {
        Genes {
            d_m: g[0],
            alpha_rad: g[1],
            beta_rad: if self.derived {
                libm::atan2(self.view.cam.z, g[0].max(1e-6)) - self.view.gamma
            } else {
                g[2]
            },
            theta_rad: g[3],
        }
    }
}

/// The genes of an individual as the output sees them (β derived when configured).
pub(super) fn genes_of(ctx: &Context, ind: &Ind) -> Genes {
    Setup::new(ctx).genes(&ind.g)
}

/// Reused buffers of the GA.
#[derive(Debug, Clone)]
pub(super) struct Work {
    pop: Vec<Ind>,
    next: Vec<Ind>,
    neigh: Vec<usize>,
    pub projector: Projector,
    memo: Memo,
}

impl Work {
    pub fn new(n: usize) -> Work {
        Work {
            pop: Vec::with_capacity(n),
            next: Vec::with_capacity(n + 1),
            neigh: Vec::with_capacity(n),
            projector: Projector::default(),
            memo: Memo::default(),
        }
    }

    /// The individual of genes `g` (clamped, β derived when configured) with its
    /// fitness: projected and counted the first time these genes occur in the run, looked
    /// up after that ([`Memo`]).
    fn eval(&mut self, ctx: &Context, s: &Setup, mut g: [f64; 4]) -> Ind {
        s.clamp(&mut g);
        let genes = s.genes(&g);
        g[2] = genes.beta_rad;
        // the genes determine the placement, and the placement the counts
        let key = g.map(f64::to_bits);
        if let Some(fit) = self.memo.get(&key) {
            return Ind { g, fit };
        }
        let place = Placement::from_view(&genes, &s.view);
        let fit = self
            .projector
            .count(ctx.obj, &place, ctx.camera, ctx.sats, &s.raster)
            .fitness();
        self.memo.put(key, fit);
        Ind { g, fit }
    }

    /// The pixel counts (and image bounding box) of an individual's projection.
    pub fn counts(&mut self, ctx: &Context, ind: &Ind) -> super::model::Counts {
        let s = Setup::new(ctx);
        let place = Placement::from_view(&s.genes(&ind.g), &s.view);
        self.projector
            .count(ctx.obj, &place, ctx.camera, ctx.sats, &s.raster)
    }

    /// One object's GA run; returns the hill-climbed best. The final generation stays in
    /// the work buffers for [`final_population`](Self::final_population).
    pub fn run(&mut self, ctx: &Context, rng: &mut ChaCha8Rng) -> Ind {
        let s = Setup::new(ctx);
        let p = ctx.params;
        let n = p.population;
        // at most this many evaluations: the initial population, one child per cell and
        // generation (restarts re-draw as many), two per gene and hill-climbing round
        self.memo
            .start(n * (p.generations + 1) + 2 * s.n_active * p.hill_climb_steps);
        let seed = Seed::new(ctx, &s);
        self.populate(ctx, &s, &seed, ctx.clone_prob, rng);
        let mut best = *self.best_of_pop();
        let restart_after = ((p.restart_share * p.generations as f64).ceil() as usize).max(1);
        let mut stall = 0usize;
        for _ in 0..p.generations {
            if ctx.variant.restarts() && stall >= restart_after {
                self.populate(ctx, &s, &seed, 0.0, rng);
                stall = 0;
            } else {
                self.next.clear();
                if ctx.variant.cellular() {
                    self.breed_cellular(ctx, &s, rng);
                } else {
                    self.breed_panmictic(ctx, &s, rng);
                }
                self.next.truncate(n);
                std::mem::swap(&mut self.pop, &mut self.next);
            }
            let b = *self.best_of_pop();
            if b.fit > best.fit {
                best = b;
                stall = 0;
            } else {
                stall += 1;
            }
        }
        self.hill_climb(ctx, &s, best)
    }

    fn best_of_pop(&self) -> &Ind {
        let mut b = &self.pop[0];
        for i in &self.pop[1..] {
            if i.fit > b.fit {
                b = i;
            }
        }
        b
    }

    /// Fills the population from clones, the colour filter and random draws.
    fn populate(
        &mut self,
        ctx: &Context,
        s: &Setup,
        seed: &Seed,
        clone_prob: f64,
        rng: &mut ChaCha8Rng,
    ) {
        self.pop.clear();
        let seeded = (1.0 - clone_prob) * ctx.params.seeded_share;
        for _ in 0..ctx.params.population {
            let r: f64 = rng.random();
            let g = if r < clone_prob && !ctx.clones.is_empty() {
                let c = ctx.clones[rng.random_range(0..ctx.clones.len())];
                let rel = DVec2::new(c[0], c[1]) - s.view.cam.truncate();
                [
                    rel.length(),
                    field::angle_diff(libm::atan2(rel.y, rel.x), s.view.psi),
                    c[2] - s.view.gamma,
                    c[3],
                ]
            } else if r < clone_prob + seeded && seed.valid {
                [
                    seed.d * rng.random_range(0.75..1.25),
                    seed.alpha + rng.random_range(-0.05..0.05),
                    seed.beta + rng.random_range(-0.05..0.05),
                    uniform(rng, s.lo[3], s.hi[3]),
                ]
            } else {
                let mut g = [0.0; 4];
                for (i, x) in g.iter_mut().enumerate() {
                    *x = uniform(rng, s.lo[i], s.hi[i]);
                }
                g
            };
            let ind = self.eval(ctx, s, g);
            self.pop.push(ind);
        }
    }

    fn breed_panmictic(&mut self, ctx: &Context, s: &Setup, rng: &mut ChaCha8Rng) {
        let n = ctx.params.population;
        while self.next.len() < n {
            let a = self.pop[roulette(&self.pop, None, rng)].g;
            let b = self.pop[roulette(&self.pop, None, rng)].g;
            let (mut c1, mut c2) = (a, b);
            if rng.random::<f64>() < ctx.params.crossover {
                crossover(s, &mut c1, &mut c2, rng);
            }
            mutate(ctx.params, s, &mut c1, rng);
            mutate(ctx.params, s, &mut c2, rng);
            let i1 = self.eval(ctx, s, c1);
            self.next.push(i1);
            if self.next.len() < n {
                let i2 = self.eval(ctx, s, c2);
                self.next.push(i2);
            }
        }
    }

    fn breed_cellular(&mut self, ctx: &Context, s: &Setup, rng: &mut ChaCha8Rng) {
        let n = self.pop.len();
        self.pop.sort_unstable_by(|a, b| {
            a.g[0]
                .total_cmp(&b.g[0])
                .then(a.g[1].total_cmp(&b.g[1]))
                .then(a.fit.total_cmp(&b.fit))
        });
        let spread = self.pop[n - 1].g[0] - self.pop[0].g[0];
        let win = ctx.params.cell_window * spread;
        let side = (n / 4).max(1);
        for i in 0..n {
            self.neigh.clear();
            self.neigh.push(i);
            // the ring is cut between the nearest and the farthest individual: the ends
            // have one immediate neighbour, and no pair across the cut mates
            for j in [i.checked_sub(1), (i + 1 < n).then_some(i + 1)]
                .into_iter()
                .flatten()
            {
                self.neigh.push(j);
            }
            let di = self.pop[i].g[0];
            for k in 2..=side {
                if k > i || di - self.pop[i - k].g[0] > win {
                    break;
                }
                self.neigh.push(i - k);
            }
            for k in 2..=side {
                if i + k >= n || self.pop[i + k].g[0] - di > win {
                    break;
                }
                self.neigh.push(i + k);
            }
            let a = roulette(&self.pop, Some((&self.neigh, usize::MAX)), rng);
            let b = if self.neigh.len() > 1 {
                roulette(&self.pop, Some((&self.neigh, a)), rng)
            } else {
                a
            };
            let (mut c1, mut c2) = (self.pop[a].g, self.pop[b].g);
            if rng.random::<f64>() < ctx.params.crossover {
                crossover(s, &mut c1, &mut c2, rng);
            }
            let mut c = if rng.random::<bool>() { c1 } else { c2 };
            mutate(ctx.params, s, &mut c, rng);
            let ind = self.eval(ctx, s, c);
            self.next.push(ind);
        }
    }

    fn hill_climb(&mut self, ctx: &Context, s: &Setup, mut best: Ind) -> Ind {
        let mut step = [0.0; 4];
        for (i, st) in step.iter_mut().enumerate() {
            *st = ctx.params.hill_climb_step * (s.hi[i] - s.lo[i]);
        }
        for _ in 0..ctx.params.hill_climb_steps {
            let mut improved = false;
            for &gi in &s.active[..s.n_active] {
                for sign in [1.0, -1.0] {
                    let mut g = best.g;
                    g[gi] += sign * step[gi];
                    let cand = self.eval(ctx, s, g);
                    if cand.fit > best.fit {
                        best = cand;
                        improved = true;
                        break;
                    }
                }
            }
            if !improved {
                for st in &mut step {
                    *st *= 0.5;
                }
            }
        }
        best
    }

    /// The final generation with `best` in place of its worst member, best first, in the
    /// percept's frame (see the module docs), into `out` (cleared first).
    pub fn final_population(&self, ctx: &Context, best: &Ind, out: &mut Vec<GaIndividual>) {
        out.clear();
        let s = Setup::new(ctx);
        let mut worst = 0;
        for (i, ind) in self.pop.iter().enumerate() {
            if ind.fit < self.pop[worst].fit {
                worst = i;
            }
        }
        let conv = |ind: &Ind| {
            let genes = s.genes(&ind.g);
            let p = Placement::from_view(&genes, &s.view).reference.truncate();
            GaIndividual {
                d_m: p.length(),
                alpha_rad: libm::atan2(p.y, p.x),
                beta_rad: genes.beta_rad,
                theta_rad: genes.theta_rad,
                fitness: ind.fit,
            }
        };
        out.push(conv(best));
        for (i, ind) in self.pop.iter().enumerate() {
            if i != worst {
                out.push(conv(ind));
            }
        }
    }
}

/// Filter-seeded genes: d from the pixel count, α and β from the centroid.
struct Seed {
    valid: bool,
    d: f64,
    alpha: f64,
    beta: f64,
}

impl Seed {
    fn new(ctx: &Context, s: &Setup) -> Seed {
        let (cls, n) = ctx.obj.classes();
        let (mut count, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for c in &cls[..n] {
            let st = &ctx.stats[*c as usize];
            let k = st.count as f64;
            count += k;
            sx += st.mean_x * k;
            sy += st.mean_y * k;
        }
        if count <= 0.0 {
            return Seed {
                valid: false,
                d: 0.0,
                alpha: 0.0,
                beta: 0.0,
            };
        }
        let k = ctx.camera.intrinsics();
        let d = (ctx.obj.area_m2 * k.fx * k.fy / count).sqrt();
        let ray = ctx.camera.pixel_ray(DVec2::new(sx / count, sy / count));
        let horiz = ray.truncate().length().max(1e-9);
        let alpha = field::angle_diff(libm::atan2(ray.y, ray.x), s.view.psi);
        let dep_c = -ray.z / horiz;
        let beta = libm::atan(dep_c + ctx.obj.centre_height_m / d.max(1e-6)) - s.view.gamma;
        Seed {
            valid: true,
            d,
            alpha,
            beta,
        }
    }
}

#[inline]
fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        lo + (hi - lo) * rng.random::<f64>()
    } else {
        lo
    }
}

/// Fitness-proportional choice among `pop` (or among the indices of `subset`, except
/// `subset.1`); uniform when every candidate has fitness 0.
fn roulette(pop: &[Ind], subset: Option<(&[usize], usize)>, rng: &mut ChaCha8Rng) -> usize {
    match subset {
        None => {
            let total: f64 = pop.iter().map(|i| i.fit).sum();
            if total <= 0.0 {
                return rng.random_range(0..pop.len());
            }
            let mut r = rng.random::<f64>() * total;
            for (k, i) in pop.iter().enumerate() {
                r -= i.fit;
                if r < 0.0 {
                    return k;
                }
            }
            pop.len() - 1
        }
        Some((idx, skip)) => {
            // the candidates: the cells of `idx` but `skip`, in order
            let mut m = 0;
            let mut total = 0.0;
            let mut last = idx[0];
            for &j in idx {
                if j != skip {
                    total += pop[j].fit;
                    m += 1;
                    last = j;
                }
            }
            if m == 0 {
                return idx[0];
            }
            if total <= 0.0 {
                let k = rng.random_range(0..m);
                let mut cands = idx.iter().copied().filter(|&j| j != skip);
                return cands.nth(k).expect("k < m candidates");
            }
            let mut r = rng.random::<f64>() * total;
            for &j in idx {
                if j != skip {
                    r -= pop[j].fit;
                    if r < 0.0 {
                        return j;
                    }
                }
            }
            last
        }
    }
}

/// The fitness of every gene vector evaluated in one object's run, by the vector's bits:
/// the frame's fitness is a function of the genes (their placement's projection against
/// the frame's integral images), and a GA breeds the same genes again and again (a child
/// that is not mutated recombines its parents' genes; as the population converges most
/// parents are copies of one another). An open-addressing table of at least twice the
/// run's evaluations, emptied per run by a stamp; an evaluation not stored (a full
/// table) is only computed again, so the results are those of evaluating every time.
#[derive(Debug, Clone, Default)]
struct Memo {
    keys: Vec<[u64; 4]>,
    fits: Vec<f64>,
    /// The run that wrote each slot (a slot of an earlier run is free).
    stamps: Vec<u32>,
    run: u32,
    used: usize,
    shift: u32,
}

impl Memo {
    /// Most slots (65,536: 2.9 MB); larger runs store what fits.
    const MAX_BITS: u32 = 16;

    /// Empties the table for a run of at most `evals` evaluations.
    fn start(&mut self, evals: usize) {
        let bits = (2 * evals.max(1))
            .next_power_of_two()
            .trailing_zeros()
            .clamp(6, Self::MAX_BITS);
        let size = 1usize << bits;
        if self.keys.len() != size {
            self.keys = vec![[0; 4]; size];
            self.fits = vec![0.0; size];
            self.stamps = vec![0; size];
            self.run = 0;
        }
        self.run = self.run.wrapping_add(1);
        if self.run == 0 {
            // the stamps wrapped: every slot is free again
            self.stamps.iter_mut().for_each(|s| *s = 0);
            self.run = 1;
        }
        self.used = 0;
        self.shift = 64 - bits;
    }

    #[inline]
    fn slot(&self, key: &[u64; 4]) -> usize {
        let mut h = 0u64;
        for k in key {
            h = (h ^ k).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
        }
        (h.wrapping_mul(0xff51_afd7_ed55_8ccd) >> self.shift) as usize
    }

    #[inline]
    fn get(&self, key: &[u64; 4]) -> Option<f64> {
        if self.keys.is_empty() {
            return None;
        }
        let mask = self.keys.len() - 1;
        let mut i = self.slot(key);
        while self.stamps[i] == self.run {
            if self.keys[i] == *key {
                return Some(self.fits[i]);
            }
            i = (i + 1) & mask;
        }
        None
    }

    #[inline]
    fn put(&mut self, key: [u64; 4], fit: f64) {
        // at most half full: probes stay short
        if self.keys.is_empty() || 2 * (self.used + 1) > self.keys.len() {
            return;
        }
        let mask = self.keys.len() - 1;
        let mut i = self.slot(&key);
        while self.stamps[i] == self.run {
            if self.keys[i] == key {
                return;
            }
            i = (i + 1) & mask;
        }
        self.keys[i] = key;
        self.fits[i] = fit;
        self.stamps[i] = self.run;
        self.used += 1;
    }
}

/// One-point crossover over the active genes.
fn crossover(s: &Setup, a: &mut [f64; 4], b: &mut [f64; 4], rng: &mut ChaCha8Rng) {
    let m = s.n_active;
    if m < 2 {
        return;
    }
    let k = rng.random_range(1..m);
    for &gi in &s.active[k..m] {
        std::mem::swap(&mut a[gi], &mut b[gi]);
    }
}

/// Per-gene mutation: a normal deviate of `mutation_scale` × range (Box–Muller). The
/// genes are clamped to their ranges where the child is evaluated ([`Work::eval`]), the
/// only place a mutated child goes.
fn mutate(p: &GaParams, s: &Setup, g: &mut [f64; 4], rng: &mut ChaCha8Rng) {
    for &gi in &s.active[..s.n_active] {
        if rng.random::<f64>() < p.mutation {
            let u1: f64 = 1.0 - rng.random::<f64>();
            let u2: f64 = rng.random();
            let z = libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2);
            g[gi] += z * p.mutation_scale * (s.hi[gi] - s.lo[gi]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Memo;

    #[test]
    fn the_memo_returns_what_was_put_in_this_run_only() {
        let mut m = Memo::default();
        assert_eq!(m.get(&[1, 2, 3, 4]), None, "not started");
        m.start(10);
        assert_eq!(m.keys.len(), 64, "at least 64 slots");
        let keys: Vec<[u64; 4]> = (0..32u64).map(|i| [i, i * 7, 0, 1 << 63]).collect();
        for (i, k) in keys.iter().enumerate() {
            assert_eq!(m.get(k), None);
            m.put(*k, i as f64 + 0.5);
        }
        for (i, k) in keys.iter().enumerate() {
            assert_eq!(m.get(k), Some(i as f64 + 0.5), "key {k:?}");
        }
        // half full: the next key is not stored, and so not found
        m.put([99, 0, 0, 0], 1.0);
        assert_eq!(m.get(&[99, 0, 0, 0]), None);
        // a new run sees none of them
        m.start(10);
        assert!(keys.iter().all(|k| m.get(k).is_none()));
        m.put(keys[3], 2.0);
        assert_eq!(m.get(&keys[3]), Some(2.0));
        // stamps that wrap around free every slot
        m.run = u32::MAX;
        m.start(10);
        assert_eq!(m.run, 1);
        assert_eq!(m.get(&keys[3]), None);
        // a larger run gets a larger table, capped
        m.start(1000);
        assert_eq!(m.keys.len(), 2048);
        m.start(10_000_000);
        assert_eq!(m.keys.len(), 1 << Memo::MAX_BITS);
    }
}
