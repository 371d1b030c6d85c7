//! Error statistics of one run: what `summary.json` reports.

use serde::{Deserialize, Serialize};

/// Position error above which a frame counts as lost, metres.
pub const LOST_M: f64 = 0.5;
/// Kidnap recovery: position error below this ...
pub const RECOVERED_POS_M: f64 = 0.3;
/// ... and heading error below this (degrees) ...
pub const RECOVERED_THETA_DEG: f64 = 15.0;
/// ... holding for this long without a break (seconds).
pub const RECOVERED_HOLD_S: f64 = 2.0;

/// Recovery after one kidnap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KidnapRecovery {
    /// Time of the kidnap event, seconds: the start of the frame at which it fired (the
    /// previous capture's time), not that frame's capture one frame period later.
    pub at_s: f64,
    /// Seconds from the kidnap to the start of the first stretch of
    /// [`RECOVERED_HOLD_S`] with errors below the thresholds; `None` if never.
    pub recovered_after_s: Option<f64>,
    /// Whether the event carried the robot away from its estimate ([`displaced`]): false
    /// when it landed the robot where the localizer already put it (a mirror kidnap of a
    /// filter that had settled on the twin pose). Such an event tests no recovery, so
    /// `compare` counts it apart. Summaries written before this field read as displaced.
    #[serde(default = "displaced_by_default")]
    pub displaced: bool,
}

fn displaced_by_default() -> bool {
    true
}

/// An event whose recovery is scored (a kidnap, a penalty return): its time, and whether
/// it [`displaced`] the robot from its estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Displacement {
    /// Time of the event, seconds (as [`KidnapRecovery::at_s`]).
    pub at_s: f64,
    /// [`displaced`] of the estimate before the event and the truth after it.
    pub displaced: bool,
}

/// Whether an event that moved the robot to `truth_after` displaced it from its estimate:
/// the localizer's last estimate before the event (`None` before the first frame) was not
/// within the recovery thresholds ([`RECOVERED_POS_M`], [`RECOVERED_THETA_DEG`]) of the
/// true pose after it. Errors below the thresholds right after a kidnap that did not
/// displace the robot are luck, not a recovery.
pub fn displaced(estimate_before: Option<&field::Pose2>, truth_after: &field::Pose2) -> bool {
    estimate_before.is_none_or(|e| {
        let pos = truth_after.distance(e);
        let theta = field::angle_diff(e.theta, truth_after.theta)
            .abs()
            .to_degrees();
        !within_recovery(pos, theta)
    })
}

/// Whether a frame's errors are below the recovery thresholds ([`RECOVERED_POS_M`],
/// [`RECOVERED_THETA_DEG`]): the one test behind recoveries and [`displaced`].
fn within_recovery(pos_err_m: f64, theta_err_deg: f64) -> bool {
    pos_err_m < RECOVERED_POS_M && theta_err_deg < RECOVERED_THETA_DEG
}

/// Whether a field's landmarks are point-symmetric: every landmark has a twin of the same
/// kind, colour and height at the mirrored position (−x, −y), within a millimetre. Only on
/// such a field can a localizer confuse a pose with its 180° twin from the landmarks alone,
/// so only there does [`ErrorStats::mirror_share`] measure mirror confusion.
pub fn point_symmetric(landmarks: &[field::Landmark]) -> bool {
    use field::LandmarkKind;
    let class = |k: &LandmarkKind| match k {
        LandmarkKind::Goal { .. } => 0,
        LandmarkKind::Post { .. } => 1,
        LandmarkKind::Beacon { .. } => 2,
    };
    landmarks.iter().all(|a| {
        landmarks.iter().any(|b| {
            class(&a.kind) == class(&b.kind)
                && a.material == b.material
                && (a.height_m - b.height_m).abs() <= 1e-3
                && (a.position + b.position).length() <= 1e-3
        })
    })
}

