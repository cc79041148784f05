//! Resource limits (issue 14): an up-front estimate of each job's peak
//! memory, and the check that refuses a sweep whose jobs would not fit.
//!
//! Why up front: a job too large for the host used to abort its process
//! ("memory allocation of 32000000000 bytes failed", exit 134), or run
//! until killed, after the output folder was written to. The sizes that
//! matter are all known from the job alone (panel count, samples × basis,
//! grid nodes, tree nodes), so validation can refuse such a sweep with
//! exit 2, naming the field to change, before anything is written.
//!
//! The model. A job's planners run one after the other or share their big
//! structures (the thesis methods share the map and the training), so the
//! job's peak is
//!
//!   peak(job) = [`PROCESS_BASE`] + max over planners p of peak(p),
//!
//! and a planner's peak is its largest phase (map build, training, rollouts,
//! fast marching, tree growth), each phase the bytes alive at its high point.
//! Each method's module lists its planner's phases (`MethodSpec::phases`)
//! from the helpers of [`phases`]. Every helper states its formula and
//! where in the worker the memory is allocated.
//!
//! It is an estimate of the peak resident set, not a bound: the worker also
//! holds to the limit with RLIMIT_AS (`worker/main.rs`), so an estimate that
//! is wrong fails one job and not the host.


pub mod phases;

use crate::error::InputError;
use crate::job::Job;
pub use phases::{panel_count, JobSizes, Phase};

/// A job's estimated peak memory: the largest phase of any of its planners.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The phase at the peak (None for a job without planners).
    pub peak: Option<Phase>,
    /// [`PROCESS_BASE`] plus the peak phase's bytes.
    pub bytes: u64,
}

/// What the phases need to know of `job`.
pub fn sizes(job: &Job) -> JobSizes<'_> {
    JobSizes { workspace: &job.workspace, starts: job.starts.len(), map: job.map, objective: job.objective }
}

/// The phases of one planner of `job`, from its method's module.
pub fn planner_phases(job: &Job, planner: &crate::methods::Planner) -> Vec<Phase> {
    planner.phases(&sizes(job))
}

/// The job's estimated run time on one core [s]: the sum of its planners'
/// phases. Rough (see [`Phase::seconds`]); `run` hands out jobs in
/// decreasing order of it, so that the sweep does not end waiting on one
/// long job that started last.
pub fn work_seconds(job: &Job) -> f64 {
    job.methods.iter().flat_map(|p| planner_phases(job, p)).map(|p| p.seconds).sum()
}

/// The indices of `jobs`, the longest first by [`work_seconds`], ties in
/// the given order: the order in which `run` and `plan` hand jobs out.
pub fn longest_first<J: std::borrow::Borrow<Job>>(jobs: &[J]) -> Vec<usize> {
    let work: Vec<f64> = jobs.iter().map(|j| work_seconds(j.borrow())).collect();
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| work[b].total_cmp(&work[a]).then(a.cmp(&b)));
    order
}

/// The job's estimated peak: [`PROCESS_BASE`] plus its largest phase.
pub fn estimate(job: &Job) -> Estimate {
    let peak = job
        .methods
        .iter()
        .flat_map(|p| planner_phases(job, p))
        .max_by(|a, b| a.bytes.total_cmp(&b.bytes));
    let bytes = phases::PROCESS_BASE + peak.as_ref().map_or(0.0, |p| p.bytes);
    // `as` saturates: an estimate beyond u64 is u64::MAX, still refused.
    Estimate { peak, bytes: bytes as u64 }
}

/// "16 GB", "1.5 GB", "300 MB", "64 TB": decimal units, three significant digits.
pub fn fmt_bytes(b: u64) -> String {
    let x = b as f64;
    let units = [(1e15, "PB"), (1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")];
    for (scale, unit) in units {
        if x >= scale {
            let v = x / scale;
            return if v >= 100.0 { format!("{v:.0} {unit}") } else if v >= 10.0 { format!("{v:.1} {unit}") } else { format!("{v:.2} {unit}") };
        }
    }
    format!("{b} bytes")
}

/// Parses a memory size: a whole number of bytes, or a number with a unit
/// ("12 GB", "512MB", "1.5 GiB"; kB/MB/GB/TB are powers of 1000, KiB/MiB/
/// GiB/TiB of 1024, case-insensitive, "B" optional).
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim().to_ascii_lowercase());
    let value: f64 = num.parse().map_err(|_| format!("`{s}` is not a size such as \"12 GB\" or a number of bytes"))?;
    let scale = match unit.as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "m" | "mb" => 1e6,
        "g" | "gb" => 1e9,
        "t" | "tb" => 1e12,
        "kib" => 1024.0,
        "mib" => 1024.0 * 1024.0,
        "gib" => 1024.0 * 1024.0 * 1024.0,
        "tib" => 1024.0f64.powi(4),
        _ => return Err(format!("`{s}`: unknown unit `{unit}` (use B, kB, MB, GB, TB, KiB, MiB, GiB or TiB)")),
    };
    let bytes = value * scale;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("`{s}` must be at least 1 byte and below 18 EB"));
    }
    Ok(bytes as u64)
}

