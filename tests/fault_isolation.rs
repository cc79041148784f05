//! Numerical fault isolation (issue 7): a sweep whose configurations break
//! the method in different ways runs through `coordinator run --workers 2`.
//! The broken configurations give `failed` rows with a reason that names
//! the cause, and every other configuration still completes, every row
//! exactly once.
//!
//! What breaks, as measured:
//! - a grid of 2: the basis spacing (x_max - x_min)/(G - 3) needs G ≥ 4;
//! - β = 1e300: the running cost overflows, so the regression and the
//!   online law become non-finite.
//!
//! A tiny λ (1e-12: needle-thin Gaussians) and a huge γ (1e12: k pinned to
//! α) are also swept. They are ill-conditioned but not broken (the ridge
//! takes the null directions, and γ → ∞ is the harmonic controller), so
//! they must run to the goal, not fail.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

mod common;

const SWEEP: &str = r#"
name = "faults"
workspace = "ws.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0], [0.0, 4.0]]
methods = ["harmonic", "offline", "online"]
seeds = [0]
[cost]
beta = [1.0, 1e300]
rho = [1.0]
u_max = [1.0]
[hapf]
grid = [2, 6]
overlap = [1e-12, 0.5]
gamma = [1.0, 1e12]
samples = [200]
"#;

#[test]
fn broken_configurations_fail_with_a_reason_and_the_rest_completes() {
    let dir = common::fresh_dir("faults", "thesis_square.toml");
    std::fs::write(dir.join("sweep.toml"), SWEEP).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["run", "sweep.toml", "--out", "out", "--workers", "2"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "run failed: {}", String::from_utf8_lossy(&out.stderr));
    let rows = read(&dir.join("out/runs.csv"));
    // 2 β x 2 G x 2 λ x 2 γ configurations of offline and online, 2 starts;
    // harmonic once per β (it depends on no HAPF axis).
    assert_eq!(rows.len(), 16 * 2 * 2 + 2 * 2);
    let mut seen = BTreeMap::new();
    for r in &rows {
        *seen.entry((r["config"].clone(), r["method"].clone(), r["start_index"].clone())).or_insert(0) += 1;
    }
    assert!(seen.values().all(|&n| n == 1), "a row appears twice");
    assert_eq!(seen.len(), 16 * 2 * 2 + 2 * 2);
    for r in &rows {
        let (method, status, reason) = (r["method"].as_str(), r["status"].as_str(), r["reason"].as_str());
        let what = format!("{} {} start {}: {status} {reason}", r["config"], method, r["start_index"]);
        if method == "harmonic" {
            assert_eq!(status, "ok", "{what}");
        } else if r["grid"] == "2" {
            assert_eq!(status, "failed", "{what}");
            assert!(reason.contains("basis grid 2 is too small"), "{what}");
        } else if r["beta"] != "1" {
            assert_eq!(status, "failed", "{what}");
            assert!(reason.contains("non-finite") || reason.contains("not finite") || reason.contains("could not"), "{what}");
        } else {
            assert_eq!((status, r["reached"].as_str()), ("ok", "1"), "{what}");
        }
        if status != "ok" {
            assert!(!reason.is_empty(), "{what}: a failed row must say why");
        }
    }
    assert!(dir.join("out/report.md").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

fn read(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let h = rdr.headers().unwrap().clone();
    rdr.records().map(|r| h.iter().zip(r.unwrap().iter()).map(|(k, v)| (k.to_string(), v.to_string())).collect()).collect()
}