/// Per-frame errors of one run.
#[derive(Debug, Clone, Default)]
pub struct ErrorSeries {
    /// Time of each frame, seconds.
    pub t_s: Vec<f64>,
    /// Position error, metres.
    pub pos_err_m: Vec<f64>,
    /// Absolute heading error, degrees.
    pub theta_err_deg: Vec<f64>,
    /// Distance from the estimate to the 180°-mirrored ground truth (−x, −y), metres.
    pub mirror_err_m: Vec<f64>,
}

/// Summary statistics of an [`ErrorSeries`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Mean absolute position error, metres.
    pub pos_mae_m: f64,
    /// Standard deviation of the position error, metres.
    pub pos_std_m: f64,
    /// Root-mean-square position error, metres.
    pub pos_rmse_m: f64,
    /// 95th percentile of the position error, metres.
    pub pos_p95_m: f64,
    /// Mean absolute heading error, degrees.
    pub theta_mae_deg: f64,
    /// Standard deviation of the absolute heading error, degrees.
    pub theta_std_deg: f64,
    /// Share of frames with position error above [`LOST_M`].
    pub lost_share: f64,
    /// Share of frames where the estimate is nearer the 180°-mirrored ground truth than
    /// the ground truth (mirror confusion on a symmetric field).
    pub mirror_share: f64,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// The q-quantile (0..=1) by linear interpolation between order statistics.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let pos = q * (s.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

impl ErrorSeries {
    /// Appends one frame.
    pub fn push(&mut self, t_s: f64, pos_err_m: f64, theta_err_deg: f64, mirror_err_m: f64) {
        self.t_s.push(t_s);
        self.pos_err_m.push(pos_err_m);
        self.theta_err_deg.push(theta_err_deg);
        self.mirror_err_m.push(mirror_err_m);
    }

    /// Summary statistics.
    pub fn stats(&self) -> ErrorStats {
        let p = &self.pos_err_m;
        let n = p.len().max(1) as f64;
        ErrorStats {
            pos_mae_m: mean(p),
            pos_std_m: std_dev(p),
            pos_rmse_m: (p.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            pos_p95_m: quantile(p, 0.95),
            theta_mae_deg: mean(&self.theta_err_deg),
            theta_std_deg: std_dev(&self.theta_err_deg),
            lost_share: p.iter().filter(|e| **e > LOST_M).count() as f64 / n,
            mirror_share: p
                .iter()
                .zip(&self.mirror_err_m)
                .filter(|(e, m)| m < e)
                .count() as f64
                / n,
        }
    }

    /// Recovery after each kidnap at the given frame indices, each with whether it
    /// [`displaced`] the robot. A stretch is cut short by the next kidnap: recovery must
    /// happen before it.
    pub fn kidnap_recoveries(&self, kidnap_frames: &[(usize, bool)]) -> Vec<KidnapRecovery> {
        let mut out = Vec::with_capacity(kidnap_frames.len());
        for (k, &(start, displaced)) in kidnap_frames.iter().enumerate() {
            let end = kidnap_frames
                .get(k + 1)
                .map(|&(f, _)| f)
                .unwrap_or(self.t_s.len())
                .min(self.t_s.len());
            let at_s = self.t_s.get(start).copied().unwrap_or(0.0);
            let mut stretch: Option<usize> = None;
            let mut found = None;
            for i in start..end {
                let ok = within_recovery(self.pos_err_m[i], self.theta_err_deg[i]);
                if !ok {
                    stretch = None;
                    continue;
                }
                let s = *stretch.get_or_insert(i);
                if self.t_s[i] - self.t_s[s] >= RECOVERED_HOLD_S {
                    found = Some(self.t_s[s] - at_s);
                    break;
                }
            }
            out.push(KidnapRecovery {
                at_s,
                recovered_after_s: found,
                displaced,
            });
        }
        out
    }
}

/// Where an [`ErrorAccumulator`] keeps the per-frame position and heading errors that its
/// exact statistics (the standard deviations' second pass, the 95th percentile) read
/// again at the end: in memory, or as raw `f64`s in a temporary file, so that a run's
/// memory does not grow with its length.
pub struct Spill {
    store: Store,
    len: u64,
}

enum Store {
    Memory(Vec<f64>),
    File {
        out: std::io::BufWriter<std::fs::File>,
        /// The path, while the file still has one (on Unix it is unlinked as soon as it
        /// is open: nothing is left behind, whatever ends the process).
        path: Option<std::path::PathBuf>,
    },
}

/// Bytes of one frame in a spill file: the position and the heading error.
const SPILL_FRAME: usize = 16;

impl Spill {
    /// A spill in memory (16 bytes per frame).
    pub fn memory() -> Spill {
        Spill {
            store: Store::Memory(Vec::new()),
            len: 0,
        }
    }

