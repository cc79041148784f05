//! Disks as exact circles carrying Fourier series (`[map] disks = "series"`,
//! DESIGN.md section 16, "The map at scale"), instead of circumscribed
//! polygons of panels.
//!
//! Outside disk k (centre c_k, radius r_k) each component of q gets the
//! series
//!
//! `u_k(z) = Re Σ_{n=1..p_k} α_kn w^n`, `w = r_k / (z - c_k)`, `α_kn = a_kn - i b_kn`,
//!
//! harmonic outside the disk and decaying like |z|⁻¹: no logarithmic term,
//! so the flux through the circle is zero exactly (the zero-flux condition
//! of DESIGN.md section 2 needs no row). On the circle, w = e^{-iθ} and
//! `u_k = Σ a_kn cos nθ - b_kn sin nθ`. The condition q = Q_k on the circle
//! is collocated at the K_k = 2p_k + 1 points θ_i = 2πi/K_k: with Q_k that is
//! K_k equations in K_k unknowns, and their own block is the discrete
//! Fourier transform, inverted exactly by
//! `Q_k = -mean(v)`, `a_kn = (2/K) Σ v_i cos nθ_i`, `b_kn = -(2/K) Σ v_i sin nθ_i`.
//!
//! The other boundaries (the outer polygon, polygon obstacles) keep their
//! panels, so the system has the unknowns [μ, Q of the polygon obstacles,
//! (a, b, Q) of each disk] and the rows [panel midpoints, zero flux of the
//! polygon obstacles, each disk's K_k points]. It is solved by GMRES with
//! the preconditioner blockdiag(panel system, each disk's DFT): the disk
//! blocks are then the identity plus the coupling to the other boundaries,
//! a second-kind system.
//!
//! **Order.** The series of disk k converges outside the circle through the
//! singularities of its continuation into the disk, which lie near the
//! limit points of the disk and its nearest neighbour (the foci of their
//! bipolar coordinates): for a disk of radius r_j at centre distance d,
//! x = (B - √(B² - 4r_k²))/2 from c_k with B = (d² + r_k² - r_j²)/d; for a
//! wall at gap g, x = h - √(h² - r_k²) with h = r_k + g. The coefficients
//! fall like ρ^n, ρ = max x / r_k, so p_k = ⌈ln ε / ln ρ⌉ for ε = 1e-11,
//! within [8, 1024] (`hapf_proto::map_settings::disk_series_order`, which
//! the resource estimate uses too). The map checks q = Q_k on every circle
//! half-way between the collocation points after the solve and refuses
//! the map when it is off by more than [`MAX_CIRCLE_ERROR`].
//!
//! **Products.** The solver's rows on the disks are one fast multipole
//! product (module `disk_fmm`: a local expansion per circle of the far
//! disks and panels); its rows at the panel midpoints take far groups of
//! disks as one expansion each (module `disk_tree`).
//!
//! **Evaluation.** Far groups of disks are one expansion each (module
//! `disk_tree`) in [`Series::add_to`]. A term
//! n of a near disk j at distance R is at most A_n (r_j/R)^n with
//! A_n = max_{m ≥ n} |α_jm|; the sum stops where the rest is below
//! [`EVAL_TOLERANCE`] (absolute, in q's units; |q| < 1).

use super::disk_fmm::{self, DiskFmm};
use super::disk_tree::{self, series_re, DiskTree, Visit};
use super::panels::Panels;
use super::treecode::{Accum, Tree};
use nalgebra::Complex;
use rayon::prelude::*;

type C = Complex<f64>;

/// Most terms a disk gets: the order rule's cap
/// (hapf_proto::map_settings::disk_series_order).
pub(super) const MAX_ORDER: usize = hapf_proto::map_settings::MAX_SERIES_ORDER;
/// Largest accepted |q - Q_k| half-way between collocation points.
pub(super) const MAX_CIRCLE_ERROR: f64 = 1e-6;
/// Absolute truncation of the evaluated series (q is of order 1).
const EVAL_TOLERANCE: f64 = 1e-14;

