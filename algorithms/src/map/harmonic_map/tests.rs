//! Unit tests of the harmonic map. The workspace-file tests (finite
//! differences on grids, boundary values, probe) are in tests/harmonic_map.rs.

use super::*;

fn disk(x: f64, y: f64, r: f64) -> Obstacle {
    Obstacle::Disk { center: [x, y], radius: r }
}

/// reference/thesis_scenario.md: the 10 m square and its three disks.
fn thesis_square() -> Workspace {
    Workspace::new(
        "thesis-square".into(),
        vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
        vec![disk(-2.0, 0.5, 1.0), disk(0.5, 2.5, 0.8), disk(2.5, -1.5, 1.0)],
        "test",
    )
    .unwrap()
}

/// An L-shaped room with a polygon and a disk obstacle.
fn l_room() -> Workspace {
    Workspace::new(
        "l-room".into(),
        vec![[0.0, 0.0], [6.0, 0.0], [6.0, 3.0], [3.0, 3.0], [3.0, 6.0], [0.0, 6.0]],
        vec![Obstacle::Polygon { vertices: vec![[4.0, 1.0], [5.0, 1.0], [4.5, 2.0]] }, disk(1.5, 4.5, 0.6)],
        "test",
    )
    .unwrap()
}

fn params(n: usize) -> MapParams {
    MapParams::uniform(n)
}

/// Grid points of the bounding box with clearance at least `min_clear`.
fn interior_grid(ws: &Workspace, side: usize, min_clear: f64) -> Vec<Vector2<f64>> {
    let [x0, y0, x1, y1] = ws.bbox();
    let mut pts = Vec::new();
    for iy in 0..side {
        for ix in 0..side {
            let p =
                [x0 + (x1 - x0) * (ix as f64 + 0.5) / side as f64, y0 + (y1 - y0) * (iy as f64 + 0.5) / side as f64];
            if ws.clearance(p) >= min_clear {
                pts.push(Vector2::new(p[0], p[1]));
            }
        }
    }
    pts
}

/// Applies p -> λ p + t to every part of a workspace.
fn similar(ws: &Workspace, lambda: f64, t: [f64; 2]) -> Workspace {
    ws.similar(lambda, t).unwrap()
}

#[test]
fn treecode_agrees_with_the_direct_sum() {
    for ws in [thesis_square(), l_room()] {
        let map = HarmonicMap::build(&ws, &params(DEFAULT_BOUNDARY_PANELS)).unwrap();
        // Interior points, and points within one panel length of the walls.
        let mut pts = interior_grid(&ws, 37, map.panel_length());
        pts.extend(
            interior_grid(&ws, 101, 1e-3).into_iter().filter(|p| ws.clearance([p.x, p.y]) < 3.0 * map.panel_length()),
        );
        let mut worst = (0.0f64, 0.0f64);
        for p in pts {
            let (q, j) = map.eval(p);
            let (qd, jd) = map.eval_direct(p);
            let eq = (q - qd).amax();
            let ej = (j - jd).amax() / jd.amax().max(1.0);
            worst = (worst.0.max(eq), worst.1.max(ej));
            assert!(eq <= 1e-9 && ej <= 1e-9, "{}: p={p:?}: |Δq|={eq:.2e} |ΔJ|/|J|={ej:.2e}", ws.name);
        }
        eprintln!("{}: treecode vs direct: max |Δq| {:.2e}, max |ΔJ|/max(1,|J|) {:.2e}", ws.name, worst.0, worst.1);
    }
}

