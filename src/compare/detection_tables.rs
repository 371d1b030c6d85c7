//! The detection tables: each scenario × detector × object class pooled over the batch's
//! detection streams (`compare-detections.csv`/`.json`, and its table in `compare.md`).

use super::batch::RunRecord;
use crate::detections::{CLASSES, DetectionStats};
use serde::Serialize;
use std::fmt::Write as _;

/// One row of the detections table: a scenario × detector × object class, pooled over
/// the batch's detection streams (in scripted mode one per seed, since all localizers of
/// a seed see the same detections; in closed-loop mode one per run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionRow {
    /// Scenario.
    pub scenario: String,
    /// Detector.
    pub detector: String,
    /// Object class: goal, post, beacon, ball.
    pub class: String,
    /// Detection streams pooled.
    pub streams: usize,
    /// Detections of the class.
    pub detections: u64,
    /// Detections matched to an object of which something was visible.
    pub hits: u64,
    /// Detections matched to nothing visible.
    pub false_positives: u64,
    /// Mean |estimated − true distance| over the hits, metres.
    pub dist_mae_m: Option<f64>,
    /// Share of the hits with distance error under 100, 75, 50 and 30 cm.
    pub under_share: [Option<f64>; 4],
    /// Hits with fitness above 0, 0.25, 0.5 and 0.75.
    pub fit_hits: [u64; 4],
    /// Distance MAE of those subsets, metres.
    pub fit_mae_m: [Option<f64>; 4],
    /// Object-frames with at least [`crate::detections::VISIBLE_MIN`] of the object
    /// visible.
    pub visible: u64,
    /// Of those, the ones detected.
    pub detected: u64,
    /// `detected / visible`.
    pub detection_rate: Option<f64>,
}

fn ratio(a: f64, b: u64) -> Option<f64> {
    (b > 0).then(|| a / b as f64)
}

/// Pools the records' detection statistics per scenario × detector × class, in record
/// order. Scripted runs of one scenario, detector and seed share one detection stream:
/// only the first completed one counts. Classes with neither detections nor visible
/// objects are left out.
pub fn detection_rows(records: &[RunRecord]) -> Vec<DetectionRow> {
    let mut groups: Vec<(&str, &str, usize, DetectionStats, Vec<u64>)> = Vec::new();
    for r in records {
        let Ok(s) = &r.result else { continue };
        let g = match groups
            .iter_mut()
            .position(|g| g.0 == r.scenario && g.1 == r.detector)
        {
            Some(i) => &mut groups[i],
            None => {
                groups.push((
                    &r.scenario,
                    &r.detector,
                    0,
                    DetectionStats::default(),
                    Vec::new(),
                ));
                groups.last_mut().expect("just pushed")
            }
        };
        if s.control == "scripted" {
            if g.4.contains(&r.seed) {
                continue;
            }
            g.4.push(r.seed);
        }
        g.2 += 1;
        g.3.add(&s.detections);
    }
    let mut rows = Vec::new();
    for (scenario, detector, streams, stats, _) in groups {
        for class in CLASSES {
            let c = stats.class(class).expect("a known class");
            if c.detections == 0 && c.visible == 0 {
                continue;
            }
            rows.push(DetectionRow {
                scenario: scenario.to_string(),
                detector: detector.to_string(),
                class: class.to_string(),
                streams,
                detections: c.detections,
                hits: c.hits,
                false_positives: c.false_positives,
                dist_mae_m: ratio(c.abs_err_sum_m, c.hits),
                under_share: c.under.map(|u| ratio(u as f64, c.hits)),
                fit_hits: c.fit_hits,
                fit_mae_m: [0, 1, 2, 3].map(|k| ratio(c.fit_abs_err_sum_m[k], c.fit_hits[k])),
                visible: c.visible,
                detected: c.detected,
                detection_rate: ratio(c.detected as f64, c.visible),
            });
        }
    }
    rows
}

