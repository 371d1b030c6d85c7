//! Automatic colour-filter calibration with exposure control (thesis §4.3.1, methods §2.6).
//!
//! * **Light estimate**: the *carpet key* of a frame ([`carpet_key`]), the per-channel
//!   median (Y, Cb/U, Cr/V) of the pixels of green hue (both chroma channels at least
//!   [`GREEN_CHROMA_MARGIN`] below neutral), sampled on a grid of every 2nd row and 4th
//!   column, smoothed over frames (`key_smoothing`). Green is used because the carpet is in
//!   almost every frame.
//! * **Table**: [`CalibrationTable`] (`data/calibration.toml`, derived by
//!   `cargo run --release --example derive_calibration` from rendered frames across light
//!   levels and colour temperatures): per entry the carpet key measured under that light
//!   and the filter boxes derived from known-material samples under it. The entry whose
//!   key is nearest (Euclidean, levels) to the frame's key gives the bounds. The thesis's
//!   table is indexed by luminance alone; ours also has the colour temperature, so the
//!   whole key (luma and chroma) selects the entry.
//! * **Filter quality**: a value in [0, 1] per colour filter, lowered every frame by the
//!   thesis's rules on the yellow and sky-blue distributions given what the detector saw
//!   ([`Calibrator::observe`]): only a goal (its colour must outnumber the other, else
//!   −20 %; its σx must exceed its σy, else −10 %), only a beacon (counts similar, mean x
//!   similar: else −20 % both; σx and σy similar: else −10 % both), goal and beacon (goal
//!   colour outnumbers the other, else −20 % both; goal σx > σy, else −10 %; the two mean
//!   x separated, else −20 % both), nothing (each distribution compact for its pixel
//!   count, else −20 %). Added here, because static filters that lose a colour show
//!   nothing the rules could catch: when the carpet key is more than `drift_levels` from
//!   the key of the entry a filter was taken from, every such filter loses 20 %. The
//!   default, 5 levels, is about half the spacing of the table's light levels near
//!   nominal light (9–12 levels), so a filter starts losing quality once the light is
//!   nearer the next level than its own. (It was 8 until issue 13 item 3's third stage:
//!   a filter not judged by the rules, such as the yellow one while no yellow goal is in
//!   view, then stayed a whole level behind the light, and the goal it was kept for was
//!   lost for the 3–11 frames until the filter recalibrated.)
//! * **Recalibration**: a filter whose quality is below `recalibrate_below` takes its
//!   box from the entry nearest to the current key and its quality is reset to 1.
//! * **Exposure**: the entry's light level divided by the current exposure factor
//!   estimates the scene illuminance; the exposure that brings it back to the nominal
//!   signal, snapped to the levels `10 ms · 2^k` within `[exposure_min_ms,
//!   exposure_max_ms]`, is requested when it is more than 0.75 of a level away from the
//!   current one and `exposure_hold_frames` frames have passed since the last request.
//!   (The thesis's AIBO chose among three shutter speeds by the same estimate.) When a
//!   frame arrives with another exposure, all filters recalibrate.
//! * **Local light** (`local_light`, on by default; [`local`]): the thesis's method
//!   assumes one light per frame, which a window gradient breaks (the carpet in view is
//!   lit differently from the goal). The carpet samples are also binned into small image
//!   cells; a cell without carpet takes the key of the nearest carpet cell below it in its
//!   column; the cell's light is the smoothed key plus the cell's offset from the
//!   frame's key, and a cell whose offset is more than `local_levels`, or whose light is
//!   more than `drift_levels` from a filter's source entry (the drift rule at the cell),
//!   is classified with the table entry nearest to its light. The rules, qualities and
//!   recalibrations above are unchanged; under uniform light almost every cell uses the
//!   frame's filters.
//!
//! Parameters (detector table, all optional):
//!
//! Parameters: `fieldsim params NAME` lists every key with its default, range, unit
//! and meaning, from the declarations read here.

use crate::colour::{ChannelBox, ColourClass, ColourTable, ColourTables, N_CLASSES};
use crate::segment::Segmenter;
use camera::{ColourSpace, Frame, SensorControls};
use field::params::{Flag, Int, Real};
use field::{Material, ObjectKind, ParamError, Params, Percepts};
use serde::{Deserialize, Serialize};

