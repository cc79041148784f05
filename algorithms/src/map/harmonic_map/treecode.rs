//! A treecode for the panel sum: the same q and J_q as the direct sum over
//! panels, to a bounded error, with far groups of panels replaced by their
//! multipole expansions (DESIGN.md section 2, "Cost of evaluation").
//!
//! Each boundary loop is split by index into a binary tree of contiguous
//! arcs (leaves of at most [`LEAF`] panels). For a node with centre z_c and
//! radius r (every panel end point within r of z_c) and a point z with
//! R = |z - z_c| > r, t = 1/(z - z_c):
//!
//! `Σ_j σ_j w_j(z) = Re G(z)`, `G(z) = β_0 log(z - z_c) - Σ_{k≥1} β_k t^k`,
//!
//! from `log(z - s) = log(z - z_c) - Σ_k (s - z_c)^k t^k / k`, with
//! `β_0 = 2 Σ μ_j`, `β_k = (2 / (k (k+1))) Σ_j μ_j H_jk`, μ_j = σ_j L_j the
//! panel charge and `H_jk = Σ_{i=0..k} b^i a^{k-i}` (a = A_j - z_c,
//! b = B_j - z_c), so that `∫_panel (s - z_c)^k ds = L_j H_jk / (k+1)`
//! without the cancellation of `(b^{k+1} - a^{k+1}) / (b - a)`.
//! The gradient is `(Re G', -Im G')` with `G' = β_0 t + Σ k β_k t^{k+1}`.
//!
//! Truncation after n terms: |β_k| ≤ (2/k) S r^k with S = Σ|μ_j|, so with
//! ρ = r/R the potential's error is at most 2 S ρ^{n+1} / ((n+1)(1-ρ)) and
//! the gradient's at most 2 S ρ^{n+1} / (R (1-ρ)). A node is used when
//! ρ ≤ 1/2 and the smallest n that brings both below [`TOLERANCE`] is at most
//! [`MAX_TERMS`]; otherwise it is opened, down to a direct sum over a leaf.

use super::panels::Panels;
use nalgebra::Complex;

type C = Complex<f64>;

/// Most panels in a leaf.
const LEAF: usize = 8;
/// Most expansion terms kept per node.
pub(super) const MAX_TERMS: usize = 32;
/// Absolute error allowed per expanded node, in the normalised frame (q is
/// O(1) there, and so is J_q away from the boundary).
const TOLERANCE: f64 = 1e-13;
/// A node is only expanded when R ≥ r / RHO_OPEN.
const RHO_OPEN: f64 = 0.5;

#[derive(Debug, Clone)]
struct Node {
    cx: f64,
    cy: f64,
    /// (r / RHO_OPEN)²: expand only beyond this squared distance.
    open_r2: f64,
    /// r, and ln r.
    r: f64,
    ln_r: f64,
    /// ln(2 S / TOLERANCE), for the number of terms.
    ln_budget: f64,
    /// 2 Σ μ_j for the x and y densities.
    beta0: [f64; 2],
    /// Panels covered, contiguous.
    lo: u32,
    hi: u32,
    /// Children, or none for a leaf.
    children: Option<[u32; 2]>,
    /// Offset into `coeffs` of β_1..β_MAX for x, then for y, then kβ_k for
    /// x and for y (4 · MAX_TERMS values).
    offset: usize,
}

/// The tree over all panels with both components' densities folded in.
#[derive(Debug, Clone)]
pub(super) struct Tree {
    nodes: Vec<Node>,
    roots: Vec<u32>,
    coeffs: Vec<C>,
    /// Most panels in a leaf.
    leaf: usize,
}

/// One node's expansion of one component, for module `disk_fmm`:
/// Σ_j σ_j w_j(z) = Re G(z), `G(z) = log · log(z - centre) - Σ_{k=1..}
/// terms[k-1] (z - centre)^{-k}`, for |z - centre| > radius.
pub(super) struct Expansion<'a> {
    pub centre: C,
    pub radius: f64,
    pub log: f64,
    pub terms: &'a [C],
    /// Panels lo..hi.
    pub lo: usize,
    pub hi: usize,
    pub children: Option<[u32; 2]>,
}

/// Sums of q and J_q (both components) in the normalised frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Accum {
    pub q: [f64; 2],
    /// j[i][k] = ∂q_i/∂x_k.
    pub j: [[f64; 2]; 2],
}

