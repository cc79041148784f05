//! The harmonic map at scale (issue 28, DESIGN.md section 16): build time,
//! peak memory, GMRES iterations, and the map's validity (|q| < 1 and
//! det J_q > 0 by `HarmonicMap::eval`) at points a distance d from every
//! disk, on seeded random disk fields or OMPL's circles.
//!
//! One map per process, so that the peak RSS (VmHWM, printed at the end) is
//! that map's:
//!
//! ```text
//! cargo run --release -p hapf-algorithms --example map_scaling -- \
//!     random SEED SIDE DISKS GAP  D_MM  [uniform N | feature N FRACTION] [auto|dense|iterative]
//! cargo run --release -p hapf-algorithms --example map_scaling -- \
//!     ompl FILE D_MM [uniform N | feature N FRACTION] [auto|dense|iterative]
//! ```
//!
//! `random` is `hapf_proto::fixtures::random_disk_field(SEED, SIDE, DISKS,
//! GAP)`: disks of radius in [0.25, 0.6] m, pairwise gaps and wall
//! clearances at least GAP (rejection sampling, seeded). `ompl` reads lines `id x y r` after two header lines, bounds the
//! disks' bounding box grown by 1 m. Output: one line of `key=value`.

use hapf_proto::job::{MapParams, MapSolver, PanelRule};
use hapf_proto::workspace::{Obstacle, Workspace};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use std::time::Instant;

fn ompl(path: &str) -> (Vec<([f64; 2], f64)>, [f64; 4]) {
    let text = std::fs::read_to_string(path).expect("the OMPL file");
    let disks: Vec<([f64; 2], f64)> = text
        .lines()
        .skip(2)
        .filter_map(|l| {
            let v: Vec<f64> = l.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            (v.len() >= 4).then(|| ([v[1], v[2]], v[3]))
        })
        .collect();
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for (c, r) in &disks {
        b = [b[0].min(c[0] - r), b[1].min(c[1] - r), b[2].max(c[0] + r), b[3].max(c[1] + r)];
    }
    (disks, [b[0] - 1.0, b[1] - 1.0, b[2] + 1.0, b[3] + 1.0])
}

fn peak_rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize| -> f64 { args[i].parse().unwrap_or_else(|_| panic!("argument {i}: a number, got {}", args[i])) };
    let (ws, d, rest) = match args[0].as_str() {
        "random" => {
            let ws = hapf_proto::fixtures::random_disk_field(num(1) as u64, num(2), num(3) as usize, num(4))
                .expect("the disks fit");
            (ws, num(5) * 1e-3, 6)
        }
        "ompl" => {
            let (disks, [x0, y0, x1, y1]) = ompl(&args[1]);
            let obstacles = disks.iter().map(|&(center, radius)| Obstacle::Disk { center, radius }).collect();
            let boundary = vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
            (Workspace::new("ompl".into(), boundary, obstacles, "map_scaling").expect("a valid field"), num(2) * 1e-3, 3)
        }
        other => panic!("unknown field {other}"),
    };
    let disks: Vec<([f64; 2], f64)> = ws
        .obstacles
        .iter()
        .filter_map(|o| match o {
            Obstacle::Disk { center, radius } => Some((*center, *radius)),
            Obstacle::Polygon { .. } => None,
        })
        .collect();
    let mut params = MapParams::DEFAULT;
    let mut i = rest;
    while i < args.len() {
        match args[i].as_str() {
            "uniform" => {
                params.panels = PanelRule::Uniform;
                params.boundary_panels = num(i + 1) as usize;
                i += 2;
            }
            "feature" => {
                params.panels = PanelRule::Feature;
                params.boundary_panels = num(i + 1) as usize;
                params.feature_fraction = num(i + 2);
                i += 3;
            }
            "series" | "panels" => {
                params.disks = hapf_proto::job::DiskRule::parse(&args[i]).expect("a disk rule");
                i += 1;
            }
            "auto" | "dense" | "iterative" => {
                params.solver = match args[i].as_str() {
                    "auto" => MapSolver::Auto,
                    "dense" => MapSolver::Dense,
                    _ => MapSolver::Iterative,
                };
                i += 1;
            }
            other => panic!("unknown option {other}"),
        }
    }
    let t = Instant::now();
    let built = HarmonicMap::build(&ws, &params);
    let seconds = t.elapsed().as_secs_f64();
    let map = match built {
        Ok(m) => m,
        Err(e) => {
            println!("error=\"{e}\" seconds={seconds:.3} peak_rss_mb={:.0}", peak_rss_mb());
            return;
        }
    };
    let min_gap = disks
        .iter()
        .enumerate()
        .flat_map(|(i, a)| disks[i + 1..].iter().map(move |b| (a.0[0] - b.0[0]).hypot(a.0[1] - b.0[1]) - a.1 - b.1))
        .fold(f64::INFINITY, f64::min);
    // 256 points at distance d around every disk; MAP_SCALING_SHOW=1
    // lists the invalid ones with |q| and det J_q.
    let (invalid, total) = map.invalid_near_disks(d, 256);
    if std::env::var_os("MAP_SCALING_SHOW").is_some() {
        for p in &invalid {
            let (q, j) = map.eval(*p);
            eprintln!("invalid at ({:.4}, {:.4}): |q| = {:.6}, det J = {:.3e}", p.x, p.y, q.norm(), j.determinant());
        }
    }
    let valid = total - invalid.len();
    let its = map.solver_iterations().map_or("dense".to_string(), |[a, b]| format!("{a},{b}"));
    println!(
        "disks={} min_gap={min_gap:.4} panels={} unknowns={} seconds={seconds:.3} iterations={its} peak_rss_mb={:.0} \
         valid_at_{:.0}mm={:.4} shortest_panel_mm={:.3} longest_panel_mm={:.1} series_terms={} max_order={} \
         circle_error={:.1e}",
        disks.len(),
        map.panel_count(),
        map.panel_count() + disks.len() + map.series_orders().iter().map(|p| 2 * p).sum::<usize>(),
        peak_rss_mb(),
        d * 1e3,
        valid as f64 / total.max(1) as f64,
        map.shortest_panel_length() * 1e3,
        map.panel_length() * 1e3,
        map.series_orders().iter().sum::<usize>(),
        map.series_orders().iter().max().unwrap_or(&0),
        map.circle_error(),
    );
}