    /// A spill in a temporary file `.errors.f64.tmp-PID-N` in `dir` (which must exist).
    pub fn file_in(dir: &std::path::Path) -> std::io::Result<Spill> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = dir.join(format!(".errors.f64.tmp-{}-{n}", std::process::id()));
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        // Unix: the open file outlives its name; elsewhere it is removed on drop
        let path = std::fs::remove_file(&path).is_err().then_some(path);
        Ok(Spill {
            store: Store::File {
                out: std::io::BufWriter::with_capacity(1 << 15, file),
                path,
            },
            len: 0,
        })
    }

    /// A spill in the system's temporary directory, or in memory when no file can be
    /// made there.
    pub fn temp() -> Spill {
        Spill::file_in(&std::env::temp_dir()).unwrap_or_else(|_| Spill::memory())
    }

    /// Frames spilled.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether nothing was spilled.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn push(&mut self, pos: f64, theta: f64) -> std::io::Result<()> {
        use std::io::Write as _;
        match &mut self.store {
            Store::Memory(v) => {
                v.push(pos);
                v.push(theta);
            }
            Store::File { out, .. } => {
                let mut b = [0u8; SPILL_FRAME];
                b[..8].copy_from_slice(&pos.to_le_bytes());
                b[8..].copy_from_slice(&theta.to_le_bytes());
                out.write_all(&b)?;
            }
        }
        self.len += 1;
        Ok(())
    }

    /// Calls `f(pos, theta)` for every frame, in order.
    fn scan(&mut self, f: &mut dyn FnMut(f64, f64)) -> std::io::Result<()> {
        use std::io::{Read as _, Seek as _, SeekFrom, Write as _};
        match &mut self.store {
            Store::Memory(v) => {
                for pair in v.chunks_exact(2) {
                    f(pair[0], pair[1]);
                }
            }
            Store::File { out, .. } => {
                out.flush()?;
                let file = out.get_mut();
                file.seek(SeekFrom::Start(0))?;
                let mut buf = vec![0u8; 1 << 16];
                let mut left = self.len * SPILL_FRAME as u64;
                while left > 0 {
                    let want = (buf.len() as u64).min(left) as usize;
                    file.read_exact(&mut buf[..want])?;
                    for b in buf[..want].chunks_exact(SPILL_FRAME) {
                        let word =
                            |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
                        f(word(0), word(8));
                    }
                    left -= want as u64;
                }
                file.seek(SeekFrom::End(0))?;
            }
        }
        Ok(())
    }
}