pub mod local;
pub use local::{LocalLight, LocalParams};

/// Chroma levels below neutral (128) both chroma channels of a carpet pixel must be.
pub const GREEN_CHROMA_MARGIN: u8 = 4;

/// Fewest green-hue samples for a carpet key.
pub const MIN_KEY_SAMPLES: u32 = 64;

/// The committed calibration table.
pub const DEFAULT_CALIBRATION_TOML: &str = include_str!("../data/calibration.toml");

/// Exposure at which the calibration table's light levels are measured.
pub const NOMINAL_EXPOSURE_MS: f64 = 10.0;

/// The carpet key of a frame: per-channel medians of the green-hue pixels on the sample
/// grid (module docs), `None` when fewer than [`MIN_KEY_SAMPLES`] pixels are green.
pub fn carpet_key(frame: &Frame) -> Option<[u8; 3]> {
    carpet_key_sampled(frame, ())
}

/// Where [`carpet_key_sampled`] hands the green-hue samples: each row of the grid is
/// announced, then its samples left to right.
pub(crate) trait Samples {
    /// The grid's samples of pixel row `y` follow.
    fn row(&mut self, y: usize);
    /// The sample of group `i` of the row (pixel `x = 4 i`).
    fn push(&mut self, i: usize, px: [u8; 3]);
}

/// No one but the key wants the samples.
impl Samples for () {
    #[inline(always)]
    fn row(&mut self, _: usize) {}
    #[inline(always)]
    fn push(&mut self, _: usize, _: [u8; 3]) {}
}

/// [`carpet_key`], handing every green-hue sample to `each` too, in the grid's order
/// (rows top down, each left to right).
fn carpet_key_sampled(frame: &Frame, each: impl Samples) -> Option<[u8; 3]> {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return crate::simd::avx2(
            simd,
            #[inline(always)]
            || {
                sample_grid(
                    frame,
                    each,
                    #[inline(always)]
                    |g| x86::green_mask(simd, g),
                )
            },
        );
    }
    sample_grid(frame, each, green_mask)
}

/// The sample grid's green-hue test on one pixel (the first 3 bytes of a group of 4).
#[inline(always)]
fn is_green(px: &[u8; 12]) -> bool {
    const LIM: u8 = 128 - GREEN_CHROMA_MARGIN;
    (px[1] < LIM) & (px[2] < LIM)
}

/// Bit `i` set when sample `i` of `groups` (at most 64) is of green hue.
#[inline(always)]
fn green_mask(groups: &[[u8; 12]]) -> u64 {
    debug_assert!(groups.len() <= 64);
    groups
        .iter()
        .enumerate()
        .fold(0, |m, (i, px)| m | u64::from(is_green(px)) << i)
}

/// [`carpet_key_sampled`] with the green-hue bit masks of `mask` (64 samples at a time).
#[inline(always)]
fn sample_grid(
    frame: &Frame,
    mut each: impl Samples,
    mask: impl Fn(&[[u8; 12]]) -> u64,
) -> Option<[u8; 3]> {
    let mut hist = [[0u32; 256]; 3];
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut n = 0u32;
    for y in (0..h).step_by(2) {
        let row = &frame.data[y * w * 3..(y + 1) * w * 3];
        // every 4th pixel: the first 3 bytes of each whole 12 (a last partial group of
        // pixels is not sampled)
        let (groups, _) = row.as_chunks::<12>();
        each.row(y);
        for (b, block) in groups.chunks(64).enumerate() {
            let mut m = mask(block);
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                let px = &block[i];
                let (l, u, v) = (px[0], px[1], px[2]);
                hist[0][l as usize] += 1;
                hist[1][u as usize] += 1;
                hist[2][v as usize] += 1;
                n += 1;
                each.push(64 * b + i, [l, u, v]);
            }
        }
    }
    if n < MIN_KEY_SAMPLES {
        return None;
    }
    let median = |h: &[u32; 256]| {
        let half = n.div_ceil(2);
        let mut acc = 0;
        for (i, &c) in h.iter().enumerate() {
            acc += c;
            if acc >= half {
                return i as u8;
            }
        }
        255
    };
    Some([median(&hist[0]), median(&hist[1]), median(&hist[2])])
}

