//! Training samples p_1..p_N in the workspace, kept a margin from every
//! boundary (DESIGN.md section 5, thesis section 3.3.3).
//!
//! Two techniques, both exactly N points and deterministic given the seed:
//! - [`uniform`] (the default): uniform in W by rejection from its bounding
//!   box, with a ChaCha8 stream seeded by the job seed;
//! - [`sunflower`]: the golden-angle set in the unit disk (the thesis's
//!   "distribution based" technique), mapped back through q⁻¹.
//!
//! Both also take an `accept` predicate, so that a caller can exclude points
//! where the plane map is not valid; the count stays exactly N.

use hapf_proto::job::{HapfParams, Sampling};
use hapf_proto::workspace::Workspace;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The ChaCha8 stream reserved for training samples (other randomness of a
/// job uses other streams of the same seed).
const SAMPLE_STREAM: u64 = 1;

fn kept(ws: &Workspace, p: Vector2<f64>, margin: f64, accept: &dyn Fn(Vector2<f64>) -> bool) -> bool {
    ws.clearance([p.x, p.y]) > margin && accept(p)
}

/// N points uniform in {p ∈ W : clearance(p) > margin, accept(p)}, by
/// rejection from the bounding box of W. Fails only when fewer than N are
/// found in 1000·N + 10⁴ draws (an empty or nearly empty set).
pub fn uniform(ws: &Workspace, n: usize, margin: f64, seed: u64, accept: &dyn Fn(Vector2<f64>) -> bool) -> Result<Vec<Vector2<f64>>, String> {
    uniform_on(ws, n, margin, seed, SAMPLE_STREAM, accept)
}

/// [`uniform`] on a given ChaCha8 stream of the seed.
fn uniform_on(ws: &Workspace, n: usize, margin: f64, seed: u64, stream: u64, accept: &dyn Fn(Vector2<f64>) -> bool) -> Result<Vec<Vector2<f64>>, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    let [x0, y0, x1, y1] = ws.bbox();
    let max_draws = 1000 * n + 10_000;
    let mut out = Vec::with_capacity(n);
    for _ in 0..max_draws {
        if out.len() == n {
            break;
        }
        let p = Vector2::new(rng.random_range(x0..x1), rng.random_range(y0..y1));
        if kept(ws, p, margin, accept) {
            out.push(p);
        }
    }
    if out.len() < n {
        return Err(format!("found only {} of {n} samples with clearance > {margin} in {max_draws} draws", out.len()));
    }
    Ok(out)
}

/// The ChaCha8 stream of [`near_boundary`]'s samples: apart from
/// [`SAMPLE_STREAM`] (so the two sets are independent) and from the
/// per-start streams of RRT* (0, 1, ... the start index).
const BAND_STREAM: u64 = 1 << 32;

/// N points uniform in the band {margin < clearance(p) < band, accept(p)}
/// of the free space's boundary, by rejection from the bounding box (as
/// [`uniform`], on its own stream). Why: the value function bends most
/// where paths wrap around obstacles, and a uniform set puts few samples
/// there (`box_projection::energy` measures it).
pub fn near_boundary(ws: &Workspace, n: usize, margin: f64, band: f64, seed: u64, accept: &dyn Fn(Vector2<f64>) -> bool) -> Result<Vec<Vector2<f64>>, String> {
    let in_band = |p: Vector2<f64>| ws.clearance([p.x, p.y]) < band && accept(p);
    uniform_on(ws, n, margin, seed, BAND_STREAM, &in_band)
}

/// The golden angle π(3 - √5).
fn golden_angle() -> f64 {
    std::f64::consts::PI * (3.0 - 5f64.sqrt())
}

/// Point n of the m-point sunflower in the unit disk: r = sqrt((n+½)/m),
/// θ = θ₀ + n·(golden angle). The ½ keeps every point off |q| = 1.
pub fn sunflower_point(n: usize, m: usize, theta0: f64) -> Vector2<f64> {
    let r = ((n as f64 + 0.5) / m as f64).sqrt();
    let th = theta0 + n as f64 * golden_angle();
    Vector2::new(r * th.cos(), r * th.sin())
}

/// N points from the sunflower set in the disk, mapped back by `inverse`
/// (q⁻¹), kept when q⁻¹ converged and the point has clearance > margin and
/// passes `accept`.
///
/// Top-up rule: points that fail are skipped; if m points gave only
/// N - d valid ones, the set is rebuilt with m + d points (the spiral is
/// denser but still uniform in the disk), until N are valid; the first N
/// valid points in spiral order are kept. The seed only rotates the
/// spiral by an angle θ₀ drawn from the sample stream, so different seeds
/// give different sets. Fails when 20 rebuilds do not reach N.
pub fn sunflower(
    ws: &Workspace,
    n: usize,
    margin: f64,
    seed: u64,
    inverse: &dyn Fn(Vector2<f64>) -> Option<Vector2<f64>>,
    accept: &dyn Fn(Vector2<f64>) -> bool,
) -> Result<Vec<Vector2<f64>>, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SAMPLE_STREAM);
    let theta0 = rng.random_range(0.0..std::f64::consts::TAU);
    let mut m = n;
    for _ in 0..20 {
        let valid: Vec<Vector2<f64>> = (0..m)
            .filter_map(|i| inverse(sunflower_point(i, m, theta0)))
            .filter(|p| kept(ws, *p, margin, accept))
            .take(n)
            .collect();
        if valid.len() == n {
            return Ok(valid);
        }
        m += n - valid.len();
    }
    Err(format!("the sunflower set of {m} points mapped back to fewer than {n} valid samples with clearance > {margin}"))
}

