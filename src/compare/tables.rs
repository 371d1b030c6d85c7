//! The comparison's tables and files: `compare.md` (also stdout), `compare.csv`,
//! `compare.json`, and with detection rows the detection files.

use super::detection_tables::{DetectionRow, detections_csv, detections_markdown};
use super::stats::{Paired, Row};
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The comparison as a Markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | detector | localizer | seeds | pos MAE m [95% CI] | RMSE m | p95 m | θ MAE ° | lost % | mirror % | kidnaps recovered | median recovery s | frames/s | failed |\n\
         |---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let mut kid = if r.kidnaps == 0 && r.kidnaps_not_displaced == 0 {
            "–".to_string()
        } else {
            format!("{}/{}", r.recovered, r.kidnaps)
        };
        // kidnaps that landed the robot on its estimate test no recovery: counted apart
        if r.kidnaps_not_displaced > 0 {
            let _ = write!(kid, " (+{} on its estimate)", r.kidnaps_not_displaced);
        }
        // seconds to the millisecond: a recovery within a frame or two is 0.033 s, not 0.0
        let mut med = r
            .recovery_median_s
            .map(|m| format!("{m:.3}"))
            .unwrap_or_else(|| "–".into());
        // returns from a penalty are scored like kidnaps, shown beside them
        if r.penalty_returns > 0 {
            let m = r
                .return_median_s
                .map(|m| format!("{m:.3}"))
                .unwrap_or_else(|| "–".into());
            let _ = write!(
                kid,
                " · returns {}/{}",
                r.returns_recovered, r.penalty_returns
            );
            if r.returns_not_displaced > 0 {
                let _ = write!(kid, " (+{} on its estimate)", r.returns_not_displaced);
            }
            let _ = write!(med, " · returns {m}");
        }
        let mirror = r
            .mirror_share
            .map(|m| format!("{:.1}", 100.0 * m))
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} [{:.3}, {:.3}] | {:.3} | {:.3} | {:.1} | {:.1} | {} | {} | {} | {:.0} | {} |",
            r.scenario,
            r.detector,
            r.localizer,
            r.seeds,
            r.pos_mae_m.mean,
            r.pos_mae_m.lo,
            r.pos_mae_m.hi,
            r.pos_rmse_m,
            r.pos_p95_m,
            r.theta_mae_deg,
            100.0 * r.lost_share,
            mirror,
            kid,
            med,
            r.frames_per_s,
            r.failed
        );
    }
    if let Some(reference) = rows
        .iter()
        .find_map(|r| r.versus.as_ref().map(|v| &v.localizer))
    {
        let _ = write!(
            s,
            "\nPaired differences against `{reference}` (X − {reference}, same seeds; negative: X is better), mean [95% CI] (pairs):\n\n\
             | scenario | detector | localizer | Δ pos MAE m | Δ RMSE m | Δ recovery s |\n\
             |---|---|---|---|---|---|\n"
        );
        let cell = |p: &Option<Paired>| match p {
            Some(p) => format!(
                "{:+.3} [{:+.3}, {:+.3}] ({})",
                p.diff.mean, p.diff.lo, p.diff.hi, p.pairs
            ),
            None => "–".to_string(),
        };
        for r in rows {
            let Some(v) = &r.versus else { continue };
            if r.localizer == v.localizer {
                continue;
            }
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                r.scenario,
                r.detector,
                r.localizer,
                cell(&v.pos_mae_m),
                cell(&v.pos_rmse_m),
                cell(&v.recovery_s)
            );
        }
    }
    let failures: Vec<_> = rows
        .iter()
        .filter_map(|r| r.failure.as_ref().map(|f| (r, f)))
        .collect();
    if !failures.is_empty() {
        s.push_str("\nFailed runs:\n");
        for (r, f) in failures {
            let _ = writeln!(
                s,
                "- {} / {} / {}: {}",
                r.scenario, r.detector, r.localizer, f
            );
        }
    }
    s
}