/// Physical memory from /proc/meminfo (MemTotal), None where it cannot be read.
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

/// MemTotal of a /proc/meminfo text, in bytes.
fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// The default `[service].max_job_memory`: half of physical memory, so
/// that a job never takes the host; 4 GB where physical memory is unknown.
pub fn default_max_job_memory() -> u64 {
    physical_memory().map_or(4_000_000_000, |m| m / 2)
}

/// Jobs listed one by one in a refusal; the rest are counted.
const LISTED: usize = 8;

/// Refuses the sweep when any job's estimate exceeds `limit` (bytes): the
/// whole sweep, before anything is written. The error names the sweep
/// `file`, the field that sets the largest job's size, every job that does
/// not fit with its estimate and the phase at its peak, the limit, the jobs
/// that would fit (they do not run either), and how to raise the limit, or,
/// when the largest job would not fit even in `host` (physical memory, when
/// known), that only smaller sizes help.
pub fn check_jobs(file: &str, jobs: &[Job], limit: u64, host: Option<u64>) -> Result<(), InputError> {
    let estimates: Vec<(&Job, Estimate)> = jobs.iter().map(|j| (j, estimate(j))).collect();
    let mut over: Vec<&(&Job, Estimate)> = estimates.iter().filter(|(_, e)| e.bytes > limit).collect();
    if over.is_empty() {
        return Ok(());
    }
    over.sort_by_key(|o| std::cmp::Reverse(o.1.bytes));
    let field = over[0].1.peak.as_ref().map_or("", |p| p.field);
    let mut lines = Vec::new();
    for (job, e) in over.iter().take(LISTED) {
        let what = e.peak.as_ref().map_or(String::new(), |p| format!(", at {} (set by {})", p.what, p.field));
        lines.push(format!("  job {} ({}): estimate {}{what}", job.id, job.config, fmt_bytes(e.bytes)));
    }
    if over.len() > LISTED {
        lines.push(format!("  and {} more", over.len() - LISTED));
    }
    let fit: Vec<&(&Job, Estimate)> = estimates.iter().filter(|(_, e)| e.bytes <= limit).collect();
    if let Some((job, e)) = fit.iter().max_by_key(|(_, e)| e.bytes) {
        lines.push(format!(
            "  {} job{} would fit (largest: {} ({}), estimate {}), but the sweep is refused whole",
            fit.len(),
            if fit.len() == 1 { "" } else { "s" },
            job.id,
            job.config,
            fmt_bytes(e.bytes)
        ));
    }
    let largest = over[0].1.bytes;
    let host_text = host.map_or(String::new(), |h| format!(" ({} of physical memory here)", fmt_bytes(h)));
    let advice = if host.is_some_and(|h| largest > h) {
        format!("No limit makes the largest job fit this host{host_text}: lower the sizes named above")
    } else {
        format!(
            "Lower the sizes named above, or raise the limit in the sweep file, e.g. `[service] max_job_memory = \"{}\"` \
             (the default is half of physical memory{host_text})",
            fmt_bytes(largest.saturating_add(largest / 4))
        )
    };
    Err(InputError::new(
        file,
        field,
        format!(
            "{} of {} jobs would need more memory than [service].max_job_memory = {} ({} bytes):\n{}\n{advice}; nothing was run or written",
            over.len(),
            jobs.len(),
            fmt_bytes(limit),
            limit,
            lines.join("\n"),
        ),
    ))
}

/// The environment variable by which `coordinator run` gives each worker
/// its address-space cap [bytes]; `worker/main.rs` sets RLIMIT_AS to it
/// before anything else.
pub const WORKER_ADDRESS_SPACE_ENV: &str = "HAPF_WORKER_ADDRESS_SPACE";

