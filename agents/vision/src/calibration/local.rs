//! Local light: the carpet key per image cell, so that automatic calibration follows light
//! that differs across the image (a window gradient), not only from frame to frame.
//!
//! * **Cells**: `local_cell_px` wide (a multiple of the classifier's vector width keeps
//!   its fast path) and `local_cell_rows` high, from the image's top-left corner (the
//!   last column and row of cells may be smaller); short cells, because near the horizon
//!   a few rows span metres of carpet. The carpet samples of the frame's key
//!   ([`carpet_key`](super::carpet_key)'s grid and green-hue test) are binned by cell, and
//!   a cell with at least `local_min_samples` of them has its own key, the per-channel
//!   median of its samples.
//! * **Samples mixed with a line** are left out of a cell's key: a thin or distant field
//!   line covers part of a pixel, and its white raises the pixel's luma and pulls its
//!   chroma towards neutral, while more or less light scales a carpet pixel's luma and
//!   chroma together (the calibration table's carpet keys keep their chroma per luma
//!   within 5 % over a factor of two of light). A sample whose luma exceeds the luma its
//!   chroma implies at the frame key's ratio by more than [`LINE_MIX_LEVELS`] is such a
//!   pixel. Near the horizon a cell of 8 rows can be more than half line (the goal line
//!   and the goal area's lines at a goal's base), and its median then reads 9 levels of
//!   light too bright: the goal and the beacons standing on it, which take their light
//!   from it, were classified with the filters of a brighter light and lost.
//! * **Cells without carpet** (goals, beacons, walls, everything above the horizon) take
//!   the key of the nearest cell below them in the same image column that has one: an
//!   upright object stands on the carpet beneath it in the image, and the renderer (like
//!   a room) lights an object with the light at its base. A column with no carpet cell
//!   below keeps the frame's light.
//! * **Offset**: a cell's key minus the frame's key (both of this frame, unsmoothed); the
//!   cell's *light* is the calibrator's (smoothed) key moved by the offset. The frame's
//!   filters hold at a cell when both tests that judge them hold there: the offset is at
//!   most `local_levels` (Euclidean, levels), and the cell's light is within
//!   `drift_levels` of the key of every filter's source entry (the whole-frame drift
//!   rule, evaluated at the cell's light). A cell where they hold, or whose light reaches
//!   no other table entry, uses the frame's filters. Under uniform light that is almost
//!   every cell (`tests/local_light.rs` checks, on the four-legged field at three lights,
//!   that the segmentation is then the whole-frame calibration's exactly; on the SPL
//!   fields a few cells near the horizon, where carpet pixels mix with lines, do get
//!   their own filters), except in the few frames between the frame's light drifting
//!   from the filters' entry and their recalibration, when the cells already take the
//!   entry of their light. (Until issue 13 item 3's fourth stage only the offset
//!   counted: with the frame's filters 3–5 levels behind its light, within
//!   `drift_levels`, a cell 2–3 levels brighter still, within `local_levels`, kept the
//!   stale entry though its light was nearer the next one; a goal cut by the image
//!   border on the window gradient's dark side stands over just such cells, and its
//!   yellow, above the stale box, was lost where static filters found it.)
//! * **A cell's filters**: the cell is classified with the whole table entry nearest to
//!   its light, every filter at that light; a cell whose entry every filter already has
//!   keeps the frame's filters. The rules, the quality values and the recalibrations are
//!   the whole-frame ones; only the light each cell is evaluated at becomes local. (Until
//!   issue 13 item 3's third stage each filter took the entry nearest to *its source's*
//!   key plus the offset. That carried a filter's lag into every cell: a yellow filter
//!   calibrated on the dark side, kept by the rules while no goal was in view, stayed
//!   5–8 levels behind the carpet as the robot walked into brighter light, and the cells
//!   under the own goal, offset by 3–5 levels more, still landed on the stale entry,
//!   whose yellow box ends below the goal's brightness.)
//! * **Classification**: per row of pixels, the runs of cells with the same filters are
//!   classified in one call each ([`Lut::classify`]); compiled tables are kept in a small
//!   cache keyed by their entries (cleared when full), so a cache miss costs one
//!   [`Lut::build`].

