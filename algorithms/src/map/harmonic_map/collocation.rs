//! The collocation operator of the panel system applied in O(N log N), for
//! the iterative solve (DESIGN.md section 16, "The map at scale"; the
//! system is section 2's):
//!
//! `y_l = Σ_j A_lj μ_j - [l on obstacle k] Q_k` (l < N), `y_{N+k} = Σ_{j on k} μ_j`,
//!
//! with `A_lj = w_j(c_l) / L_j` (unknowns the charges μ_j = L_j σ_j, as in
//! the dense matrix). The geometry is fixed, so everything that depends on
//! it alone is computed once:
//!
//! - a k-d tree over all panels (split at the median midpoint along the
//!   longer side, leaves of at most [`LEAF`] panels), whatever loop they
//!   are on, so that a far group of obstacles is one expansion: centres z_c
//!   and radii r;
//! - for every collocation point, its far list (nodes with ρ = r/R ≤
//!   [`FAR_RHO`], with the number of terms n that keeps
//!   2ρ^{n+1}/(1-ρ) ≤ [`RELATIVE_TOLERANCE`]) and its near field, the exact
//!   entries A_lj of the leaves it must open, as a sparse matrix. The near
//!   field includes panel l itself, whose entry is the self term
//!   2L(ln(L/2) - 1) / L (the closed form there, checked in the tests).
//!
//! Per product only the expansions change: the moments
//! `M_k = Σ_j μ_j avg_{s∈panel j} (s - z_c)^k` (leaves from the panels,
//! parents by the exact binomial shift
//! `M_k(z_1) = Σ_{i≤k} C(k,i) (z_0 - z_1)^{k-i} M_i(z_0)`), and the far
//! field `Σ_j μ_j w_j(z)/L_j = 2 M_0 ln|z - z_c| - Re Σ_{k≥1} (2/k) M_k t^k`,
//! t = 1/(z - z_c). Its error is at most 2 S ρ^{n+1}/((n+1)(1-ρ)) per node
//! (S = Σ|μ_j| of the node), so the product is within
//! RELATIVE_TOLERANCE·‖μ‖₁ of the dense one.

use super::panels::Panels;
use nalgebra::Complex;
use rayon::prelude::*;

type C = Complex<f64>;

/// Most panels in a leaf (as the evaluation treecode).
const LEAF: usize = 8;
/// Most expansion terms.
const TERMS: usize = 34;
/// A node is expanded only when r/R is at most this.
const FAR_RHO: f64 = 0.4;
/// Truncation bound per node relative to the node's Σ|μ_j|.
const RELATIVE_TOLERANCE: f64 = 1e-13;

/// A node of a binary tree over items in an order array: a disk holding
/// them (centre, radius), the items order[lo..hi], its two children. Also
/// the node of module `disk_tree`.
#[derive(Debug, Clone)]
pub(super) struct Node {
    pub centre: C,
    pub radius: f64,
    pub lo: usize,
    pub hi: usize,
    pub children: Option<[usize; 2]>,
}

/// The operator y = A x of the (N+M)-unknown panel system.
pub(super) struct Collocation {
    n: usize,
    nodes: Vec<Node>,
    /// Panels in tree order: node i covers order[lo..hi].
    order: Vec<u32>,
    /// Obstacle of panel l (u32::MAX on the outer boundary).
    owner: Vec<u32>,
    /// Panel ranges of the obstacles.
    obstacles: Vec<std::ops::Range<usize>>,
    near_start: Vec<usize>,
    near_col: Vec<u32>,
    near_val: Vec<f64>,
    far_start: Vec<usize>,
    far_node: Vec<u32>,
    far_terms: Vec<u8>,
    /// C(k, i) at k (TERMS + 1) + i.
    binomial: Vec<f64>,
    /// Panel end points relative to nothing (A_j and B_j as complex numbers).
    ends: Vec<(C, C)>,
}

/// A_lj = w_j(c_l) / L_j, with the self term on the diagonal: the one
/// entry formula of the dense matrix, the near field and the preconditioner.
#[inline]
pub(super) fn entry(panels: &Panels, l: usize, j: usize, c: [f64; 2]) -> f64 {
    let inv_len = 1.0 / panels.len[j];
    (if l == j { super::panels::self_term(panels.len[j]) } else { panels.kernel_at(j, c[0], c[1]).w }) * inv_len
}