#[test]
fn collocation_equations_hold_at_panel_midpoints() {
    let ws = l_room();
    let map = HarmonicMap::build(&ws, &params(400)).unwrap();
    let pn = &map.panels;
    let s = map.frame.scale;
    let world = |c: [f64; 2]| Vector2::new(c[0] / s + map.frame.centre[0], c[1] / s + map.frame.centre[1]);
    let outer = pn.loops[0].clone();
    let perimeter: f64 = pn.len[outer.clone()].iter().sum();
    let mut arc = 0.0;
    for l in outer {
        let theta = 2.0 * std::f64::consts::PI * (arc + 0.5 * pn.len[l]) / perimeter;
        let q = map.eval_direct(world(pn.midpoint(l))).0;
        assert!((q - Vector2::new(theta.cos(), theta.sin())).norm() < 1e-9, "outer panel {l}: {q:?}");
        arc += pn.len[l];
    }
    for (k, r) in pn.loops.iter().enumerate().skip(1) {
        for l in r.clone() {
            let q = map.eval_direct(world(pn.midpoint(l))).0;
            assert!((q - map.punctures()[k - 1]).norm() < 1e-9);
        }
        // Zero flux, length-weighted: Σ L_j σ_j = 0 for both components.
        for c in 0..2 {
            let flux: f64 = r.clone().map(|j| pn.len[j] * map.sigma[c][j]).sum();
            let scale: f64 = r.clone().map(|j| (pn.len[j] * map.sigma[c][j]).abs()).sum();
            assert!(flux.abs() <= 1e-12 * scale.max(1e-300), "obstacle {}: flux {flux}", k - 1);
        }
    }
}

#[test]
fn map_is_invariant_under_translation_and_scaling() {
    let ws = thesis_square();
    let map = HarmonicMap::build(&ws, &params(400)).unwrap();
    // λ = 0.169494 makes the world square's side 1.69494, where the
    // unnormalised log kernel is singular (DESIGN.md section 2, "Scale").
    for (lambda, t) in [(0.169494, [3.0, -7.0]), (37.5, [-100.0, 250.0])] {
        let other = HarmonicMap::build(&similar(&ws, lambda, t), &params(400)).unwrap();
        for (a, b) in map.punctures().iter().zip(other.punctures()) {
            assert!((a - b).norm() < 1e-9, "λ={lambda}: punctures {a:?} vs {b:?}");
        }
        assert!((other.panel_length() / map.panel_length() - lambda).abs() < 1e-9 * lambda);
        for p in interior_grid(&ws, 9, 0.3) {
            let tp = Vector2::new(lambda * p.x + t[0], lambda * p.y + t[1]);
            let (q, j) = map.eval(p);
            let (q2, j2) = other.eval(tp);
            assert!((q - q2).norm() < 1e-9, "λ={lambda}, p={p:?}: q {q:?} vs {q2:?}");
            assert!((j - j2 * lambda).norm() < 1e-8 * j.norm(), "λ={lambda}, p={p:?}: J {j} vs λ·{j2}");
        }
    }
}

#[test]
fn condition_number_stays_moderate_across_world_scales() {
    // Normalisation makes the system independent of the world's size, so
    // the degenerate side 1.69494 of the raw kernel is harmless.
    let ws = thesis_square();
    for lambda in [0.169494, 0.17, 1.0, 1e3] {
        let map = HarmonicMap::build(&similar(&ws, lambda, [0.0, 0.0]), &params(200)).unwrap();
        let c = map.condition_estimate();
        assert!(c.is_finite() && c > 1.0 && c < 1e6, "λ={lambda}: κ₁ ≈ {c:e}");
    }
}

#[test]
fn condition_estimator_matches_the_exact_norm_on_a_small_matrix() {
    let a = DMatrix::<f64>::from_fn(7, 7, |i, j| 1.0 / (1.0 + (i + 2 * j) as f64) + if i == j { 0.3 } else { 0.0 });
    let lu = lu::Lu::factor(a.clone()).unwrap();
    let inv = a.clone().try_inverse().unwrap();
    let norm1 = |m: &DMatrix<f64>| (0..m.ncols()).map(|j| m.column(j).abs().sum()).fold(0.0, f64::max);
    let exact = norm1(&a) * norm1(&inv);
    let est = condition_1norm(&a, &lu);
    // Hager's estimate is a lower bound, exact in most small cases.
    assert!(est <= exact * (1.0 + 1e-12) && est >= 0.3 * exact, "estimate {est} vs exact {exact}");
}

