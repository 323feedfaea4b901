//! The shipped `check` report in a real browser: headless Chromium, driven over the DevTools
//! protocol by `browser/cdp.mjs` (Node, no npm package), loads every page from the file system.
//! Needs `chromium` (Debian: `apt-get install -y chromium`; `.ci/run` installs it) and `node`;
//! without them the test fails saying so. Screenshots of the index and one report are written to
//! `target/browser/` for people to look at.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The whole report folder's budget, bytes.
const REPORT_BUDGET: u64 = 20_000_000;

fn tool(env: &str, names: &[&str], install: &str) -> PathBuf {
    if let Ok(path) = std::env::var(env) {
        return PathBuf::from(path);
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in names {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return candidate;
            }
        }
    }
    panic!(
        "the browser test needs {} on PATH (or ${env}): {install}",
        names.join(" or ")
    );
}

fn folder_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                folder_size(&e.path())
            } else {
                meta.len()
            }
        })
        .sum()
}

#[test]
fn the_shipped_check_report_works_offline_in_headless_chromium() {
    let started = std::time::Instant::now();
    let chromium = tool(
        "TWINCAR_CHROMIUM",
        &["chromium", "chromium-browser"],
        "install it with `apt-get install -y chromium`",
    );
    let node = tool("TWINCAR_NODE", &["node"], "install Node.js 18 or later");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = Command::new(env!("CARGO_BIN_EXE_twincar"))
        .args(["check", "scenarios", "--allow-external", "--out"])
        .arg(&out)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        run.status.code() == Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let size = folder_size(&out);
    assert!(size <= REPORT_BUDGET, "the report is {size} bytes");

    let shots = root.join("target/browser");
    std::fs::create_dir_all(&shots).unwrap();
    let driven = Command::new(&node)
        .arg(root.join("tests/it/browser/cdp.mjs"))
        .arg(&chromium)
        .arg(&out)
        .arg(&shots)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&driven.stdout);
    let result: serde_json::Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{e}: {stdout}{}", String::from_utf8_lossy(&driven.stderr)));
    assert!(result.get("failure").is_none(), "{result:#}");
    let pages = result["pages"].as_array().unwrap();
    let reports = pages
        .iter()
        .filter(|p| p["page"].as_str().unwrap().ends_with("report.html"))
        .count();
    // The index and one page per comparison (the three-build scenario has three).
    assert!(
        pages.len() >= 20 && reports == pages.len() - 1,
        "{result:#}"
    );
    let mut slowest = (0.0, "");
    // The pages of 18 channels of a 52 s run, whose time to interactive has a 1 s target.
    let mut long_runs = Vec::new();
    for p in pages {
        let page = p["page"].as_str().unwrap();
        for key in ["errors", "remote", "broken"] {
            assert_eq!(p[key].as_array().unwrap().len(), 0, "{page}: {key}: {p:#}");
        }
        if page.ends_with("report.html") {
            let zoom = &p["zoom"];
            // 18 channels, each a time plot and a difference plot, all following one zoom.
            assert_eq!(zoom["plots"], 36, "{page}: {zoom}");
            assert_eq!(zoom["linked"], true, "{page}: {zoom}");
            let ms = p["interactiveMs"].as_f64().unwrap();
            if ["suv-iso8608-c", "truck-measured-544m"]
                .iter()
                .any(|s| page.contains(&format!("/{s}/")))
            {
                long_runs.push(format!("{ms} ms {page}"));
            }
            if ms > slowest.0 {
                slowest = (ms, page);
            }
        }
    }
    // The index's filter and sort, driven by typed text and clicks on its headings.
    let index = &pages
        .iter()
        .find(|p| p["page"].as_str().unwrap().ends_with("/index.html"))
        .unwrap()["index"];
    assert_eq!(index["headings"][5], "worst NRMSE / limit", "{index:#}");
    let filter = &index["filter"];
    let shown = filter["shown"].as_array().unwrap();
    assert!(
        !shown.is_empty() && shown.len() as u64 == filter["matching"].as_u64().unwrap(),
        "{filter:#}"
    );
    assert!(
        shown
            .iter()
            .all(|s| s.as_str().unwrap().contains("iso8608")),
        "{filter:#}"
    );
    assert!(shown.len() < filter["rows"].as_u64().unwrap() as usize);
    let numbers = |key: &str| -> Vec<f64> {
        index[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (up, down) = (numbers("up"), numbers("down"));
    assert!(up.windows(2).all(|w| w[0] <= w[1]), "{up:?}");
    assert!(down.windows(2).all(|w| w[0] >= w[1]), "{down:?}");
    assert_eq!(index["namesInOrder"], true, "{index:#}");
    assert!(index["names"].as_array().unwrap().len() == pages.len() - 1);
    for shot in ["index.png", "report.png"] {
        assert!(shots.join(shot).exists(), "{shot} not written");
    }
    // Reported, not asserted (no timed assertions in tests).
    eprintln!(
        "report {size} bytes, {} pages; slowest page interactive after {} ms ({}); 52 s pages \
         interactive after: {}; the test took {:.1} s",
        pages.len(),
        slowest.0,
        slowest.1,
        long_runs.join(", "),
        started.elapsed().as_secs_f64()
    );
}