impl Accum {
    /// Adds panel range [lo, hi) directly: q_i += σ_ij w_j, ∇q_i += σ_ij ∇w_j.
    #[inline]
    pub fn add_direct(&mut self, panels: &Panels, sigma: &[Vec<f64>; 2], lo: usize, hi: usize, px: f64, py: f64) {
        let (mut qx, mut qy, mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for j in lo..hi {
            let k = panels.kernel_at(j, px, py);
            let (sx, sy) = (sigma[0][j], sigma[1][j]);
            qx += sx * k.w;
            qy += sy * k.w;
            j11 += sx * k.gx;
            j12 += sx * k.gy;
            j21 += sy * k.gx;
            j22 += sy * k.gy;
        }
        self.q[0] += qx;
        self.q[1] += qy;
        self.j[0][0] += j11;
        self.j[0][1] += j12;
        self.j[1][0] += j21;
        self.j[1][1] += j22;
    }
}

impl Tree {
    /// Builds the tree and every node's expansion coefficients from the
    /// panel densities `sigma[i][j]` (i = 0 for q_x, 1 for q_y).
    pub fn build(panels: &Panels, sigma: &[Vec<f64>; 2]) -> Tree {
        Tree::build_with_leaf(panels, sigma, LEAF)
    }

    /// The same with leaves of at most `leaf` panels (module `disk_fmm`
    /// takes smaller leaves than the evaluation's [`LEAF`]).
    pub fn build_with_leaf(panels: &Panels, sigma: &[Vec<f64>; 2], leaf: usize) -> Tree {
        let mut tree = Tree { nodes: Vec::new(), roots: Vec::new(), coeffs: Vec::new(), leaf: leaf.max(1) };
        for r in &panels.loops {
            if r.is_empty() {
                continue;
            }
            let root = tree.add_node(panels, sigma, r.start, r.end);
            tree.roots.push(root);
        }
        tree
    }

    fn add_node(&mut self, panels: &Panels, sigma: &[Vec<f64>; 2], lo: usize, hi: usize) -> u32 {
        let node = node_expansion(panels, sigma, lo, hi, self.coeffs.len(), &mut self.coeffs);
        let id = self.nodes.len() as u32;
        self.nodes.push(node);
        if hi - lo > self.leaf {
            let mid = lo + (hi - lo) / 2;
            let left = self.add_node(panels, sigma, lo, mid);
            let right = self.add_node(panels, sigma, mid, hi);
            self.nodes[id as usize].children = Some([left, right]);
        }
        id
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The roots, one per boundary loop.
    pub fn roots(&self) -> &[u32] {
        &self.roots
    }

    /// Node i's expansion of component `component` (0: q_x, 1: q_y); its
    /// [`MAX_TERMS`] coefficients.
    pub fn expansion(&self, i: usize, component: usize) -> Expansion<'_> {
        let node = &self.nodes[i];
        let base = node.offset + component * MAX_TERMS;
        Expansion {
            centre: C::new(node.cx, node.cy),
            radius: node.r,
            log: node.beta0[component],
            terms: &self.coeffs[base..base + MAX_TERMS],
            lo: node.lo as usize,
            hi: node.hi as usize,
            children: node.children,
        }
    }

    /// q and J_q at p (normalised frame) by the treecode.
    pub fn eval(&self, panels: &Panels, sigma: &[Vec<f64>; 2], px: f64, py: f64) -> Accum {
        let mut acc = Accum::default();
        let mut stack = [0u32; 128];
        for &root in &self.roots {
            let mut top = 1;
            stack[0] = root;
            while top > 0 {
                top -= 1;
                let node = &self.nodes[stack[top] as usize];
                let (zx, zy) = (px - node.cx, py - node.cy);
                let r2 = zx * zx + zy * zy;
                if r2 > node.open_r2 {
                    if let Some(n) = terms_needed(node, r2) {
                        self.add_expansion(node, n, zx, zy, r2, &mut acc);
                        continue;
                    }
                }
                match node.children {
                    Some([a, b]) if top + 2 <= stack.len() => {
                        stack[top] = b;
                        stack[top + 1] = a;
                        top += 2;
                    }
                    _ => acc.add_direct(panels, sigma, node.lo as usize, node.hi as usize, px, py),
                }
            }
        }
        acc
    }