#[test]
fn jacobian_matches_finite_differences_near_obstacles() {
    // The grid tests in tests/ cover the whole workspace; this one probes
    // the ring 3 to 5 panel lengths from each obstacle, where the treecode
    // opens most nodes and the map bends most.
    let ws = l_room();
    let map = HarmonicMap::build(&ws, &params(DEFAULT_BOUNDARY_PANELS)).unwrap();
    let lp = map.panel_length();
    let h = 1e-5;
    let pts: Vec<_> =
        interior_grid(&ws, 151, 3.0 * lp).into_iter().filter(|p| ws.clearance([p.x, p.y]) < 5.0 * lp).collect();
    assert!(pts.len() > 100);
    for p in pts {
        let (_, j) = map.eval(p);
        let mut fd = Matrix2::zeros();
        for k in 0..2 {
            let mut e = Vector2::zeros();
            e[k] = h;
            fd.set_column(k, &((map.q(p + e) - map.q(p - e)) / (2.0 * h)));
        }
        let rel = (fd - j).norm() / j.norm();
        assert!(rel < 1e-6, "p={p:?}: relative error {rel:e}");
        assert!(j.determinant() > 0.0, "p={p:?}: det J = {}", j.determinant());
    }
}

#[test]
fn inverse_round_trips_through_q() {
    // Disks as panels, and as series (the default).
    let ws = thesis_square();
    for params in [params(DEFAULT_BOUNDARY_PANELS), series(DEFAULT_BOUNDARY_PANELS)] {
        let map = HarmonicMap::build(&ws, &params).unwrap();
        let mut found = 0;
        for p in interior_grid(&ws, 15, 3.0 * map.panel_length()) {
            let target = map.q(p);
            let back = map.inverse(target).expect("inverse of an interior image");
            assert!((map.q(back) - target).norm() < 1e-10, "p={p:?}");
            assert!(ws.clearance([back.x, back.y]) > 0.0);
            // det J_q > 0 there, so q is locally one-to-one: the point itself.
            assert!((back - p).norm() < 1e-6, "p={p:?}: came back as {back:?}");
            found += 1;
        }
        assert!(found > 100);
        // Sunflower-like targets spread over the disk (DESIGN.md section 5).
        let n = 200;
        for i in 0..n {
            let r = ((i as f64 + 0.5) / n as f64).sqrt() * 0.98;
            let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let target = Vector2::new(r * phi.cos(), r * phi.sin());
            if let Some(p) = map.inverse(target) {
                assert!((map.q(p) - target).norm() < 1e-10 && ws.clearance([p.x, p.y]) > 0.0);
            }
        }
    }
}

#[test]
fn inverse_refuses_points_off_the_disk() {
    let map = HarmonicMap::build(&thesis_square(), &params(200)).unwrap();
    assert_eq!(map.inverse(Vector2::new(1.0, 0.0)), None);
    assert_eq!(map.inverse(Vector2::new(0.8, 0.8)), None);
    assert_eq!(map.inverse(Vector2::new(f64::NAN, 0.0)), None);
}

#[test]
fn clockwise_input_boundary_still_gives_positive_jacobian() {
    // Workspace::new orients the boundary counter-clockwise, so a clockwise
    // input gives the same map, with det J_q > 0.
    let ws = l_room();
    let mut rev = ws.boundary.clone();
    rev.reverse();
    let ws2 = Workspace::new(ws.name.clone(), rev, ws.obstacles.clone(), "test").unwrap();
    let map = HarmonicMap::build(&ws2, &params(200)).unwrap();
    for p in interior_grid(&ws2, 9, 0.5) {
        assert!(map.eval(p).1.determinant() > 0.0);
    }
}

#[test]
fn too_few_panels_is_an_error_not_a_panic() {
    assert!(HarmonicMap::build(&thesis_square(), &params(2)).is_err());
}

fn with_solver(mut p: MapParams, solver: MapSolver) -> MapParams {
    p.solver = solver;
    p
}

