//! The end-of-sweep outputs (summary.csv, report.md, plots/*.svg) checked
//! against a synthetic sweep folder, by independent recomputation from
//! runs.csv read with the csv crate alone.

use hapf_report::output::{runs_csv_bytes, write_atomic, write_side_files};
use hapf_report::report::{write_reports, write_reports_with};
use hapf_proto::job::{Anytime, JobResult, Method, RunRow, Status, TrainingIter, Trajectory, ValueField};
use hapf_proto::fixtures::{thesis_workspace, THESIS_SQUARE_TOML, THESIS_STARTS};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

const GOAL: [f64; 2] = [1.0, 1.0];
const STARTS: [[f64; 2]; 4] = THESIS_STARTS;
const SEEDS: [u64; 3] = [0, 1, 2];
/// Base costs per start (the thesis scenario's optimal costs, u_max = 1,
/// reference/thesis_scenario.md), scaled per method below.
const BASE: [f64; 4] = [54.775, 16.053, 46.333, 77.679];


fn hapf_config(grid: usize) -> String {
    format!("g{grid}_l0.5_gam1_n2000_a10_b1_r1_u1")
}

fn job_id(method: Method, grid: usize, seed: u64) -> String {
    match method {
        Method::RrtStar => format!("rrt{seed:02}"),
        Method::Optimal => "opt".into(),
        _ => format!("h{grid}s{seed}"),
    }
}

/// A deterministic pseudo-noise in [0, 1) from the indices.
fn noise(a: u64, b: u64, c: u64) -> f64 {
    let h = hapf_proto::job::fnv1a64(format!("{a}/{b}/{c}").as_bytes());
    (h % 10_000) as f64 / 10_000.0
}

/// The thesis methods, which the synthetic folders give HAPF configurations.
fn is_thesis(m: Method) -> bool {
    matches!(m, Method::Harmonic | Method::Offline | Method::Online)
}

/// The setting columns of a synthetic row, as the methods' modules write them.
fn settings_of(method: Method, hapf: bool, grid: usize) -> std::collections::BTreeMap<String, f64> {
    let mut s = std::collections::BTreeMap::new();
    if hapf {
        s.extend([("grid", grid as f64), ("overlap", 0.5), ("gamma", 1.0), ("samples", 2000.0)].map(|(k, v)| (k.to_string(), v)));
    }
    // The method's own (non-HAPF) columns at their defaults, as its module writes them.
    let own = hapf_proto::job::Planner::default_for(method).setting_values();
    let is_hapf_column = |k: &str| method.columns().iter().any(|c| c.name == k && c.kind == hapf_proto::methods::ColumnKind::Hapf);
    let keep: Vec<(String, f64)> = own.into_iter().filter(|(k, _)| if hapf { !s.contains_key(*k) } else { !is_hapf_column(k) }).map(|(k, v)| (k.to_string(), v)).collect();
    s.extend(keep);
    s
}

fn row(method: Method, grid: usize, seed: u64, start: usize) -> RunRow {
    let hapf = is_thesis(method);
    // Cost over J* by method; a method the table does not name costs 1.10.
    const FACTORS: [(Method, f64); 7] = [
        (Method::Harmonic, 1.40),
        (Method::Offline, 1.18),
        (Method::Online, 1.30),
        (Method::Ceiling, 1.01),
        (Method::Energy, 1.08),
        (Method::RrtStar, 1.10),
        (Method::Optimal, 1.0),
    ];
    let factor = FACTORS.iter().find(|(m, _)| *m == method).map_or(1.10, |(_, f)| *f) + if hapf && grid == 11 { 0.05 } else { 0.0 };
    let jitter = if method == Method::Optimal { 0.0 } else { 0.08 * noise(seed, start as u64, method as u64 + grid as u64) };
    let cost = BASE[start] * (factor + jitter);
    let mut r = RunRow {
        job: job_id(method, grid, seed),
        config: if hapf { hapf_config(grid) } else { "b1_r1_u1".into() },
        workspace: "thesis-square".into(),
        method,
        seed,
        beta: 1.0,
        rho: 1.0,
        u_max: 1.0,
        objective: Default::default(),
        settings: settings_of(method, hapf, grid),
        start_index: start,
        start_x: STARTS[start][0],
        start_y: STARTS[start][1],
        goal_x: GOAL[0],
        goal_y: GOAL[1],
        status: Status::Ok,
        reason: String::new(),
        reached: true,
        cost,
        cost_flown: if hapf { cost * 1.05 } else { f64::NAN },
        cost_native: if hapf { cost * 3.0 / factor } else if method == Method::Optimal { cost * 0.998 } else { f64::NAN },
        grid_error: if method == Method::Optimal { cost * 0.001 } else { f64::NAN },
        path_length: 6.0,
        min_clearance: if hapf { 0.2 } else { f64::NAN },
        final_distance: 0.005,
        max_speed: if hapf { 0.9 + 0.2 * noise(start as u64, seed, 7) } else { f64::NAN },
        sim_time: if hapf { 200.0 } else { f64::NAN },
        iterations: 10,
        train_s: if method == Method::Offline { 0.4 + 0.1 * seed as f64 } else { f64::NAN },
        plan_s: if hapf { 0.01 * (1.0 + noise(seed, start as u64, 3)) } else { 0.5 + 0.1 * noise(seed, start as u64, 4) },
    };
    if method == Method::Online && grid == 15 && start == 3 && seed == 1 {
        r.reached = false;
        r.reason = "stalled at (3.2, -2.9) after 812 s".into();
        r.final_distance = 4.4;
    }
    if method == Method::Offline && grid == 11 && start == 1 && seed == 2 {
        r = r.failed("least squares: singular system");
    }
    r
}

