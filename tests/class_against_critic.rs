//! report.md's "The class against the critic" (issue 19): a sweep that runs
//! `ceiling` with circulation W = 0 and W > 0 gets the section, and its
//! median gaps are the medians over starts of summary.csv's optimality
//! gaps of each configuration (and of `harmonic`); a sweep with one W does
//! not get it.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

mod common;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");

fn sweep(dir: &Path, circulation: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(common::experiments("workspaces/thesis_square.toml"), dir.join("ws.toml")).unwrap();
    let text = format!(
        "name = \"class\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0], [1.0, -4.0], [4.0, -4.0]]\n\
         methods = [\"harmonic\", \"ceiling\", \"optimal\"]\nseeds = [0]\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n\
         [ceiling]\ncirculation = {circulation}\nresolution = 0.02\n[optimal]\nresolution = 0.02\n"
    );
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn plan(sweep: &Path, out: &Path) -> String {
    let o = Command::new(COORDINATOR).args(["plan", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(out.join("report.md")).unwrap()
}

/// Median over starts of summary.csv's optimality_gap, per (method, config).
fn medians(out: &Path) -> BTreeMap<(String, String), f64> {
    let mut r = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (m, c, g) = (col("method"), col("config"), col("optimality_gap"));
    let mut by: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        by.entry((rec[m].to_string(), rec[c].to_string())).or_default().push(rec[g].parse().unwrap());
    }
    by.into_iter()
        .map(|(k, mut v)| {
            v.sort_by(f64::total_cmp);
            let n = v.len();
            (k, if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
        })
        .collect()
}

/// The median-gap cell of the section's row that starts with `label`, as a fraction.
fn cell(section: &str, label: &str) -> f64 {
    let line = section.lines().find(|l| l.starts_with(&format!("| {label}"))).unwrap_or_else(|| panic!("no row {label} in\n{section}"));
    let v: Vec<&str> = line.split('|').map(str::trim).collect();
    v[2].trim_end_matches('%').parse::<f64>().unwrap() / 100.0
}

#[test]
fn the_class_against_the_critic_shows_both_classes_with_summary_medians() {
    let root = std::env::temp_dir().join(format!("hapf_class_critic_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let out = root.join("both");
    let report = plan(&sweep(&root.join("in_both"), "[0.0, 1000.0]"), &out);
    let at = report.find("**The class against the critic.**").expect("the section is written when W = 0 and W > 0 both ran");
    let section = &report[at..at + report[at..].find("What W = 0 leaves").unwrap()];
    let med = medians(&out);
    let ceiling = |w: &str| med.iter().find(|((m, c), _)| m == "ceiling" && c.contains(&format!("_w{w}_"))).map(|(_, v)| *v).unwrap();
    let harmonic = med.iter().find(|((m, _), _)| m == "harmonic").map(|(_, v)| *v).unwrap();
    for (label, want) in [
        ("untrained field", harmonic),
        ("exact critic, thesis class", ceiling("0")),
        ("exact critic, with circulation", ceiling("1000")),
    ] {
        let got = cell(section, label);
        assert!((got - want).abs() <= 1e-3 * want.abs() + 1e-9, "{label}: report {got} against summary.csv {want}");
    }
    assert!(section.contains("W = 1000"), "{section}");

    let out = root.join("one");
    let report = plan(&sweep(&root.join("in_one"), "[1000.0]"), &out);
    assert!(!report.contains("The class against the critic"), "one W: no comparison to make");
    let _ = std::fs::remove_dir_all(&root);
}