/// The exit status of a worker whose allocation failed (`worker/main.rs`'s
/// allocator exits with it instead of aborting), so that the coordinator
/// can tell "out of memory" from any other death (a SIGABRT may be
/// anything). Not one of the worker's other statuses (0-3, 101 for a panic).
pub const OUT_OF_MEMORY_EXIT: i32 = 86;

/// Address space a worker reserves without using it, before its first job:
/// measured VmPeak of a worker on a tiny job is 88 MB + 68 MB per rayon
/// thread (glibc's 64 MB malloc arena per thread, its stack, iceoryx2's
/// mappings); the allowance is 128 MB + 80 MB per thread.
pub fn worker_reserved_address_space(threads: usize) -> u64 {
    128_000_000 + 80_000_000 * threads as u64
}

/// A worker's RLIMIT_AS: the job budget plus what the process reserves
/// anyway. RLIMIT_AS counts virtual memory, while the estimate and the
/// budget are resident memory, so without the allowance an idle worker
/// would already be near a small limit.
pub fn worker_address_space(max_job_memory: u64, threads: usize) -> u64 {
    max_job_memory.saturating_add(worker_reserved_address_space(threads))
}

/// [`check_jobs`] for a sweep file's jobs at its `[service].max_job_memory`,
/// on this host: the one call `plan` and `run` make after expansion, before
/// the output folder is touched. (It takes the file and the limit, not the
/// sweep, so that this module stays below the sweep parser, which uses its
/// size parsing.)
pub fn check_sweep(file: &std::path::Path, max_job_memory: u64, jobs: &[Job]) -> Result<(), InputError> {
    check_jobs(&file.display().to_string(), jobs, max_job_memory, physical_memory())
}

#[cfg(test)]
mod tests {
    use super::*;
    use super::phases::{map_build, PROCESS_BASE, MAP_BYTES_PER_PANEL};
    use crate::job::{HapfParams, MapParams, MapSolver, Planner};
    use crate::fixtures::{thesis_job, thesis_job_with};
    use crate::job::{Method, OptimalParams, RrtParams};

    #[test]
    fn panel_count_of_the_thesis_square_matches_its_closed_form() {
        // 800 outer panels + 4 graded corners x 12; disks r = 1, 0.8, 1 at
        // L = 0.05 give ceil(2πr/L) = 126, 101, 126 sides of one panel each
        // (2r tan(π/n) < L).
        let ws = crate::fixtures::thesis_workspace();
        assert_eq!(panel_count(&ws, &MapParams::uniform(800)), 800 + 48 + 126 + 101 + 126);
        // Coarse panels: the disks' minimum of 8 sides applies at n = 16
        // (L = 2.5 m): each side 2 tan(π/8) = 0.83 m is one panel.
        assert_eq!(panel_count(&ws, &MapParams::uniform(16)), 16 + 48 + 3 * 8);
    }

    #[test]
    fn the_feature_rule_is_bounded_by_its_lipschitz_pieces() {
        // Under "feature" the count is at least the uniform one, and at most
        // 64x it (h ≥ L/64) plus the grading and the disks' rounding.
        let ws = crate::fixtures::thesis_workspace();
        let uniform = panel_count(&ws, &MapParams::uniform(800));
        let feature = panel_count(&ws, &MapParams { panels: crate::job::PanelRule::Feature, disks: crate::job::DiskRule::Panels, ..MapParams::DEFAULT });
        assert!(feature >= uniform && feature < 3 * uniform, "{feature} vs {uniform}");
        // A finer fraction never gives fewer panels.
        let finer = panel_count(&ws, &MapParams { feature_fraction: 0.05, panels: crate::job::PanelRule::Feature, disks: crate::job::DiskRule::Panels, ..MapParams::DEFAULT });
        assert!(finer >= feature, "{finer} vs {feature}");
    }

    #[test]
    fn map_build_follows_the_solver() {
        let mut job = thesis_job(vec![Method::Harmonic]);
        job.map.solver = MapSolver::Iterative;
        let s = (1201 + 3) as f64;
        let p = map_build(&sizes(&job));
        assert_eq!(p.bytes, s * super::phases::ITERATIVE_BYTES_PER_UNKNOWN + 1201.0 * MAP_BYTES_PER_PANEL);
        // Auto: dense up to the limit, then linear in the unknowns.
        job.map.solver = MapSolver::Auto;
        assert!(map_build(&sizes(&job)).what.contains("LU"));
        job.map.boundary_panels = 8000;
        let big = map_build(&sizes(&job));
        assert!(big.what.contains("GMRES") && big.bytes < 1e9, "{big:?}");
    }