#[test]
fn treecode_product_agrees_with_the_dense_matrix() {
    // The product of the iterative path against the dense matrix, at
    // arbitrary charges and punctures: within 1e-13 ‖μ‖₁ (the truncation
    // bound of module collocation) plus rounding.
    let ws = l_room();
    let frame = Frame::of(&ws);
    let (panels, _, _) = cut_workspace(&ws, &frame, &params(DEFAULT_BOUNDARY_PANELS));
    let a = assemble(&panels);
    let op = collocation::Collocation::build(&panels);
    let size = a.nrows();
    assert_eq!(op.size(), size);
    assert!(op.far_entries() > 0, "the product must use expansions at all");
    let x: Vec<f64> = (0..size).map(|i| ((i as f64) * 0.731).sin() + 0.1).collect();
    let mut y = vec![0.0; size];
    op.apply(&x, &mut y);
    let dense = &a * nalgebra::DVector::from_vec(x.clone());
    let l1: f64 = x.iter().map(|v| v.abs()).sum();
    let worst = y.iter().zip(dense.iter()).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(worst <= 1e-12 * l1, "max |Δy| = {worst:e}, ‖x‖₁ = {l1:e}");
}

#[test]
fn the_kernel_at_a_panel_midpoint_is_the_self_term() {
    // The treecode's near field evaluates panel l at its own midpoint by
    // the general closed form; it must equal 2L(ln(L/2) - 1).
    let ws = l_room();
    let frame = Frame::of(&ws);
    let (panels, _, _) = cut_workspace(&ws, &frame, &params(400));
    for j in 0..panels.count() {
        let c = panels.midpoint(j);
        let w = panels.kernel_at(j, c[0], c[1]).w;
        let s = panels::self_term(panels.len[j]);
        assert!((w - s).abs() <= 1e-13 * s.abs(), "panel {j}: {w} vs {s}");
    }
}

#[test]
fn iterative_solve_gives_the_dense_map_on_the_thesis_square() {
    let ws = thesis_square();
    let p = params(DEFAULT_BOUNDARY_PANELS);
    let dense = HarmonicMap::build(&ws, &with_solver(p, MapSolver::Dense)).unwrap();
    let iter = HarmonicMap::build(&ws, &with_solver(p, MapSolver::Iterative)).unwrap();
    assert!(dense.solver_iterations().is_none() && dense.condition_estimate().is_finite());
    let its = iter.solver_iterations().expect("solved by GMRES");
    assert!(iter.condition_estimate().is_nan());
    eprintln!("thesis square, {} panels: GMRES iterations {its:?}", iter.panel_count());
    for (a, b) in dense.punctures().iter().zip(iter.punctures()) {
        assert!((a - b).norm() < 1e-8, "punctures {a:?} vs {b:?}");
    }
    let mut pts = interior_grid(&ws, 41, 0.0);
    pts.extend(interior_grid(&ws, 201, 1e-3).into_iter().filter(|p| ws.clearance([p.x, p.y]) < 0.1));
    assert!(pts.len() > 1000);
    let mut worst = (0.0f64, 0.0f64);
    for p in pts {
        let (q, j) = dense.eval(p);
        let (q2, j2) = iter.eval(p);
        worst = (worst.0.max((q - q2).amax()), worst.1.max((j - j2).amax() / j.amax().max(1.0)));
    }
    eprintln!("dense vs iterative: max |Δq| {:.2e}, max |ΔJ|/max(1,|J|) {:.2e}", worst.0, worst.1);
    assert!(worst.0 < 1e-8 && worst.1 < 1e-8, "{worst:?}");
}

#[test]
fn auto_solver_is_dense_below_the_limit() {
    let map = HarmonicMap::build(&thesis_square(), &params(200)).unwrap();
    assert!(map.solver_iterations().is_none());
}

/// Fraction of points at distance `d` around every disk of `ws` where the
/// map is valid: |q| < 1 and det J_q > 0 (by `eval`).
fn valid_fraction_near_disks(map: &HarmonicMap, d: f64) -> f64 {
    let (invalid, total) = map.invalid_near_disks(d, 128);
    1.0 - invalid.len() as f64 / total as f64
}