/// One disk of the normalised frame and its series' order.
#[derive(Debug, Clone)]
pub(super) struct Disk {
    pub centre: C,
    pub radius: f64,
    pub order: usize,
    /// Index of the obstacle in the workspace.
    pub obstacle: usize,
}

impl Disk {
    /// Collocation points K = 2p + 1.
    pub fn points(&self) -> usize {
        2 * self.order + 1
    }

    /// The point at angle 2π t / K on the circle (t need not be whole).
    pub fn point_at(&self, t: f64) -> C {
        let theta = 2.0 * std::f64::consts::PI * t / self.points() as f64;
        self.centre + C::new(theta.cos(), theta.sin()) * self.radius
    }

    /// w = r / (z - c).
    #[inline]
    fn w(&self, z: C) -> C {
        C::new(self.radius, 0.0) / (z - self.centre)
    }

    /// Terms kept in a product at z (`disk_tree::product_terms`).
    fn product_terms(&self, z: C) -> u16 {
        disk_tree::product_terms(self.radius / (z - self.centre).norm(), self.order) as u16
    }
}

/// α_n = a_n - i b_n, n = 1..p, from a disk's block [a_1, b_1, ..., a_p, b_p]
/// of the unknowns.
fn coefficients(block: &[f64], p: usize) -> Vec<C> {
    (0..p).map(|n| C::new(block[2 * n], -block[2 * n + 1])).collect()
}

/// The solved series of every disk: α_kn for q_x and q_y, and the tail
/// bounds A_n for the evaluation's truncation.
#[derive(Debug, Clone, Default)]
pub(super) struct Series {
    pub disks: Vec<Disk>,
    /// alpha[k][i][n - 1] = α_kn of component i.
    alpha: Vec<[Vec<C>; 2]>,
    /// ln max_{m ≥ n} |α_km| over both components, n = 1..=p (index n - 1),
    /// and -∞ past the end.
    ln_tail: Vec<Vec<f64>>,
    pub punctures: Vec<[f64; 2]>,
    tree: DiskTree,
    /// The tree's node expansions of q_x and q_y, and their largest |β|.
    beta: [Vec<C>; 2],
    beta_max: f64,
}

impl Series {
    /// From the solution columns: disk k's block at `offsets[k]`.
    pub fn from_solution(disks: Vec<Disk>, offsets: &[usize], x: [&[f64]; 2]) -> Series {
        let mut alpha = Vec::with_capacity(disks.len());
        let mut ln_tail = Vec::with_capacity(disks.len());
        let mut punctures = Vec::with_capacity(disks.len());
        for (k, d) in disks.iter().enumerate() {
            let o = offsets[k];
            let p = d.order;
            let a = [0, 1].map(|i| coefficients(&x[i][o..], p));
            let mut tail = vec![f64::NEG_INFINITY; p];
            let mut m = 0.0f64;
            for n in (0..p).rev() {
                m = m.max(a[0][n].norm()).max(a[1][n].norm());
                tail[n] = m.ln();
            }
            punctures.push([x[0][o + 2 * p], x[1][o + 2 * p]]);
            alpha.push(a);
            ln_tail.push(tail);
        }
        let geometry: Vec<(C, f64)> = disks.iter().map(|d| (d.centre, d.radius)).collect();
        let tree = DiskTree::build(&geometry);
        let beta = [0, 1].map(|i| tree.expansions(&geometry, |k| &alpha[k][i][..]));
        let beta_max = beta.iter().flatten().fold(0.0f64, |m, b| m.max(b.norm()));
        Series { disks, alpha, ln_tail, punctures, tree, beta, beta_max }
    }

    /// Coefficients kept [count]: the map's memory.
    pub fn coefficient_count(&self) -> usize {
        self.disks.iter().map(|d| d.order).sum()
    }