use super::CalibrationEntry;
use crate::colour::{ColourClass, Lut, N_CLASSES};
use camera::Frame;

/// Most compiled cell tables kept; the cache is cleared when it is full.
const CACHE_CAP: usize = 24;

/// Marks a cell that uses the frame's filters.
const FRAME_FILTERS: u16 = u16::MAX;

/// Luma levels a cell's carpet sample may lie above the luma its chroma implies at the
/// frame's carpet (the frame key's luma per level of chroma) before it counts as carpet
/// mixed with a line and is left out of the cell's key (module docs). About three
/// standard deviations of that difference on pure carpet (the chroma noise, times the
/// carpet's luma per chroma of about 3.4, measured 5–6 levels); a pixel a tenth covered
/// by a white line lies about 23 above.
pub const LINE_MIX_LEVELS: f64 = 18.0;

/// Least chroma (levels from neutral) of the frame key for the line test: a carpet key
/// nearer grey than this tells light from a line's white too poorly, and every sample
/// counts.
const MIN_KEY_CHROMA: f64 = 8.0;

/// Parameters of the local light (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalParams {
    /// `local_cell_px`: cell width.
    pub cell_px: u32,
    /// `local_cell_rows`: cell height.
    pub cell_rows: u32,
    /// `local_min_samples`.
    pub min_samples: u32,
    /// `local_levels`.
    pub levels: f64,
}

/// Per-cell light state, reused from frame to frame (module docs).
#[derive(Debug, Clone)]
pub struct LocalLight {
    p: LocalParams,
    width: usize,
    height: usize,
    cols: usize,
    rows: usize,
    /// The green-hue samples of this frame, cell by cell: cell `i`'s are
    /// `samples[i * per..i * per + counts[i]]` (the pixel's 3 bytes and a 0, little
    /// endian: one store).
    samples: Vec<u32>,
    /// Samples per cell this frame.
    counts: Vec<u32>,
    /// Most samples a cell can hold (its sample grid's rows times columns).
    per: usize,
    /// The cell column of each sample column (`x / 4`).
    col_of: Vec<u32>,
    /// The first cell of each pixel row's cell row.
    row_of: Vec<u32>,
    /// Per channel, the histogram of one cell's kept samples (all zero between cells).
    hist: Box<[[u32; 256]; 3]>,
    /// Per cell, its key after filling (None: the frame's light).
    keys: Vec<Option<[u8; 3]>>,
    /// Per cell, the index into `cache`, or [`FRAME_FILTERS`].
    cell_lut: Vec<u16>,
    /// Per cell, the table entry it wants this frame (None: the frame's filters).
    want: Vec<Option<u16>>,
    /// Compiled tables by their table entry.
    cache: Vec<(u16, Lut)>,
    /// Cells of the last frame that did not use the frame's filters.
    local_cells: u32,
    /// Table compilations so far.
    builds: u64,
}