#[test]
fn feature_panels_make_the_map_valid_closer_to_crowded_disks() {
    // A seeded field: 30 disks in a 10 m square, gaps ≥ 0.05 m; L = 0.1 m
    // (400 outer panels) either way.
    let ws = hapf_proto::fixtures::random_disk_field(11, 10.0, 30, 0.05).unwrap();
    let uniform = HarmonicMap::build(&ws, &params(400)).unwrap();
    let feature = HarmonicMap::build(&ws, &MapParams { boundary_panels: 400, panels: PanelRule::Feature, disks: hapf_proto::job::DiskRule::Panels, ..MapParams::DEFAULT }).unwrap();
    let (u, f) = (valid_fraction_near_disks(&uniform, 5e-3), valid_fraction_near_disks(&feature, 5e-3));
    eprintln!("valid at 5 mm: uniform {u:.4} ({} panels), feature {f:.4} ({} panels)", uniform.panel_count(), feature.panel_count());
    assert!(f > u + 0.1 && f >= 0.95, "uniform {u}, feature {f}");
    assert!(feature.panel_length() <= uniform.panel_length() * (1.0 + 1e-9));
}

/// Two disks of radius 1 with a 0.02 m gap between them, in a 10 m square.
fn two_disk_gap() -> Workspace {
    Workspace::new(
        "gap".into(),
        vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
        vec![disk(-1.01, 0.0, 1.0), disk(1.01, 0.0, 1.0)],
        "test",
    )
    .unwrap()
}

#[test]
fn feature_panels_follow_the_gap_between_two_close_disks() {
    // Gap 0.02 m between two disks of radius 1 in a 10 m square; L = 0.05.
    let ws = two_disk_gap();
    let p = MapParams { boundary_panels: 800, feature_fraction: 0.25, panels: PanelRule::Feature, disks: hapf_proto::job::DiskRule::Panels, ..MapParams::DEFAULT };
    let map = HarmonicMap::build(&ws, &p).unwrap();
    let pn = &map.panels;
    let s = map.frame.scale;
    // Panels whose midpoint is within 0.05 m of the gap's centre line x = 0
    // and |y| < 0.03 are at most 0.25 · 0.0215 (there lfs ≤ 0.0209).
    let mut near = 0;
    for j in pn.loops[1].start..pn.loops[2].end {
        let c = pn.midpoint(j);
        let world = [c[0] / s + map.frame.centre[0], c[1] / s + map.frame.centre[1]];
        if world[0].abs() < 0.05 && world[1].abs() < 0.03 {
            near += 1;
            assert!(pn.len[j] / s <= 0.25 * 0.0215, "panel {j} at {world:?}: {} m", pn.len[j] / s);
        }
        assert!(pn.len[j] / s <= 0.05 * (1.0 + 1e-9));
    }
    assert!(near >= 4, "{near} panels in the gap");
    // Still circumscribed: every vertex at or outside the true circle.
    for (k, r) in [(1, -1.01), (2, 1.01)] {
        for j in pn.loops[k].clone() {
            let a = [pn.ax[j] / s + map.frame.centre[0], pn.ay[j] / s + map.frame.centre[1]];
            assert!((a[0] - r).hypot(a[1]) >= 1.0 - 1e-12);
        }
    }
}

/// The default map: disks as exact circles with series.
fn series(n: usize) -> MapParams {
    MapParams { boundary_panels: n, disks: hapf_proto::job::DiskRule::Series, ..MapParams::DEFAULT }
}

#[test]
fn series_disks_hold_q_at_their_punctures_and_the_map_is_valid_at_3_mm() {
    // The field of the panel test above (30 disks, gaps ≥ 0.05 m): under
    // panels 5 mm was the best reached (≥ 95%); with series every point at
    // 3 mm from every disk is valid, and q = Q_k on every circle between
    // the collocation points.
    let ws = hapf_proto::fixtures::random_disk_field(11, 10.0, 30, 0.05).unwrap();
    let map = HarmonicMap::build(&ws, &series(400)).unwrap();
    assert_eq!(map.series_orders().len(), 30);
    // What limits q = Q_k here is the outer wall's 0.1 m panels 5 cm from
    // some disks (6.6e-8 measured), not the series (4e-12 on OMPL's
    // circles, 1 m from the walls).
    assert!(map.circle_error() <= 1e-7, "circle error {:e}", map.circle_error());
    assert!(map.solver_iterations().is_some());
    let v = valid_fraction_near_disks(&map, 3e-3);
    assert_eq!(v, 1.0, "valid at 3 mm: {v}");
    // The punctures are where the disks went: q inside a disk is its own.
    for (k, o) in ws.obstacles.iter().enumerate() {
        let Obstacle::Disk { center, .. } = o else { unreachable!() };
        let (q, j) = map.eval(Vector2::new(center[0], center[1]));
        assert_eq!(q, map.punctures()[k]);
        assert_eq!(j, Matrix2::zeros());
    }
}

