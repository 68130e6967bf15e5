//! SPD matrices: square root, inverse square root, log, and the affine-invariant Riemannian
//! distance (AIRM, Eq. 17, `eq:airm`) used between manipulability ellipsoids
//! `M = J_s J_sᵀ + εI` (Eq. 16, `eq:spd_manip`). 6 × 6, the size of a manipulability matrix.

use nalgebra::SymmetricEigen;

use super::Mat6;

/// Applies `f` to the eigenvalues of a symmetric matrix: `U f(Λ) Uᵀ`.
fn map_eigen(m: &Mat6, f: impl Fn(f64) -> f64) -> Mat6 {
    let sym = (m + m.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let d = Mat6::from_diagonal(&eig.eigenvalues.map(f));
    eig.eigenvectors * d * eig.eigenvectors.transpose()
}

/// Principal square root of an SPD matrix.
pub fn sqrt(m: &Mat6) -> Mat6 {
    map_eigen(m, |l| l.max(0.0).sqrt())
}

/// Inverse square root `M^{-1/2}` of an SPD matrix.
pub fn inv_sqrt(m: &Mat6) -> Mat6 {
    map_eigen(m, |l| 1.0 / l.max(f64::MIN_POSITIVE).sqrt())
}

/// Matrix logarithm of an SPD matrix.
pub fn log(m: &Mat6) -> Mat6 {
    map_eigen(m, |l| l.max(f64::MIN_POSITIVE).ln())
}

/// AIRM distance `‖log(A^{-1/2} B A^{-1/2})‖_F` (Eq. 17). Symmetric, zero iff `A = B`, and
/// invariant under `A, B → G A Gᵀ, G B Gᵀ` for invertible `G`.
pub fn airm(a: &Mat6, b: &Mat6) -> f64 {
    airm_with_inv_sqrt(&inv_sqrt(a), b)
}

/// AIRM distance `‖log(A^{-1/2} B A^{-1/2})‖_F` (Eq. 17) with `A^{-1/2}` precomputed (a fixed
/// target compared with many matrices): one symmetric eigenvalue computation per call.
pub fn airm_with_inv_sqrt(a_inv_sqrt: &Mat6, b: &Mat6) -> f64 {
    let c = a_inv_sqrt * b * a_inv_sqrt;
    let c = (c + c.transpose()) * 0.5;
    let eig = super::sym6::eigenvalues_of(&c).unwrap_or_else(|| {
        let e = c.symmetric_eigenvalues();
        std::array::from_fn(|i| e[i])
    });
    eig.iter()
        .map(|&l| {
            let ll = l.max(f64::MIN_POSITIVE).ln();
            ll * ll
        })
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat6;

    fn spd(seed: u64) -> Mat6 {
        // Deterministic pseudo-random SPD matrix G Gᵀ + 0.1 I.
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        let g = Mat6::from_fn(|_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        });
        g * g.transpose() + Mat6::identity() * 0.1
    }

    #[test]
    fn sqrt_squares_back() {
        let a = spd(1);
        let s = sqrt(&a);
        assert!((s * s - a).norm() < 1e-12);
        let is = inv_sqrt(&a);
        assert!((is * a * is - Mat6::identity()).norm() < 1e-10);
    }

    #[test]
    fn log_of_diagonal() {
        let d = Mat6::from_diagonal(&nalgebra::Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
        let l = log(&d);
        for i in 0..6 {
            assert!((l[(i, i)] - ((i + 1) as f64).ln()).abs() < 1e-14);
        }
    }

    #[test]
    fn airm_properties() {
        let a = spd(2);
        let b = spd(3);
        assert!(airm(&a, &a) < 1e-7);
        let dab = airm(&a, &b);
        let dba = airm(&b, &a);
        assert!(dab > 0.1);
        assert!((dab - dba).abs() < 1e-10, "symmetric: {dab} vs {dba}");
        // Affine invariance.
        let g = spd(4) + Mat6::from_fn(|r, c| if r < c { 0.3 } else { 0.0 });
        let ga = g * a * g.transpose();
        let gb = g * b * g.transpose();
        assert!((airm(&ga, &gb) - dab).abs() < 1e-8);
        // Scalar case: distance between I and e^k I is √6 |k|.
        let e = Mat6::identity() * 2.0_f64.exp();
        assert!((airm(&Mat6::identity(), &e) - 2.0 * 6.0_f64.sqrt()).abs() < 1e-12);
        // The precomputed form agrees.
        assert!((airm_with_inv_sqrt(&inv_sqrt(&a), &b) - dab).abs() < 1e-9);
    }
}
