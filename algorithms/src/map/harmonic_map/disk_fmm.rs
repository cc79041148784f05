//! The hybrid product's rows on the disks (module `disk_series`) by the fast
//! multipole method: every disk's circle gets one local expansion of the
//! far field, instead of a treecode walk from each of its collocation
//! points (DESIGN.md section 16, "The map at scale").
//!
//! The tree is module `disk_tree`'s with one disk a leaf, so that a leaf's
//! circle is its disk's and its multipole is the disk's own series. Node ν
//! (centre z_ν, radius R_ν ≥ |c_j - z_ν| + r_j over its disks) carries the
//! multipole `Σ_{n=1..P} β_n (R_ν/(z - z_ν))^n` (`DiskTree::expansions`) and
//! the local expansion `L_ν(z) = Σ_{m=0..P} λ_m u^m`, u = (z - z_ν)/R_ν,
//! of the sources far from it. With t = z_B - z_A, x = R_A/t, y = -R_B/t:
//!
//! - **M2L**, disk node A to node B when ρ = (R_A + R_B)/|t| ≤ [`THETA`]:
//!   `(R_A/(z - z_A))^n = x^n Σ_{m≥0} C(n+m-1, m) y^m u^m`, so
//!   `λ_m += y^m Σ_{n ≥ 1} C(n+m-1, m) x^n β_n`. Since
//!   Σ_{n+m=s} C(n+m-1, m)|x|^n|y|^m ≤ ρ^s, keeping n + m ≤ N leaves at most
//!   S ρ^{N+1}/(1-ρ) (S the node's Σ_j max_n |α_jn|); N is the least with
//!   ρ^{N+1}/(1-ρ) ≤ [`TOLERANCE`].
//! - **M2L, panels** (module `treecode`'s expansion
//!   `G = β_0 log(z - z_A) - Σ_k β_k (z - z_A)^{-k}`, radius r_A), when
//!   (r_A + R_B)/|t| ≤ [`THETA_PANELS`]: with `log(t + R_B u) = log t -
//!   Σ_{m≥1} y^m u^m / m`, `λ_0 += β_0 log t - Σ_k β_k t^{-k}` and
//!   `λ_m += y^m (-β_0/m - Σ_k C(k+m-1, m) β_k t^{-k})`.
//! - **L2L**, parent P to child C: `L_P = Σ λ_m (a u_C + b)^m` with
//!   a = R_C/R_P, b = (z_C - z_P)/R_P, by the exact Taylor shift.
//! - **Near**: pairs of disks the dual walk cannot separate are summed at
//!   the target's points by the source's series (terms (r_j/R)^n ≤ 1e-15
//!   at the nearest point; a disk's own series on its circle among them),
//!   and the panel leaves near a disk by their exact kernel.
//!
//! The lists depend on the geometry alone and are built once; a product
//! computes the multipoles, the locals, the downward pass and the values.

use super::collocation::Node;
use super::disk_tree::{product_terms, series_re, DiskTree, P};
use super::panels::Panels;
use super::treecode::Tree;
use nalgebra::Complex;
use rayon::prelude::*;

type C = Complex<f64>;

/// Disk nodes interact by M2L when (R_A + R_B)/|z_A - z_B| ≤ THETA.
const THETA: f64 = 0.4;
/// Panel nodes (at most `treecode::MAX_TERMS` terms) interact when
/// (r_A + R_B)/|t| ≤ THETA_PANELS: 0.3^33 < 1e-17, so cutting the panel
/// expansion at its 32 terms costs nothing.
const THETA_PANELS: f64 = 0.3;
/// Most panels in a leaf of the panel tree the product takes: the
/// evaluation's leaves of 8 (3.2 m on an 80 m field) left every disk
/// within 7 m of the wall summing 16–32 panel kernels a point.
pub(super) const PANEL_LEAF: usize = 2;
/// Truncation of an M2L, relative to the source's coefficients.
const TOLERANCE: f64 = 1e-15;