#[test]
fn series_map_agrees_with_fine_panels_away_from_the_disks() {
    // The same problem two ways: exact circles with series, and
    // circumscribed polygons of 2.5 cm panels (3200 on the outer boundary),
    // whose own error is about 1e-3 at half a metre from the boundaries.
    // A wrong sign or a missing block would be O(0.1) off.
    let ws = thesis_square();
    let exact = HarmonicMap::build(&ws, &series(800)).unwrap();
    let panels = HarmonicMap::build(&ws, &MapParams { solver: MapSolver::Iterative, ..params(3200) }).unwrap();
    let mut worst = 0.0f64;
    for p in interior_grid(&ws, 24, 0.5) {
        worst = worst.max((exact.q(p) - panels.q(p)).norm());
    }
    for (a, b) in exact.punctures().iter().zip(panels.punctures()) {
        worst = worst.max((a - b).norm());
    }
    eprintln!("series vs 3200-panel map: max |Δq| = {worst:.2e}");
    assert!(worst < 2e-3, "max |Δq| = {worst:e}");
}

#[test]
fn series_jacobian_matches_finite_differences_next_to_the_circles() {
    // Central differences at 5 mm and 5 cm from each disk of a two-disk
    // gap of 2 cm (orders near the cap of the rule), and against the
    // direct sum with every term kept.
    let ws = two_disk_gap();
    let map = HarmonicMap::build(&ws, &series(800)).unwrap();
    assert!(map.series_orders().iter().all(|&p| p >= 100), "{:?}", map.series_orders());
    let h = 1e-6;
    for (cx, sign) in [(-1.01, 1.0), (1.01, -1.0)] {
        for d in [5e-3, 5e-2] {
            for phi in [0.3f64, 1.2, 2.5, 4.0] {
                let p = Vector2::new(cx + (1.0 + d) * phi.cos() * sign, (1.0 + d) * phi.sin());
                let (q, j) = map.eval(p);
                let (qd, jd) = map.eval_direct(p);
                assert!((q - qd).norm() <= 1e-12 && (j - jd).norm() <= 1e-10 * jd.norm().max(1.0));
                for axis in 0..2 {
                    let e = if axis == 0 { Vector2::new(h, 0.0) } else { Vector2::new(0.0, h) };
                    let fd = (map.q(p + e) - map.q(p - e)) / (2.0 * h);
                    let col = j.column(axis);
                    assert!(
                        (fd - col).norm() <= 1e-6 * col.norm().max(1e-3),
                        "at {p:?} axis {axis}: {fd:?} vs {col:?}"
                    );
                }
                assert!(j.determinant() > 0.0, "det J ≤ 0 at {p:?}");
            }
        }
    }
}

/// w_j(z) = ∫_panel log|z - s|² ds: the closed form near the panel, and
/// 5-point Gauss–Legendre beyond 8 panel lengths, where the closed form
/// loses digits to cancellation ((1 - a) log|r - d|² + a log|r|² with a of
/// order distance / L) and the quadrature is exact to about 1e-15.
fn layer_kernel(panels: &panels::Panels, j: usize, z: nalgebra::Complex<f64>) -> f64 {
    let m = panels.midpoint(j);
    if (z.re - m[0]).hypot(z.im - m[1]) <= 8.0 * panels.len[j] {
        return panels.kernel_at(j, z.re, z.im).w;
    }
    let nodes = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    let weights =
        [0.236_926_885_056_189, 0.478_628_670_499_366, 0.568_888_888_888_889, 0.478_628_670_499_366, 0.236_926_885_056_189];
    let mut s = 0.0;
    for (u, w) in nodes.iter().zip(weights) {
        let (px, py) = (m[0] + 0.5 * u * panels.dx[j], m[1] + 0.5 * u * panels.dy[j]);
        s += 0.5 * w * ((z.re - px).powi(2) + (z.im - py).powi(2)).ln();
    }
    s * panels.len[j]
}

