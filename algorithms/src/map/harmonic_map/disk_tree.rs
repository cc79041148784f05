//! Far disks as one expansion: a k-d tree over the disks of module
//! `disk_series`, so that a point sums the series of the disks near it
//! and one expansion per far group (a treecode, as module `collocation`
//! does for panels; DESIGN.md section 16, "The map at scale").
//!
//! Node ν (centre z_ν, radius R_ν ≥ |c_j - z_ν| + r_j over its disks)
//! carries `F_ν(z) = Σ_{m=1..P} β_m (R_ν / (z - z_ν))^m`, the sum of its disks'
//! series re-expanded about z_ν by
//! `(z - c)^{-n} = Σ_{m ≥ n} C(m-1, n-1) δ^{m-n} (z - z_ν)^{-m}`, δ = c - z_ν:
//!
//! `β_m = Σ_j Σ_{n ≤ m} α_jn (r_j/R_ν)^n C(m-1, n-1) (δ_j/R_ν)^{m-n}`,
//!
//! and a parent from its children by the same shift. Since |δ| + r ≤ R,
//! Σ_n C(m-1, n-1)(r/R)^n(|δ|/R)^{m-n} ≤ 1, so |β_m| ≤ Σ_j max_n |α_jn|
//! and the tail beyond P is at most that times ρ^{P+1}/(1-ρ), ρ = R/|z - z_ν|
//! ≤ [`THETA`]: with P = [`P`] = 40 and θ = 0.4, 5e-17 of the node's
//! coefficients. Disk series longer than P are cut at P in a node's
//! expansion; their terms n > P are at most (r/|z - c|)^n ≤ (1/2)^n there
//! (|z - c| ≥ R + r when |z - z_ν| ≥ 2R), below 1e-12 of α.

use super::collocation::Node;
use nalgebra::Complex;

type C = Complex<f64>;

/// Terms of a node expansion.
pub(super) const P: usize = 40;
/// A node is used as one expansion at z when R / |z - z_ν| ≤ THETA.
pub(super) const THETA: f64 = 0.4;
/// Most disks in a leaf of the evaluation tree ([`DiskTree::build`]).
const LEAF: usize = 4;

/// The tree, over disks given as (centre, radius).
#[derive(Debug, Clone, Default)]
pub(super) struct DiskTree {
    nodes: Vec<Node>,
    order: Vec<usize>,
    /// C(m - 1, n - 1) at m (P + 1) + n.
    binomial: Vec<f64>,
    /// Most disks in a leaf.
    leaf: usize,
}

/// Truncation of a near disk's series in the solver's products: terms
/// (r/R)^n below it are dropped (relative to the series' coefficients).
pub(super) const PRODUCT_TOLERANCE: f64 = 1e-15;

/// Terms of a series of `order` kept where w = r/R is `rho`: the least n
/// with rho^n ≤ [`PRODUCT_TOLERANCE`], all of them on or inside the circle,
/// at least 1.
pub(super) fn product_terms(rho: f64, order: usize) -> usize {
    let n = if !(rho < 1.0 - 1e-12) { order } else { (PRODUCT_TOLERANCE.ln() / rho.ln()).ceil() as usize };
    n.clamp(1, order)
}

/// Re Σ_{n=1..} a_n w^n by Horner: a disk's series (w = r/(z - c)) or a
/// node's (w = R/(z - z_ν)).
#[inline]
pub(super) fn series_re(a: &[C], w: C) -> f64 {
    a.iter().rev().fold(C::new(0.0, 0.0), |s, &an| (s + an) * w).re
}

/// One step of [`DiskTree::visit`]: a node as one expansion with its
/// terms, or one disk by itself.
pub(super) enum Visit {
    Far(usize, usize),
    Near(usize),
}

/// What a point sums: far nodes with their terms, near disks.
#[derive(Debug, Clone, Default)]
pub(super) struct Interactions {
    pub far: Vec<(u32, u8)>,
    pub near: Vec<u32>,
}

impl DiskTree {
    /// The tree with leaves of at most [`LEAF`] disks, for evaluation at
    /// points.
    pub fn build(disks: &[(C, f64)]) -> DiskTree {
        DiskTree::build_with_leaf(disks, LEAF)
    }