impl LocalLight {
    /// Empty state (sized by the first frame).
    pub fn new(p: LocalParams) -> LocalLight {
        LocalLight {
            p,
            width: 0,
            height: 0,
            cols: 0,
            rows: 0,
            samples: Vec::new(),
            counts: Vec::new(),
            per: 0,
            col_of: Vec::new(),
            row_of: Vec::new(),
            hist: Box::new([[0; 256]; 3]),
            keys: Vec::new(),
            cell_lut: Vec::new(),
            want: Vec::new(),
            cache: Vec::with_capacity(CACHE_CAP),
            local_cells: 0,
            builds: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LocalParams {
        &self.p
    }

    /// Cells per row and per column of the last frame.
    pub fn grid(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// The key of cell (`col`, `row`) after filling, `None` where the frame's light holds.
    pub fn cell_key(&self, col: usize, row: usize) -> Option<[u8; 3]> {
        self.keys.get(row * self.cols + col).copied().flatten()
    }

    /// Whether cell (`col`, `row`) was classified with filters of its own last frame.
    pub fn cell_is_local(&self, col: usize, row: usize) -> bool {
        self.cell_lut
            .get(row * self.cols + col)
            .is_some_and(|&l| l != FRAME_FILTERS)
    }

    /// The table entry (index into the entries of the frame's colour space) whose filters
    /// cell (`col`, `row`) was classified with last frame, `None` where the frame's
    /// filters held.
    pub fn cell_entry(&self, col: usize, row: usize) -> Option<usize> {
        match self.cell_lut.get(row * self.cols + col) {
            Some(&l) if l != FRAME_FILTERS => Some(usize::from(self.cache[usize::from(l)].0)),
            _ => None,
        }
    }

    /// Cells of the last frame classified with filters of their own.
    pub fn local_cells(&self) -> u32 {
        self.local_cells
    }

    /// Cell tables compiled so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Sizes the grid for `frame` and clears the samples.
    pub(super) fn start(&mut self, frame: &Frame) {
        let (w, h) = (frame.width as usize, frame.height as usize);
        if (w, h) != (self.width, self.height) {
            let (c, r) = (self.p.cell_px as usize, self.p.cell_rows as usize);
            self.width = w;
            self.height = h;
            self.cols = w.div_ceil(c);
            self.rows = h.div_ceil(r);
            let n = self.cols * self.rows;
            // the grid's rows (every 2nd) and columns (every 4th) inside one cell
            self.per = r.div_ceil(2) * c.div_ceil(4);
            self.samples = vec![0; n * self.per];
            self.counts = vec![0; n];
            self.col_of = (0..w.div_ceil(4)).map(|i| ((4 * i) / c) as u32).collect();
            self.row_of = (0..h).map(|y| ((y / r) * self.cols) as u32).collect();
            self.keys = vec![None; n];
            self.cell_lut = vec![FRAME_FILTERS; n];
            self.want = vec![None; n];
        }
        self.counts.fill(0);
        self.cell_lut.fill(FRAME_FILTERS);
        self.local_cells = 0;
    }

    /// The frame's sample lists, to be filled by [`Sampler::push`] (after
    /// [`start`](Self::start)).
    pub(super) fn sampler(&mut self) -> Sampler<'_> {
        Sampler {
            row_of: &self.row_of,
            col_of: &self.col_of,
            counts: &mut self.counts,
            samples: &mut self.samples,
            per: self.per,
            row: 0,
        }
    }

    /// Per-cell keys (medians of the samples not mixed with a line, see
    /// [`LINE_MIX_LEVELS`]; `frame_key` is this frame's key), filled from below (module
    /// docs).
    fn cell_keys(&mut self, frame_key: [u8; 3]) {
        let min = self.p.min_samples as usize;
        let table = chroma_table();
        // the luma per level of chroma of the frame's carpet (none: no test)
        let luma_per_chroma = Some(chroma(table, frame_key[1], frame_key[2]))
            .filter(|&c| c >= MIN_KEY_CHROMA)
            .map(|c| f64::from(frame_key[0]) / c);
        let per = self.per;
        let hist = &mut *self.hist;
        for (cell, k) in self.keys.iter_mut().enumerate() {
            let s = &self.samples[cell * per..cell * per + self.counts[cell] as usize];
            // the kept samples straight into the histograms (the same multiset as
            // keeping them first, so the same medians)
            let mut acc = Histograms::new(hist);
            match luma_per_chroma {
                Some(r) => {
                    for &px in s {
                        let [y, u, v, _] = px.to_le_bytes();
                        if f64::from(y) - r * chroma(table, u, v) <= LINE_MIX_LEVELS {
                            acc.add([y, u, v]);
                        }
                    }
                }
                None => s.iter().for_each(|&px| {
                    let [y, u, v, _] = px.to_le_bytes();
                    acc.add([y, u, v]);
                }),
            }
            *k = if acc.n as usize >= min.max(1) {
                Some(acc.medians())
            } else {
                acc.clear();
                None
            };
        }
        for col in 0..self.cols {
            let mut below: Option<[u8; 3]> = None;
            for row in (0..self.rows).rev() {
                let k = &mut self.keys[row * self.cols + col];
                match k {
                    Some(v) => below = Some(*v),
                    None => *k = below,
                }
            }
        }
    }

    /// Chooses each cell's filters from this frame's key `frame_key`, the smoothed key
    /// `smoothed` (the calibrator's light estimate), the filters' sources, the table
    /// `entries` and the drift rule's distance `drift` (levels); `nearest` finds the entry
    /// nearest to a key.
    pub(super) fn assign(
        &mut self,
        frame_key: [u8; 3],
        smoothed: [f64; 3],
        sources: &[Option<usize>; N_CLASSES],
        entries: &[CalibrationEntry],
        drift: f64,
        nearest: impl Fn([f64; 3]) -> usize,
    ) {
        self.cell_keys(frame_key);
        let fk = frame_key.map(f64::from);
        let src: [Option<usize>; 5] = std::array::from_fn(|i| sources[FILTERS[i] as usize]);
        if src.iter().any(Option::is_none) {
            return;
        }
        // the drift rule at a cell's light: some filter's source entry is more than
        // `drift` from it
        let dist = |a: [f64; 3], e: usize| {
            let k = entries[e].key;
            norm(std::array::from_fn(|i| a[i] - f64::from(k[i])))
        };
        let drifts_here = |light: [f64; 3]| src.iter().flatten().any(|&s| dist(light, s) > drift);
        for cell in 0..self.keys.len() {
            self.want[cell] = None;
            let Some(k) = self.keys[cell] else { continue };
            let off: [f64; 3] = std::array::from_fn(|i| f64::from(k[i]) - fk[i]);
            // the cell's light: the frame's estimate moved by the cell's offset
            let light: [f64; 3] = std::array::from_fn(|i| smoothed[i] + off[i]);
            if norm(off) <= self.p.levels && !drifts_here(light) {
                continue;
            }
            let e = nearest(light);
            // a light whose entry every filter already has keeps the frame's filters
            if src.iter().any(|&s| s != Some(e)) {
                self.want[cell] = Some(e as u16);
            }
        }
        // room for this frame's new tables, else a fresh cache
        let mut misses = 0;
        for (i, w) in self.want.iter().enumerate() {
            if let Some(e) = w
                && !self.cache.iter().any(|(c, _)| c == e)
                && !self.want[..i].contains(w)
            {
                misses += 1;
            }
        }
        if self.cache.len() + misses > CACHE_CAP {
            self.cache.clear();
        }
        for cell in 0..self.want.len() {
            let Some(e) = self.want[cell] else { continue };
            let slot = match self.cache.iter().position(|(c, _)| *c == e) {
                Some(i) => i,
                // more distinct lights in one frame than the cache holds: the frame's
                None if self.cache.len() == CACHE_CAP => continue,
                None => self.push_table(e, entries),
            };
            self.cell_lut[cell] = slot as u16;
            self.local_cells += 1;
        }
    }

    fn push_table(&mut self, e: u16, entries: &[CalibrationEntry]) -> usize {
        self.cache
            .push((e, Lut::build(&entries[usize::from(e)].table)));
        self.builds += 1;
        self.cache.len() - 1
    }

    /// Whether any cell of the last frame has filters of its own.
    pub fn any_local(&self) -> bool {
        self.local_cells > 0
    }

    /// Classifies row `y` of `frame` (`pixels`, 3 bytes each) into `ids`, each run of
    /// cells with its filters; `frame_lut` holds the frame's filters.
    pub fn classify_row(&self, frame_lut: &Lut, y: usize, pixels: &[u8], ids: &mut [u8]) {
        let (c, r) = (self.p.cell_px as usize, self.p.cell_rows as usize);
        let w = ids.len();
        let row = &self.cell_lut[(y / r) * self.cols..(y / r + 1) * self.cols];
        let mut col = 0;
        while col < row.len() {
            let l = row[col];
            let mut end = col + 1;
            while end < row.len() && row[end] == l {
                end += 1;
            }
            let (x0, x1) = (col * c, (end * c).min(w));
            let lut = if l == FRAME_FILTERS {
                frame_lut
            } else {
                &self.cache[usize::from(l)].1
            };
            lut.classify(&pixels[3 * x0..3 * x1], &mut ids[x0..x1]);
            col = end;
        }
    }
}

/// The sample lists of a frame being filled ([`LocalLight::sampler`]), the tables and
/// buffers held as slices, and the first cell of the row being sampled.
pub(super) struct Sampler<'a> {
    row_of: &'a [u32],
    col_of: &'a [u32],
    counts: &'a mut [u32],
    samples: &'a mut [u32],
    per: usize,
    row: usize,
}

impl super::Samples for Sampler<'_> {
    #[inline(always)]
    fn row(&mut self, y: usize) {
        self.row = self.row_of[y] as usize;
    }