impl Collocation {
    pub fn build(panels: &Panels) -> Collocation {
        let n = panels.count();
        let ends: Vec<(C, C)> = (0..n)
            .map(|j| {
                let b = panels.end(j);
                (C::new(panels.ax[j], panels.ay[j]), C::new(b[0], b[1]))
            })
            .collect();
        let mut nodes = Vec::new();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let roots = if n > 0 { vec![add_node(&ends, &mut order, 0, n, &mut nodes)] } else { Vec::new() };
        let mut owner = vec![u32::MAX; n];
        let obstacles: Vec<_> = panels.loops.iter().skip(1).cloned().collect();
        for (k, r) in obstacles.iter().enumerate() {
            owner[r.clone()].iter_mut().for_each(|o| *o = k as u32);
        }
        // Interaction lists, one collocation point at a time.
        struct Lists {
            near: Vec<(u32, f64)>,
            far: Vec<(u32, u8)>,
        }
        let lists: Vec<Lists> = (0..n)
            .into_par_iter()
            .map(|l| {
                let c = panels.midpoint(l);
                let z = C::new(c[0], c[1]);
                let mut out = Lists { near: Vec::new(), far: Vec::new() };
                let mut stack: Vec<usize> = roots.clone();
                while let Some(id) = stack.pop() {
                    let node = &nodes[id];
                    let big_r = (z - node.centre).norm();
                    if let Some(t) = terms_for(node.radius / big_r) {
                        out.far.push((id as u32, t as u8));
                        continue;
                    }
                    match node.children {
                        Some([a, b]) => {
                            stack.push(b);
                            stack.push(a);
                        }
                        None => out.near.extend(order[node.lo..node.hi].iter().map(|&j| (j, entry(panels, l, j as usize, c)))),
                    }
                }
                out
            })
            .collect();
        let mut near_start = Vec::with_capacity(n + 1);
        let mut far_start = Vec::with_capacity(n + 1);
        let (near_total, far_total) = lists.iter().fold((0, 0), |(a, b), l| (a + l.near.len(), b + l.far.len()));
        let (mut near_col, mut near_val) = (Vec::with_capacity(near_total), Vec::with_capacity(near_total));
        let (mut far_node, mut far_terms) = (Vec::with_capacity(far_total), Vec::with_capacity(far_total));
        near_start.push(0);
        far_start.push(0);
        for l in lists {
            near_col.extend(l.near.iter().map(|e| e.0));
            near_val.extend(l.near.iter().map(|e| e.1));
            far_node.extend(l.far.iter().map(|e| e.0));
            far_terms.extend(l.far.iter().map(|e| e.1));
            near_start.push(near_col.len());
            far_start.push(far_node.len());
        }
        let mut binomial = vec![0.0; (TERMS + 1) * (TERMS + 1)];
        for k in 0..=TERMS {
            binomial[k * (TERMS + 1)] = 1.0;
            for i in 1..=k {
                binomial[k * (TERMS + 1) + i] =
                    binomial[(k - 1) * (TERMS + 1) + i - 1] + if i < k { binomial[(k - 1) * (TERMS + 1) + i] } else { 0.0 };
            }
        }
        Collocation { n, nodes, order, owner, obstacles, near_start, near_col, near_val, far_start, far_node, far_terms, binomial, ends }
    }

    /// Number of unknowns N + M.
    pub fn size(&self) -> usize {
        self.n + self.obstacles.len()
    }

    /// Stored far-field (point, node) pairs.
    #[cfg(test)]
    pub fn far_entries(&self) -> usize {
        self.far_node.len()
    }