/// The detections table in Markdown.
pub fn detections_markdown(rows: &[DetectionRow]) -> String {
    let mut s = String::from(
        "Detections per detector (distance errors of the hits; detection rate against ground-truth visibility ≥ 50 %):\n\n\
         | scenario | detector | class | detections | dist MAE m | < 100 / 75 / 50 / 30 cm % | MAE m at fitness > 0 / .25 / .5 / .75 | detected / visible | false pos. |\n\
         |---|---|---|---:|---:|---|---|---:|---:|\n",
    );
    let m = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
    let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.0}", 100.0 * v));
    for r in rows {
        let rate = r.detection_rate.map_or("–".to_string(), |v| {
            format!("{:.0} % ({}/{})", 100.0 * v, r.detected, r.visible)
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.scenario,
            r.detector,
            r.class,
            r.detections,
            m(r.dist_mae_m),
            r.under_share.map(pct).join(" / "),
            r.fit_mae_m.map(m).join(" / "),
            rate,
            r.false_positives
        );
    }
    s
}

/// `compare-detections.csv`: one row per scenario × detector × class; empty cells where a
/// ratio has no denominator. Every column is determined by the inputs (no timing).
pub fn detections_csv(rows: &[DetectionRow]) -> String {
    let mut s = String::from(
        "scenario,detector,class,streams,detections,hits,false_positives,dist_mae_m,under_100cm,under_75cm,under_50cm,under_30cm,fit_above_0_hits,fit_above_0_mae_m,fit_above_025_hits,fit_above_025_mae_m,fit_above_05_hits,fit_above_05_mae_m,fit_above_075_hits,fit_above_075_mae_m,visible,detected,detection_rate\n",
    );
    let f = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{}",
            r.scenario,
            r.detector,
            r.class,
            r.streams,
            r.detections,
            r.hits,
            r.false_positives,
            f(r.dist_mae_m)
        );
        for u in r.under_share {
            let _ = write!(s, ",{}", f(u));
        }
        for k in 0..4 {
            let _ = write!(s, ",{},{}", r.fit_hits[k], f(r.fit_mae_m[k]));
        }
        let _ = writeln!(s, ",{},{},{}", r.visible, r.detected, f(r.detection_rate));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{record, summary};
    use super::*;

    #[test]
    fn detection_rows_pool_one_stream_per_scripted_seed() {
        let mut st = DetectionStats::default();
        st.goal.detections = 3;
        st.goal.hits = 2;
        st.goal.false_positives = 1;
        st.goal.abs_err_sum_m = 0.6;
        st.goal.under = [2, 2, 1, 0];
        st.goal.fit_hits = [2, 1, 1, 0];
        st.goal.fit_abs_err_sum_m = [0.6, 0.1, 0.1, 0.0];
        st.goal.visible = 4;
        st.goal.detected = 2;
        let with = |loc: &str, seed: u64, control: &str| {
            let mut s = summary(0.1, 0.1, &[]);
            s.detections = st;
            s.control = control.into();
            record(loc, seed, Ok(s))
        };
        // scripted: two localizers of seed 1 share one stream, seed 2 is another
        let records = vec![
            with("x", 1, "scripted"),
            with("x", 2, "scripted"),
            with("y", 1, "scripted"),
            with("y", 2, "scripted"),
            record("z", 3, Err("failed".into())),
        ];
        let rows = detection_rows(&records);
        assert_eq!(
            rows.len(),
            1,
            "only the goal class has detections: {rows:?}"
        );
        let r = &rows[0];
        assert_eq!((r.class.as_str(), r.streams), ("goal", 2));
        assert_eq!((r.detections, r.hits, r.false_positives), (6, 4, 2));
        assert!((r.dist_mae_m.unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(r.under_share, [Some(1.0), Some(1.0), Some(0.5), Some(0.0)]);
        assert_eq!(r.fit_hits, [4, 2, 2, 0]);
        assert!((r.fit_mae_m[1].unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(r.fit_mae_m[3], None);
        assert_eq!(r.detection_rate, Some(0.5));
        // closed-loop: every run is its own stream
        let rows = detection_rows(&[with("x", 1, "closed-loop"), with("y", 1, "closed-loop")]);
        assert_eq!((rows[0].streams, rows[0].visible), (2, 8));
        let text = detections_csv(&rows);
        assert!(
            text.lines().nth(1).unwrap().starts_with(
                "s,oracle,goal,2,6,4,2,0.300000,1.000000,1.000000,0.500000,0.000000,4,0.300000,2,0.100000,2,0.100000,0,,8,4,0.500000"
            ),
            "{text}"
        );
    }
}