    #[test]
    fn map_build_is_two_dense_copies_of_the_panel_system() {
        let job = thesis_job(vec![Method::Harmonic]);
        let s = (1201 + 3) as f64;
        let p = map_build(&sizes(&job));
        assert_eq!(p.bytes, 2.0 * s * s * 8.0 + 1201.0 * MAP_BYTES_PER_PANEL);
        assert_eq!(p.field, "[map].boundary_panels");
    }

    #[test]
    fn under_feature_panels_the_map_estimate_names_the_panel_rule() {
        // Feature panels follow every corner (an imported grid map has one
        // every few cells), so there the count is theirs, not
        // boundary_panels': a 10 m room whose top wall is a comb of 40
        // teeth 0.15 m wide and 1 m deep (a corner every 0.05-0.15 m).
        let mut b = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        for i in (0..40).rev() {
            let x = 0.25 * i as f64;
            b.extend([[x + 0.2, 10.0], [x + 0.2, 9.0], [x + 0.05, 9.0], [x + 0.05, 10.0]]);
        }
        let mut job = thesis_job(vec![Method::Harmonic]);
        job.workspace = crate::workspace::Workspace::new("comb".into(), b, vec![], "test").unwrap();
        job.map.panels = crate::job::PanelRule::Feature;
        job.map.disks = crate::job::DiskRule::Panels;
        let (feature, uniform) = (panel_count(&job.workspace, &job.map), panel_count(&job.workspace, &MapParams::uniform(800)));
        assert!(feature > 3 * uniform, "{feature} vs {uniform}");
        let p = map_build(&sizes(&job));
        assert!(p.field.starts_with("[map].panels = \"feature\""), "{}", p.field);
        // On the thesis square nothing is close: the feature estimate is
        // 1.1x the uniform count (its own slack), so boundary_panels sets
        // the count, at 800 and at 200,000 alike (issue 28: the default).
        let mut job = thesis_job(vec![Method::Harmonic]);
        job.map.panels = crate::job::PanelRule::Feature;
        for n in [800, 200_000] {
            job.map.boundary_panels = n;
            for disks in [crate::job::DiskRule::Panels, crate::job::DiskRule::Series] {
                job.map.disks = disks;
                let p = map_build(&sizes(&job));
                assert_eq!(p.field, "[map].boundary_panels", "{n} {disks:?}: {}", p.what);
            }
        }
    }

    #[test]
    fn the_issue_sizes_are_estimated_at_their_dominant_term() {
        // [hapf] grid = 200, samples = 50000: one N x L matrix is 16 GB (the
        // abort of issue 14); four of them are held, and five L x L = 12.8 GB
        // ones for R and its SVD: 64 + 64 GB.
        let h = HapfParams { grid: 200, samples: 50_000, ..HapfParams::DEFAULT };
        let e = estimate(&thesis_job_with(vec![Planner::Offline(h)]));
        assert!(e.bytes > 128_000_000_000 && e.bytes < 128_100_000_000, "{}", e.bytes);
        assert_eq!(e.peak.map(|p| p.field), Some("[hapf].samples"));
        // samples = 2e9 at G = 15: 4·N·225·8 bytes.
        let h = HapfParams { samples: 2_000_000_000, ..HapfParams::DEFAULT };
        assert!(estimate(&thesis_job_with(vec![Planner::Offline(h)])).bytes > 14_400_000_000_000);
        // 5e7 boundary panels: 2·(5e7)²·8 = 4e16 bytes.
        let mut j = thesis_job(vec![Method::Harmonic]);
        j.map.boundary_panels = 50_000_000;
        let e = estimate(&j);
        assert!(e.bytes as f64 > 4e16, "{}", e.bytes);
        assert_eq!(e.peak.map(|p| p.field), Some("[map].boundary_panels"));
        // 1e11 RRT* iterations from 4 starts: terabytes.
        let r = RrtParams { iterations: 100_000_000_000, time_budget_s: Some(10.0), ..RrtParams::DEFAULT };
        let e = estimate(&thesis_job_with(vec![Planner::RrtStar(r)]));
        assert!(e.bytes > 50_000_000_000_000, "{}", e.bytes);
        assert_eq!(e.peak.map(|p| p.field), Some("[rrt_star].iterations"));
    }