    /// Adds Re G and ∇ Re G of one node, with n terms, for both components.
    #[inline]
    fn add_expansion(&self, node: &Node, n: usize, zx: f64, zy: f64, r2: f64, acc: &mut Accum) {
        let t = C::new(zx / r2, -zy / r2);
        let ln_r = 0.5 * r2.ln();
        let base = node.offset;
        let m = MAX_TERMS;
        let (bx, by) = (&self.coeffs[base..base + n], &self.coeffs[base + m..base + m + n]);
        let (kx, ky) = (&self.coeffs[base + 2 * m..base + 2 * m + n], &self.coeffs[base + 3 * m..base + 3 * m + n]);
        // Horner: s1 = Σ β_k t^{k-1}, s2 = Σ k β_k t^{k-1}.
        let zero = C::new(0.0, 0.0);
        let (mut s1x, mut s1y, mut s2x, mut s2y) = (zero, zero, zero, zero);
        for k in (0..n).rev() {
            s1x = s1x * t + bx[k];
            s1y = s1y * t + by[k];
            s2x = s2x * t + kx[k];
            s2y = s2y * t + ky[k];
        }
        let t2 = t * t;
        let sums = [(node.beta0[0], s1x, s2x), (node.beta0[1], s1y, s2y)];
        for (i, (b0, s1, s2)) in sums.into_iter().enumerate() {
            let g = b0 * ln_r - (s1 * t).re;
            let dg = t * b0 + s2 * t2;
            acc.q[i] += g;
            acc.j[i][0] += dg.re;
            acc.j[i][1] -= dg.im;
        }
    }
}

/// The smallest n ≤ MAX_TERMS with both truncation bounds ≤ TOLERANCE, or
/// None when the node must be opened. The gradient bound 2Sρ^{n+1}/(R(1-ρ))
/// and the potential bound 2Sρ^{n+1}/((n+1)(1-ρ)) are both below
/// 2Sρ^{n+1}/(min(R,1)(1-ρ)).
#[inline]
fn terms_needed(node: &Node, r2: f64) -> Option<usize> {
    let ln_big_r = 0.5 * r2.ln();
    let ln_rho = node.ln_r - ln_big_r;
    if ln_rho == f64::NEG_INFINITY {
        return Some(0); // a node of zero size: only its monopole
    }
    let rho = ln_rho.exp();
    let need = (node.ln_budget - (1.0 - rho).ln() - ln_big_r.min(0.0)) / -ln_rho; // ≥ n + 1
    let n = need.ceil() - 1.0;
    if n <= MAX_TERMS as f64 {
        Some(n.max(0.0) as usize)
    } else {
        None
    }
}

/// The node over panels [lo, hi): centre, radius and coefficients
/// β_k = (2/(k(k+1))) Σ μ_j H_jk and k β_k, appended to `coeffs`.
fn node_expansion(
    panels: &Panels,
    sigma: &[Vec<f64>; 2],
    lo: usize,
    hi: usize,
    offset: usize,
    coeffs: &mut Vec<C>,
) -> Node {
    let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for j in lo..hi {
        for p in [[panels.ax[j], panels.ay[j]], panels.end(j)] {
            xmin = xmin.min(p[0]);
            ymin = ymin.min(p[1]);
            xmax = xmax.max(p[0]);
            ymax = ymax.max(p[1]);
        }
    }
    let (cx, cy) = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax));
    let mut r = 0.0f64;
    let mut abs_charge = [0.0f64; 2];
    let mut charge = [0.0f64; 2];
    let mut h_sum = [[C::new(0.0, 0.0); MAX_TERMS]; 2];
    for j in lo..hi {
        let a = C::new(panels.ax[j] - cx, panels.ay[j] - cy);
        let b = C::new(panels.ax[j] + panels.dx[j] - cx, panels.ay[j] + panels.dy[j] - cy);
        r = r.max(a.norm()).max(b.norm());
        let mu = [sigma[0][j] * panels.len[j], sigma[1][j] * panels.len[j]];
        for i in 0..2 {
            charge[i] += mu[i];
            abs_charge[i] += mu[i].abs();
        }
        // H_k = a H_{k-1} + b^k, H_0 = 1.
        let mut h = C::new(1.0, 0.0);
        let mut b_pow = C::new(1.0, 0.0);
        for slot in 0..MAX_TERMS {
            b_pow *= b;
            h = a * h + b_pow;
            h_sum[0][slot] += h * mu[0];
            h_sum[1][slot] += h * mu[1];
        }
    }
    let mut beta = [[C::new(0.0, 0.0); MAX_TERMS]; 2];
    for i in 0..2 {
        for slot in 0..MAX_TERMS {
            let k = (slot + 1) as f64;
            beta[i][slot] = h_sum[i][slot] * (2.0 / (k * (k + 1.0)));
        }
    }
    coeffs.extend_from_slice(&beta[0]);
    coeffs.extend_from_slice(&beta[1]);
    for b in &beta {
        coeffs.extend(b.iter().enumerate().map(|(slot, c)| c * (slot + 1) as f64));
    }
    let s = abs_charge[0].max(abs_charge[1]);
    Node {
        cx,
        cy,
        open_r2: (r / RHO_OPEN).powi(2),
        r,
        ln_r: r.ln(),
        ln_budget: if s > 0.0 { (2.0 * s / TOLERANCE).ln() } else { f64::NEG_INFINITY },
        beta0: [2.0 * charge[0], 2.0 * charge[1]],
        lo: lo as u32,
        hi: hi as u32,
        children: None,
        offset,
    }
}