/// A plausible path from a start to the goal through one bend, inside [-5, 5]².
fn path(method: Method, start: usize) -> Vec<[f64; 3]> {
    let s = STARTS[start];
    let bend = [0.5 * (s[0] + GOAL[0]) + 0.3 * method as usize as f64, 0.5 * (s[1] + GOAL[1]) - 0.6];
    let mut pts = Vec::new();
    for (a, b) in [(s, bend), (bend, GOAL)] {
        for k in 0..20 {
            let t = k as f64 / 20.0;
            pts.push([f64::NAN, a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    pts.push([f64::NAN, GOAL[0], GOAL[1]]);
    pts
}

fn result_for(rows: Vec<RunRow>, with_training: bool, increasing_v: bool) -> JobResult {
    let job = rows[0].job.clone();
    let trajectories = rows.iter().map(|r| Trajectory { method: r.method, start_index: r.start_index, points: path(r.method, r.start_index) }).collect();
    let anytime = rows
        .iter()
        .filter(|r| r.method == Method::RrtStar)
        .map(|r| Anytime {
            start_index: r.start_index,
            // Best cost falls from 2x to the row's final cost over 5000 iterations.
            checkpoints: (0..=50u64)
                .map(|k| {
                    let best = if k < 3 { f64::INFINITY } else { r.cost * (1.0 + (50 - k) as f64 / 47.0) };
                    (k * 100, 1e-3 + k as f64 * 0.01, best)
                })
                .collect(),
            tree: (0..40).map(|k| {
                let a = k as f64 * 0.3;
                [[STARTS[r.start_index][0] * 0.9, STARTS[r.start_index][1] * 0.9], [3.0 * a.cos(), 3.0 * a.sin()]]
            }).collect(),
        })
        .collect();
    let training = if with_training {
        (0..6)
            .map(|i| TrainingIter {
                iteration: i,
                residual: 0.5 / (i + 1) as f64,
                condition: 1e6,
                mean_v: if increasing_v && i == 3 { 47.0 } else { 50.0 - 3.0 * i as f64 },
                min_v: 0.0,
                policy_change: 0.1 / (i + 1) as f64,
                weight_norm: 10.0,
            })
            .collect()
    } else {
        Vec::new()
    };
    let value = with_training.then(|| {
        let (nx, ny) = (41, 41);
        let mut value = Vec::new();
        let mut velocity = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let p = [-5.0 + 10.0 * i as f64 / 40.0, -5.0 + 10.0 * j as f64 / 40.0];
                let free = thesis_workspace().is_free(p);
                let d = [GOAL[0] - p[0], GOAL[1] - p[1]];
                value.push(if free { d[0] * d[0] + d[1] * d[1] } else { f64::NAN });
                velocity.push(if free { [0.2 * d[0], 0.2 * d[1]] } else { [f64::NAN; 2] });
            }
        }
        ValueField { bbox: [-5.0, -5.0, 5.0, 5.0], nx, ny, value, velocity }
    });
    JobResult { job, rows, training, trajectories, anytime, value, map: None }
}

/// How the synthetic sweep is laid out.
struct Layout {
    /// HAPF configurations as (grid, overlap, γ); each adds its own cost offset.
    configs: Vec<(usize, f64, f64)>,
    /// harmonic as one job per (cost configuration, seed), its rows without
    /// HAPF axes (the registry's later layout), instead of one per HAPF configuration.
    harmonic_per_cost: bool,
    /// Side files (trajectories, training, value, anytime) are written.
    side_files: bool,
}

impl Layout {
    fn two_grids() -> Layout {
        Layout { configs: vec![(11, 0.5, 1.0), (15, 0.5, 1.0)], harmonic_per_cost: false, side_files: true }
    }
}

fn config_name(grid: usize, overlap: f64, gamma: f64) -> String {
    format!("g{grid}_l{overlap}_gam{gamma}_n2000_a10_b1_r1_u1")
}

/// Writes a synthetic sweep folder; `reverse` writes runs.csv in reverse

/// A whole sweep.toml as a folder's copy holds one (the report reads it
/// with the sweep parser), named `name`, with `extra` sections after it.
fn sweep_copy(name: &str, extra: &str) -> String {
    format!(
        "name = \"{name}\"\nworkspace = \"workspace.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0]]\nmethods = [\"harmonic\"]\nseeds = [0]\n\
         [cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n{extra}"
    )
}

/// row order (as an unsorted merge might) to check order independence.
fn make_dir(name: &str, reverse: bool) -> (PathBuf, Vec<RunRow>) {
    make_dir_with(name, reverse, &Layout::two_grids())
}

fn make_dir_with(name: &str, reverse: bool, layout: &Layout) -> (PathBuf, Vec<RunRow>) {
    let dir = std::env::temp_dir().join(format!("hapf-report-test-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let mut all = Vec::new();
    let mut results = Vec::new();
    let hapf: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| is_thesis(*m) && !(layout.harmonic_per_cost && *m == Method::Harmonic))
        .collect();
    for &seed in &SEEDS {
        for (k, &(grid, overlap, gamma)) in layout.configs.iter().enumerate() {
            let config = config_name(grid, overlap, gamma);
            let rows: Vec<RunRow> = hapf
                .iter()
                .flat_map(|&m| (0..4).map(move |s| row(m, grid, seed, s)))
                .map(|mut r| {
                    let scale = 1.0 + 0.01 * (k % 9) as f64 * f64::from(u8::from(gamma != 1.0 || overlap != 0.5));
                    (r.config, r.cost) = (config.clone(), r.cost * scale);
                    r.settings.insert("overlap".into(), overlap);
                    r.settings.insert("gamma".into(), gamma);
                    r.job = format!("{}k{k}", r.job);
                    r
                })
                .collect();
            results.push(result_for(rows, true, grid == 15 && seed == 2 && k == 1));
        }
        results.push(result_for((0..4).map(|s| row(Method::RrtStar, 0, seed, s)).collect(), false, false));
        if layout.harmonic_per_cost {
            let rows = (0..4)
                .map(|s| {
                    let mut r = row(Method::Harmonic, 0, seed, s);
                    (r.job, r.config) = (format!("harm{seed}"), "b1_r1_u1".into());
                    r.settings.clear();
                    r
                })
                .collect();
            results.push(result_for(rows, false, false));
        }
    }
    results.push(result_for((0..4).map(|s| row(Method::Optimal, 0, 0, s)).collect(), false, false));
    for r in &results {
        if layout.side_files {
            write_side_files(&dir, r).unwrap();
        }
        all.extend(r.rows.iter().cloned());
    }
    let bytes = runs_csv_bytes(&all).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    if reverse {
        lines[1..].reverse();
    }
    write_atomic(&dir.join("runs.csv"), (lines.join("\n") + "\n").as_bytes()).unwrap();
    write_atomic(&dir.join("workspace.toml"), THESIS_SQUARE_TOML.as_bytes()).unwrap();
    write_atomic(&dir.join("sweep.toml"), sweep_copy("synthetic", "").as_bytes()).unwrap();
    (dir, all)
}

/// Removes a test folder, unless HAPF_KEEP_TEST_DIRS is set (to look at the plots).
fn cleanup(dir: &Path) {
    if std::env::var_os("HAPF_KEEP_TEST_DIRS").is_none() {
        let _ = fs::remove_dir_all(dir);
    }
}

/// runs.csv as records keyed by column name, read with the csv crate alone.
fn read_raw(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    rdr.records().map(|r| header.iter().cloned().zip(r.unwrap().iter().map(str::to_string)).collect()).collect()
}

fn num(s: &str) -> f64 {
    if s.is_empty() { f64::NAN } else { s.parse().unwrap() }
}

fn med(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 { f64::NAN } else if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn ok_row(r: &BTreeMap<String, String>) -> bool {
    r["status"] == "ok" && r["reached"] == "1" && num(&r["cost"]).is_finite()
}

/// |shown - x| is within half a unit in the 4th significant digit.
fn shown_with_4_digits(shown: f64, x: f64) -> bool {
    let unit = 10f64.powf(x.abs().log10().floor() - 3.0);
    (shown - x).abs() <= 0.5 * unit * (1.0 + 1e-9)
}

#[test]
fn summary_csv_agrees_with_an_independent_recomputation_from_runs_csv() {
    let (dir, _) = make_dir("summary", false);
    write_reports(&dir).unwrap();
    let runs = read_raw(&dir.join("runs.csv"));
    let summary = read_raw(&dir.join("summary.csv"));
    let mut groups: BTreeMap<(String, String, String), Vec<&BTreeMap<String, String>>> = BTreeMap::new();
    for r in &runs {
        groups.entry((r["config"].clone(), r["start_index"].clone(), r["method"].clone())).or_default().push(r);
    }
    assert_eq!(summary.len(), groups.len(), "one summary line per (config, start, method)");
    for s in &summary {
        let g = &groups[&(s["config"].clone(), s["start_index"].clone(), s["method"].clone())];
        let costs: Vec<f64> = g.iter().filter(|r| ok_row(r)).map(|r| num(&r["cost"])).collect();
        assert_eq!(num(&s["n"]) as usize, g.len());
        assert_eq!(num(&s["n_success"]) as usize, costs.len());
        let mean = costs.iter().sum::<f64>() / costs.len() as f64;
        let sd = (costs.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (costs.len() as f64 - 1.0)).sqrt();
        assert!((num(&s["cost_mean"]) - mean).abs() <= 1e-12 * mean, "{s:?}");
        assert_eq!(num(&s["cost_median"]), med(costs.clone()));
        if costs.len() > 1 {
            assert!((num(&s["cost_sd"]) - sd).abs() <= 1e-9 * sd.max(1e-12), "{s:?}");
        }
        let (lo, hi) = (num(&s["cost_ci_lo"]), num(&s["cost_ci_hi"]));
        let (cmin, cmax) = costs.iter().fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(*c), b.max(*c)));
        let eps = 1e-12 * cmax;
        assert!(lo <= mean && mean <= hi && lo >= cmin - eps && hi <= cmax + eps, "{s:?}");
        let plan = med(g.iter().map(|r| num(&r["plan_s"])).filter(|x| x.is_finite()).collect());
        assert_eq!(num(&s["plan_s_median"]), plan);
        let opt = runs
            .iter()
            .find(|r| r["method"] == "optimal" && r["start_index"] == s["start_index"])
            // J* is the eikonal T(start) (cost_native), else the path's cost.
            .map(|r| if num(&r["cost_native"]).is_finite() { num(&r["cost_native"]) } else { num(&r["cost"]) })
            .unwrap();
        assert_eq!(num(&s["optimal_cost"]), opt);
        assert!((num(&s["optimality_gap"]) - (med(costs) / opt - 1.0)).abs() < 1e-12);
    }
    cleanup(&dir);
}

/// The cells of the first Table 5.1 table under `### config`.
fn table_after(report: &str, section: &str, config: &str) -> Vec<Vec<String>> {
    let sec = report.find(section).expect("section");
    let at = sec + report[sec..].find(&format!("### {config}\n")).expect("config heading");
    report[at..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

#[test]
fn report_numbers_match_runs_csv() {
    let (dir, _) = make_dir("numbers", false);
    // g15 is every method's best; g11 is detailed because it is named.
    write_reports_with(&dir, &[hapf_config(11)]).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    let runs = read_raw(&dir.join("runs.csv"));
    assert!(report.contains("ranked by `cost`"), "the ranking column is stated");
    for grid in [11, 15] {
        let config = hapf_config(grid);
        let t = table_after(&report, "## Results in the layout of thesis Table 5.1", &config);
        let header = &t[0];
        assert_eq!(&header[..3], &["#", "Start [m]", "Goal [m]"]);
        for line in &t[2..] {
            let start = line[0].parse::<usize>().unwrap() - 1;
            for (col, head) in header.iter().enumerate().skip(3) {
                let Some(method) = head.strip_prefix("cost ") else { continue };
                let cfg = if method == "rrt_star" || method == "optimal" { "b1_r1_u1".to_string() } else { config.clone() };
                let costs: Vec<f64> = runs
                    .iter()
                    .filter(|r| r["config"] == cfg && r["method"] == method && r["start_index"] == start.to_string() && ok_row(r))
                    .map(|r| num(&r["cost"]))
                    .collect();
                let cell = &line[col];
                let shown: f64 = cell.split(' ').next().unwrap().parse().unwrap();
                assert!(shown_with_4_digits(shown, med(costs.clone())), "{config} {method} start {start}: {cell}");
                let n = runs.iter().filter(|r| r["config"] == cfg && r["method"] == method && r["start_index"] == start.to_string()).count();
                assert_eq!(cell.contains('('), costs.len() < n, "{cell}: (k/n) shown exactly when a seed failed");
            }
        }
    }
    // The stall and the failure are listed with their reasons.
    assert!(report.contains("stalled at (3.2, -2.9) after 812 s"));
    assert!(report.contains("least squares: singular system"));
    // Lemma 4 is measured on the training files: one of six runs rose.
    assert!(report.contains("non-increasing at every step in 5 of 6 training runs"), "{report}");
    // Paired statistics: pairs where both reached, pooled over starts.
    let pairs_online_15 = runs
        .iter()
        .filter(|r| r["config"] == hapf_config(15) && r["method"] == "online" && ok_row(r))
        .filter(|h| runs.iter().any(|r| r["method"] == "rrt_star" && r["seed"] == h["seed"] && r["start_index"] == h["start_index"] && ok_row(r)))
        .count();
    let stats = table_after(&report, "## Paired statistics against RRT*", &hapf_config(15));
    let online = stats.iter().find(|l| l[0] == "online").unwrap();
    assert_eq!(online[1], pairs_online_15.to_string());
    // Every synthetic HAPF cost exceeds RRT*'s: a significant loss, said plainly.
    assert!(report.contains("does not reproduce here"), "{report}");
    assert!(report.contains("## Sweep summary") && report.contains("#### grid"));
    cleanup(&dir);
}

fn points_of(attr: &str) -> Vec<(f64, f64)> {
    attr.split_whitespace()
        .filter_map(|p| p.split_once(','))
        .map(|(x, y)| (x.parse().unwrap(), y.parse().unwrap()))
        .collect()
}

fn in_legend(n: roxmltree::Node) -> bool {
    n.ancestors().any(|a| a.attribute("class") == Some("legend"))
}

#[test]
fn every_plot_is_valid_svg_and_paths_lie_inside_the_drawn_workspace() {
    let (dir, _) = make_dir("plots", false);
    write_reports_with(&dir, &[hapf_config(11)]).unwrap();
    let plots: Vec<PathBuf> = fs::read_dir(dir.join("plots")).unwrap().map(|e| e.unwrap().path()).collect();
    let names: Vec<String> = plots.iter().map(|p| p.file_name().unwrap().to_string_lossy().to_string()).collect();
    for want in [
        format!("trajectories_{}.svg", hapf_config(15)),
        format!("value_{}.svg", hapf_config(15)),
        "rrt_tree_b1_r1_u1_0.svg".to_string(),
        format!("anytime_{}_3.svg", hapf_config(11)),
        "sweep_grid.svg".to_string(),
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    let colors: Vec<String> = Method::ALL
        .iter()
        .map(|m| {
            let c = hapf_report::plots::method_color(*m);
            format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
        })
        .collect();
    let free = {
        let c = hapf_report::plots::FREE_SPACE;
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    };
    for p in &plots {
        let text = fs::read_to_string(p).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        let texts: Vec<String> = doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text().map(|t| t.trim().to_string())).collect();
        assert!(!texts.is_empty(), "{name}: labels are <text> elements");
        let is_ws = ["trajectories_", "value_", "rrt_tree_"].iter().any(|k| name.starts_with(k));
        if !is_ws {
            continue;
        }
        assert!(texts.iter().any(|t| t == "x [m]") && texts.iter().any(|t| t == "y [m]"), "{name}: axes in metres");
        let ws = doc
            .descendants()
            .find(|n| n.has_tag_name("polygon") && n.attribute("fill") == Some(free.as_str()))
            .expect("free space polygon");
        let wp = points_of(ws.attribute("points").unwrap());
        let (x0, x1) = wp.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (y0, y1) = wp.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        assert!(((x1 - x0) - (y1 - y0)).abs() <= 2.0, "{name}: a square workspace is drawn square ({x0}..{x1} x {y0}..{y1})");
        let mut checked = 0;
        for n in doc.descendants().filter(|n| !in_legend(*n)) {
            let stroke = n.attribute("stroke").or(n.attribute("fill")).unwrap_or("");
            if !colors.iter().any(|c| c == stroke) {
                continue;
            }
            let pts = match n.tag_name().name() {
                "polyline" => points_of(n.attribute("points").unwrap()),
                "circle" => vec![(num(n.attribute("cx").unwrap()), num(n.attribute("cy").unwrap()))],
                _ => continue,
            };
            for (x, y) in pts {
                checked += 1;
                assert!(x >= x0 - 1.0 && x <= x1 + 1.0 && y >= y0 - 1.0 && y <= y1 + 1.0, "{name}: ({x}, {y}) outside the workspace");
            }
        }
        if name.starts_with("trajectories_") || name.starts_with("rrt_tree_") {
            assert!(checked > 40, "{name}: only {checked} path points found");
        }
    }
    cleanup(&dir);
}

#[test]
fn report_does_not_depend_on_row_order_so_merge_matches_unsharded() {
    let (a, _) = make_dir("order-a", false);
    let (b, _) = make_dir("order-b", true);
    write_reports(&a).unwrap();
    write_reports(&b).unwrap();
    for f in ["summary.csv", "report.md", "plots/sweep_grid.svg", &format!("plots/trajectories_{}.svg", hapf_config(15))] {
        assert!(fs::read(a.join(f)).unwrap() == fs::read(b.join(f)).unwrap(), "{f} differs");
    }
    // Rewriting is idempotent.
    let first = fs::read(a.join("report.md")).unwrap();
    write_reports(&a).unwrap();
    assert!(first == fs::read(a.join("report.md")).unwrap(), "report.md changed on rewrite");
    cleanup(&a);
    cleanup(&b);
}

#[test]
fn training_note_says_whether_training_met_its_tolerance_or_ended_at_the_cap() {
    let (dir, _) = make_dir("training", false);
    // The synthetic training's last policy change is 0.1/6 ≈ 0.0167.
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("below the tolerance 0.001 in 0 of 3 seeds"), "{report}");
    assert!(report.contains("ended at the iteration cap (15 iterations) without meeting it for seeds 0, 1, 2"), "{report}");
    write_atomic(&dir.join("sweep.toml"), sweep_copy("synthetic", "[hapf]\ntolerance = 0.02\n").as_bytes()).unwrap();
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("below the tolerance 0.02 in 3 of 3 seeds (met: seeds 0, 1, 2)"), "{report}");
    assert!(!report.contains("ended at the iteration cap"), "{report}");
    cleanup(&dir);
}

#[test]
fn a_failed_write_is_an_io_error_with_its_path_not_bad_input() {
    let (dir, _) = make_dir("io-error", false);
    // A folder where report.md should go: the atomic rename onto it fails.
    fs::create_dir_all(dir.join("report.md").join("x")).unwrap();
    let e = write_reports(&dir).unwrap_err();
    assert_eq!(e.exit_code(), 1, "{e}");
    assert!(e.to_string().contains("report.md"), "{e}");
    // A missing runs.csv is bad input.
    fs::remove_file(dir.join("runs.csv")).unwrap();
    assert_eq!(write_reports(&dir).unwrap_err().exit_code(), 2);
    cleanup(&dir);
}

/// The 27 configurations of the researcher's sweep (issue 12): grid x overlap x γ.
fn layout27(harmonic_per_cost: bool) -> Layout {
    let mut configs = Vec::new();
    for grid in [10, 15, 20] {
        for overlap in [0.3, 0.5, 0.7] {
            for gamma in [0.1, 1.0, 10.0] {
                configs.push((grid, overlap, gamma));
            }
        }
    }
    Layout { configs, harmonic_per_cost, side_files: true }
}

/// The `| rank | configuration | median gap | ...` table under `#### method` of the sweep summary.
fn ranking_table(report: &str, method: &str) -> Vec<Vec<String>> {
    let sec = report.find("### Configurations ranked by optimality gap").expect("ranking section");
    let at = sec + report[sec..].find(&format!("#### {method}\n")).expect("method heading");
    report[at..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

#[test]
fn a_multi_config_report_opens_with_the_ranking_by_gap_and_stays_small() {
    let (dir, _) = make_dir_with("sweep27", false, &layout27(false));
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    // 40 KB was the bound until issue 28: the τ line of the header (about
    // 120 bytes) and "Why runs ended without the goal" (its 9 stalled online
    // rows add 0.5 KB here), and 42 KB since issue 30's grid-error column
    // and the J* note of the gap section (0.4 KB here); the real
    // 27-configuration sweep is 17.4 KB (README, Performance).
    assert!(report.len() < 42_000, "report.md is {} bytes", report.len());
    let first = report.lines().find(|l| l.starts_with("## ")).unwrap();
    assert_eq!(first, "## Sweep summary", "the sweep summary comes first");
    // The ranking is by the median over starts of summary.csv's gap, ascending.
    let summary = read_raw(&dir.join("summary.csv"));
    for method in ["harmonic", "offline", "online"] {
        let t = ranking_table(&report, method);
        assert_eq!(t.len(), 27, "{method}: every configuration ranked");
        let mut prev = f64::NEG_INFINITY;
        for line in &t {
            let gaps: Vec<f64> = summary
                .iter()
                .filter(|s| s["config"] == line[1] && s["method"] == method)
                .map(|s| num(&s["optimality_gap"]))
                .filter(|g| g.is_finite())
                .collect();
            let want = med(gaps);
            let shown: f64 = line[2].trim_end_matches('%').parse().unwrap();
            assert!(shown_with_4_digits(shown, 100.0 * want), "{method} {}: {shown} vs {want}", line[1]);
            assert!(want >= prev, "{method}: not ranked by gap");
            prev = want;
        }
    }
    // Only the best configuration of each method is detailed.
    let detailed = report.matches("\n### g").count();
    assert!(detailed <= 4 * 3, "{detailed} detailed configuration headings");
    assert!(report.contains("Holm p"));
    cleanup(&dir);
}

#[test]
fn harmonic_as_one_job_per_cost_configuration_is_shown_beside_every_hapf_configuration() {
    let (dir, _) = make_dir_with("harmonic-per-cost", false, &Layout { harmonic_per_cost: true, ..Layout::two_grids() });
    write_reports_with(&dir, &[hapf_config(11)]).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    let runs = read_raw(&dir.join("runs.csv"));
    for grid in [11, 15] {
        let t = table_after(&report, "## Results in the layout of thesis Table 5.1", &hapf_config(grid));
        let col = t[0].iter().position(|h| h == "cost harmonic").expect("harmonic column beside the HAPF configuration");
        for line in &t[2..] {
            let start = (line[0].parse::<usize>().unwrap() - 1).to_string();
            let costs: Vec<f64> = runs
                .iter()
                .filter(|r| r["method"] == "harmonic" && r["start_index"] == start && ok_row(r))
                .map(|r| num(&r["cost"]))
                .collect();
            assert!(shown_with_4_digits(line[col].parse().unwrap(), med(costs)), "{grid}: {line:?}");
        }
        // Paired against RRT* on the same start and seed: 4 starts x 3 seeds.
        let stats = table_after(&report, "## Paired statistics against RRT*", &hapf_config(grid));
        assert_eq!(stats.iter().find(|l| l[0] == "harmonic").expect("harmonic paired")[1], "12");
    }
    // Claims pair offline with harmonic by start and seed.
    assert!(report.contains("offline has the lower `cost` in"), "{report}");
    // In the summary, harmonic's tests are made once (its own configuration), not once per HAPF configuration.
    let sec = &report[report.find("### Paired tests against RRT*, every configuration").unwrap()..];
    let table: Vec<&str> = sec.lines().skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')).collect();
    assert_eq!(table.iter().filter(|l| l.contains("| harmonic |")).count(), 1, "{table:?}");
    cleanup(&dir);
}

/// The CSV in `<metadata class="values">` of a plot.
fn plotted_values(svg: &str) -> Vec<BTreeMap<String, String>> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let meta = doc.descendants().find(|n| n.has_tag_name("metadata") && n.attribute("class") == Some("values")).expect("values");
    let text = meta.text().unwrap().trim();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines.map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(str::to_string)).collect()).collect()
}

#[test]
fn sweep_plots_show_the_median_gap_of_summary_csv_per_axis_value() {
    let (dir, _) = make_dir_with("sweep-plot", false, &layout27(false));
    write_reports(&dir).unwrap();
    let summary = read_raw(&dir.join("summary.csv"));
    let runs = read_raw(&dir.join("runs.csv"));
    let colors: BTreeMap<&str, String> = Method::ALL
        .iter()
        .map(|m| {
            let c = hapf_report::plots::method_color(*m);
            (m.name(), format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2))
        })
        .collect();
    for axis in ["grid", "overlap", "gamma"] {
        let svg = fs::read_to_string(dir.join("plots").join(format!("sweep_{axis}.svg"))).unwrap();
        let values = plotted_values(&svg);
        assert!(!values.is_empty());
        for v in &values {
            let method = v["method"].as_str();
            let at = num(&v["value"]);
            // The configurations whose rows take this axis value (rrt_star: every start of its cost configuration).
            let configs: std::collections::BTreeSet<String> = runs
                .iter()
                .filter(|r| r["config"] != "b1_r1_u1" && num(&r[axis]) == at)
                .map(|r| r["config"].clone())
                .collect();
            let gaps: Vec<f64> = summary
                .iter()
                .filter(|s| s["method"] == method && (configs.contains(&s["config"]) || (method == "rrt_star" && s["config"] == "b1_r1_u1")))
                .map(|s| num(&s["optimality_gap"]))
                .filter(|g| g.is_finite())
                .collect();
            assert_eq!(num(&v["n"]) as usize, gaps.len(), "{axis} {method} {at}");
            let want = med(gaps);
            assert!((num(&v["median"]) - want).abs() <= 1e-12 * want.abs().max(1.0), "{axis} {method} {at}: {} vs {want}", v["median"]);
            assert!(num(&v["lo"]) <= num(&v["median"]) && num(&v["median"]) <= num(&v["hi"]));
        }
        // One marker per plotted value, higher gaps drawn higher (smaller y).
        let doc = roxmltree::Document::parse(&svg).unwrap();
        for (method, color) in &colors {
            let mut mine: Vec<f64> = values.iter().filter(|v| v["method"] == *method).map(|v| num(&v["median"])).collect();
            let ys: Vec<f64> = doc
                .descendants()
                .filter(|n| n.has_tag_name("circle") && !in_legend(*n) && n.attribute("fill") == Some(color.as_str()))
                .map(|n| num(n.attribute("cy").unwrap()))
                .collect();
            assert_eq!(ys.len(), mine.len(), "{axis} {method}: markers");
            let mut order: Vec<usize> = (0..mine.len()).collect();
            order.sort_by(|&a, &b| mine[a].total_cmp(&mine[b]));
            for w in order.windows(2) {
                assert!(ys[w[0]] >= ys[w[1]], "{axis} {method}: marker heights do not follow the gaps");
            }
            mine.clear();
        }
    }
    cleanup(&dir);
}

