//! `fieldsim render` (one frame as a PNG) and `fieldsim report` (the HTML page of a compare
//! directory).

use super::Exit;
use super::args::{RenderArgs, ReportArgs, View};
use super::{check_localizers, input};
use crate::suite;
use anyhow::{Result, bail};
use std::time::Instant;

/// `render`.
pub fn render(a: RenderArgs) -> Result<Exit> {
    check_localizers(std::slice::from_ref(&a.localizer))?;
    // the bytes written are PNG: a name that says otherwise is refused
    if !a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!(input(anyhow::anyhow!(
            "--out {}: render writes PNG only; name the file *.png",
            a.out.display()
        )));
    }
    let scenario = suite::load_all(std::slice::from_ref(&a.scenario)).map_err(input)?;
    let sc = &scenario[0];
    let max_s = sc.world.frames as f64 / sc.world.frame_rate_hz;
    if !(a.at.is_finite() && a.at >= 0.0 && a.at < max_s) {
        bail!(input(anyhow::anyhow!(
            "--at {}: allowed 0 <= at < {max_s} (the scenario's duration)",
            a.at
        )));
    }
    let (w, h, rgb) =
        crate::snapshot::snapshot(sc, &a.localizer, a.seed, a.at, matches!(a.view, View::Top))?;
    crate::snapshot::write_png(&a.out, w, h, &rgb)?;
    say!("wrote {} ({w} × {h})", a.out.display());
    Ok(Exit::Success)
}

/// `report`.
pub fn report(a: ReportArgs) -> Result<Exit> {
    use crate::report::{ReportError, write_report};
    let given = if a.scenarios.is_empty() {
        Vec::new()
    } else {
        suite::load_all(&a.scenarios).map_err(input)?
    };
    let t0 = Instant::now();
    let r = match write_report(&a.dir, &given) {
        Ok(r) => r,
        Err(e @ ReportError::NotACompareDir { .. }) => return Err(input(e)),
        Err(e) => return Err(e.into()),
    };
    for n in &r.notes {
        say!("note: {n}");
    }
    say!(
        "wrote {} ({:.1} MB, {} images) and {} plot files in {} in {:.1} s",
        r.path.display(),
        r.bytes as f64 / 1e6,
        r.images,
        r.plot_files.len(),
        a.dir.join(crate::report::PLOTS_DIR).display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(Exit::Success)
}