    /// Terms of disk k needed at ρ = r/R for EVAL_TOLERANCE: the least n
    /// with A_{n+1} ρ^{n+1} / (1 - ρ) ≤ tolerance (binary search: the
    /// bound falls with n); all of them when `all`.
    fn eval_terms(&self, k: usize, rho: f64, all: bool) -> usize {
        let p = self.disks[k].order;
        if all || rho >= 1.0 - 1e-9 {
            return p;
        }
        let ln_rho = rho.ln();
        let limit = EVAL_TOLERANCE.ln() + (1.0 - rho).ln();
        let fits = |n: usize| n >= p || self.ln_tail[k][n] + (n + 1) as f64 * ln_rho <= limit;
        let (mut lo, mut hi) = (0usize, p);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if fits(mid) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// Adds every disk's u_k and ∇u_k (both components) at z, normalised
    /// frame: far groups by their node expansions, near disks by their own
    /// series; `all` sums every disk's whole series (the direct reference).
    /// Returns the disk z lies in, if any: only a near disk can hold z (a
    /// node used as one expansion is at least 2.5 of its radii away).
    pub fn add_to(&self, acc: &mut Accum, z: C, all: bool) -> Option<usize> {
        let mut inside = None;
        if all {
            for k in 0..self.disks.len() {
                inside = inside.or(self.add_disk(acc, k, z, true));
            }
            return inside;
        }
        let tolerance = EVAL_TOLERANCE / self.beta_max.max(f64::MIN_POSITIVE);
        self.tree.visit(z, tolerance, |v| match v {
            Visit::Far(i, n) => {
                let (w, radius) = self.tree.frame(i, z);
                let b = [&self.beta[0][i * disk_tree::P..], &self.beta[1][i * disk_tree::P..]];
                add_series(acc, [&b[0][..n], &b[1][..n]], w, radius);
            }
            Visit::Near(k) => inside = inside.or(self.add_disk(acc, k, z, false)),
        });
        inside
    }

    /// Adds disk k's series at z; Some(k) when z lies inside the disk.
    fn add_disk(&self, acc: &mut Accum, k: usize, z: C, all: bool) -> Option<usize> {
        let d = &self.disks[k];
        let dz = z - d.centre;
        let w = C::new(d.radius, 0.0) / dz;
        let terms = self.eval_terms(k, w.norm(), all);
        if terms > 0 {
            add_series(acc, [&self.alpha[k][0][..terms], &self.alpha[k][1][..terms]], w, d.radius);
        }
        (dz.norm_sqr() < d.radius * d.radius).then_some(k)
    }
}

/// Adds Re F and ∇ Re F of F(z) = Σ_n α_n w^n, w = r/(z - c), for both
/// components: with s = Σ α_n w^n and t = Σ n α_n w^n, F' = -(w / r) t,
/// ∂/∂x = Re F', ∂/∂y = -Im F'.
#[inline]
fn add_series(acc: &mut Accum, alpha: [&[C]; 2], w: C, radius: f64) {
    let zero = C::new(0.0, 0.0);
    let (ax, ay) = (alpha[0], alpha[1]);
    let (mut sx, mut sy, mut tx, mut ty) = (zero, zero, zero, zero);
    for n in (0..ax.len()).rev() {
        let nf = (n + 1) as f64;
        sx = (sx + ax[n]) * w;
        sy = (sy + ay[n]) * w;
        tx = (tx + ax[n] * nf) * w;
        ty = (ty + ay[n] * nf) * w;
    }
    let f = -w / radius;
    for (i, (s, t)) in [(sx, tx), (sy, ty)].into_iter().enumerate() {
        let dfdz = f * t;
        acc.q[i] += s.re;
        acc.j[i][0] += dfdz.re;
        acc.j[i][1] -= dfdz.im;
    }
}

/// The panel part of the hybrid system, with its own solve for the
/// preconditioner.
pub(super) enum PanelPart {
    /// Dense matrix and its LU.
    Dense { a: nalgebra::DMatrix<f64>, lu: super::lu::Lu },
    /// The treecode product and block-Jacobi.
    Tree { op: super::collocation::Collocation, pre: super::precondition::BlockJacobi },
}

impl PanelPart {
    fn size(&self) -> usize {
        match self {
            PanelPart::Dense { a, .. } => a.nrows(),
            PanelPart::Tree { op, .. } => op.size(),
        }
    }