#[test]
fn many_starts_give_a_gap_cdf_and_a_gap_map_that_agree_with_summary_csv() {
    // 12 starts (random starts: more than 8): the thesis starts, moved a little each round.
    let dir = std::env::temp_dir().join(format!("hapf-report-test-many-starts-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let spread = |mut r: RunRow, s: usize| {
        r.start_index = s;
        (r.start_x, r.start_y) = (r.start_x + 0.2 * (s / 4) as f64, r.start_y + 0.1 * (s / 4) as f64);
        r.cost *= 1.0 + 0.03 * (s / 4) as f64;
        r
    };
    let mut rows = Vec::new();
    for &seed in &SEEDS {
        for m in [Method::Offline, Method::RrtStar] {
            rows.extend((0..12).map(|s| spread(row(m, 15, seed, s % 4), s)));
        }
    }
    rows.extend((0..12).map(|s| spread(row(Method::Optimal, 0, 0, s % 4), s)));
    write_atomic(&dir.join("runs.csv"), &runs_csv_bytes(&rows).unwrap()).unwrap();
    write_atomic(&dir.join("workspace.toml"), THESIS_SQUARE_TOML.as_bytes()).unwrap();
    write_atomic(&dir.join("sweep.toml"), sweep_copy("many", "").as_bytes()).unwrap();
    write_reports(&dir).unwrap();
    let summary = read_raw(&dir.join("summary.csv"));
    let config = hapf_config(15);
    let lines_of = |method: &str| -> Vec<&BTreeMap<String, String>> {
        summary.iter().filter(|s| s["method"] == method && (s["config"] == config || (method == "rrt_star" && s["config"] == "b1_r1_u1"))).collect()
    };
    let cdf = fs::read_to_string(dir.join("plots").join(format!("gap_cdf_{config}.svg"))).unwrap();
    let values = plotted_values(&cdf);
    for method in ["offline", "rrt_star"] {
        let lines = lines_of(method);
        assert_eq!(lines.len(), 12);
        let mut gaps: Vec<f64> = lines.iter().map(|s| num(&s["optimality_gap"])).collect();
        gaps.sort_by(f64::total_cmp);
        let shown: Vec<(f64, f64)> = values.iter().filter(|v| v["method"] == method).map(|v| (num(&v["gap"]), num(&v["fraction"]))).collect();
        assert_eq!(shown.len(), 12, "{method}");
        for (i, (g, f)) in shown.iter().enumerate() {
            assert_eq!(*g, gaps[i], "{method}: ECDF step {i}");
            assert_eq!(*f, (i + 1) as f64 / 12.0);
        }
    }
    // The gap axis is logarithmic: each ECDF step of rrt_star (a solid line)
    // sits where log10(gap) falls between the outermost tick labels, gaps
    // below the floor (the first tick) at the floor.
    let doc = roxmltree::Document::parse(&cdf).unwrap();
    let ticks: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text") && !in_legend(*n))
        .filter_map(|n| {
            let t = n.text()?.trim();
            let v: f64 = t.trim_start_matches('≤').strip_suffix('%')?.parse().ok()?;
            Some((v / 100.0, num(n.attribute("x")?)))
        })
        .collect();
    assert!(ticks.len() >= 2, "gap ticks: {ticks:?}");
    let ((g0, x0), (g1, x1)) = (ticks[0], ticks[ticks.len() - 1]);
    assert!(g1 >= 10.0 * g0 && x1 > x0, "ticks a decade or more apart, left to right: {ticks:?}");
    let px = |g: f64| x0 + (g.max(g0).log10() - g0.log10()) / (g1.log10() - g0.log10()) * (x1 - x0);
    let rrt = hapf_report::plots::method_color(Method::RrtStar);
    let rrt = format!("#{:02X}{:02X}{:02X}", rrt.0, rrt.1, rrt.2);
    let line = doc.descendants().find(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(rrt.as_str())).expect("rrt_star ECDF");
    let pts = points_of(line.attribute("points").unwrap());
    let mut step_x: Vec<f64> = pts[1..pts.len() - 1].iter().map(|p| p.0).collect();
    step_x.dedup();
    let mut gaps: Vec<f64> = lines_of("rrt_star").iter().map(|s| num(&s["optimality_gap"])).collect();
    gaps.sort_by(f64::total_cmp);
    let want: Vec<f64> = gaps.iter().map(|g| px(*g)).collect();
    let near = |a: &[f64], x: f64| a.iter().any(|w| (x - w).abs() <= 1.5);
    for x in &step_x {
        assert!(near(&want, *x), "an ECDF step at x = {x} where the log axis puts no gap: {want:?}");
    }
    for w in &want {
        assert!(near(&step_x, *w), "no ECDF step where the log axis puts a gap, x = {w}: {step_x:?}");
    }
    let map = fs::read_to_string(dir.join("plots").join(format!("gap_map_{config}.svg"))).unwrap();
    for v in plotted_values(&map) {
        let line = lines_of(&v["method"])
            .into_iter()
            .find(|s| num(&s["start_x"]) == num(&v["x"]) && num(&s["start_y"]) == num(&v["y"]))
            .expect("a start of summary.csv");
        assert_eq!(num(&v["gap"]), num(&line["optimality_gap"]));
    }
    // Per-start figures stay at 8 however many starts there are.
    let anytime = fs::read_dir(dir.join("plots")).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("anytime_")).count();
    assert!(anytime <= 8, "{anytime} anytime figures");
    cleanup(&dir);
}

