//! The SQLite database that OMPL's `ompl_benchmark_statistics.py LOGS -d DB`
//! makes from [`super::ompl_log`]'s logs, written directly, so that a user
//! can open it in Planner Arena without OMPL installed.
//!
//! This is OMPL 2.0's `readBenchmarkLog` then `computeViews`
//! (py-bindings/ompl/_benchmark_statistics.py) step by step, on the same
//! tokens the log holds:
//! - the five tables created by the script's own statements (byte for
//!   byte, so `sqlite_master` holds the same SQL);
//! - experiment properties become `experiments` columns, added with
//!   `ALTER TABLE` in sorted order where new (name: the words before the
//!   type joined without spaces, `-` as `_`); run and progress properties
//!   become `runs` and `progress` columns the same way (words joined by `_`);
//! - the `status` enum is inserted once;
//! - values are bound as the script binds them: the experiment's numbers
//!   as floats and its run count as an integer, every property value as its
//!   text (SQLite's column affinity converts it, as for the script), and an
//!   empty, `nan` or `inf` token as NULL;
//! - a planner configuration (name and settings text) is inserted once and
//!   shared by every experiment that has it;
//! - a progress sample whose (run, time) is already there is skipped;
//! - the two views `bestPlannerConfigsPerExperiment` and `bestPlannerConfigs`
//!   with the script's SQL (the variant without `simplification_time`).

use super::{Benchmark, PROGRESS_PROPERTIES, RUN_PROPERTIES, STATUS_ENUM};
use hapf_proto::InputError;
use rusqlite::types::Value;
use rusqlite::{params_from_iter, Connection, ErrorCode};
use std::collections::HashMap;
use std::io;
use std::path::Path;

/// The script's `CREATE TABLE` statements, verbatim.
const SCHEMA: &str = "CREATE TABLE IF NOT EXISTS experiments
        (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512),
        totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER,
        version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT,
        date DATETIME, seed VARCHAR(24), setup TEXT);
        CREATE TABLE IF NOT EXISTS plannerConfigs
        (id INTEGER PRIMARY KEY AUTOINCREMENT,
        name VARCHAR(512) NOT NULL, settings TEXT);
        CREATE TABLE IF NOT EXISTS enums
        (name VARCHAR(512), value INTEGER, description TEXT,
        PRIMARY KEY (name, value));
        CREATE TABLE IF NOT EXISTS runs
        (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
        FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
        FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
        CREATE TABLE IF NOT EXISTS progress
        (runid INTEGER, time REAL, PRIMARY KEY (runid, time),
        FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE)";

/// The experiments columns the script inserts before the properties.
const EXPERIMENT_COLUMNS: [&str; 11] =
    ["name", "totaltime", "timelimit", "memorylimit", "runcount", "version", "hostname", "cpuinfo", "date", "seed", "setup"];

/// computeViews' innermost query when `runs` has no `simplification_time`.
const VIEW_S0: &str = "SELECT plannerid, plannerConfigs.name AS plannerName, experimentid,
            solved, time AS total_time
            FROM plannerConfigs INNER JOIN experiments INNER JOIN runs
            ON plannerConfigs.id=runs.plannerid AND experiments.id=runs.experimentid";

/// computeViews' two views, as the script forms them from [`VIEW_S0`].
fn views() -> [(&'static str, String); 2] {
    let per_experiment_s1 = format!(
        "SELECT plannerid, plannerName, experimentid, AVG(solved) AS avg_solved,
        AVG(total_time) AS avg_total_time
        FROM ({VIEW_S0}) GROUP BY plannerid, experimentid"
    );
    let per_experiment = format!(
        "SELECT plannerid, experimentid, MIN(avg_solved) AS avg_solved, avg_total_time
        FROM ({per_experiment_s1}) GROUP BY plannerName, experimentid ORDER BY avg_solved DESC,
        avg_total_time ASC"
    );
    let overall_s1 = format!(
        "SELECT plannerid, plannerName, AVG(solved) AS avg_solved,
        AVG(total_time) AS avg_total_time
        FROM ({VIEW_S0}) GROUP BY plannerid"
    );
    let overall = format!(
        "SELECT plannerid, MIN(avg_solved) AS avg_solved, avg_total_time
        FROM ({overall_s1}) GROUP BY plannerName ORDER BY avg_solved DESC, avg_total_time ASC"
    );
    [("bestPlannerConfigsPerExperiment", per_experiment), ("bestPlannerConfigs", overall)]
}

/// A property's column as the script names it: `(name, type)`, the type
/// being the last word. Experiment properties join the other words without
/// a separator and replace `-` by `_`; run and progress properties join
/// them with `_`.
fn column(property: &str, joiner: &str) -> (String, String) {
    let words: Vec<&str> = if joiner.is_empty() { property.split(' ').collect() } else { property.split_whitespace().collect() };
    let (ty, name) = words.split_last().map_or(("", &[][..]), |(t, n)| (*t, n));
    let name = if joiner.is_empty() { name.concat().replace('-', "_") } else { name.join(joiner) };
    (name, ty.to_string())
}

/// A value token as the script binds it: NULL for an empty, `nan` or `inf`
/// token, else its text, which SQLite converts by the column's affinity.
/// In a `REAL` column the number itself is bound instead: the text would
/// land as the same REAL, but through SQLite's own decimal conversion,
/// which before 3.43 or so could miss the nearest double by an ulp
/// (0.001826204 became 0.0018262040000000001 in 3.40); Rust's parse is
/// correctly rounded, so the database holds runs.csv's values exactly.
fn bound(token: &str, ty: &str) -> Value {
    if token.is_empty() || token == "nan" || token == "inf" {
        return Value::Null;
    }
    match token.parse::<f64>() {
        Ok(x) if ty == "REAL" => Value::Real(x),
        _ => Value::Text(token.to_string()),
    }
}

/// The first whitespace-separated word of a line, as `readLogValue` takes it.
fn word(s: &str, last: bool) -> String {
    let mut w = s.split_whitespace();
    if last { w.last() } else { w.next() }.unwrap_or("").to_string()
}

/// A float token as the script's `float(...)` reads it.
fn real(token: &str) -> io::Result<f64> {
    token.parse::<f64>().map_err(|_| io::Error::other(format!("`{token}` is not a number")))
}

/// Columns a table already has, extended with `ALTER TABLE` for new ones.
fn add_columns(conn: &Connection, table: &str, have: &mut Vec<String>, wanted: &[(String, String)]) -> rusqlite::Result<()> {
    for (name, ty) in wanted {
        if !have.contains(name) {
            conn.execute(&format!("ALTER TABLE {table} ADD {name} {ty}"), [])?;
            have.push(name.clone());
        }
    }
    Ok(())
}

/// Checks that `path` may receive the database: not a folder. An existing
/// file is replaced, as the script replaces it without `--append`.
pub fn check_target(path: &Path) -> Result<(), InputError> {
    if path.is_dir() {
        return Err(InputError::new(path.display().to_string(), "--ompl-db", "is a folder; name the database file to write"));
    }
    Ok(())
}

/// Writes the database to a temporary file beside `path`, then renames it
/// over `path`: a reader sees the old database or the new one.
pub fn write(bench: &Benchmark, path: &Path) -> io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    let result = fill(bench, &tmp).map_err(|e| io::Error::other(e.to_string()));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)
}