    fn apply(&self, x: &[f64], out: &mut [f64]) {
        match self {
            PanelPart::Dense { a, .. } => {
                let n = a.nrows();
                out.fill(0.0);
                for (j, col) in a.as_slice().chunks(n).enumerate() {
                    let xj = x[j];
                    if xj != 0.0 {
                        out.iter_mut().zip(col).for_each(|(o, v)| *o += v * xj);
                    }
                }
            }
            PanelPart::Tree { op, .. } => op.apply(x, out),
        }
    }

    fn precondition(&self, v: &mut [f64]) {
        match self {
            PanelPart::Dense { lu, .. } => {
                let mut m = nalgebra::DMatrix::from_column_slice(v.len(), 1, v);
                lu.solve_in_place(&mut m);
                v.copy_from_slice(m.as_slice());
            }
            PanelPart::Tree { pre, .. } => pre.apply(v),
        }
    }

    pub fn max_abs_entry(&self) -> f64 {
        match self {
            PanelPart::Dense { a, .. } => a.amax().max(1.0),
            PanelPart::Tree { op, .. } => op.max_abs_entry(),
        }
    }
}

/// The hybrid system's operator and preconditioner (module doc).
pub(super) struct Hybrid<'a> {
    panels: &'a Panels,
    disks: &'a [Disk],
    part: PanelPart,
    /// Start of disk k's unknowns and rows.
    pub offsets: Vec<usize>,
    size: usize,
    /// The panel midpoints (the first rows).
    midpoints: Vec<C>,
    /// The disks' rows by the fast multipole method, and its tree (one
    /// disk a leaf), from which each midpoint has its far nodes (with
    /// terms) at far[far_start[t]..far_start[t + 1]] and its near disks
    /// (with terms) likewise.
    fmm: DiskFmm,
    far_start: Vec<usize>,
    far: Vec<(u32, u8)>,
    near_start: Vec<usize>,
    near: Vec<(u32, u16)>,
    /// cos and sin of 2π m / K for each disk, m < K.
    trig: Vec<(Vec<f64>, Vec<f64>)>,
}