    #[test]
    fn estimates_grow_with_every_size_they_depend_on() {
        let base = estimate(&thesis_job(vec![Method::Offline])).bytes;
        let bigger = |h: HapfParams| estimate(&thesis_job_with(vec![Planner::Offline(h)])).bytes;
        assert!(bigger(HapfParams { samples: 8000, ..HapfParams::DEFAULT }) > base);
        assert!(bigger(HapfParams { grid: 40, ..HapfParams::DEFAULT }) > base);
        let fm = |h: f64| estimate(&thesis_job_with(vec![Planner::Optimal(OptimalParams { resolution: h, ..OptimalParams::DEFAULT })])).bytes;
        // Halving h quadruples the nodes: the grid term grows about 4x.
        let (a, b) = (fm(0.01) as f64 - PROCESS_BASE, fm(0.005) as f64 - PROCESS_BASE);
        assert!((b / a - 4.0).abs() < 0.01, "{}", b / a);
        // The thesis job's phases: one per planner, the peak the largest.
        let job = thesis_job(vec![Method::Harmonic, Method::Offline, Method::Online]);
        let all: Vec<f64> = job.methods.iter().flat_map(|p| planner_phases(&job, p)).map(|p| p.bytes).collect();
        let max = all.iter().cloned().fold(0.0, f64::max);
        assert_eq!(estimate(&job).bytes, (PROCESS_BASE + max) as u64);
    }

    #[test]
    fn sizes_parse_in_decimal_and_binary_units_and_refuse_nonsense() {
        assert_eq!(parse_bytes("12 GB"), Ok(12_000_000_000));
        assert_eq!(parse_bytes("512MB"), Ok(512_000_000));
        assert_eq!(parse_bytes("1.5 GiB"), Ok(1_610_612_736));
        assert_eq!(parse_bytes("4096"), Ok(4096));
        assert_eq!(parse_bytes("2 tb"), Ok(2_000_000_000_000));
        for bad in ["", "GB", "-1 GB", "12 parsecs", "0", "1e400", "nan GB"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
        assert_eq!(fmt_bytes(16_000_000_000), "16.0 GB");
        assert_eq!(fmt_bytes(8_000_000_000), "8.00 GB");
        assert_eq!(fmt_bytes(640_000_000_000_000), "640 TB");
    }

    #[test]
    fn meminfo_total_is_read_in_bytes() {
        assert_eq!(parse_meminfo("MemTotal:       24000000 kB\nMemFree: 1 kB\n"), Some(24_576_000_000));
        assert_eq!(parse_meminfo("MemFree: 1 kB\n"), None);
        assert!(default_max_job_memory() > 0);
    }

    #[test]
    fn a_mixed_sweep_is_refused_whole_listing_both_jobs() {
        let small = thesis_job(vec![Method::Offline]);
        let h = HapfParams { grid: 200, samples: 50_000, ..HapfParams::DEFAULT };
        let big = thesis_job_with(vec![Planner::Offline(h)]);
        let limit = 8_000_000_000;
        assert_eq!(check_jobs("s.toml", std::slice::from_ref(&small), limit, None), Ok(()));
        let e = check_jobs("s.toml", &[small.clone(), big.clone()], limit, Some(1_000_000_000_000)).unwrap_err();
        assert_eq!((e.file.as_str(), e.field.as_str()), ("s.toml", "[hapf].samples"));
        assert!(e.problem.contains("1 of 2 jobs"), "{}", e.problem);
        assert!(e.problem.contains(&big.id) && e.problem.contains(&small.id), "{}", e.problem);
        assert!(e.problem.contains("8.00 GB") && e.problem.contains("max_job_memory"), "{}", e.problem);
        assert!(e.problem.contains("refused whole"), "{}", e.problem);
        // 128 GB fits a 1 TB host: raise the limit to 1.25 x the estimate.
        assert!(e.problem.contains("max_job_memory = \"160 GB\"") && e.problem.contains("1.00 TB of physical memory"), "{}", e.problem);
        // It does not fit a 24 GB host: only smaller sizes help.
        let e = check_jobs("s.toml", &[small, big], limit, Some(24_000_000_000)).unwrap_err();
        assert!(e.problem.contains("No limit makes the largest job fit this host (24.0 GB"), "{}", e.problem);
        assert!(!e.problem.contains("e.g."), "{}", e.problem);
    }
}
