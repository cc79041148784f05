//! Output folders written before the method redesign stay readable
//! (issue 18). `tests/fixtures/old_main/` holds two shard folders of
//! `sweep.toml` there, written by the code of commit 800a0d1 (`coordinator
//! run sweep.toml --shard I/2`), whose runs.csv read its columns by
//! position and named its settings columns differently in order. Today's
//! `merge` joins them, `export` reads them, and every value of the old rows
//! survives, read by column name.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/old_main").join(rel)
}

/// Rows keyed by (config, method, start_index, seed), each a map from
/// column name to value, timing columns and the end marker left out.
fn rows_by_name(path: &Path) -> BTreeMap<(String, String, String, String), BTreeMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = rdr.headers().unwrap().clone();
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let m: BTreeMap<String, String> = header
                .iter()
                .zip(r.iter())
                .filter(|(h, _)| !matches!(*h, "train_s" | "plan_s" | "_end"))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect();
            ((m["config"].clone(), m["method"].clone(), m["start_index"].clone(), m["seed"].clone()), m)
        })
        .collect()
}

#[test]
fn shards_written_before_the_redesign_merge_report_and_export_with_every_old_value_kept() {
    let dir = std::env::temp_dir().join(format!("hapf-old-folders-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    for s in ["shard0", "shard1"] {
        common::copy_dir(&fixture(s), &dir.join(s), &[]);
    }
    let coordinator = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_coordinator")).args(args).current_dir(&dir).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    coordinator(&["merge", "shard0", "shard1", "--out", "merged"]);
    let report = fs::read_to_string(dir.join("merged/report.md")).unwrap();
    for m in ["harmonic", "offline", "ceiling", "rrt_star", "optimal"] {
        assert!(report.contains(m), "report.md names {m}");
    }
    assert!(report.contains("## Paired statistics against RRT*"), "the paired section is there");

    let mut old = rows_by_name(&fixture("shard0/runs.csv"));
    old.extend(rows_by_name(&fixture("shard1/runs.csv")));
    let new = rows_by_name(&dir.join("merged/runs.csv"));
    assert_eq!(old.len(), new.len(), "every row merged once");
    for (key, o) in &old {
        let n = new.get(key).unwrap_or_else(|| panic!("{key:?} is in the merged runs.csv"));
        for (col, v) in o {
            // Every old column is still there under its name with its value
            // (the job ids too: a job's id is a hash of what it was).
            assert_eq!(n.get(col), Some(v), "{key:?}, column {col}");
        }
    }
    // summary.csv is made again from the old rows alone.
    assert!(fs::read_to_string(dir.join("merged/summary.csv")).unwrap().lines().count() > 1);
    coordinator(&["export", "merged", "--ompl-log", "logs", "--ompl-db", "arena.db"]);
    assert!(fs::read_dir(dir.join("logs")).unwrap().count() >= 2, "one log per experiment");
    let _ = fs::remove_dir_all(&dir);
}