/// The green-hue masks eight samples (96 bytes) at a time in AVX2 registers, without
/// `unsafe` of ours (see [`crate::colour`]'s kernels).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{GREEN_CHROMA_MARGIN, green_mask as scalar};
    use pulp::x86::V3;

    /// [`super::green_mask`]: per 96 bytes, the bytes below the limit as a 96-bit mask
    /// (compare, move mask); a sample is green when its bytes 1 and 2 both are, so bit
    /// `12i + 1` of `mask & mask >> 1` is sample `i`'s, and a multiplication gathers
    /// four such bits 12 apart into four adjacent ones (each partial product lands on a
    /// bit of its own, so no carries: `12j − 11i` differs for every pair).
    #[inline(always)]
    pub(super) fn green_mask(simd: V3, groups: &[[u8; 12]]) -> u64 {
        let (avx, avx2) = (simd.avx, simd.avx2);
        let below = avx._mm256_set1_epi8((127 - GREEN_CHROMA_MARGIN) as i8);
        let (eights, rest) = groups.as_chunks::<8>();
        let mut m = 0u64;
        for (k, e) in eights.iter().enumerate() {
            let bytes: &[[u8; 32]; 3] = e
                .as_flattened()
                .as_chunks::<32>()
                .0
                .try_into()
                .expect("96 bytes");
            let lt = |x: [u8; 32]| -> u32 {
                let x = pulp::cast(x);
                // x <= 123 <=> max(x, 123) == 123
                avx2._mm256_movemask_epi8(
                    avx2._mm256_cmpeq_epi8(avx2._mm256_max_epu8(x, below), below),
                ) as u32
            };
            let all = u128::from(lt(bytes[0]))
                | u128::from(lt(bytes[1])) << 32
                | u128::from(lt(bytes[2])) << 64;
            let both = all & (all >> 1);
            const SPREAD: u64 = 1 << 33 | 1 << 22 | 1 << 11 | 1;
            const EVERY_12: u64 = 1 | 1 << 12 | 1 << 24 | 1 << 36;
            let four = |bits: u64| ((bits & EVERY_12).wrapping_mul(SPREAD) >> 33) & 0xF;
            let eight = four((both >> 1) as u64) | four((both >> 49) as u64) << 4;
            m |= eight << (8 * k);
        }
        m | scalar(rest)
            .checked_shl(8 * eights.len() as u32)
            .unwrap_or(0)
    }
}
/// One light level of the calibration table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibrationEntry {
    /// Carpet key measured under this light.
    pub key: [u8; 3],
    /// Effective light: illuminance × exposure / nominal exposure (1 = nominal).
    pub light: f64,
    /// Colour temperature of the light, kelvin.
    pub kelvin: f64,
    /// The filter boxes for this light.
    pub table: ColourTable,
}

/// The luminance → filter-bounds table of both colour spaces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationTable {
    /// AIBO entries.
    pub ycbcr: Vec<CalibrationEntry>,
    /// NAO entries.
    pub yuv: Vec<CalibrationEntry>,
}

impl CalibrationTable {
    /// Parses and validates a table (every box on cell boundaries, both spaces non-empty).
    pub fn parse(text: &str) -> Result<CalibrationTable, ParamError> {
        let bad = |m: String| ParamError::NotOneOf {
            key: "calibration table".into(),
            value: m,
            allowed: "a valid data/calibration.toml".into(),
        };
        let t: CalibrationTable = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        for (space, es) in [("ycbcr", &t.ycbcr), ("yuv", &t.yuv)] {
            if es.is_empty() {
                return Err(bad(format!("no {space} entries")));
            }
            for e in es {
                e.table.validate(space).map_err(|e| bad(e.to_string()))?;
            }
        }
        Ok(t)
    }