/// Terms N of an M2L at separation ρ: the least with ρ^{N+1}/(1-ρ) ≤ tol,
/// at most P.
fn m2l_terms(rho: f64, tol: f64) -> u8 {
    if !(rho > 0.0) {
        return 1;
    }
    let n = ((tol * (1.0 - rho)).ln() / rho.ln()).ceil() - 1.0;
    (n.max(1.0) as usize).min(P) as u8
}

/// The precomputed lists (module doc).
pub(super) struct DiskFmm {
    tree: DiskTree,
    geometry: Vec<(C, f64)>,
    /// Node of each disk's leaf.
    leaf_of: Vec<usize>,
    /// Disk k's collocation points at points[start[k]..start[k + 1]].
    points: Vec<C>,
    start: Vec<usize>,
    /// Per target node: (source node, N) at m2l[m2l_start[b]..m2l_start[b+1]].
    m2l_start: Vec<usize>,
    m2l: Vec<(u32, u8)>,
    /// Per target node: (panel tree node, N).
    panel_m2l_start: Vec<usize>,
    panel_m2l: Vec<(u32, u8)>,
    /// Per target disk: (source disk, terms) summed directly.
    near_start: Vec<usize>,
    near: Vec<(u32, u16)>,
    /// Per target disk: panel ranges lo..hi summed directly.
    panel_near_start: Vec<usize>,
    panel_near: Vec<(u32, u32)>,
    /// C(n + m - 1, m) at n (P + 1) + m, n, m ≤ P.
    binomial: Vec<f64>,
}

/// Groups (target, item) pairs by target, keeping the walk's order
/// within a target (a stable sort): `start` of length targets + 1.
fn group<T>(targets: usize, mut pairs: Vec<(usize, T)>) -> (Vec<usize>, Vec<T>) {
    pairs.sort_by_key(|p| p.0);
    let mut start = vec![0usize; targets + 1];
    for &(t, _) in &pairs {
        start[t + 1] += 1;
    }
    for i in 0..targets {
        start[i + 1] += start[i];
    }
    (start, pairs.into_iter().map(|p| p.1).collect())
}

impl DiskFmm {
    /// The lists for disks (centre, radius) of series orders `orders` and
    /// collocation points `points` (disk k's `counts[k]` of them in turn),
    /// with the panels of `panel_tree` (built with [`PANEL_LEAF`]; its
    /// nodes depend on the geometry alone, so it may carry any densities).
    pub fn build(
        geometry: Vec<(C, f64)>,
        orders: Vec<usize>,
        points: Vec<C>,
        counts: &[usize],
        panel_tree: &Tree,
    ) -> DiskFmm {
        let tree = DiskTree::build_with_leaf(&geometry, 1);
        let nodes = tree.nodes();
        let mut leaf_of = vec![0usize; geometry.len()];
        for (i, node) in nodes.iter().enumerate() {
            if node.children.is_none() {
                leaf_of[tree.disks_of(i)[0]] = i;
            }
        }
        let mut start = vec![0usize; counts.len() + 1];
        for (k, c) in counts.iter().enumerate() {
            start[k + 1] = start[k] + c;
        }
        let mut m2l = Vec::new();
        let mut near = Vec::new();
        if !nodes.is_empty() {
            dual_walk(&tree, &geometry, &orders, 0, 0, &mut m2l, &mut near);
        }
        let mut panel_m2l = Vec::new();
        let mut panel_near = Vec::new();
        if !nodes.is_empty() {
            for &root in panel_tree.roots() {
                panel_walk(&tree, panel_tree, root as usize, 0, &mut panel_m2l, &mut panel_near);
            }
        }
        let (m2l_start, m2l) = group(nodes.len(), m2l);
        let (panel_m2l_start, panel_m2l) = group(nodes.len(), panel_m2l);
        let (near_start, near) = group(geometry.len(), near);
        let (panel_near_start, panel_near) = group(geometry.len(), panel_near);
        let mut pascal = vec![vec![0.0f64; 2 * P + 1]; 2 * P + 1];
        for a in 0..=2 * P {
            pascal[a][0] = 1.0;
            for b in 1..=a {
                pascal[a][b] = pascal[a - 1][b - 1] + if b < a { pascal[a - 1][b] } else { 0.0 };
            }
        }
        let mut binomial = vec![0.0; (P + 1) * (P + 1)];
        for m in 0..=P {
            for n in 1..=P {
                binomial[n * (P + 1) + m] = pascal[n + m - 1][m];
            }
        }
        DiskFmm {
            tree,
            geometry,
            leaf_of,
            points,
            start,
            m2l_start,
            m2l,
            panel_m2l_start,
            panel_m2l,
            near_start,
            near,
            panel_near_start,
            panel_near,
            binomial,
        }
    }