fn fill(bench: &Benchmark, path: &Path) -> io::Result<()> {
    let sql = |e: rusqlite::Error| io::Error::other(e.to_string());
    let mut conn = Connection::open(path).map_err(sql)?;
    conn.execute_batch("PRAGMA FOREIGN_KEYS = ON").map_err(sql)?;
    conn.execute_batch(SCHEMA).map_err(sql)?;
    let tx = conn.transaction().map_err(sql)?;
    let mut experiment_columns: Vec<String> = std::iter::once("id").chain(EXPERIMENT_COLUMNS).map(str::to_string).collect();
    let mut run_columns: Vec<String> = ["id", "experimentid", "plannerid"].map(str::to_string).to_vec();
    let mut progress_columns: Vec<String> = ["runid", "time"].map(str::to_string).to_vec();
    let mut planner_ids: HashMap<(String, String), i64> = HashMap::new();
    let mut have_status_enum = false;
    let version = super::Benchmark::version();
    let run_props: Vec<(String, String)> = RUN_PROPERTIES.iter().map(|p| column(p, "_")).collect();
    let progress_props: Vec<(String, String)> = PROGRESS_PROPERTIES.iter().map(|p| column(p, "_")).collect();
    for e in &bench.experiments {
        // Experiment properties, in the log's order; columns added in sorted order.
        let props: Vec<((String, String), &str)> = e.properties.iter().map(|(k, v)| (column(k, ""), v.as_str())).collect();
        let mut sorted: Vec<(String, String)> = props.iter().map(|(c, _)| c.clone()).collect();
        sorted.sort();
        add_columns(&tx, "experiments", &mut experiment_columns, &sorted).map_err(sql)?;
        if !have_status_enum {
            let mut parts = STATUS_ENUM.split('|');
            let enum_name = parts.next().unwrap_or("status");
            for (j, description) in parts.enumerate() {
                tx.execute("INSERT INTO enums VALUES (?,?,?)", (enum_name, j as i64, description)).map_err(sql)?;
            }
            have_status_enum = true;
        }
        let date = e.date.split_whitespace().collect::<Vec<_>>().join(" ");
        let mut values = vec![
            Value::Text(word(&e.name, true)),
            Value::Real(real(&e.total_time)?),
            Value::Real(real(&e.time_limit)?),
            Value::Real(real(&e.memory_limit)?),
            Value::Integer(e.runs_per_planner as i64),
            Value::Text(version.clone()),
            Value::Text(word(&e.host, true)),
            Value::Null,
            Value::Text(date),
            Value::Text(word(&e.seed, false)),
            Value::Text(e.setup.clone()),
        ];
        let mut names: Vec<String> = EXPERIMENT_COLUMNS.map(str::to_string).to_vec();
        for ((name, ty), v) in &props {
            // The script binds a property's text as it is (no NULL rule); a REAL
            // one is bound as its number, as in [`bound`].
            let v = v.trim();
            names.push(name.clone());
            values.push(match v.parse::<f64>() {
                Ok(x) if ty == "REAL" => Value::Real(x),
                _ => Value::Text(v.to_string()),
            });
        }
        let marks = vec!["?"; values.len()].join(",");
        tx.execute(&format!("INSERT INTO experiments ({}) VALUES ({marks})", names.join(",")), params_from_iter(values)).map_err(sql)?;
        let experiment_id = tx.last_insert_rowid();
        for p in &e.planners {
            let settings: String = p.common.iter().map(|(k, v)| format!("{k} = {v}\n;")).collect();
            let key = (p.name.clone(), settings);
            let planner_id = match planner_ids.get(&key) {
                Some(id) => *id,
                None => {
                    tx.execute("INSERT INTO plannerConfigs VALUES (?,?,?)", (Value::Null, &key.0, &key.1)).map_err(sql)?;
                    let id = tx.last_insert_rowid();
                    planner_ids.insert(key, id);
                    id
                }
            };
            add_columns(&tx, "runs", &mut run_columns, &run_props).map_err(sql)?;
            let names: Vec<&str> = ["experimentid", "plannerid"].into_iter().chain(run_props.iter().map(|(n, _)| n.as_str())).collect();
            let insert_run = format!("INSERT INTO runs ({}) VALUES ({})", names.join(","), vec!["?"; names.len()].join(","));
            let mut run_ids = Vec::with_capacity(p.runs.len());
            {
                let mut stmt = tx.prepare(&insert_run).map_err(sql)?;
                for run in &p.runs {
                    let values = [Value::Integer(experiment_id), Value::Integer(planner_id)].into_iter().chain(run.iter().zip(&run_props).map(|(t, (_, ty))| bound(t, ty)));
                    stmt.execute(params_from_iter(values)).map_err(sql)?;
                    run_ids.push(tx.last_insert_rowid());
                }
            }
            let Some(progress) = &p.progress else { continue };
            add_columns(&tx, "progress", &mut progress_columns, &progress_props).map_err(sql)?;
            let names: Vec<&str> = std::iter::once("runid").chain(progress_props.iter().map(|(n, _)| n.as_str())).collect();
            let mut stmt = tx
                .prepare(&format!("INSERT INTO progress ({}) VALUES ({})", names.join(","), vec!["?"; names.len()].join(",")))
                .map_err(sql)?;
            for (run_id, samples) in run_ids.iter().zip(progress) {
                for sample in samples {
                    let values = std::iter::once(Value::Integer(*run_id)).chain(sample.iter().zip(&progress_props).map(|(t, (_, ty))| bound(t, ty)));
                    match stmt.execute(params_from_iter(values)) {
                        Ok(_) => {}
                        // The script prints "Ignoring duplicate progress data" and goes on.
                        Err(rusqlite::Error::SqliteFailure(f, _)) if f.code == ErrorCode::ConstraintViolation => {}
                        Err(e) => return Err(sql(e)),
                    }
                }
            }
        }
    }
    tx.commit().map_err(sql)?;
    for (name, select) in views() {
        conn.execute(&format!("DROP VIEW IF EXISTS {name}"), []).map_err(sql)?;
        conn.execute(&format!("CREATE VIEW IF NOT EXISTS {name} AS {select}"), []).map_err(sql)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn property_columns_are_named_as_the_script_names_them() {
        assert_eq!(column("best cost REAL", "_"), ("best_cost".into(), "REAL".into()));
        assert_eq!(column("start-x  REAL", "_"), ("start-x".into(), "REAL".into()));
        assert_eq!(column("j star-2 REAL", ""), ("jstar_2".into(), "REAL".into()));
        assert_eq!([bound("", "REAL"), bound("nan", "REAL"), bound("inf", "INTEGER")], [Value::Null, Value::Null, Value::Null]);
        assert_eq!([bound("-1", "BOOLEAN"), bound("0.001826204", "REAL")], [Value::Text("-1".into()), Value::Real(0.001826204)]);
    }
}
