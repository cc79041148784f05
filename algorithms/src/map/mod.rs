//! The map from the workspace to the plane, f = v∘q (DESIGN.md sections 2-3):
//! the harmonic map q onto the punctured unit disk by the panel method, and
//! the disk-to-plane map v(q) = q/(1-|q|²).

pub mod disk_plane;
pub mod harmonic_map;
pub mod picture;