#[test]
fn the_fast_multipole_product_equals_the_direct_sum() {
    // The hybrid product y = A x (module disk_series) at seeded x, against
    // the same rows summed directly: every disk's whole series and every
    // panel's exact kernel at every collocation point. Disk coefficients
    // fall like 0.8^n, as a solution's do. The far field is cut at 1e-15
    // of the sources' coefficients per interaction (module disk_fmm), so
    // the product may be off by about 1e-15 of S = Σ_k max_n |α_kn| + Σ_j
    // |μ_j| (the disks' and the panel charges'), and by the closed-form
    // kernel's rounding (the dense matrix has it too); measured 8e-15 of S
    // at most. A wrong sign, term or shift would be off by 1e-3 or more.
    use nalgebra::Complex;
    let fields = [
        hapf_proto::fixtures::random_disk_field(7, 20.0, 140, 0.093).unwrap(),
        hapf_proto::fixtures::random_disk_field(8, 8.0, 40, 0.03).unwrap(),
        l_room(),
    ];
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for ws in fields {
        let frame = Frame::of(&ws);
        let (panels, _, disks) = cut_workspace(&ws, &frame, &series(400));
        assert!(!disks.is_empty());
        let a = assemble(&panels);
        let lu = lu::Lu::factor(a.clone()).unwrap();
        let op = disk_series::Hybrid::build(&panels, &disks, disk_series::PanelPart::Dense { a: a.clone(), lu });
        let pp = a.nrows();
        let np = panels.count();
        let mut x = vec![0.0; op.size()];
        x[..pp].iter_mut().for_each(|v| *v = next());
        let mut alpha: Vec<Vec<Complex<f64>>> = Vec::new();
        let mut s_total = 0.0;
        for (k, d) in disks.iter().enumerate() {
            let o = op.offsets[k];
            let mut ak = Vec::new();
            for n in 0..d.order {
                let f = 0.8f64.powi(n as i32 + 1);
                x[o + 2 * n] = next() * f;
                x[o + 2 * n + 1] = next() * f;
                ak.push(Complex::new(x[o + 2 * n], -x[o + 2 * n + 1]));
            }
            x[o + 2 * d.order] = next();
            s_total += ak.iter().map(|c| c.norm()).fold(0.0, f64::max);
            alpha.push(ak);
        }
        let mut y = vec![0.0; op.size()];
        op.apply(&x, &mut y);
        let series_at = |z: Complex<f64>| -> f64 {
            disks
                .iter()
                .zip(&alpha)
                .map(|(d, ak)| disk_tree::series_re(ak, Complex::new(d.radius, 0.0) / (z - d.centre)))
                .sum()
        };
        let mut worst = 0.0f64;
        for l in 0..pp {
            let mut r: f64 = (0..pp).map(|j| a[(l, j)] * x[j]).sum();
            if l < np {
                let m = panels.midpoint(l);
                r += series_at(Complex::new(m[0], m[1]));
            }
            worst = worst.max((y[l] - r).abs());
        }
        for (k, d) in disks.iter().enumerate() {
            let o = op.offsets[k];
            for i in 0..d.points() {
                let z = d.point_at(i as f64);
                let layer: f64 = (0..np).map(|j| x[j] / panels.len[j] * layer_kernel(&panels, j, z)).sum();
                let r = series_at(z) + layer - x[o + 2 * d.order];
                worst = worst.max((y[o + i] - r).abs());
            }
        }
        let s_panels: f64 = x[..np].iter().map(|v| v.abs()).sum();
        eprintln!("{}: {} disks, max |FMM - direct| = {worst:.2e}, S = {s_total:.1} + {s_panels:.1}", ws.name, disks.len());
        assert!(worst <= 1e-13 * (s_total + s_panels), "max |FMM - direct| = {worst:e} (S = {s_total} + {s_panels})");
    }
}