    /// The tree with leaves of at most `leaf` disks (module `disk_fmm`
    /// takes one disk a leaf, whose node is then that disk's own circle).
    pub fn build_with_leaf(disks: &[(C, f64)], leaf: usize) -> DiskTree {
        let mut binomial = vec![0.0; (P + 1) * (P + 1)];
        for m in 1..=P {
            binomial[m * (P + 1) + 1] = 1.0;
            for n in 2..=m {
                binomial[m * (P + 1) + n] =
                    binomial[(m - 1) * (P + 1) + n - 1] + if n < m { binomial[(m - 1) * (P + 1) + n] } else { 0.0 };
            }
        }
        let mut tree = DiskTree { nodes: Vec::new(), order: (0..disks.len()).collect(), binomial, leaf: leaf.max(1) };
        if !disks.is_empty() {
            tree.add(disks, 0, disks.len());
        }
        tree
    }

    fn add(&mut self, disks: &[(C, f64)], lo: usize, hi: usize) -> usize {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for &k in &self.order[lo..hi] {
            let (c, r) = disks[k];
            (x0, y0, x1, y1) = (x0.min(c.re - r), y0.min(c.im - r), x1.max(c.re + r), y1.max(c.im + r));
        }
        let mut centre = C::new(0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut radius = self.order[lo..hi].iter().map(|&k| (disks[k].0 - centre).norm() + disks[k].1).fold(0.0, f64::max);
        if hi - lo == 1 {
            // One disk: its own circle, so that its expansion is its series.
            (centre, radius) = disks[self.order[lo]];
        }
        let id = self.nodes.len();
        self.nodes.push(Node { centre, radius, lo, hi, children: None });
        if hi - lo > self.leaf {
            let along_x = x1 - x0 >= y1 - y0;
            let key = |k: &usize| if along_x { disks[*k].0.re } else { disks[*k].0.im };
            self.order[lo..hi].sort_by(|a, b| key(a).total_cmp(&key(b)));
            let mid = lo + (hi - lo) / 2;
            let a = self.add(disks, lo, mid);
            let b = self.add(disks, mid, hi);
            self.nodes[id].children = Some([a, b]);
        }
        id
    }

    /// The nodes, parents before their children (node 0 the root).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The disks of node i.
    pub fn disks_of(&self, i: usize) -> &[usize] {
        &self.order[self.nodes[i].lo..self.nodes[i].hi]
    }

    /// Walks the tree from z, a point outside every disk: [`Visit::Far`]
    /// for each node used as one expansion, with the terms n ≤ P that make
    /// ρ^n ≤ `tolerance`, and [`Visit::Near`] for each disk summed itself.
    #[inline]
    pub fn visit(&self, z: C, tolerance: f64, mut f: impl FnMut(Visit)) {
        if self.nodes.is_empty() {
            return;
        }
        let ln_tol = tolerance.ln();
        let mut stack = [0usize; 128];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = &self.nodes[i];
            let rho = node.radius / (z - node.centre).norm();
            if rho <= THETA {
                f(Visit::Far(i, (ln_tol / rho.ln()).ceil().clamp(1.0, P as f64) as usize));
            } else {
                match node.children {
                    Some([a, b]) if top + 2 <= stack.len() => {
                        stack[top] = b;
                        stack[top + 1] = a;
                        top += 2;
                    }
                    _ => self.order[node.lo..node.hi].iter().for_each(|&k| f(Visit::Near(k))),
                }
            }
        }
    }

    /// [`Self::visit`]'s lists, for a point whose sums are repeated.
    pub fn interactions(&self, z: C, tolerance: f64) -> Interactions {
        let mut out = Interactions::default();
        self.visit(z, tolerance, |v| match v {
            Visit::Far(i, n) => out.far.push((i as u32, n as u8)),
            Visit::Near(k) => out.near.push(k as u32),
        });
        out
    }

