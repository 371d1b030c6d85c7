//! End-to-end: `fieldsim report DIR` makes one self-contained page that a real browser
//! shows whole — the comparison table with one row per localizer, every plot and sample
//! frame decoded — plus the plots as PNG and SVG files; the page is the same every time;
//! a directory that is not a compare output is refused with exit 2.
//!
//! The browser is Debian's `chromium` (installed by `.ci/run`), run headless on the page
//! with a probe script appended that writes what the DOM holds once the page has loaded.
//! Without `/usr/bin/chromium` (or `$CHROMIUM`) the browser part fails in CI
//! (`FIELDSIM_REQUIRE_TOOLS=1`, set by `.ci/run`, or `CI`) and is skipped with a loud
//! message elsewhere, so that a fresh clone's `cargo test` passes; set
//! `FIELDSIM_SKIP_BROWSER=1` to skip it deliberately even in CI.

mod common;

use common::{bin, ok};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Appended to a copy of the page: once everything has loaded, writes a JSON summary of
/// the DOM into `<pre id="probe">`.
const PROBE: &str = r#"<script>
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const probe = {
    images: imgs.length,
    decoded: imgs.filter(i => i.complete && i.naturalWidth > 0 && i.naturalHeight > 0).length,
    kinds: imgs.map(i => i.dataset.kind),
    external: Array.from(document.querySelectorAll('[src],[href]'))
      .map(e => e.getAttribute('src') || e.getAttribute('href'))
      .filter(u => !u.startsWith('data:') && !u.startsWith('#')).length,
    tables: document.querySelectorAll('table').length,
    comparison_rows: document.querySelectorAll('#comparison table:first-of-type tbody tr').length,
  };
  const pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(probe);
  document.body.appendChild(pre);
});
</script>
"#;

fn chromium() -> Option<PathBuf> {
    let p = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    p.is_file().then_some(p)
}

/// The DOM of `page` after load, as headless Chromium dumps it.
fn dump_dom(browser: &Path, page: &Path, profile: &Path) -> String {
    // to files, not pipes: the DOM is larger than a pipe's buffer, and nothing reads a
    // pipe while the test waits for the browser
    let (out_p, err_p) = (profile.with_extension("dom"), profile.with_extension("log"));
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_p).unwrap())
        .stderr(std::fs::File::create(&err_p).unwrap())
        .spawn()
        .expect("chromium starts");
    // a hung browser must not hang the test suite
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(90) {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "chromium did not finish within 90 s:\n{}",
                std::fs::read_to_string(&err_p).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        status.success(),
        "chromium failed: {status:?}\n{}",
        std::fs::read_to_string(&err_p).unwrap_or_default()
    );
    std::fs::read_to_string(&out_p).unwrap()
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

#[test]
fn report_page_shows_tables_plots_and_frames_in_a_headless_browser() {
    let d = common::scratch("report", "page");
    let sc = common::short_scenario(&d, "short", "scripted", 1.5);
    let out = d.join("out");
    ok(&bin()
        .args([
            "compare",
            sc.to_str().unwrap(),
            "-d",
            "oracle",
            "-l",
            "odometry",
            "-l",
            "ekf",
        ])
        .args(["--seeds", "2", "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let report = || {
        ok(&bin()
            .arg("report")
            .arg(&out)
            .args(["--scenario", sc.to_str().unwrap()])
            .output()
            .unwrap())
        .stderr
        .clone()
    };
    let stderr = report();
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !String::from_utf8_lossy(&stderr).contains("note:"),
        "nothing should be missing: {}",
        String::from_utf8_lossy(&stderr)
    );
    // the plots are files too, in both formats
    for stem in [
        "short--oracle--error",
        "short--oracle--trajectories",
        "detections--oracle",
    ] {
        for ext in ["png", "svg"] {
            let p = out.join("plots").join(format!("{stem}.{ext}"));
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(
                bytes.len() > 1000,
                "{} is {} bytes",
                p.display(),
                bytes.len()
            );
        }
    }
    // the same directory gives the same page
    report();
    assert_eq!(
        std::fs::read_to_string(&page).unwrap(),
        html,
        "a second report of the same directory differs"
    );

    let rows: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(rows.len(), 2);

    // only the tables (a merged directory, whose runs stay in the shard directories) and
    // no scenario file: still a page, with the table, saying what it could not show
    let bare = d.join("bare");
    std::fs::create_dir_all(&bare).unwrap();
    for f in ["compare.json", "compare.md"] {
        std::fs::copy(out.join(f), bare.join(f)).unwrap();
    }
    let o = bin().arg("report").arg(&bare).output().unwrap();
    let err = String::from_utf8_lossy(&ok(&o).stderr).into_owned();
    assert!(err.contains("no scenario file found"), "{err}");
    assert!(err.contains("no completed run directory"), "{err}");
    let bare_html = std::fs::read_to_string(bare.join("report.html")).unwrap();
    assert_eq!(
        bare_html.matches("<td").count(),
        html.matches("<td").count()
    );
    assert!(bare_html.contains("<h2>Notes</h2>") && !bare_html.contains("<img"));
    if std::env::var_os("FIELDSIM_SKIP_BROWSER").is_some_and(|v| v == "1") {
        eprintln!("FIELDSIM_SKIP_BROWSER=1: browser check skipped");
        return;
    }
    let Some(browser) = chromium() else {
        common::tool_missing(
            "/usr/bin/chromium",
            "apt-get install chromium, or set CHROMIUM=path",
        );
        return;
    };
    let probe_page = d.join("probe.html");
    std::fs::write(
        &probe_page,
        html.replacen("</body>", &format!("{PROBE}</body>"), 1),
    )
    .unwrap();
    let dom = dump_dom(&browser, &probe_page, &d.join("chromium-profile"));
    let json = dom
        .split("<pre id=\"probe\">")
        .nth(1)
        .and_then(|s| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("no probe in the dumped DOM (did the page load?):\n{dom:.2000}"));
    let p: serde_json::Value = serde_json::from_str(&unescape(json)).unwrap();
    // one scenario: camera frame, top view, error over time, trajectories; one histogram
    let mut kinds: Vec<&str> = p["kinds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    kinds.sort_unstable();
    assert_eq!(
        kinds,
        [
            "camera",
            "error-over-time",
            "histogram",
            "top",
            "trajectories"
        ],
        "{p}"
    );
    assert_eq!(p["decoded"], p["images"], "every image decodes: {p}");
    assert_eq!(p["external"], 0, "no external references: {p}");
    assert_eq!(
        p["comparison_rows"].as_u64().unwrap() as usize,
        rows.len(),
        "one table row per compare.json row: {p}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn report_refuses_a_directory_that_compare_did_not_write() {
    let d = common::scratch("report", "bad");
    for dir in [d.join("missing"), d.clone()] {
        let out = bin().arg("report").arg(&dir).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{}", dir.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("not a compare output directory"),
            "{}: {err}",
            dir.display()
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}
