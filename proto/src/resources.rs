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
//! Each planner's phases are one match arm of [`planner_phases`]; a new
//! planner adds one arm that reuses the phase helpers below. Every helper
//! states its formula and where in the worker the memory is allocated.
//!
//! It is an estimate of the peak resident set, not a bound: the worker also
//! holds to the limit with RLIMIT_AS (`worker/main.rs`), so an estimate that
//! is wrong fails one job and not the host.

use crate::error::InputError;
use crate::job::{HapfParams, Job, OnlineInit, Planner};
use crate::workspace::{Obstacle, Workspace};

/// Bytes of an f64.
const F64: f64 = 8.0;

/// Resident memory of a worker before its first job, measured: the binary,
/// its libraries, the rayon pool and the iceoryx2 segments it has touched
/// (VmHWM of an idle `worker`, about 9 MB, rounded up).
pub const PROCESS_BASE: f64 = 10e6;

/// Retained bytes of the built map per panel: the panel arrays (6 f64) and
/// the treecode (about P/4 nodes, each with 32 complex expansion terms for
/// q_x and q_y and their derivatives: about 3 KB a node).
const MAP_BYTES_PER_PANEL: f64 = 1024.0;

/// Bytes of one rollout's buffers: the recorded path, (t, p) = 24 bytes a
/// point, for a typical 40,000 recorded points (the ODE's hard cap of
/// 500,000 steps is rarely approached; a rollout that runs long is slow
/// before it is large), and the decimated output of at most 2000 points.
const ROLLOUT_BYTES: f64 = 1e6;

/// Bytes per RRT* tree node: the tree's arrays (position 16, parent 4,
/// edge cost 8, cost 8, three child-list links 12 = 48), the bucket grid of
/// `worker/src/baselines/neighbours.rs` (a point copy 16; an entry of 24 in
/// a cell vector grown by doubling, and the cell headers: about 64; its old
/// and new cells both alive while it is rebuilt: 144 then), the edge list
/// of the result (32) and its encoded copy on the way to the coordinator
/// (32): the larger of 48 + 144 and 48 + 80 + 64, rounded up.
const RRT_BYTES_PER_NODE: f64 = 200.0;

/// Bytes per fast-marching grid node at the solver's high point: the state
/// (1), the rate (8) and the arrival times T (8), plus the heap's share and
/// rayon's collect of the rate into chunks before the final vector (3).
const FMM_BYTES_PER_NODE: f64 = 20.0;

/// Bytes per training sample besides the matrices: the sample (16), its
/// controller frame (p, f, α and the 2 x (M+1) matrix P: 64 + 16(M+1) plus
/// a vector header) and its gain vector k (8(M+1) plus a header), before
/// and after improvement.
fn sample_bytes(obstacles: usize) -> f64 {
    let m1 = (obstacles + 1) as f64;
    16.0 + 64.0 + 24.0 + 16.0 * m1 + 2.0 * (24.0 + 8.0 * m1)
}

/// One phase of a planner: what is alive at its high point, and roughly
/// how long it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// What runs, in words: "the panel system (1201 x 1201, LU)".
    pub what: String,
    /// The sweep field that sets its size, for the message.
    pub field: &'static str,
    pub bytes: f64,
    /// Seconds of one core, from the leading term of its work with a
    /// constant fitted to the README's Performance table: good to a factor
    /// of about 2, used only to hand out long jobs first ([`work_seconds`]).
    pub seconds: f64,
}

/// A job's estimated peak memory: the largest phase of any of its planners.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The phase at the peak (None for a job without planners).
    pub peak: Option<Phase>,
    /// [`PROCESS_BASE`] plus the peak phase's bytes.
    pub bytes: u64,
}

/// Panels the harmonic map cuts the workspace into, as
/// `worker/src/map/harmonic_map.rs` (`cut_workspace`) and `panels.rs`
/// (`Panels::cut`) do: target length L = S/n for the outer perimeter S and
/// n = `boundary_panels`; an outer edge gets max(1, round(len/L)) panels, an
/// obstacle edge max(1, ceil(len/L)); a disk of radius r is the
/// circumscribed polygon of max(8, ceil(2πr/L)) sides of length
/// 2r·tan(π/sides); every corner that is graded adds 6 panels on each side
/// (GRADING_LEVELS): every outer corner turning more than 0.17 rad, and
/// every polygon-obstacle vertex turning more than that (counted whichever
/// way it turns, which can only overestimate).
pub fn panel_count(ws: &Workspace, boundary_panels: usize) -> usize {
    const GRADED: usize = 12;
    const CORNER_ANGLE: f64 = 0.17;
    let dist = |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]).hypot(b[1] - a[1]);
    let ring = |v: &[[f64; 2]], edge_pieces: &dyn Fn(f64) -> usize| -> usize {
        let n = v.len();
        (0..n)
            .map(|i| {
                let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
                let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
                let turn = (u[0] * w[1] - u[1] * w[0]).atan2(u[0] * w[0] + u[1] * w[1]);
                edge_pieces(dist(b, c)) + if turn.abs() > CORNER_ANGLE { GRADED } else { 0 }
            })
            .sum()
    };
    let b = &ws.boundary;
    let perimeter: f64 = (0..b.len()).map(|i| dist(b[i], b[(i + 1) % b.len()])).sum();
    let target = perimeter / boundary_panels.max(1) as f64;
    if !(target.is_finite() && target > 0.0) {
        return 0;
    }
    let pieces = |len: f64, ceil: bool| -> usize {
        let r = len / target;
        (if ceil { r.ceil() } else { r.round() }).max(1.0) as usize
    };
    let mut total = ring(b, &|len| pieces(len, false));
    for o in &ws.obstacles {
        total = total.saturating_add(match o {
            Obstacle::Polygon { vertices } => ring(vertices, &|len| pieces(len, true)),
            Obstacle::Disk { radius, .. } => {
                let sides = ((2.0 * std::f64::consts::PI * radius / target).ceil() as usize).max(8);
                let side = 2.0 * radius * (std::f64::consts::PI / sides as f64).tan();
                sides.saturating_mul(pieces(side, true))
            }
        });
    }
    total
}