    /// Every node's β_1..β_P (node-major), from the disks' coefficients:
    /// `alpha(k)` gives α_k1, α_k2, ... of disk k, `disks` their (c, r).
    pub fn expansions<'s>(&self, disks: &[(C, f64)], alpha: impl Fn(usize) -> &'s [C]) -> Vec<C> {
        let mut beta = vec![C::new(0.0, 0.0); self.nodes.len() * P];
        // Children come after their parent: fill leaves, then walk up.
        for i in (0..self.nodes.len()).rev() {
            let node = &self.nodes[i];
            let (zc, big_r) = (node.centre, node.radius);
            let mut b = [C::new(0.0, 0.0); P];
            match node.children {
                None => {
                    for &k in &self.order[node.lo..node.hi] {
                        let (c, r) = disks[k];
                        self.shift(alpha(k), r / big_r, (c - zc) / big_r, &mut b);
                    }
                }
                Some(children) => {
                    for ch in children {
                        let child = &self.nodes[ch];
                        let from: Vec<C> = beta[ch * P..(ch + 1) * P].to_vec();
                        self.shift(&from, child.radius / big_r, (child.centre - zc) / big_r, &mut b);
                    }
                }
            }
            beta[i * P..(i + 1) * P].copy_from_slice(&b);
        }
        beta
    }

    /// b_m += Σ_{n ≤ m} a_n s^n C(m-1, n-1) d^{m-n}: the expansion
    /// Σ a_n (ρ_0/(z - c))^n with radius s·R and centre z_ν + d·R, re-expanded
    /// about z_ν in units of R.
    fn shift(&self, a: &[C], s: f64, d: C, b: &mut [C; P]) {
        let mut dpow = [C::new(1.0, 0.0); P];
        for k in 1..P {
            dpow[k] = dpow[k - 1] * d;
        }
        let mut spow = 1.0;
        for (n0, &an) in a.iter().take(P).enumerate() {
            let n = n0 + 1;
            spow *= s;
            let coef = an * spow;
            if coef == C::new(0.0, 0.0) {
                continue;
            }
            for m in n..=P {
                b[m - 1] += coef * (self.binomial[m * (P + 1) + n] * dpow[m - n]);
            }
        }
    }

    /// Re Σ_{m ≤ terms} β_m (R/(z - z_ν))^m of node i.
    #[inline]
    pub fn value(&self, beta: &[C], i: usize, z: C, terms: usize) -> f64 {
        let node = &self.nodes[i];
        let w = C::new(node.radius, 0.0) / (z - node.centre);
        series_re(&beta[i * P..i * P + terms], w)
    }

    /// Node i's (w, radius) at z, for the value and the derivative.
    #[inline]
    pub fn frame(&self, i: usize, z: C) -> (C, f64) {
        let node = &self.nodes[i];
        (C::new(node.radius, 0.0) / (z - node.centre), node.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Re Σ_n α_n (r/(z - c))^n summed disk by disk.
    fn direct(disks: &[(C, f64)], alpha: &[Vec<C>], z: C) -> f64 {
        disks
            .iter()
            .zip(alpha)
            .map(|(&(c, r), a)| series_re(a, C::new(r, 0.0) / (z - c)))
            .sum()
    }

    #[test]
    fn the_tree_sum_equals_the_disk_by_disk_sum() {
        // 60 disks on a jittered grid, series of 8 to 90 terms whose
        // coefficients fall like 0.9^n (as a close neighbour's do), read at
        // points beside the disks and far from them: within 1e-13 of the
        // direct sum (the bound of the module doc plus rounding).
        let mut disks = Vec::new();
        let mut alpha: Vec<Vec<C>> = Vec::new();
        for i in 0..60usize {
            let (gx, gy) = ((i % 10) as f64, (i / 10) as f64);
            let jitter = ((i as f64) * 1.7).sin() * 0.1;
            let r = 0.2 + 0.15 * ((i as f64) * 0.37).cos().abs();
            disks.push((C::new(gx + jitter, gy - jitter), r));
            let p = 8 + (i * 13) % 83;
            alpha.push((1..=p).map(|n| C::new(((n * i) as f64).sin(), ((n + i) as f64).cos()) * 0.9f64.powi(n as i32)).collect());
        }
        let tree = DiskTree::build(&disks);
        let beta = tree.expansions(&disks, |k| &alpha[k][..]);
        let mut far_used = 0;
        let mut worst = 0.0f64;
        for t in 0..400usize {
            let (k, phi) = (t % 60, t as f64 * 0.618 * std::f64::consts::TAU);
            let d = if t % 2 == 0 { 0.004 } else { 0.5 };
            let (c, r) = disks[k];
            let z = c + C::new(phi.cos(), phi.sin()) * (r + d);
            if disks.iter().any(|&(c2, r2)| (z - c2).norm() < r2) {
                continue;
            }
            let mut s = 0.0;
            tree.visit(z, 1e-16, |v| match v {
                Visit::Far(i, n) => {
                    far_used += 1;
                    s += tree.value(&beta, i, z, n);
                }
                Visit::Near(j) => {
                    let (c, r) = disks[j];
                    s += series_re(&alpha[j], C::new(r, 0.0) / (z - c));
                }
            });
            worst = worst.max((s - direct(&disks, &alpha, z)).abs());
        }
        assert!(far_used > 1000, "the tree must group far disks ({far_used} far nodes used)");
        assert!(worst <= 1e-13, "max |tree - direct| = {worst:e}");
    }
}