    /// One green-hue sample of group `i` (pixel `4 i`) of the row; the cell from the
    /// per-column and per-row tables, without a division.
    #[inline(always)]
    fn push(&mut self, i: usize, px: [u8; 3]) {
        let cell = self.row + self.col_of[i] as usize;
        let n = &mut self.counts[cell];
        self.samples[cell * self.per + *n as usize] = u32::from_le_bytes([px[0], px[1], px[2], 0]);
        *n += 1;
    }
}

/// The colour classes with filters, in id order (as the calibrator's).
const FILTERS: [ColourClass; 5] = [
    ColourClass::Green,
    ColourClass::White,
    ColourClass::Yellow,
    ColourClass::SkyBlue,
    ColourClass::Orange,
];

/// Euclidean length of a key difference, levels.
fn norm(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Per channel, the median (the lower one of an even count, as the frame's key) of a
/// non-empty sample: the smallest level whose cumulative count reaches (n − 1) / 2 + 1,
/// from a histogram (`hist`, all zero before and after) instead of a selection that
/// reorders the sample; the same value, since the median of a multiset does not depend
/// on how it is found.
#[cfg(test)]
fn medians(s: &[[u8; 3]], hist: &mut [[u32; 256]; 3]) -> [u8; 3] {
    let mut acc = Histograms::new(hist);
    s.iter().for_each(|&px| acc.add(px));
    acc.medians()
}

/// One cell's per-channel histograms being filled (`hist`, all zero before and after
/// `medians` or `clear`), with the range of levels they hold.
struct Histograms<'a> {
    hist: &'a mut [[u32; 256]; 3],
    lo: [u8; 3],
    hi: [u8; 3],
    n: u32,
}

impl<'a> Histograms<'a> {
    fn new(hist: &'a mut [[u32; 256]; 3]) -> Histograms<'a> {
        Histograms {
            hist,
            lo: [255; 3],
            hi: [0; 3],
            n: 0,
        }
    }

    #[inline]
    fn add(&mut self, px: [u8; 3]) {
        for (ch, &x) in px.iter().enumerate() {
            self.hist[ch][usize::from(x)] += 1;
            self.lo[ch] = self.lo[ch].min(x);
            self.hi[ch] = self.hi[ch].max(x);
        }
        self.n += 1;
    }

    /// Per channel, the median of the non-empty sample added (the lower one of an even
    /// count, as the frame's key): the smallest level whose cumulative count reaches
    /// (n − 1) / 2 + 1; clears the histograms.
    fn medians(self) -> [u8; 3] {
        // the element at index (n - 1) / 2 of the sorted sample
        let want = (self.n - 1) / 2 + 1;
        let (lo, hi) = (self.lo, self.hi);
        let hist = self.hist;
        std::array::from_fn(|ch| {
            let h = &mut hist[ch];
            let (a, b) = (usize::from(lo[ch]), usize::from(hi[ch]));
            let mut acc = 0;
            let mut m = b;
            for (i, &c) in h[a..=b].iter().enumerate() {
                acc += c;
                if acc >= want {
                    m = a + i;
                    break;
                }
            }
            h[a..=b].fill(0);
            m as u8
        })
    }

    /// Empties the histograms without a median.
    fn clear(self) {
        if self.n == 0 {
            return;
        }
        for ch in 0..3 {
            let (a, b) = (usize::from(self.lo[ch]), usize::from(self.hi[ch]));
            self.hist[ch][a..=b].fill(0);
        }
    }
}

/// `hypot(u − 128, v − 128)` for every pair of chroma levels, indexed by the offsets'
/// magnitudes (`|u − 128| · 129 + |v − 128|`; `hypot` depends on the magnitudes only),
/// built once per process: the line test's chroma per sample is a look-up, the same
/// value as computing it (`tests::the_chroma_table_is_hypot`).
fn chroma_table() -> &'static [f64] {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..129 * 129)
            .map(|i| f64::from(i / 129).hypot(f64::from(i % 129)))
            .collect()
    })
}