/// A sweep folder (runs.csv, workspace, sweep.toml; no side files) with `n`
/// starts: the thesis starts moved a little each round of four, each run's
/// cost scaled by its own pseudo-noise (so every start has its own gap), one
/// HAPF configuration (harmonic, offline, ceiling) against RRT* and the
/// optimum, three seeds; offline never reaches the starts (indices) `misses` picks.
fn many_starts_dir(name: &str, n: usize, misses: fn(usize) -> bool) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hapf-report-test-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let spread = |mut r: RunRow, s: usize| {
        let round = ((s / 4) % 12) as f64;
        r.start_index = s;
        (r.start_x, r.start_y) = (r.start_x + 0.2 * round, r.start_y + 0.1 * round);
        if r.method != Method::Optimal {
            r.cost *= 1.0 + 0.5 * noise(s as u64, r.seed, r.method as u64);
        }
        if r.method == Method::Offline && misses(s) {
            r.reached = false;
            r.reason = "stalled".into();
        }
        r
    };
    let mut rows = Vec::new();
    for &seed in &SEEDS {
        for m in [Method::Harmonic, Method::Offline, Method::Ceiling, Method::RrtStar] {
            rows.extend((0..n).map(|s| spread(row(m, 15, seed, s % 4), s)));
        }
    }
    rows.extend((0..n).map(|s| spread(row(Method::Optimal, 0, 0, s % 4), s)));
    write_atomic(&dir.join("runs.csv"), &runs_csv_bytes(&rows).unwrap()).unwrap();
    write_atomic(&dir.join("workspace.toml"), THESIS_SQUARE_TOML.as_bytes()).unwrap();
    write_atomic(&dir.join("sweep.toml"), sweep_copy(name, "").as_bytes()).unwrap();
    dir
}