/// Building the map (`harmonic_map.rs`, `solve_system`): the (P+M)² dense
/// collocation matrix A and the copy that faer's LU factors in place
/// (`lu.rs`): 2·(P+M)²·8 bytes, plus the map's retained part.
fn map_build(job: &Job) -> Phase {
    let p = panel_count(&job.workspace, job.map.boundary_panels) as f64;
    let s = p + job.workspace.obstacles.len() as f64;
    Phase {
        what: format!("the harmonic map's panel system ({s} x {s}, and its LU copy)"),
        field: "[map].boundary_panels",
        bytes: 2.0 * s * s * F64 + map_retained(job),
        // LU is (2/3) s³ flops: 71–81 ms at s = 1204.
        seconds: 4.5e-11 * s * s * s,
    }
}

/// The built map that every later HAPF phase keeps: P · [`MAP_BYTES_PER_PANEL`].
fn map_retained(job: &Job) -> f64 {
    panel_count(&job.workspace, job.map.boundary_panels) as f64 * MAP_BYTES_PER_PANEL
}

/// Offline training (`worker/src/hapf/training.rs`) with N samples and
/// L = G² Gaussians: ∂φ/∂x, ∂φ/∂y and Φ - φ(p0) (three N x L matrices,
/// `precompute`), the regression matrix X (one more, which nalgebra's QR
/// factors in place), R (L x L), and the SVD of R with U, Vᵀ and its work
/// copy (four more L x L): 8·(4NL + 5L²), plus the per-sample frames and
/// gains, plus the map.
fn training(job: &Job, h: &HapfParams) -> Phase {
    let (n, l) = (h.samples as f64, (h.grid as f64).powi(2));
    Phase {
        what: format!("offline training's least squares ({n} samples x {l} basis functions)"),
        field: "[hapf].samples",
        bytes: F64 * (4.0 * n * l + 5.0 * l * l) + n * sample_bytes(job.workspace.obstacles.len()) + map_retained(job),
        // A QR of the N x L regression per iteration: 0.86 s for 15
        // iterations at N = 2000, L = 225.
        seconds: 5.7e-10 * h.max_iterations as f64 * n * l * l,
    }
}

/// Rollouts of a policy from every start (`rollout.rs`): each start's
/// buffers, all starts at once (rayon may run them together), plus the
/// trained weights (L) and the map. `extra` is the ODE state beyond the
/// five path states (the online law's ŵ: L more), held in about 16 vectors
/// by Dormand–Prince (7 stages, y, the error and the dense output).
fn rollouts(job: &Job, h: &HapfParams, extra: f64, field: &'static str) -> Phase {
    let starts = job.starts.len() as f64;
    let l = (h.grid as f64).powi(2);
    Phase {
        what: format!("rollouts from {starts} starts"),
        field,
        bytes: starts * (ROLLOUT_BYTES + 16.0 * (5.0 + extra) * F64) + l * F64 + map_retained(job),
        // 1.3–6 ms a rollout; the online law's extra states cost about
        // 0.1 ms each (10–30 ms at L = 225).
        seconds: starts * (4e-3 + 1e-4 * extra),
    }
}

/// RRT* (`worker/src/baselines/rrt_star.rs`) from every start at once: up
/// to iterations + 1 nodes a tree, [`RRT_BYTES_PER_NODE`] each, times the
/// growth slack of a vector past its initial capacity of 4,000,000 nodes
/// (at most 2, about 1.5 on average). The wall-time budget may end a run
/// earlier, but the iteration budget is the only bound known in advance.
fn rrt_tree(job: &Job, iterations: usize) -> Phase {
    let nodes = iterations as f64 + 1.0;
    let slack = if nodes > 4e6 { 1.5 } else { 1.0 };
    Phase {
        what: format!("RRT* trees of {nodes} nodes from {} starts", job.starts.len()),
        field: "[rrt_star].iterations",
        bytes: job.starts.len() as f64 * nodes * RRT_BYTES_PER_NODE * slack,
        // k ∝ ln n neighbours a sample: 0.23 s for 20,000 iterations.
        seconds: job.starts.len() as f64 * nodes * nodes.ln() * 1.2e-6,
    }
}

