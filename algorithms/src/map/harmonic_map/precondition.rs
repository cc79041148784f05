//! Block-Jacobi preconditioner of the panel system for GMRES (DESIGN.md
//! section 16, "The map at scale"): M = blockdiag(A_BB) over disjoint
//! blocks B of unknowns, each factored by dense LU.
//!
//! A block is a contiguous run of at most [`BLOCK`] panels of one loop: a
//! whole obstacle when it is small, else chunks of it (and of the outer
//! boundary). The near-field interactions are the large ones of the log
//! kernel, so A_BB holds the part of A that makes it ill-conditioned
//! within a block. An obstacle's puncture Q_k and its zero-flux row join
//! the obstacle's last block, which is then the saddle-point system
//! `[A_BB, -1; 1ᵀ, 0]` of that piece: the pair (Q_k, flux row) alone would
//! be a zero block.

use super::collocation::entry;
use super::lu::Lu;
use super::panels::Panels;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// Most panels in one block.
pub(super) const BLOCK: usize = 128;

struct Block {
    /// Unknowns of the block, in order: panels, then the puncture N+k if any.
    unknowns: Vec<usize>,
    lu: Lu,
}

pub(super) struct BlockJacobi {
    blocks: Vec<Block>,
}

impl BlockJacobi {
    /// Factors every block; None when one is singular.
    pub fn build(panels: &Panels) -> Option<BlockJacobi> {
        let n = panels.count();
        let mut specs: Vec<(std::ops::Range<usize>, Option<usize>)> = Vec::new();
        for (k, r) in panels.loops.iter().enumerate() {
            let pieces = r.len().div_ceil(BLOCK).max(1);
            for p in 0..pieces {
                let lo = r.start + p * r.len() / pieces;
                let hi = r.start + (p + 1) * r.len() / pieces;
                let puncture = (k > 0 && p + 1 == pieces).then_some(n + k - 1);
                specs.push((lo..hi, puncture));
            }
        }
        let blocks: Option<Vec<Block>> = specs
            .into_par_iter()
            .map(|(range, puncture)| {
                let b = range.len();
                let size = b + puncture.is_some() as usize;
                let mut a = DMatrix::<f64>::zeros(size, size);
                for (li, l) in range.clone().enumerate() {
                    let c = panels.midpoint(l);
                    for (ji, j) in range.clone().enumerate() {
                        a[(li, ji)] = entry(panels, l, j, c);
                    }
                }
                if puncture.is_some() {
                    for i in 0..b {
                        a[(i, b)] = -1.0;
                        a[(b, i)] = 1.0;
                    }
                }
                let mut unknowns: Vec<usize> = range.collect();
                unknowns.extend(puncture);
                Lu::factor(a).map(|lu| Block { unknowns, lu })
            })
            .collect();
        Some(BlockJacobi { blocks: blocks? })
    }

    /// Overwrites v with M⁻¹ v.
    pub fn apply(&self, v: &mut [f64]) {
        let solved: Vec<DMatrix<f64>> = self
            .blocks
            .par_iter()
            .map(|blk| {
                let mut x = DMatrix::from_iterator(blk.unknowns.len(), 1, blk.unknowns.iter().map(|&i| v[i]));
                blk.lu.solve_in_place(&mut x);
                x
            })
            .collect();
        for (blk, x) in self.blocks.iter().zip(solved) {
            for (&i, xi) in blk.unknowns.iter().zip(x.iter()) {
                v[i] = *xi;
            }
        }
    }
}