    /// The tree (one disk a leaf), for the treecode walks from other points.
    pub fn tree(&self) -> &DiskTree {
        &self.tree
    }

    /// The disks' (centre, radius).
    pub fn geometry(&self) -> &[(C, f64)] {
        &self.geometry
    }

    /// The values at every disk's collocation points, disk by disk:
    /// Σ_j Re Σ_n α_jn (r_j/(z - c_j))^n over every disk j (its own
    /// included) plus Σ_j σ_j w_j(z) over the panels, for the disks'
    /// coefficients `alpha`, the tree's multipoles `beta`
    /// (`DiskTree::expansions` of `alpha`), and the panel tree of σ, its
    /// component `component`.
    pub fn disk_values(
        &self,
        alpha: &[Vec<C>],
        beta: &[C],
        panels: &Panels,
        sigma: &[f64],
        panel_tree: &Tree,
        component: usize,
    ) -> Vec<f64> {
        let nodes = self.tree.nodes();
        let width = P + 1;
        let zero = C::new(0.0, 0.0);
        let mut lambda = vec![zero; nodes.len() * width];
        lambda.par_chunks_mut(width).enumerate().for_each(|(b, out)| {
            let target = &nodes[b];
            for &(a, n) in &self.m2l[self.m2l_start[b]..self.m2l_start[b + 1]] {
                let source = &nodes[a as usize];
                let coefficients = &beta[a as usize * P..(a as usize + 1) * P];
                self.m2l_disks(coefficients, source, target, n as usize, out);
            }
            for &(a, n) in &self.panel_m2l[self.panel_m2l_start[b]..self.panel_m2l_start[b + 1]] {
                let e = panel_tree.expansion(a as usize, component);
                self.m2l_panels(e.log, e.terms, e.centre, target, n as usize, out);
            }
        });
        // Downward: parents come before their children.
        for i in 0..nodes.len() {
            let Some(children) = nodes[i].children else { continue };
            let parent: Vec<C> = lambda[i * width..(i + 1) * width].to_vec();
            if parent.iter().all(|c| *c == zero) {
                continue;
            }
            for ch in children {
                let (p, c) = (&nodes[i], &nodes[ch]);
                let shifted = taylor_shift(&parent, (c.centre - p.centre) / p.radius, c.radius / p.radius);
                lambda[ch * width..(ch + 1) * width].iter_mut().zip(&shifted).for_each(|(l, s)| *l += s);
            }
        }
        (0..self.geometry.len())
            .into_par_iter()
            .flat_map_iter(|k| {
                let leaf = &nodes[self.leaf_of[k]];
                let local = &lambda[self.leaf_of[k] * width..(self.leaf_of[k] + 1) * width];
                let points = &self.points[self.start[k]..self.start[k + 1]];
                let mut values: Vec<f64> = points
                    .iter()
                    .map(|&z| {
                        let u = (z - leaf.centre) / leaf.radius;
                        local.iter().rev().fold(zero, |acc, &l| acc * u + l).re
                    })
                    .collect();
                for &(j, n) in &self.near[self.near_start[k]..self.near_start[k + 1]] {
                    let (c, r) = self.geometry[j as usize];
                    add_series_at(&alpha[j as usize][..n as usize], c, r, points, &mut values);
                }
                for &(lo, hi) in &self.panel_near[self.panel_near_start[k]..self.panel_near_start[k + 1]] {
                    for (v, z) in values.iter_mut().zip(points) {
                        *v += (lo as usize..hi as usize).map(|j| sigma[j] * panels.kernel_at(j, z.re, z.im).w).sum::<f64>();
                    }
                }
                values
            })
            .collect()
    }