    /// The committed table (parsed once per process: every front end starts from it).
    pub fn committed() -> CalibrationTable {
        static TABLE: std::sync::OnceLock<CalibrationTable> = std::sync::OnceLock::new();
        TABLE
            .get_or_init(|| {
                Self::parse(DEFAULT_CALIBRATION_TOML)
                    .expect("the committed calibration table is valid (tested)")
            })
            .clone()
    }

    /// The entries of a colour space.
    pub fn entries(&self, cs: ColourSpace) -> &[CalibrationEntry] {
        match cs {
            ColourSpace::YCbCr => &self.ycbcr,
            ColourSpace::Yuv => &self.yuv,
        }
    }

    /// Index of the entry whose key is nearest to `key` (ties: the first).
    pub fn nearest(&self, cs: ColourSpace, key: [f64; 3]) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, e) in self.entries(cs).iter().enumerate() {
            let d = key_distance(key, e.key);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }
}

fn key_distance(a: [f64; 3], b: [u8; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|i| a[i] - f64::from(b[i]));
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Calibration parameters (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationParams {
    /// `recalibrate_below`.
    pub recalibrate_below: f64,
    /// `drift_levels`.
    pub drift_levels: f64,
    /// `key_smoothing`.
    pub key_smoothing: f64,
    /// `rule_min_pixels`.
    pub rule_min_pixels: u32,
    /// `exposure_control`.
    pub exposure_control: bool,
    /// `exposure_min_ms`.
    pub exposure_min_ms: f64,
    /// `exposure_max_ms`.
    pub exposure_max_ms: f64,
    /// `exposure_hold_frames`.
    pub exposure_hold_frames: u32,
    /// The local light ([`local`] keys), `None` when `local_light` is off.
    pub local: Option<LocalParams>,
}

impl CalibrationParams {
    /// Reads the parameters (module docs).
    pub fn from_params(p: &Params) -> Result<CalibrationParams, ParamError> {
        let min_ms = p.real(Real::new(
            "exposure_min_ms",
            2.5,
            0.1..=100.0,
            "ms",
            "(auto) shortest exposure requested",
        ))?;
        let out = CalibrationParams {
            recalibrate_below: p.real(Real::new(
                "recalibrate_below",
                0.5,
                0.0..=1.0,
                "",
                "(auto) filter quality below which the filters are recalibrated",
            ))?,
            drift_levels: p.real(Real::new(
                "drift_levels",
                5.0,
                1.0..=255.0,
                "levels",
                "(auto) carpet-key distance that counts as a change of light",
            ))?,
            key_smoothing: p.real(Real::new(
                "key_smoothing",
                0.5,
                0.01..=1.0,
                "",
                "(auto) weight of the new frame's carpet key",
            ))?,
            rule_min_pixels: p.int(Int::new(
                "rule_min_pixels",
                30,
                1..=100_000,
                "px",
                "(auto) fewest pixels of a colour for the rules to judge it",
            ))? as u32,
            exposure_control: p.flag(Flag::new(
                "exposure_control",
                true,
                "(auto) request exposure changes",
            ))?,
            exposure_min_ms: min_ms,
            exposure_max_ms: p.real(
                Real::new(
                    "exposure_max_ms",
                    20.0,
                    0.1..=100.0,
                    "ms",
                    "(auto) longest exposure requested",
                )
                .at_least("exposure_min_ms", min_ms),
            )?,
            exposure_hold_frames: p.int(Int::new(
                "exposure_hold_frames",
                15,
                1..=10_000,
                "frames",
                "(auto) frames between two exposure requests",
            ))? as u32,
            local: None,
        };
        let on = p.flag(Flag::new(
            "local_light",
            true,
            "(auto) filters per image cell from the carpet's light there (false: one light per frame)",
        ))?;
        let local = LocalParams {
            cell_px: p.int(Int::new(
                "local_cell_px",
                32,
                4..=1024,
                "px",
                "(auto, local_light) width of the image cells the light is estimated in",
            ))? as u32,
            cell_rows: p.int(Int::new(
                "local_cell_rows",
                8,
                2..=1024,
                "px",
                "(auto, local_light) height of the image cells the light is estimated in",
            ))? as u32,
            min_samples: p.int(Int::new(
                "local_min_samples",
                12,
                1..=100_000,
                "px",
                "(auto, local_light) fewest carpet samples (every 2nd row, 4th column) for a cell's own key",
            ))? as u32,
            levels: p.real(Real::new(
                "local_levels",
                3.0,
                0.0..=255.0,
                "levels",
                "(auto, local_light) carpet-key offset of a cell from the frame's beyond which it gets filters of its own (so does a cell whose light lies more than drift_levels from a frame filter's source entry)",
            ))?,
        };
        let out = CalibrationParams {
            local: on.then_some(local),
            ..out
        };
        Ok(out)
    }
}

/// Counters of what the calibrator did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CalibrationCounts {
    /// Frames with at least one filter recalibrated.
    pub recalibrations: u32,
    /// Single filters recalibrated.
    pub filters_recalibrated: u32,
    /// Exposure changes requested.
    pub exposure_requests: u32,
    /// Frames that arrived with a new exposure (all filters recalibrated).
    pub exposure_changes: u32,
}

/// The calibrator's state for one camera.
#[derive(Debug, Clone)]
pub struct Calibrator {
    p: CalibrationParams,
    table: CalibrationTable,
    space: ColourSpace,
    current: ColourTable,
    quality: [f64; N_CLASSES],
    source: [Option<usize>; N_CLASSES],
    key: Option<[f64; 3]>,
    entry: Option<usize>,
    last_exposure_ms: Option<f64>,
    since_request: u32,
    counts: CalibrationCounts,
    local: Option<LocalLight>,
}

/// The colour classes with filters, in id order.
const FILTERS: [ColourClass; 5] = [
    ColourClass::Green,
    ColourClass::White,
    ColourClass::Yellow,
    ColourClass::SkyBlue,
    ColourClass::Orange,
];

fn box_mut(t: &mut ColourTable, c: ColourClass) -> Option<&mut ChannelBox> {
    match c {
        ColourClass::None => None,
        ColourClass::Green => Some(&mut t.green),
        ColourClass::White => Some(&mut t.white),
        ColourClass::Yellow => Some(&mut t.yellow),
        ColourClass::SkyBlue => Some(&mut t.sky_blue),
        ColourClass::Orange => Some(&mut t.orange),
    }
}

impl Calibrator {
    /// A calibrator starting from the static `start` tables; the first frame with a
    /// carpet key calibrates every filter.
    pub fn new(p: CalibrationParams, table: CalibrationTable, start: &ColourTables) -> Calibrator {
        Calibrator {
            p,
            table,
            space: ColourSpace::YCbCr,
            current: start.ycbcr,
            quality: [0.0; N_CLASSES],
            source: [None; N_CLASSES],
            key: None,
            entry: None,
            last_exposure_ms: None,
            since_request: u32::MAX / 2,
            counts: CalibrationCounts::default(),
            local: p.local.map(LocalLight::new),
        }
    }

    /// The filter boxes in use.
    pub fn current(&self) -> &ColourTable {
        &self.current
    }

    /// The quality of a class's filter (1 for `None`).
    pub fn filter_quality(&self, c: ColourClass) -> f64 {
        if c == ColourClass::None {
            1.0
        } else {
            self.quality[c as usize]
        }
    }

    /// The index (into the table's entries of the last frame's colour space) of the entry
    /// a class's filter was last calibrated from; `None` before the first calibration and
    /// for `None`.
    pub fn source(&self, c: ColourClass) -> Option<usize> {
        if c == ColourClass::None {
            None
        } else {
            self.source[c as usize]
        }
    }

    /// The calibration table in use.
    pub fn table(&self) -> &CalibrationTable {
        &self.table
    }

    /// The smoothed carpet key, once seen.
    pub fn key(&self) -> Option<[f64; 3]> {
        self.key
    }

    /// The table entry nearest to the current key.
    pub fn entry(&self) -> Option<&CalibrationEntry> {
        self.entry.map(|i| &self.table.entries(self.space)[i])
    }

    /// What the calibrator did so far.
    pub fn counts(&self) -> CalibrationCounts {
        self.counts
    }

    /// Start of a frame: light estimate, drift rule, recalibration of the filters whose
    /// quality is below the threshold. Returns true when the boxes changed (the caller
    /// rebuilds its look-up table).
    pub fn begin_frame(&mut self, frame: &Frame, sensor: &SensorControls) -> bool {
        let mut all = false;
        if frame.colour_space != self.space {
            self.space = frame.colour_space;
            all = true;
            self.key = None;
        }
        if self
            .last_exposure_ms
            .is_some_and(|e| e != sensor.exposure_ms)
        {
            all = true;
            self.key = None;
            self.counts.exposure_changes += 1;
        }
        self.last_exposure_ms = Some(sensor.exposure_ms);
        self.since_request = self.since_request.saturating_add(1);
        let raw = match self.local.as_mut() {
            Some(l) => {
                l.start(frame);
                carpet_key_sampled(frame, l.sampler())
            }
            None => carpet_key(frame),
        };
        if let Some(k) = raw {
            let k = k.map(f64::from);
            let a = self.p.key_smoothing;
            self.key = Some(match self.key {
                None => k,
                Some(old) => std::array::from_fn(|i| old[i] + a * (k[i] - old[i])),
            });
        }
        let Some(key) = self.key else {
            return false;
        };
        let idx = self.table.nearest(self.space, key);
        self.entry = Some(idx);
        let entries = self.table.entries(self.space);
        // drift: the carpet says the light moved away from the filter's entry
        for c in FILTERS {
            let i = c as usize;
            if let Some(s) = self.source[i]
                && key_distance(key, entries[s].key) > self.p.drift_levels
            {
                self.quality[i] *= 0.8;
            }
        }
        let mut changed = false;
        let mut n = 0;
        for c in FILTERS {
            let i = c as usize;
            if all || self.source[i].is_none() || self.quality[i] < self.p.recalibrate_below {
                let new = *entries[idx].table.get(c).expect("filters have boxes");
                let slot = box_mut(&mut self.current, c).expect("filters have boxes");
                changed |= *slot != new;
                *slot = new;
                self.source[i] = Some(idx);
                self.quality[i] = 1.0;
                n += 1;
            }
        }
        if n > 0 {
            self.counts.recalibrations += 1;
            self.counts.filters_recalibrated += n;
        }
        if let (Some(l), Some(fk)) = (self.local.as_mut(), raw) {
            let (table, space) = (&self.table, self.space);
            let drift = self.p.drift_levels;
            l.assign(fk, key, &self.source, entries, drift, |k| {
                table.nearest(space, k)
            });
        }
        changed
    }

    /// The local light (`local_light`), with the last frame's cells.
    pub fn local(&self) -> Option<&LocalLight> {
        self.local.as_ref()
    }

    /// End of a frame: the thesis's rules on the yellow and sky-blue distributions given
    /// what the detector reported in `percepts` (module docs).
    pub fn observe(&mut self, seg: &Segmenter, percepts: &Percepts) {
        let (y, b) = (ColourClass::Yellow, ColourClass::SkyBlue);
        let class_of_material = |m: Material| ColourClass::of_material(m);
        let goal = percepts
            .items
            .iter()
            .find(|p| {
                matches!(p.kind, ObjectKind::Goal | ObjectKind::Post)
                    && matches!(
                        class_of_material(p.material),
                        ColourClass::Yellow | ColourClass::SkyBlue
                    )
            })
            .map(|p| class_of_material(p.material));
        let beacon = percepts.items.iter().any(|p| p.kind == ObjectKind::Beacon);
        let w = seg.width().max(1) as f64;
        let (sy, sb) = (*seg.stats(y), *seg.stats(b));
        let min_px = self.p.rule_min_pixels;
        let mut cut = |c: ColourClass, f: f64| self.quality[c as usize] *= f;
        let similar = |a: f64, b: f64| a.min(b) >= 0.5 * a.max(b);
        match (goal, beacon) {
            (Some(g), false) => {
                let (sg, so) = if g == y { (sy, sb) } else { (sb, sy) };
                if sg.count <= so.count {
                    cut(g, 0.8);
                }
                if sg.sigma_x <= sg.sigma_y {
                    cut(g, 0.9);
                }
            }
            (None, true) => {
                if !similar(f64::from(sy.count), f64::from(sb.count)) {
                    cut(y, 0.8);
                    cut(b, 0.8);
                }
                if (sy.mean_x - sb.mean_x).abs() > 0.1 * w {
                    cut(y, 0.8);
                    cut(b, 0.8);
                }
                if !similar(sy.sigma_x, sb.sigma_x) || !similar(sy.sigma_y, sb.sigma_y) {
                    cut(y, 0.9);
                    cut(b, 0.9);
                }
            }
            (Some(g), true) => {
                let (sg, so) = if g == y { (sy, sb) } else { (sb, sy) };
                if sg.count <= so.count {
                    cut(y, 0.8);
                    cut(b, 0.8);
                }
                if sg.sigma_x <= sg.sigma_y {
                    cut(g, 0.9);
                }
                if (sy.mean_x - sb.mean_x).abs() < 0.1 * w {
                    cut(y, 0.8);
                    cut(b, 0.8);
                }
            }
            (None, false) => {
                for (c, s) in [(y, sy), (b, sb)] {
                    if s.count >= min_px {
                        let lim = f64::from(s.count).sqrt();
                        if s.sigma_x > lim || s.sigma_y > lim {
                            cut(c, 0.8);
                        }
                    }
                }
            }
        }
    }

    /// The exposure to request after this frame, if any (module docs).
    pub fn exposure_request(&mut self, sensor: &SensorControls) -> Option<SensorControls> {
        if !self.p.exposure_control || self.since_request < self.p.exposure_hold_frames {
            return None;
        }
        let e = self.entry()?;
        let cur = sensor.exposure_ms.max(0.1);
        let scene = e.light * NOMINAL_EXPOSURE_MS / cur;
        let desired = NOMINAL_EXPOSURE_MS / scene.max(1e-3);
        let (lo, hi) = (self.p.exposure_min_ms, self.p.exposure_max_ms);
        // levels 10 ms · 2^k inside [lo, hi], nearest to `desired` in log
        let mut best: Option<f64> = None;
        for k in -10..=10 {
            let l = NOMINAL_EXPOSURE_MS * libm::exp2(f64::from(k));
            if l < lo * (1.0 - 1e-9) || l > hi * (1.0 + 1e-9) {
                continue;
            }
            let d = libm::log2(l / desired).abs();
            if best.is_none_or(|b| d < libm::log2(b / desired).abs()) {
                best = Some(l);
            }
        }
        let level = best.unwrap_or_else(|| desired.clamp(lo, hi));
        if libm::log2(desired / cur).abs() <= 0.75 || (level - cur).abs() < 1e-9 {
            return None;
        }
        self.since_request = 0;
        self.counts.exposure_requests += 1;
        Some(SensorControls {
            exposure_ms: level,
            ..*sensor
        })
    }
}

#[cfg(test)]
mod tests {
    use super::green_mask;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_vector_green_masks_are_the_scalar_ones() {
        #[cfg(target_arch = "x86_64")]
        let Some(simd) = pulp::x86::V3::try_new() else {
            return;
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        for n in 0..=64 {
            for _ in 0..50 {
                // chroma near the limit (120-127) or anywhere
                let groups: Vec<[u8; 12]> = (0..n)
                    .map(|_| {
                        std::array::from_fn(|_| {
                            if rng.random_range(0..4) == 0 {
                                rng.random()
                            } else {
                                rng.random_range(120..=127)
                            }
                        })
                    })
                    .collect();
                let want = green_mask(&groups);
                #[cfg(target_arch = "x86_64")]
                assert_eq!(
                    simd.vectorize(|| super::x86::green_mask(simd, &groups)),
                    want,
                    "{n} samples"
                );
                let bits: Vec<bool> = groups.iter().map(|g| g[1] < 124 && g[2] < 124).collect();
                assert!(
                    bits.iter()
                        .enumerate()
                        .all(|(i, &b)| (want >> i & 1 == 1) == b)
                );
            }
        }
    }
}