#[test]
fn with_many_starts_report_md_stays_small_and_does_not_grow_with_the_starts() {
    let size = |n: usize| {
        // Offline misses a start in four: 30 unreached rows with 40 starts, 150 with 200.
        let dir = many_starts_dir(&format!("size{n}"), n, |s| s % 4 == 1);
        write_reports(&dir).unwrap();
        let report = fs::read_to_string(dir.join("report.md")).unwrap();
        // Every figure drawn is linked.
        for f in fs::read_dir(dir.join("plots")).unwrap() {
            let name = f.unwrap().file_name().to_string_lossy().to_string();
            assert!(report.contains(&format!("(plots/{name})")), "{name} is not linked from report.md");
        }
        cleanup(&dir);
        report
    };
    let (r40, r200) = (size(40), size(200));
    assert!(r40.len() < 30_000, "report.md with 40 starts is {} bytes", r40.len());
    let growth = (r200.len() as f64 - r40.len() as f64) * 100.0 / 160.0;
    assert!(growth < 400.0, "report.md grows {growth:.0} bytes per 100 starts ({} -> {} bytes)", r40.len(), r200.len());
    // Not one line per start in any table: no table has as many lines as there are starts.
    let longest = r200.split("\n\n").filter(|b| b.starts_with('|')).map(|b| b.lines().count()).max().unwrap_or(0);
    assert!(longest < 40, "a table of {longest} lines");
}