    /// s_m = Σ_{n=1..N-m} C(n+m-1, m) a_n for m < N, a_n = β_n x^n (n ≤
    /// `most`, 0 beyond), as separate real and imaginary sums over m (so
    /// that the loop vectorises).
    #[inline]
    fn binomial_sums(&self, beta: &[C], x: C, most: usize, n_terms: usize) -> ([f64; P + 1], [f64; P + 1]) {
        let (mut a_re, mut a_im) = ([0.0; P + 1], [0.0; P + 1]);
        let mut xp = C::new(1.0, 0.0);
        for n in 1..=most.min(n_terms) {
            xp *= x;
            let a = beta[n - 1] * xp;
            (a_re[n], a_im[n]) = (a.re, a.im);
        }
        let (mut s_re, mut s_im) = ([0.0; P + 1], [0.0; P + 1]);
        for n in 1..=n_terms {
            let row = &self.binomial[n * (P + 1)..n * (P + 1) + n_terms - n + 1];
            let (ar, ai) = (a_re[n], a_im[n]);
            for ((sr, si), b) in s_re.iter_mut().zip(s_im.iter_mut()).zip(row) {
                *sr += ar * b;
                *si += ai * b;
            }
        }
        (s_re, s_im)
    }

    /// λ_m += y^m Σ_{n=1..N-m} C(n+m-1, m) x^n β_n (module doc).
    fn m2l_disks(&self, beta: &[C], source: &Node, target: &Node, n_terms: usize, out: &mut [C]) {
        let inv_t = C::new(1.0, 0.0) / (target.centre - source.centre);
        let (x, y) = (inv_t * source.radius, -inv_t * target.radius);
        let (s_re, s_im) = self.binomial_sums(beta, x, n_terms, n_terms);
        let mut yp = C::new(1.0, 0.0);
        for m in 0..n_terms {
            out[m] += C::new(s_re[m], s_im[m]) * yp;
            yp *= y;
        }
    }

    /// A panel node's G (log coefficient `log`, terms β_k) into the local
    /// of `target` (module doc).
    fn m2l_panels(&self, log: f64, beta: &[C], centre: C, target: &Node, n_terms: usize, out: &mut [C]) {
        let t = target.centre - centre;
        let inv_t = C::new(1.0, 0.0) / t;
        let y = -inv_t * target.radius;
        let (s_re, s_im) = self.binomial_sums(beta, inv_t, beta.len(), n_terms);
        // Re(β_0 log t) = β_0 ln|t|: the branch of the log drops out.
        out[0] += C::new(log * t.norm().ln() - s_re[0], -s_im[0]);
        let mut yp = C::new(1.0, 0.0);
        for m in 1..n_terms {
            yp *= y;
            out[m] += C::new(-log / m as f64 - s_re[m], -s_im[m]) * yp;
        }
    }
}

/// values[i] += Re Σ_n α_n (r/(z_i - c))^n at every point z_i, four
/// points at a time (independent Horner chains).
fn add_series_at(alpha: &[C], c: C, r: f64, points: &[C], values: &mut [f64]) {
    let zero = C::new(0.0, 0.0);
    let mut chunks = points.chunks_exact(4);
    let mut i = 0;
    for z in &mut chunks {
        let w = [0, 1, 2, 3].map(|q| C::new(r, 0.0) / (z[q] - c));
        let mut s = [zero; 4];
        for &a in alpha.iter().rev() {
            for q in 0..4 {
                s[q] = (s[q] + a) * w[q];
            }
        }
        for q in 0..4 {
            values[i + q] += s[q].re;
        }
        i += 4;
    }
    for &z in chunks.remainder() {
        values[i] += series_re(alpha, C::new(r, 0.0) / (z - c));
        i += 1;
    }
}