/// The comparison as CSV. `frames_per_s` is the only timing column and stays last: every
/// other column is determined by the inputs, so two batches of the same configuration
/// (any `--jobs`, resumed, sharded and merged) agree on everything but that column.
///
/// With `--versus L` (any row has [`Row::versus`]), the paired columns [`VERSUS_COLUMNS`]
/// come between `recovery_median_s` and `frames_per_s`: `versus` (L), then per metric
/// the number of pairs, the mean difference and its interval (empty for L's own rows and
/// where nothing pairs).
pub fn csv(rows: &[Row]) -> String {
    let with_versus = rows.iter().any(|r| r.versus.is_some());
    let mut s = String::from(
        "scenario,detector,localizer,seeds,failed,pos_mae_m,pos_mae_lo_m,pos_mae_hi_m,pos_rmse_m,pos_p95_m,theta_mae_deg,lost_share,mirror_share,kidnaps,recovered,recovery_median_s,penalty_returns,returns_recovered,return_median_s,kidnaps_not_displaced,returns_not_displaced,",
    );
    if with_versus {
        s.push_str(VERSUS_COLUMNS);
        s.push(',');
    }
    s.push_str("frames_per_s\n");
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{},",
            r.scenario,
            r.detector,
            r.localizer,
            r.seeds,
            r.failed,
            r.pos_mae_m.mean,
            r.pos_mae_m.lo,
            r.pos_mae_m.hi,
            r.pos_rmse_m,
            r.pos_p95_m,
            r.theta_mae_deg,
            r.lost_share,
            r.mirror_share
                .map(|m| format!("{m:.6}"))
                .unwrap_or_default(),
            r.kidnaps,
            r.recovered,
            r.recovery_median_s
                .map(|m| format!("{m:.3}"))
                .unwrap_or_default(),
            r.penalty_returns,
            r.returns_recovered,
            r.return_median_s
                .map(|m| format!("{m:.3}"))
                .unwrap_or_default(),
            r.kidnaps_not_displaced,
            r.returns_not_displaced,
        );
        if with_versus {
            match &r.versus {
                Some(v) => {
                    s.push_str(&v.localizer);
                    for p in [&v.pos_mae_m, &v.pos_rmse_m, &v.recovery_s] {
                        match p {
                            Some(p) => {
                                let _ = write!(
                                    s,
                                    ",{},{:.6},{:.6},{:.6}",
                                    p.pairs, p.diff.mean, p.diff.lo, p.diff.hi
                                );
                            }
                            None => s.push_str(",0,,,"),
                        }
                    }
                }
                None => s.push_str(",0,,,,0,,,,0,,,"),
            }
            s.push(',');
        }
        let _ = writeln!(s, "{:.1}", r.frames_per_s);
    }
    s
}

/// The `--versus` columns of `compare.csv`, in order.
pub const VERSUS_COLUMNS: &str = "versus,d_pos_mae_pairs,d_pos_mae_m,d_pos_mae_lo_m,d_pos_mae_hi_m,d_pos_rmse_pairs,d_pos_rmse_m,d_pos_rmse_lo_m,d_pos_rmse_hi_m,d_recovery_pairs,d_recovery_s,d_recovery_lo_s,d_recovery_hi_s";

/// Writes compare.md, compare.csv and compare.json into `out`.
pub fn write_comparison(out: &Path, rows: &[Row]) -> std::io::Result<Vec<PathBuf>> {
    write_comparison_with(out, rows, None)
}

/// [`write_comparison`], and with detection rows also `compare-detections.csv` and
/// `compare-detections.json`, and their table in `compare.md` after the localizers'.
pub fn write_comparison_with(
    out: &Path,
    rows: &[Row],
    detections: Option<&[DetectionRow]>,
) -> std::io::Result<Vec<PathBuf>> {
    let md = out.join("compare.md");
    let c = out.join("compare.csv");
    let j = out.join("compare.json");
    write_atomic(&md, full_markdown(rows, detections).as_bytes())?;
    write_atomic(&c, csv(rows).as_bytes())?;
    let json = serde_json::to_string_pretty(rows).expect("rows serialise");
    write_atomic(&j, json.as_bytes())?;
    let mut files = vec![md, c, j];
    if let Some(d) = detections {
        let dc = out.join("compare-detections.csv");
        let dj = out.join("compare-detections.json");
        write_atomic(&dc, detections_csv(d).as_bytes())?;
        let json = serde_json::to_string_pretty(d).expect("rows serialise");
        write_atomic(&dj, json.as_bytes())?;
        files.extend([dc, dj]);
    }
    Ok(files)
}

/// `compare.md`: the localizers' table, then (with detection rows) the detections table.
pub fn full_markdown(rows: &[Row], detections: Option<&[DetectionRow]>) -> String {
    let mut s = markdown(rows);
    if let Some(d) = detections {
        s.push('\n');
        s.push_str(&detections_markdown(d));
    }
    s
}