/// The first table under `heading` and then `### config`, without its header lines.
fn body_after(report: &str, heading: &str, config: &str) -> Vec<Vec<String>> {
    table_after(report, heading, config).into_iter().skip(2).collect()
}

#[test]
fn many_start_tables_show_the_quantiles_and_worst_starts_of_summary_csv() {
    let dir = many_starts_dir("many-tables", 40, |s| s == 5);
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    let summary = read_raw(&dir.join("summary.csv"));
    let config = hapf_config(15);
    // A method's own lines in the configuration, or its partner lines (one set per cost configuration).
    let lines_of = |method: &str| -> Vec<&BTreeMap<String, String>> {
        let own: Vec<_> = summary.iter().filter(|s| s["method"] == method && s["config"] == config).collect();
        if !own.is_empty() {
            return own;
        }
        summary.iter().filter(|s| s["method"] == method && s["config"] == "b1_r1_u1").collect()
    };
    // A start no seed reached has an unbounded gap.
    let gap = |s: &BTreeMap<String, String>| if num(&s["n_success"]) == 0.0 { f64::INFINITY } else { num(&s["optimality_gap"]) };
    let gaps = body_after(&report, "## Optimality gap", &config);
    assert_eq!(gaps.len(), 4, "one line per method but optimal: {gaps:?}");
    for line in &gaps {
        let mine = lines_of(&line[0]);
        let mut g: Vec<(f64, usize)> = mine.iter().map(|s| (gap(s), num(&s["start_index"]) as usize)).collect();
        assert_eq!(line[1].parse::<usize>().unwrap(), g.len(), "{line:?}");
        assert_eq!(line[2].parse::<usize>().unwrap(), g.iter().filter(|x| x.0.is_infinite()).count(), "{line:?}");
        // The median (type 7: the mean of the 20th and 21st of 40, neither unbounded here).
        g.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let want = 0.5 * (g[19].0 + g[20].0);
        let shown: f64 = line[5].trim_end_matches('%').parse().unwrap();
        assert!(shown_with_4_digits(shown, 100.0 * want), "{}: median gap {shown} vs {want}", line[0]);
        // The worst starts, largest gap first, by index from 1.
        let worst: Vec<String> = g.iter().rev().take(3).map(|x| format!("#{} ", x.1 + 1)).collect();
        let named: Vec<&str> = line[8].split("; ").collect();
        assert_eq!(named.len(), 3, "{line:?}");
        for (n, w) in named.iter().zip(&worst) {
            assert!(n.starts_with(w.as_str()), "{}: worst starts {named:?}, want {worst:?}", line[0]);
        }
    }
    let offline = gaps.iter().find(|l| l[0] == "offline").unwrap();
    assert_eq!(offline[2], "1");
    assert!(offline[8].starts_with("#6 ") && offline[8].contains(": ∞"), "{offline:?}");
    // Table 5.1 over starts: the starts every seed reached, and the median run time over starts.
    let t51 = body_after(&report, "## Results in the layout of thesis Table 5.1", &config);
    for line in &t51 {
        let mine = lines_of(&line[0]);
        let all = mine.iter().filter(|s| s["n_success"] == s["n"]).count();
        assert_eq!(line[2].parse::<usize>().unwrap(), all, "{line:?}");
        let want = med(mine.iter().map(|s| num(&s["plan_s_median"])).collect());
        assert!(shown_with_4_digits(line[4].parse().unwrap(), want), "{line:?} vs {want}");
    }
    assert_eq!(t51.iter().find(|l| l[0] == "offline").unwrap()[2], "39");
    assert!(report.contains("summary.csv has every start"), "the report names where every start is");
    cleanup(&dir);
}