/// Σ λ_m (a u + b)^m as a polynomial in u: the Taylor shift by b, then the
/// scaling by a^k.
fn taylor_shift(lambda: &[C], b: C, a: f64) -> Vec<C> {
    let mut c = lambda.to_vec();
    let deg = c.len() - 1;
    for i in 0..deg {
        for j in (i..deg).rev() {
            let next = c[j + 1];
            c[j] += b * next;
        }
    }
    let mut ak = 1.0;
    for ck in c.iter_mut() {
        *ck *= ak;
        ak *= a;
    }
    c
}

/// The dual walk over (source node a, target node b) of the disk tree:
/// M2L when separated, near disk pairs at two leaves, else the larger node
/// split (both children of a node with itself).
fn dual_walk(
    tree: &DiskTree,
    geometry: &[(C, f64)],
    orders: &[usize],
    a: usize,
    b: usize,
    m2l: &mut Vec<(usize, (u32, u8))>,
    near: &mut Vec<(usize, (u32, u16))>,
) {
    let nodes = tree.nodes();
    let (na, nb) = (&nodes[a], &nodes[b]);
    if a == b {
        match na.children {
            Some(ch) => {
                for &x in &ch {
                    for &y in &ch {
                        dual_walk(tree, geometry, orders, x, y, m2l, near);
                    }
                }
            }
            None => {
                let k = tree.disks_of(a)[0];
                near.push((k, (k as u32, orders[k] as u16)));
            }
        }
        return;
    }
    let d = (nb.centre - na.centre).norm();
    let rho = (na.radius + nb.radius) / d;
    if rho <= THETA {
        m2l.push((b, (a as u32, m2l_terms(rho, TOLERANCE))));
        return;
    }
    match (na.children, nb.children) {
        (None, None) => {
            let (j, k) = (tree.disks_of(a)[0], tree.disks_of(b)[0]);
            let (cj, rj) = geometry[j];
            let (ck, rk) = geometry[k];
            // At the nearest point of circle k to c_j.
            let terms = product_terms(rj / ((ck - cj).norm() - rk), orders[j]);
            near.push((k, (j as u32, terms as u16)));
        }
        (Some(ch), None) => ch.iter().for_each(|&x| dual_walk(tree, geometry, orders, x, b, m2l, near)),
        (None, Some(ch)) => ch.iter().for_each(|&y| dual_walk(tree, geometry, orders, a, y, m2l, near)),
        (Some(ca), Some(cb)) => {
            if na.radius >= nb.radius {
                ca.iter().for_each(|&x| dual_walk(tree, geometry, orders, x, b, m2l, near));
            } else {
                cb.iter().for_each(|&y| dual_walk(tree, geometry, orders, a, y, m2l, near));
            }
        }
    }
}

/// The walk over (panel tree node p, disk tree node b).
fn panel_walk(
    tree: &DiskTree,
    panel_tree: &Tree,
    p: usize,
    b: usize,
    m2l: &mut Vec<(usize, (u32, u8))>,
    near: &mut Vec<(usize, (u32, u32))>,
) {
    let e = panel_tree.expansion(p, 0);
    let nb = &tree.nodes()[b];
    let d = (nb.centre - e.centre).norm();
    let rho = (e.radius + nb.radius) / d;
    if rho <= THETA_PANELS {
        // A panel node's terms are at most 2S (S = Σ|μ_j|, module
        // treecode): 1e-16 keeps the cut below 2e-16 S.
        m2l.push((b, (p as u32, m2l_terms(rho, 0.1 * TOLERANCE))));
        return;
    }
    match (e.children, nb.children) {
        (None, None) => near.push((tree.disks_of(b)[0], (e.lo as u32, e.hi as u32))),
        (Some(cp), None) => cp.iter().for_each(|&x| panel_walk(tree, panel_tree, x as usize, b, m2l, near)),
        (None, Some(cb)) => cb.iter().for_each(|&y| panel_walk(tree, panel_tree, p, y, m2l, near)),
        (Some(cp), Some(cb)) => {
            if e.radius >= nb.radius {
                cp.iter().for_each(|&x| panel_walk(tree, panel_tree, x as usize, b, m2l, near));
            } else {
                cb.iter().for_each(|&y| panel_walk(tree, panel_tree, p, y, m2l, near));
            }
        }
    }
}
