//! A safe upper bound of a mesh's highest frequency, for the explicit step of meshes too large
//! for the dense eigen-solver.

use super::eigen;
use crate::beam::Beam;
use faer::Mat;

/// Elements per patch of [`patch_bound`]: at 20 the highest frequency of a uniform free-free
/// patch has converged to that of a long mesh with a free end to 1e-6 (5 elements: 2 % above,
/// 1 element: 53 % above for the reference strip).
pub const PATCH_ELEMENTS: usize = 20;

/// An upper bound of the highest angular frequency (rad/s) from overlapping patches of `size`
/// consecutive elements (a generalization of the Irons-Treharne element bound).
///
/// Split K and M into patch pieces: patch p (elements i..i+size) takes `K_e / c_e` and
/// `M_e / c_e` of each of its elements, `c_e` being the number of patches covering element e,
/// so the pieces sum to K and M. Then for any x, `x.Kx = sum x_p.K_p x_p <= max_p lambda_p
/// sum x_p.M_p x_p = max_p lambda_p x.Mx`, so `lambda_max <= max_p lambda_p`, each `lambda_p`
/// the largest eigenvalue of a small dense patch problem (with the mesh's constraints on its
/// nodes). All interior patches are equal and solved once.
pub fn patch_bound(beam: &Beam, size: usize) -> f64 {
    let n_el = beam.elements();
    let size = size.clamp(1, n_el);
    let patches = n_el - size + 1;
    let cover = |e: usize| (e + 1).min(size).min(n_el - e).min(patches);
    let (ke, me) = beam.element_matrices();
    let free = &beam.dofs().free_index;
    let mut interior: Option<f64> = None;
    let mut worst: f64 = 0.0;
    for p in 0..patches {
        let first_dof = 3 * p;
        let dofs = 3 * (size + 1);
        let uniform = (p..p + size).all(|e| cover(e) == size);
        let constrained = (first_dof..first_dof + dofs).any(|d| free[d].is_none());
        if uniform
            && !constrained
            && let Some(l) = interior
        {
            worst = worst.max(l);
            continue;
        }
        // Local numbering of the patch's free DOFs.
        let mut local = vec![None; dofs];
        let mut count = 0;
        for (i, slot) in local.iter_mut().enumerate() {
            if free[first_dof + i].is_some() {
                *slot = Some(count);
                count += 1;
            }
        }
        if count == 0 {
            continue;
        }
        let mut k = Mat::<f64>::zeros(count, count);
        let mut m = Mat::<f64>::zeros(count, count);
        for e in p..p + size {
            let w = 1.0 / cover(e) as f64;
            let base = 3 * (e - p);
            for a in 0..6 {
                let Some(r) = local[base + a] else { continue };
                for b in 0..6 {
                    let Some(c) = local[base + b] else { continue };
                    k[(r, c)] += w * ke[(a, b)];
                    m[(r, c)] += w * me[(a, b)];
                }
            }
        }
        let lambda = eigen::largest_generalized(&k, &m).unwrap_or(f64::INFINITY);
        if uniform && !constrained {
            interior = Some(lambda);
        }
        worst = worst.max(lambda);
    }
    worst.max(0.0).sqrt()
}