#[test]
fn a_best_configuration_that_misses_the_goal_is_flagged_with_the_best_that_always_reaches_it() {
    let (dir, mut rows) = make_dir_with("reaching", false, &Layout::two_grids());
    let (g11, g15) = (config_name(11, 0.5, 1.0), config_name(15, 0.5, 1.0));
    // offline g15 (the lower gaps) never reaches start #1; offline g11 reaches every start in every seed.
    for r in rows.iter_mut().filter(|r| r.method == Method::Offline && r.setting("grid") == 15.0 && r.start_index == 0) {
        (r.reached, r.reason) = (false, "stalled".into());
    }
    let ok = rows.iter().find(|r| r.method == Method::Offline && r.config == g11 && r.start_index == 1 && r.seed == 1).unwrap().clone();
    for r in rows.iter_mut().filter(|r| r.method == Method::Offline && r.config == g11 && r.status != Status::Ok) {
        *r = RunRow { seed: r.seed, job: r.job.clone(), ..ok.clone() };
    }
    write_atomic(&dir.join("runs.csv"), &runs_csv_bytes(&rows).unwrap()).unwrap();
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    let best = report.lines().find(|l| l.starts_with("- **offline**: ")).expect("offline's best line");
    assert!(best.starts_with(&format!("- **offline**: {g15} (")), "{best}");
    assert!(
        best.contains(&format!("It misses the goal in 25.00% of its runs; the best configuration that reaches it in every run is {g11} (rank 2")),
        "{best}"
    );
    // Against the runner-up: the starts both reached, and where the best has the lower gap (from summary.csv).
    let summary = read_raw(&dir.join("summary.csv"));
    let gap = |c: &str, k: usize| {
        summary
            .iter()
            .find(|s| s["method"] == "offline" && s["config"] == c && s["start_index"] == k.to_string() && s["n_success"] != "0")
            .map(|s| num(&s["optimality_gap"]))
    };
    let both: Vec<(f64, f64)> = (0..4).filter_map(|k| Some((gap(&g15, k)?, gap(&g11, k)?))).collect();
    let lower = both.iter().filter(|(a, b)| a < b).count();
    assert_eq!(both.len(), 3);
    assert!(best.contains(&format!("runner-up {g11} (")), "{best}");
    assert!(best.contains(&format!("the best's gap is lower at {lower} of 3 starts both reached (paired Wilcoxon p = ")), "{best}");
    assert!(best.contains("with fewer than 6 starts no p below 0.05 is possible"), "{best}");
    // The main effect of grid shows the reach rate beside the median gap.
    let sec = &report[report.find("#### grid\n").expect("grid main effect")..];
    let cells = |v: &str| sec.lines().find(|l| l.starts_with(&format!("| {v} |"))).unwrap().split('|').map(str::trim).collect::<Vec<_>>().join("|");
    assert!(cells("11").contains("(100.0%)") && cells("15").contains("(75.00%)"), "{}\n{}", cells("11"), cells("15"));
    cleanup(&dir);
}