    /// The largest |A_lj| stored (the self terms dominate): the scale of
    /// the residual check.
    pub fn max_abs_entry(&self) -> f64 {
        self.near_val.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0)
    }

    /// out = A x, x = [μ_1..μ_N, Q_1..Q_M].
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let beta = self.expansions(&x[..n]);
        out[..n].par_chunks_mut(256).enumerate().for_each(|(chunk, ys)| {
            for (i, y) in ys.iter_mut().enumerate() {
                let l = chunk * 256 + i;
                let mut s = 0.0;
                for e in self.near_start[l]..self.near_start[l + 1] {
                    s += self.near_val[e] * x[self.near_col[e] as usize];
                }
                let z = (self.ends[l].0 + self.ends[l].1) * 0.5;
                // Two far nodes at a time: two independent Horner chains.
                let (lo, hi) = (self.far_start[l], self.far_start[l + 1]);
                let mut e = lo;
                while e + 1 < hi {
                    let (p, q) = (self.far_setup(z, e), self.far_setup(z, e + 1));
                    let (cp, cq) = (&beta[p.0 * (TERMS + 1)..], &beta[q.0 * (TERMS + 1)..]);
                    let (mut hp, mut hq) = (C::new(0.0, 0.0), C::new(0.0, 0.0));
                    let (np, nq) = (p.1, q.1);
                    for k in (1..=np.max(nq)).rev() {
                        if k <= np {
                            hp = (hp + cp[k]) * p.2;
                        }
                        if k <= nq {
                            hq = (hq + cq[k]) * q.2;
                        }
                    }
                    s += cp[0].re * p.3 - hp.re + cq[0].re * q.3 - hq.re;
                    e += 2;
                }
                if e < hi {
                    let p = self.far_setup(z, e);
                    let cp = &beta[p.0 * (TERMS + 1)..];
                    let mut hp = C::new(0.0, 0.0);
                    for k in (1..=p.1).rev() {
                        hp = (hp + cp[k]) * p.2;
                    }
                    s += cp[0].re * p.3 - hp.re;
                }
                if self.owner[l] != u32::MAX {
                    s -= x[n + self.owner[l] as usize];
                }
                *y = s;
            }
        });
        for (k, r) in self.obstacles.iter().enumerate() {
            out[n + k] = x[r.clone()].iter().sum();
        }
    }

    /// Far entry e of the point z: (node, terms, t = 1/(z - z_c), ln|z - z_c|).
    #[inline(always)]
    fn far_setup(&self, z: C, e: usize) -> (usize, usize, C, f64) {
        let id = self.far_node[e] as usize;
        let dz = z - self.nodes[id].centre;
        let r2 = dz.norm_sqr();
        (id, self.far_terms[e] as usize, C::new(dz.re / r2, -dz.im / r2), 0.5 * r2.ln())
    }

    /// β_0 = 2 M_0 and β_k = (2/k) M_k of every node, (TERMS + 1) per node.
    fn expansions(&self, mu: &[f64]) -> Vec<C> {
        let w = TERMS + 1;
        let mut moments = vec![C::new(0.0, 0.0); self.nodes.len() * w];
        // Children come after their parent: run backwards.
        for id in (0..self.nodes.len()).rev() {
            let node = &self.nodes[id];
            let (done, rest) = moments.split_at_mut(id * w + w);
            let m = &mut done[id * w..];
            match node.children {
                None => {
                    for &j in &self.order[node.lo..node.hi] {
                        let j = j as usize;
                        let (a, b) = (self.ends[j].0 - node.centre, self.ends[j].1 - node.centre);
                        // avg (s - z_c)^k = H_k / (k+1), H_k = a H_{k-1} + b^k.
                        let (mut h, mut b_pow) = (C::new(1.0, 0.0), C::new(1.0, 0.0));
                        m[0] += mu[j];
                        for (k, mk) in m.iter_mut().enumerate().skip(1) {
                            b_pow *= b;
                            h = a * h + b_pow;
                            *mk += h * (mu[j] / (k + 1) as f64);
                        }
                    }
                }
                Some(children) => {
                    for c in children {
                        let d = self.nodes[c].centre - node.centre;
                        let child = &rest[(c - id - 1) * w..(c - id) * w];
                        let mut d_pow = [C::new(1.0, 0.0); TERMS + 1];
                        for k in 1..=TERMS {
                            d_pow[k] = d_pow[k - 1] * d;
                        }
                        for k in 0..=TERMS {
                            let row = &self.binomial[k * w..k * w + k + 1];
                            let mut s = C::new(0.0, 0.0);
                            for i in 0..=k {
                                s += child[i] * (row[i]) * d_pow[k - i];
                            }
                            m[k] += s;
                        }
                    }
                }
            }
        }
        for node_m in moments.chunks_mut(w) {
            node_m[0] *= 2.0;
            for (k, mk) in node_m.iter_mut().enumerate().skip(1) {
                *mk *= 2.0 / k as f64;
            }
        }
        moments
    }
}

/// Terms n for ratio ρ = r/R: the smallest with 2ρ^{n+1}/(1-ρ) ≤
/// RELATIVE_TOLERANCE, or None (open the node) when ρ > FAR_RHO or n > TERMS.
fn terms_for(rho: f64) -> Option<usize> {
    if !(rho <= FAR_RHO) {
        return None;
    }
    if rho == 0.0 {
        return Some(0);
    }
    let need = (2.0 / (RELATIVE_TOLERANCE * (1.0 - rho))).ln() / -rho.ln(); // ≥ n + 1
    let n = (need.ceil() - 1.0).max(0.0) as usize;
    (n <= TERMS).then_some(n)
}

/// Adds the node over panels order[lo..hi) and its subtree (reordering
/// that slice: the median split); returns its index.
fn add_node(ends: &[(C, C)], order: &mut [u32], lo: usize, hi: usize, nodes: &mut Vec<Node>) -> usize {
    let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &j in &order[lo..hi] {
        let (a, b) = ends[j as usize];
        for p in [a, b] {
            xmin = xmin.min(p.re);
            ymin = ymin.min(p.im);
            xmax = xmax.max(p.re);
            ymax = ymax.max(p.im);
        }
    }
    let centre = C::new(0.5 * (xmin + xmax), 0.5 * (ymin + ymax));
    let radius = order[lo..hi].iter().fold(0.0f64, |r, &j| {
        let (a, b) = ends[j as usize];
        r.max((a - centre).norm()).max((b - centre).norm())
    });
    let id = nodes.len();
    nodes.push(Node { centre, radius, lo, hi, children: None });
    if hi - lo > LEAF {
        let mid = lo + (hi - lo) / 2;
        let along_x = xmax - xmin >= ymax - ymin;
        let key = |j: &u32| {
            let (a, b) = ends[*j as usize];
            if along_x { a.re + b.re } else { a.im + b.im }
        };
        order[lo..hi].select_nth_unstable_by(mid - lo, |p, q| key(p).total_cmp(&key(q)));
        let left = add_node(ends, order, lo, mid, nodes);
        let right = add_node(ends, order, mid, hi, nodes);
        nodes[id].children = Some([left, right]);
    }
    id
}