/// Per chroma level `c`, `|c − 128|` ([`CHROMA_ROW`]: times 129, the row of
/// [`chroma_table`]), so that a pair's index is two look-ups and an addition.
const CHROMA_COL: [u16; 256] = chroma_offsets(1);
/// [`CHROMA_COL`] times 129.
const CHROMA_ROW: [u16; 256] = chroma_offsets(129);

const fn chroma_offsets(times: u16) -> [u16; 256] {
    let mut t = [0u16; 256];
    let mut c = 0;
    while c < 256 {
        t[c] = (c as i32 - 128).unsigned_abs() as u16 * times;
        c += 1;
    }
    t
}

/// The chroma (distance from neutral, levels) of a pixel's chroma pair, from
/// [`chroma_table`].
#[inline]
fn chroma(table: &[f64], u: u8, v: u8) -> f64 {
    table[usize::from(CHROMA_ROW[usize::from(u)] + CHROMA_COL[usize::from(v)])]
}

#[cfg(test)]
mod tests {
    use super::{chroma, chroma_table, medians};

    #[test]
    fn the_chroma_table_is_hypot() {
        let t = chroma_table();
        for u in 0..=255u8 {
            for v in 0..=255u8 {
                let want = (f64::from(u) - 128.0).hypot(f64::from(v) - 128.0);
                assert_eq!(chroma(t, u, v).to_bits(), want.to_bits(), "u {u} v {v}");
            }
        }
    }

    #[test]
    fn medians_are_those_of_a_selection() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut hist = Box::new([[0u32; 256]; 3]);
        for n in 1..80 {
            for spread in [1u8, 3, 20, 255] {
                let s: Vec<[u8; 3]> = (0..n)
                    .map(|_| {
                        let base: u8 = rng.random();
                        std::array::from_fn(|_| base.saturating_add(rng.random_range(0..=spread)))
                    })
                    .collect();
                let want: [u8; 3] = std::array::from_fn(|ch| {
                    let mut v: Vec<u8> = s.iter().map(|p| p[ch]).collect();
                    let mid = (v.len() - 1) / 2;
                    *v.select_nth_unstable(mid).1
                });
                assert_eq!(medians(&s, &mut hist), want, "n {n} spread {spread}");
                assert!(
                    hist.iter().flatten().all(|&c| c == 0),
                    "histograms left clean"
                );
            }
        }
    }
}