/// Fast marching (`worker/src/baselines/eikonal.rs`, `solve`) at spacing h
/// on the bounding box: (⌈w/h⌉+1)(⌈H/h⌉+1) nodes of [`FMM_BYTES_PER_NODE`];
/// with extrapolation the 2h grid is solved at the same time (a quarter as
/// many nodes more).
fn fast_marching(job: &Job, resolution: f64, extrapolate: bool) -> Phase {
    let [x0, y0, x1, y1] = job.workspace.bbox();
    let nodes = |h: f64| (((x1 - x0) / h).ceil() + 1.0) * (((y1 - y0) / h).ceil() + 1.0);
    let n = nodes(resolution) + if extrapolate { nodes(2.0 * resolution) } else { 0.0 };
    Phase {
        what: format!("the fast-marching grid ({n} nodes)"),
        field: "[optimal].resolution",
        bytes: n * FMM_BYTES_PER_NODE,
        // A heap of n nodes: 0.38 s for 1001² nodes; then about 10 ms a
        // start for the descent and its polish.
        seconds: 2.8e-8 * n * n.max(2.0).ln() + 0.01 * job.starts.len() as f64,
    }
}

/// The phases of one planner of `job`: one arm per planner.
pub fn planner_phases(job: &Job, planner: &Planner) -> Vec<Phase> {
    match planner {
        Planner::Harmonic => vec![map_build(job), rollouts(job, &HapfParams { grid: 0, ..HapfParams::DEFAULT }, 0.0, "starts")],
        Planner::Offline(h) => vec![map_build(job), training(job, h), rollouts(job, h, 0.0, "starts")],
        Planner::Online(h, o) => {
            let l = (h.grid as f64).powi(2);
            let mut phases = vec![map_build(job), rollouts(job, h, l, "[hapf].grid")];
            if o.init == OnlineInit::Offline {
                phases.push(training(job, h));
            }
            phases
        }
        // The critic is a fast-marching field (kept for the rollouts, with
        // a gradient per node: three times the solver's grid, no 2h grid).
        Planner::Ceiling(c) => {
            let mut fmm = fast_marching(job, c.resolution, false);
            fmm.field = "[ceiling].resolution";
            fmm.bytes *= 3.0;
            // Time: node gradients (0.50 s in all at 0.01 m against 0.38 s)
            // and a rollout a start (its buffers are below the grid's).
            let seconds = 1.3 * fmm.seconds + 6e-3 * job.starts.len() as f64;
            vec![map_build(job), Phase { bytes: fmm.bytes + map_retained(job), seconds, ..fmm }]
        }
        // Like offline's least squares (the same matrices on the same grid
        // and samples), plus the selection rollouts.
        // Its own iteration count, and six selection rollouts besides.
        Planner::Energy(h, e) => {
            let t = training(job, h);
            let seconds = t.seconds * e.iterations as f64 / h.max_iterations.max(1) as f64 + 6.0 * 4e-3;
            vec![map_build(job), Phase { seconds, ..t }, rollouts(job, h, 0.0, "starts")]
        }
        Planner::RrtStar(r) => vec![rrt_tree(job, r.iterations)],
        Planner::Optimal(o) => vec![fast_marching(job, o.resolution, o.extrapolate)],
    }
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
    let bytes = PROCESS_BASE + peak.as_ref().map_or(0.0, |p| p.bytes);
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
    use crate::fixtures::{thesis_job, thesis_job_with};
    use crate::job::{Method, OptimalParams, RrtParams};

    #[test]
    fn panel_count_of_the_thesis_square_matches_its_closed_form() {
        // 800 outer panels + 4 graded corners x 12; disks r = 1, 0.8, 1 at
        // L = 0.05 give ceil(2πr/L) = 126, 101, 126 sides of one panel each
        // (2r tan(π/n) < L).
        let ws = crate::fixtures::thesis_workspace();
        assert_eq!(panel_count(&ws, 800), 800 + 48 + 126 + 101 + 126);
        // Coarse panels: the disks' minimum of 8 sides applies at n = 16
        // (L = 2.5 m): each side 2 tan(π/8) = 0.83 m is one panel.
        assert_eq!(panel_count(&ws, 16), 16 + 48 + 3 * 8);
    }

    #[test]
    fn map_build_is_two_dense_copies_of_the_panel_system() {
        let job = thesis_job(vec![Method::Harmonic]);
        let s = (1201 + 3) as f64;
        let p = map_build(&job);
        assert_eq!(p.bytes, 2.0 * s * s * 8.0 + 1201.0 * MAP_BYTES_PER_PANEL);
        assert_eq!(p.field, "[map].boundary_panels");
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
        let fm = |h: f64| estimate(&thesis_job_with(vec![Planner::Optimal(OptimalParams { resolution: h, extrapolate: true })])).bytes;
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
