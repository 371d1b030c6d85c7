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
    /// Time of the kidnap, seconds.
    pub at_s: f64,
    /// Seconds from the kidnap to the start of the first stretch of
    /// [`RECOVERED_HOLD_S`] with errors below the thresholds; `None` if never.
    pub recovered_after_s: Option<f64>,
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

    /// Recovery after each kidnap at the given frame indices. A stretch is cut short by
    /// the next kidnap: recovery must happen before it.
    pub fn kidnap_recoveries(&self, kidnap_frames: &[usize]) -> Vec<KidnapRecovery> {
        let mut out = Vec::with_capacity(kidnap_frames.len());
        for (k, &start) in kidnap_frames.iter().enumerate() {
            let end = kidnap_frames
                .get(k + 1)
                .copied()
                .unwrap_or(self.t_s.len())
                .min(self.t_s.len());
            let at_s = self.t_s.get(start).copied().unwrap_or(0.0);
            let mut stretch: Option<usize> = None;
            let mut found = None;
            for i in start..end {
                let ok = self.pos_err_m[i] < RECOVERED_POS_M
                    && self.theta_err_deg[i] < RECOVERED_THETA_DEG;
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
            });
        }
        out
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
        let r = s.kidnap_recoveries(&[5]);
        assert_eq!(r.len(), 1);
        assert!((r[0].at_s - 0.5).abs() < 1e-12);
        assert!(
            (r[0].recovered_after_s.unwrap() - 1.1).abs() < 1e-9,
            "{r:?}"
        );
        // good from 4.0 s to the end at 5.9 s: 1.9 s is short of the 2 s hold
        let r = s.kidnap_recoveries(&[40]);
        assert_eq!(r[0].recovered_after_s, None);
        // a second kidnap cuts the first one's search short
        let r = s.kidnap_recoveries(&[5, 12]);
        assert_eq!(r[0].recovered_after_s, None);
        assert!(r[1].recovered_after_s.is_some());
    }
}