/// The samples of a configuration: its technique, N, margin and seed.
pub fn draw(
    ws: &Workspace,
    params: &HapfParams,
    seed: u64,
    inverse: &dyn Fn(Vector2<f64>) -> Option<Vector2<f64>>,
    accept: &dyn Fn(Vector2<f64>) -> bool,
) -> Result<Vec<Vector2<f64>>, String> {
    match params.sampling {
        Sampling::Uniform => uniform(ws, params.samples, params.margin, seed, accept),
        Sampling::Sunflower => sunflower(ws, params.samples, params.margin, seed, inverse, accept),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Workspace {
        Workspace::from_toml(
            r#"
name = "t"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
[[obstacle]]
disk = { center = [2.5, -1.5], radius = 1.0 }
"#,
            "t.toml",
        )
        .unwrap()
    }

    /// A 96-gon inscribed in the disk of radius 5.
    fn disk_ws() -> Workspace {
        hapf_proto::fixtures::disk(96)
    }

    #[test]
    fn uniform_samples_are_exactly_n_with_margin_and_deterministic() {
        let ws = square();
        let all = |_p: Vector2<f64>| true;
        let a = uniform(&ws, 500, 0.1, 7, &all).unwrap();
        let b = uniform(&ws, 500, 0.1, 7, &all).unwrap();
        let c = uniform(&ws, 500, 0.1, 8, &all).unwrap();
        assert_eq!(a.len(), 500);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|p| ws.clearance([p.x, p.y]) > 0.1));
        // Uniform: the share in the left half is about the free-area share.
        let left = a.iter().filter(|p| p.x < 0.0).count() as f64 / 500.0;
        assert!((left - 0.5).abs() < 0.08, "{left}");
    }

    #[test]
    fn boundary_band_samples_lie_in_the_band_and_differ_from_the_uniform_set() {
        let ws = square();
        let all = |_p: Vector2<f64>| true;
        let a = near_boundary(&ws, 300, 0.1, 0.5, 7, &all).unwrap();
        assert_eq!(a.len(), 300);
        assert_eq!(a, near_boundary(&ws, 300, 0.1, 0.5, 7, &all).unwrap());
        assert!(a.iter().all(|p| (0.1..0.5).contains(&ws.clearance([p.x, p.y]))));
        let u = uniform(&ws, 300, 0.1, 7, &all).unwrap();
        assert!(a.iter().all(|p| !u.contains(p)), "the band set must come from its own stream");
    }

    #[test]
    fn accept_predicate_is_honoured_and_count_kept() {
        let ws = square();
        let right = |p: Vector2<f64>| p.x > 0.0;
        let a = uniform(&ws, 300, 0.1, 1, &right).unwrap();
        assert_eq!(a.len(), 300);
        assert!(a.iter().all(|p| p.x > 0.0));
        assert!(uniform(&ws, 10, 0.1, 1, &|_| false).is_err());
    }

    #[test]
    fn sunflower_is_exact_n_deterministic_and_uniform_in_the_disk() {
        let ws = disk_ws();
        let inv = |q: Vector2<f64>| Some(q * 5.0);
        let all = |_p: Vector2<f64>| true;
        let a = sunflower(&ws, 1000, 0.1, 3, &inv, &all).unwrap();
        assert_eq!(a.len(), 1000);
        assert_eq!(a, sunflower(&ws, 1000, 0.1, 3, &inv, &all).unwrap());
        assert_ne!(a, sunflower(&ws, 1000, 0.1, 4, &inv, &all).unwrap());
        assert!(a.iter().all(|p| ws.clearance([p.x, p.y]) > 0.1));
        // Uniform in the disk: mean |q|² = 1/2 (the rim band lost to the
        // margin lowers it slightly).
        let m2 = a.iter().map(|p| (p / 5.0).norm_squared()).sum::<f64>() / 1000.0;
        assert!((m2 - 0.5).abs() < 0.03, "{m2}");
    }

    #[test]
    fn sunflower_tops_up_failed_inversions() {
        let ws = disk_ws();
        // q⁻¹ "fails" in the left half-disk: the top-up must still give N.
        let inv = |q: Vector2<f64>| if q.x < 0.0 { None } else { Some(q * 5.0) };
        let a = sunflower(&ws, 400, 0.1, 0, &inv, &|_| true).unwrap();
        assert_eq!(a.len(), 400);
        assert!(a.iter().all(|p| p.x >= 0.0));
        assert!(sunflower(&ws, 10, 0.1, 0, &|_| None, &|_| true).is_err());
    }

    #[test]
    fn sunflower_points_stay_inside_the_unit_disk() {
        for m in [1, 2, 10, 2000] {
            assert!((0..m).all(|i| sunflower_point(i, m, 0.3).norm() < 1.0));
        }
    }
}
