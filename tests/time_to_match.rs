//! report.md's per-start time-to-match verdict in "Where the gap comes
//! from" (issue 20): "RRT* took longer to match it than its plan plus
//! amortised preparation on n of m starts" is recomputed here from
//! runs.csv and the RRT* anytime curves: per start, the median over seeds
//! of RRT*'s first checkpoint time with best cost ≤ the method's cost (∞
//! when none), against the median of plan_s + train_s / starts.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

mod common;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else if v[n / 2].is_infinite() {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// RRT*'s first anytime checkpoint time with best cost ≤ target, ∞ when none.
fn match_time(out: &Path, job: &str, start: usize, target: f64) -> f64 {
    let mut r = csv::Reader::from_path(out.join("anytime").join(format!("{job}_{start}.csv"))).unwrap();
    for rec in r.records() {
        let rec = rec.unwrap();
        if rec[2].parse::<f64>().unwrap() <= target {
            return rec[1].parse().unwrap();
        }
    }
    f64::INFINITY
}

#[test]
fn the_per_start_race_against_rrt_star_is_recomputed_from_runs_and_anytime_curves() {
    let dir = common::fresh_dir("time-to-match", "thesis_square.toml");
    let text = "name = \"race\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0], [1.0, -4.0], [4.0, -4.0]]\n\
         methods = [\"harmonic\", \"ceiling\", \"roadmap\", \"rrt_star\", \"optimal\"]\nseeds = [0, 1]\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n\
         [ceiling]\nresolution = 0.02\n[rrt_star]\niterations = 3000\n[optimal]\nresolution = 0.02\n";
    let sweep = dir.join("sweep.toml");
    std::fs::write(&sweep, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(COORDINATOR).args(["plan", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();

    let mut r = csv::Reader::from_path(out.join("runs.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let rrt_job: BTreeMap<(String, String), String> = rows
        .iter()
        .filter(|x| &x[col("method")] == "rrt_star")
        .map(|x| ((x[col("seed")].to_string(), x[col("start_index")].to_string()), x[col("job")].to_string()))
        .collect();
    let mut checked = 0;
    for method in ["ceiling", "roadmap"] {
        let mut race: BTreeMap<usize, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
        for x in rows.iter().filter(|x| &x[col("method")] == method && &x[col("reached")] == "1") {
            let start: usize = x[col("start_index")].parse().unwrap();
            let job = &rrt_job[&(x[col("seed")].to_string(), x[col("start_index")].to_string())];
            let cost: f64 = x[col("cost")].parse().unwrap();
            let own = x[col("plan_s")].parse::<f64>().unwrap() + x[col("train_s")].parse::<f64>().unwrap() / 3.0;
            let e = race.entry(start).or_default();
            e.0.push(match_time(&out, job, start, cost));
            e.1.push(own);
        }
        let slower = race.values().filter(|(rrt, own)| median(rrt) > median(own)).count();
        let line = report
            .lines()
            .find(|l| l.starts_with(&format!("- **{method}** against RRT*:")))
            .unwrap_or_else(|| panic!("no verdict line for {method} in\n{report}"));
        let want = format!("RRT* took longer to match it than its plan plus amortised preparation on {slower} of {} starts.", race.len());
        assert!(line.ends_with(&want), "{method}: want «{want}» in\n{line}");
        checked += race.len();
    }
    assert_eq!(checked, 6, "both methods reached every start");
    let _ = std::fs::remove_dir_all(&dir);
}