impl<'a> Hybrid<'a> {
    pub fn build(panels: &'a Panels, disks: &'a [Disk], part: PanelPart) -> Hybrid<'a> {
        let np = panels.count();
        let pp = part.size();
        let mut offsets = Vec::with_capacity(disks.len());
        let mut o = pp;
        for d in disks {
            offsets.push(o);
            o += d.points();
        }
        let size = o;
        let midpoints: Vec<C> = (0..np)
            .map(|l| {
                let m = panels.midpoint(l);
                C::new(m[0], m[1])
            })
            .collect();
        let points: Vec<C> = disks.iter().flat_map(|d| (0..d.points()).map(|i| d.point_at(i as f64))).collect();
        let counts: Vec<usize> = disks.iter().map(Disk::points).collect();
        let geometry: Vec<(C, f64)> = disks.iter().map(|d| (d.centre, d.radius)).collect();
        let orders: Vec<usize> = disks.iter().map(|d| d.order).collect();
        let zero = vec![0.0; np];
        let structure = Tree::build_with_leaf(panels, &[zero.clone(), zero], disk_fmm::PANEL_LEAF);
        let fmm = DiskFmm::build(geometry, orders, points, &counts, &structure);
        let lists: Vec<_> = midpoints.par_iter().map(|&z| fmm.tree().interactions(z, disk_tree::PRODUCT_TOLERANCE)).collect();
        let (mut far_start, mut far, mut near_start, mut near) = (vec![0], Vec::new(), vec![0], Vec::new());
        for (l, &z) in lists.into_iter().zip(&midpoints) {
            far.extend(l.far);
            near.extend(l.near.iter().map(|&k| (k, disks[k as usize].product_terms(z))));
            far_start.push(far.len());
            near_start.push(near.len());
        }
        let trig = disks
            .iter()
            .map(|d| {
                let k = d.points();
                (0..k)
                    .map(|m| {
                        let t = 2.0 * std::f64::consts::PI * m as f64 / k as f64;
                        (t.cos(), t.sin())
                    })
                    .unzip()
            })
            .collect();
        Hybrid { panels, disks, part, offsets, size, midpoints, fmm, far_start, far, near_start, near, trig }
    }

    pub fn size(&self) -> usize {
        self.size
    }

    pub fn max_abs_entry(&self) -> f64 {
        self.part.max_abs_entry()
    }

    /// out = A x.
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        let np = self.panels.count();
        let pp = self.part.size();
        self.part.apply(&x[..pp], &mut out[..pp]);
        // The panels' single layer at the disks' points, with σ_j = μ_j / L_j.
        let sigma = [(0..np).map(|j| x[j] / self.panels.len[j]).collect::<Vec<_>>(), vec![0.0; np]];
        let tree = Tree::build_with_leaf(self.panels, &sigma, disk_fmm::PANEL_LEAF);
        // The disks' coefficients α_kn = a_kn - i b_kn, and the tree's
        // expansions of them.
        let alpha: Vec<Vec<C>> = self
            .disks
            .iter()
            .zip(&self.offsets)
            .map(|(d, &o)| coefficients(&x[o..], d.order))
            .collect();
        let disk_tree = self.fmm.tree();
        let beta = disk_tree.expansions(self.fmm.geometry(), |k| &alpha[k][..]);
        // The disks' series at the panel midpoints, by the treecode.
        let at_midpoints: Vec<f64> = (0..np)
            .into_par_iter()
            .map(|t| {
                let z = self.midpoints[t];
                let mut s = 0.0;
                for &(i, n) in &self.far[self.far_start[t]..self.far_start[t + 1]] {
                    s += disk_tree.value(&beta, i as usize, z, n as usize);
                }
                for &(j, n) in &self.near[self.near_start[t]..self.near_start[t + 1]] {
                    let j = j as usize;
                    s += series_re(&alpha[j][..n as usize], self.disks[j].w(z));
                }
                s
            })
            .collect();
        out[..np].iter_mut().zip(at_midpoints).for_each(|(o, v)| *o += v);
        // Everything at the disks' points, by the fast multipole method.
        let at_disks = self.fmm.disk_values(&alpha, &beta, self.panels, &sigma[0], &tree, 0);
        out[pp..].copy_from_slice(&at_disks);
        for (k, d) in self.disks.iter().enumerate() {
            let o = self.offsets[k];
            let q = x[o + 2 * d.order];
            out[o..o + d.points()].iter_mut().for_each(|y| *y -= q);
        }
    }

    /// v ← M⁻¹ v: the panel system's solve, and each disk's inverse DFT.
    pub fn precondition(&self, v: &mut [f64]) {
        let pp = self.part.size();
        let (head, tail) = v.split_at_mut(pp);
        self.part.precondition(head);
        let mut rest = tail;
        for (k, d) in self.disks.iter().enumerate() {
            let (block, next) = rest.split_at_mut(d.points());
            rest = next;
            let kk = d.points();
            let (cos, sin) = &self.trig[k];
            let values = block.to_vec();
            let mean = values.iter().sum::<f64>() / kk as f64;
            for n in 1..=d.order {
                let (mut a, mut b) = (0.0, 0.0);
                for (i, v) in values.iter().enumerate() {
                    let m = (n * i) % kk;
                    a += v * cos[m];
                    b += v * sin[m];
                }
                block[2 * (n - 1)] = 2.0 * a / kk as f64;
                block[2 * (n - 1) + 1] = -2.0 * b / kk as f64;
            }
            block[2 * d.order] = -mean;
        }
    }
}