/// The table under "## Why runs ended without the goal": its header cells
/// and its lines, each (method, rows, ended, counts by kind).
fn endings_table(report: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let at = report.find("## Why runs ended without the goal").expect("the endings section");
    let lines: Vec<Vec<String>> = report[at..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    (lines[0].clone(), lines[2..].to_vec())
}

#[test]
fn unreached_and_failed_rows_are_counted_per_method_by_reason_and_the_gap_note_says_what_it_checked() {
    // The texts the worker writes (algorithms/src/field/rollout.rs, baselines/),
    // with the kind each must be counted as; the last is one no kind knows.
    const REASONS: [(&str, bool, &str); 8] = [
        ("stalled at (42.3113, 51.0478), 23.388 m from the goal: |u| < 1e-6 m/s for 10 s, a false equilibrium", false, "stalled"),
        ("circling at (1, 2), 0.500 m from the goal: it moved 1e-3 m net while flying 2.0 m in the last 10 s", false, "circling"),
        ("time limit at (7.6317, 11.1033) after 3000 s, 4.916 m from the goal, moving at 1.22e-4 m/s", false, "time limit"),
        ("step budget of 20000 steps spent at (1, 2) after 12.5 s of simulated time", false, "step budget"),
        ("wall budget of 60 s spent at (1, 2) after 30 s of simulated time", false, "wall budget"),
        ("the integrator could not step on near (1, 2) at t = 0.1000 s (the map is invalid there)", true, "integrator / invalid map"),
        ("offline training failed: least squares: singular system", true, "preparation failed"),
        ("a reason no version wrote", false, "other"),
    ];
    let (dir, mut rows) = make_dir_with("endings", false, &Layout::two_grids());
    let mut want: BTreeMap<(Method, &str), usize> = BTreeMap::new();
    for (k, r) in rows.iter_mut().filter(|r| !r.method.info().baseline).enumerate() {
        let (reason, failed, kind) = REASONS[k % REASONS.len()];
        (r.reached, r.reason, r.status) = (false, reason.into(), if failed { Status::Failed } else { Status::Ok });
        *want.entry((r.method, kind)).or_default() += 1;
    }
    // A reached row with a remark did not end; a timeout row did, whatever its text.
    let mut rrt: Vec<&mut RunRow> = rows.iter_mut().filter(|r| r.method == Method::RrtStar).collect();
    let [first, second, ..] = &mut rrt[..] else { panic!("RRT* rows") };
    first.reason = "the path touches an obstacle or the boundary (min clearance 0e0)".into();
    (second.status, second.reason) = (Status::Timeout, "exceeded the 3600 s job time limit on 3 attempts; gave up".into());
    *want.entry((Method::RrtStar, "job timeout")).or_default() += 1;
    write_atomic(&dir.join("runs.csv"), &runs_csv_bytes(&rows).unwrap()).unwrap();
    write_reports(&dir).unwrap();
    let report = fs::read_to_string(dir.join("report.md")).unwrap();

    let (head, lines) = endings_table(&report);
    assert_eq!(&head[..3], ["method", "rows", "ended"]);
    let mut got: BTreeMap<(Method, &str), usize> = BTreeMap::new();
    for line in &lines {
        let m = Method::parse(&line[0]).unwrap();
        let mine = rows.iter().filter(|r| r.method == m).count();
        assert_eq!(line[1], mine.to_string(), "{}: its rows", line[0]);
        let ended: usize = line[3..].iter().filter(|c| *c != "·").map(|c| c.parse::<usize>().unwrap()).sum();
        assert_eq!(line[2], ended.to_string(), "{}: ended = the sum of its kinds", line[0]);
        for (kind, cell) in head[3..].iter().zip(&line[3..]) {
            if cell != "·" {
                let kind = REASONS.iter().map(|r| r.2).chain(["job timeout"]).find(|k| k == kind).expect("a known column");
                got.insert((m, kind), cell.parse().unwrap());
            }
        }
    }
    assert_eq!(got, want, "counts per method and kind");
    assert!(!lines.iter().any(|l| l[0] == Method::optimum().name()), "the optimum reached everywhere: no line");
    // The sweep summary's note says what it checked instead of guessing.
    assert!(!report.contains("did `optimal` run"), "the old guess is gone");
    let n_rrt = rows.iter().filter(|r| r.method == Method::RrtStar).count();
    for part in ["No method under test has a configuration with a finite median optimality gap", "gave J* for 4 of 4 problems", &format!("rrt_star {} of {n_rrt}", n_rrt - 1), "harmonic 0 of"] {
        assert!(report.contains(part), "the note lacks `{part}`");
    }
    // Every row reached: no section.
    let (dir2, _) = make_dir_with("endings-none", false, &Layout::two_grids());
    let all_ok: Vec<RunRow> = read_runs_of(&dir2).into_iter().map(|mut r| { (r.reached, r.status) = (true, Status::Ok); r }).collect();
    write_atomic(&dir2.join("runs.csv"), &runs_csv_bytes(&all_ok).unwrap()).unwrap();
    write_reports(&dir2).unwrap();
    assert!(!fs::read_to_string(dir2.join("report.md")).unwrap().contains("## Why runs ended"));
    cleanup(&dir);
    cleanup(&dir2);
}

fn read_runs_of(dir: &Path) -> Vec<RunRow> {
    hapf_report::output::read_runs(&dir.join("runs.csv"), false).unwrap()
}