impl Drop for Spill {
    fn drop(&mut self) {
        if let Store::File {
            path: Some(path), ..
        } = &self.store
        {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// The key of `x` in [`f64::total_cmp`]'s order, as an unsigned integer.
fn order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

/// The value of an [`order_key`].
fn from_order_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// A pass over values: calls its argument with each, in any order.
type Scan<'a> = dyn FnMut(&mut dyn FnMut(f64)) -> std::io::Result<()> + 'a;

/// The order statistics of ranks `ranks` (0-based, each below the number of values) of
/// the values `scan` yields, in [`f64::total_cmp`]'s order, exactly: a radix selection
/// over the values' order keys, 16 bits per pass (four passes over the values, 1 MB of
/// counters), so the values never need to be in memory together.
fn select_ranks(scan: &mut Scan<'_>, ranks: [u64; 2]) -> std::io::Result<[f64; 2]> {
    let mut prefix = [0u64; 2];
    let mut k = ranks;
    let mut counts = vec![0u64; 2 << 16];
    for pass in 0..4 {
        let shift = 48 - 16 * pass;
        counts.iter_mut().for_each(|c| *c = 0);
        scan(&mut |x| {
            let key = order_key(x);
            for r in 0..2 {
                // the values whose higher digits are those already chosen for rank r
                if pass == 0 || key >> (shift + 16) == prefix[r] >> (shift + 16) {
                    counts[(r << 16) | ((key >> shift) & 0xffff) as usize] += 1;
                }
            }
        })?;
        for r in 0..2 {
            let mut below = 0u64;
            let digit = (0..1u64 << 16)
                .find(|&d| {
                    let c = counts[(r << 16) | d as usize];
                    if k[r] < below + c {
                        true
                    } else {
                        below += c;
                        false
                    }
                })
                .expect("the rank is below the number of values");
            prefix[r] |= digit << shift;
            k[r] -= below;
        }
    }
    Ok([from_order_key(prefix[0]), from_order_key(prefix[1])])
}

/// Runs of at most this many frames (2.4 hours at 30 Hz) are read back into memory once
/// at the end of [`ErrorAccumulator::finish`] (16 bytes a frame, 4 MiB at most) instead of
/// the radix selection's five passes over the spill and its 1 MiB of counters.
const READ_BACK_FRAMES: usize = 1 << 18;

/// The per-frame errors of one run taken in as they come, for [`ErrorStats`] and the
/// kidnap recoveries equal bit for bit to [`ErrorSeries::stats`] and
/// [`ErrorSeries::kidnap_recoveries`] of the same frames: the sums in the same order, the
/// standard deviations in a second pass and the 95th percentile by an exact selection
/// over the [`Spill`], the recoveries as the frames come. Its memory does not grow with
/// the run's length when the spill is a file.
pub struct ErrorAccumulator {
    spill: Spill,
    sum_pos: f64,
    sum_pos_sq: f64,
    sum_theta: f64,
    lost: u64,
    mirrored: u64,
    frames: usize,
    kidnaps: Recoveries,
    returns: Recoveries,
}

/// The recoveries after one kind of event (kidnaps, penalty returns), looked for as the
/// frames come: each from its event's frame on until the next event of its kind.
#[derive(Debug, Default)]
struct Recoveries {
    done: Vec<KidnapRecovery>,
    /// The event whose recovery is being looked for, the start of the current stretch
    /// below the thresholds, and whether it was found.
    pending: Option<(Displacement, Option<f64>, bool)>,
}

impl Recoveries {
    /// An event (closes the search for the one before).
    fn start(&mut self, event: Displacement) {
        self.close();
        self.pending = Some((event, None, false));
    }

    /// One frame's errors at capture time `t_s`.
    fn frame(&mut self, t_s: f64, pos_err_m: f64, theta_err_deg: f64) {
        if let Some((event, stretch, found)) = &mut self.pending
            && !*found
        {
            if within_recovery(pos_err_m, theta_err_deg) {
                let s = *stretch.get_or_insert(t_s);
                if t_s - s >= RECOVERED_HOLD_S {
                    *found = true;
                    self.done.push(KidnapRecovery {
                        at_s: event.at_s,
                        recovered_after_s: Some(s - event.at_s),
                        displaced: event.displaced,
                    });
                }
            } else {
                *stretch = None;
            }
        }
    }

    fn close(&mut self) {
        if let Some((event, _, false)) = self.pending.take() {
            self.done.push(KidnapRecovery {
                at_s: event.at_s,
                recovered_after_s: None,
                displaced: event.displaced,
            });
        }
    }

    fn finish(&mut self) -> Vec<KidnapRecovery> {
        self.close();
        std::mem::take(&mut self.done)
    }
}

impl ErrorAccumulator {
    /// An empty accumulator spilling into `spill`.
    pub fn new(spill: Spill) -> ErrorAccumulator {
        ErrorAccumulator {
            spill,
            // as `Iterator::sum` of `f64` starts
            sum_pos: -0.0,
            sum_pos_sq: -0.0,
            sum_theta: -0.0,
            lost: 0,
            mirrored: 0,
            frames: 0,
            kidnaps: Recoveries::default(),
            returns: Recoveries::default(),
        }
    }

    /// A penalty return (its time the start of the frame it happened in, as a kidnap's):
    /// its recovery is looked for from the next [`ErrorAccumulator::push`] on, until the
    /// next return, like a kidnap's ([`ErrorAccumulator::finish_returns`]).
    pub fn penalty_return(&mut self, event: Displacement) {
        self.returns.start(event);
    }

    /// The recovery after each penalty return, in order (the same definition as a
    /// kidnap's; call before [`ErrorAccumulator::finish`]).
    pub fn finish_returns(&mut self) -> Vec<KidnapRecovery> {
        self.returns.finish()
    }

    /// Frames taken in.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Takes in one frame (as [`ErrorSeries::push`]); `kidnap` when a kidnap fired at
    /// this frame (its recovery is looked for from this frame on, until the next one).
    pub fn push(
        &mut self,
        t_s: f64,
        pos_err_m: f64,
        theta_err_deg: f64,
        mirror_err_m: f64,
        kidnap: Option<Displacement>,
    ) -> std::io::Result<()> {
        self.spill.push(pos_err_m, theta_err_deg)?;
        self.frames += 1;
        self.sum_pos += pos_err_m;
        self.sum_pos_sq += pos_err_m * pos_err_m;
        self.sum_theta += theta_err_deg;
        self.lost += u64::from(pos_err_m > LOST_M);
        self.mirrored += u64::from(mirror_err_m < pos_err_m);
        if let Some(event) = kidnap {
            self.kidnaps.start(event);
        }
        self.kidnaps.frame(t_s, pos_err_m, theta_err_deg);
        self.returns.frame(t_s, pos_err_m, theta_err_deg);
        Ok(())
    }

    /// The statistics and the recovery after each kidnap (reading the spill again).
    pub fn finish(self) -> std::io::Result<(ErrorStats, Vec<KidnapRecovery>)> {
        self.finish_with(READ_BACK_FRAMES)
    }

    /// [`ErrorAccumulator::finish`], reading a spill of at most `read_back` frames into
    /// memory once (the same sums in the same order, the same order statistics), a longer
    /// one by passes over the spill.
    fn finish_with(
        mut self,
        read_back: usize,
    ) -> std::io::Result<(ErrorStats, Vec<KidnapRecovery>)> {
        let kidnaps = self.kidnaps.finish();
        let len = self.frames;
        let n = len.max(1) as f64;
        let mean = |sum: f64| if len == 0 { 0.0 } else { sum / len as f64 };
        let (pos_mae_m, theta_mae_deg) = (mean(self.sum_pos), mean(self.sum_theta));
        let (mut dev_pos, mut dev_theta) = (-0.0f64, -0.0f64);
        let std = |dev: f64| {
            if len < 2 {
                0.0
            } else {
                (dev / (len - 1) as f64).sqrt()
            }
        };
        let p95_at = 0.95 * len.saturating_sub(1) as f64;
        let (lo, hi) = (p95_at.floor() as u64, p95_at.ceil() as u64);
        let pos_p95_m = if len == 0 {
            0.0
        } else if len <= read_back {
            let mut pos = Vec::with_capacity(len);
            self.spill.scan(&mut |p, t| {
                pos.push(p);
                if len >= 2 {
                    dev_pos += (p - pos_mae_m) * (p - pos_mae_m);
                    dev_theta += (t - theta_mae_deg) * (t - theta_mae_deg);
                }
            })?;
            // values equal in `total_cmp`'s order have equal bits: the ranks' values are
            // those of the radix selection
            let (_, &mut a, above) = pos.select_nth_unstable_by(lo as usize, f64::total_cmp);
            let b = if hi > lo {
                above
                    .iter()
                    .copied()
                    .min_by(f64::total_cmp)
                    .expect("rank hi is below the number of values")
            } else {
                a
            };
            a + (b - a) * (p95_at - lo as f64)
        } else {
            if len >= 2 {
                self.spill.scan(&mut |p, t| {
                    dev_pos += (p - pos_mae_m) * (p - pos_mae_m);
                    dev_theta += (t - theta_mae_deg) * (t - theta_mae_deg);
                })?;
            }
            let spill = &mut self.spill;
            let [a, b] = select_ranks(&mut |f| spill.scan(&mut |p, _| f(p)), [lo, hi])?;
            a + (b - a) * (p95_at - lo as f64)
        };
        let stats = ErrorStats {
            pos_mae_m,
            pos_std_m: std(dev_pos),
            pos_rmse_m: (self.sum_pos_sq / n).sqrt(),
            pos_p95_m,
            theta_mae_deg,
            theta_std_deg: std(dev_theta),
            lost_share: self.lost as f64 / n,
            mirror_share: self.mirrored as f64 / n,
        };
        Ok((stats, kidnaps))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_known_series() {
        let mut s = ErrorSeries::default();
        for (i, e) in [0.1, 0.2, 0.3, 1.0].iter().enumerate() {
            // the last frame is nearer the mirrored truth than the truth
            s.push(i as f64, *e, 10.0, if *e > 0.5 { 0.4 } else { 2.0 });
        }
        let st = s.stats();
        assert!((st.pos_mae_m - 0.4).abs() < 1e-12);
        assert!((st.pos_rmse_m - (1.14f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!((st.lost_share - 0.25).abs() < 1e-12);
        assert!((st.theta_mae_deg - 10.0).abs() < 1e-12);
        assert!((st.mirror_share - 0.25).abs() < 1e-12);
    }

    #[test]
    fn recovery_needs_an_unbroken_hold() {
        let mut s = ErrorSeries::default();
        // 10 Hz: bad until 1.0 s, good 1.0..1.5, one bad frame, good from 1.6 on
        for i in 0..60 {
            let t = i as f64 / 10.0;
            let e = if t < 1.0 || i == 15 { 1.0 } else { 0.1 };
            s.push(t, e, 1.0, 5.0);
        }
        let r = s.kidnap_recoveries(&[(5, true)]);
        assert_eq!(r.len(), 1);
        assert!((r[0].at_s - 0.5).abs() < 1e-12);
        assert!(
            (r[0].recovered_after_s.unwrap() - 1.1).abs() < 1e-9,
            "{r:?}"
        );
        // good from 4.0 s to the end at 5.9 s: 1.9 s is short of the 2 s hold
        let r = s.kidnap_recoveries(&[(40, true)]);
        assert_eq!(r[0].recovered_after_s, None);
        // a second kidnap cuts the first one's search short
        let r = s.kidnap_recoveries(&[(5, true), (12, false)]);
        assert_eq!(r[0].recovered_after_s, None);
        assert!(r[1].recovered_after_s.is_some());
        assert!(r[0].displaced && !r[1].displaced);
    }

    #[test]
    fn an_event_displaces_unless_the_estimate_before_is_within_the_thresholds_after() {
        use field::Pose2;
        let truth = Pose2::new(1.0, -0.5, 0.3);
        // the first frame has no estimate before it
        assert!(displaced(None, &truth));
        assert!(!displaced(Some(&truth), &truth));
        // just inside and just outside each threshold
        let near = Pose2::new(1.0 + 0.29, -0.5, 0.3 + 14.9f64.to_radians());
        assert!(!displaced(Some(&near), &truth));
        assert!(displaced(Some(&Pose2::new(1.31, -0.5, 0.3)), &truth));
        assert!(displaced(
            Some(&Pose2::new(1.0, -0.5, 0.3 + 15.1f64.to_radians())),
            &truth
        ));
        // the heading error wraps: 359° off is 1° off
        let wrapped = Pose2::new(1.0, -0.5, 0.3 + 359f64.to_radians());
        assert!(!displaced(Some(&wrapped), &truth));
        // the mirrored twin of a pose is far from it
        assert!(displaced(
            Some(&Pose2::new(-1.0, 0.5, 0.3 + std::f64::consts::PI)),
            &truth
        ));
    }

    /// Pseudo-random errors with ties, runs below the recovery thresholds and kidnaps.
    fn frames(n: usize, seed: u64) -> Vec<(f64, f64, f64, f64, bool)> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|i| {
                let good = (i / 40) % 3 != 0;
                let r = next();
                // coarse values: many ties
                let pos = if good {
                    (r * 20.0).floor() / 100.0
                } else {
                    r * 3.0
                };
                let theta = if good { r * 10.0 } else { r * 90.0 };
                let kidnap = i > 0 && next() < 0.01;
                (i as f64 / 30.0, pos, theta, next() * 2.0, kidnap)
            })
            .collect()
    }

    #[test]
    fn the_accumulated_statistics_equal_the_series_bit_for_bit_in_memory_and_on_disk() {
        let dir = std::env::temp_dir().join(format!("fieldsim-spill-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (n, seed) in [(0, 1), (1, 2), (2, 3), (21, 4), (1000, 5), (20_000, 6)] {
            let f = frames(n, seed);
            let mut series = ErrorSeries::default();
            let mut kidnaps = Vec::new();
            for (i, &(t, p, th, m, k)) in f.iter().enumerate() {
                series.push(t, p, th, m);
                if k {
                    kidnaps.push((i, i % 2 == 0));
                }
            }
            let want = (series.stats(), series.kidnap_recoveries(&kidnaps));
            for (spill, long) in [
                (Spill::memory(), false),
                (Spill::file_in(&dir).unwrap(), false),
                (Spill::temp(), false),
                (Spill::memory(), true),
                (Spill::file_in(&dir).unwrap(), true),
            ] {
                let mut acc = ErrorAccumulator::new(spill);
                for (i, &(t, p, th, m, k)) in f.iter().enumerate() {
                    let event = Displacement {
                        at_s: t,
                        displaced: i % 2 == 0,
                    };
                    acc.push(t, p, th, m, k.then_some(event)).unwrap();
                }
                // read back into memory, and by passes over the spill
                let got = acc.finish_with(if long { 0 } else { usize::MAX }).unwrap();
                let bits = |s: &ErrorStats| {
                    [
                        s.pos_mae_m,
                        s.pos_std_m,
                        s.pos_rmse_m,
                        s.pos_p95_m,
                        s.theta_mae_deg,
                        s.theta_std_deg,
                        s.lost_share,
                        s.mirror_share,
                    ]
                    .map(f64::to_bits)
                };
                assert_eq!(
                    bits(&got.0),
                    bits(&want.0),
                    "n = {n}: {:?} vs {:?}",
                    got.0,
                    want.0
                );
                assert_eq!(got.1, want.1, "n = {n}");
            }
        }
        // the spill files are gone: unlinked at once (Unix) or when dropped
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn the_selection_finds_every_rank_of_signed_and_special_values() {
        let v = [
            3.0,
            -1.0,
            0.0,
            -0.0,
            f64::INFINITY,
            1e-300,
            -1e300,
            3.0,
            f64::NEG_INFINITY,
            2.5,
        ];
        let mut sorted = v.to_vec();
        sorted.sort_by(f64::total_cmp);
        for r in 0..v.len() as u64 {
            let got = select_ranks(
                &mut |f| {
                    v.iter().for_each(|&x| f(x));
                    Ok(())
                },
                [r, v.len() as u64 - 1 - r],
            )
            .unwrap();
            assert_eq!(got[0].to_bits(), sorted[r as usize].to_bits(), "rank {r}");
            assert_eq!(
                got[1].to_bits(),
                sorted[v.len() - 1 - r as usize].to_bits(),
                "rank {r}"
            );
        }
    }

    #[test]
    fn only_the_field_with_white_goals_is_point_symmetric() {
        let sym = |name: &str| point_symmetric(&field::FieldMap::preset(name).unwrap().landmarks());
        assert!(sym("spl-2020"));
        assert!(!sym("spl-2008"), "yellow and blue goals");
        assert!(!sym("four-legged-2007"), "coloured goals and beacons");
        assert!(point_symmetric(&[]));
    }
}
