//! Eigenvalues of a symmetric 6 × 6 matrix, for the hot loops that need only them: σ_min and κ
//! of the scaled Jacobian at every waypoint (the singularity stage, Eq. 7–8) and the AIRM
//! distance of the refinement's objective (Eq. 17).
//!
//! Householder reduction to tridiagonal form (EISPACK `tred1`) followed by the rational QL
//! iteration with implicit shifts on the squared off-diagonal (EISPACK `tqlrat`, the square-root
//! free variant LAPACK's `dsterf` descends from), on fixed-size arrays: no allocation and no
//! eigenvectors. Both steps are backward stable, so every eigenvalue is exact for a matrix
//! within a few ε‖A‖ of the input (the accuracy of nalgebra's `symmetric_eigenvalues`, which
//! takes about 1.6 times as long here; `cargo bench --bench kinematics`, `sym6`).

/// Iterations per eigenvalue before the QL iteration gives up (EISPACK's limit).
const MAX_ITERS: usize = 30;

/// The eigenvalues of the symmetric matrix `a` (only its lower triangle is read), ascending.
/// `None` if the input is not finite or, never seen in practice, the iteration does not
/// converge.
#[multiversion::multiversion(targets("x86_64+avx"))]
pub fn eigenvalues(a: &[[f64; 6]; 6]) -> Option<[f64; 6]> {
    if a.iter().flatten().any(|v| !v.is_finite()) {
        return None;
    }
    let (mut d, e) = tridiagonalize(a);
    let mut e2 = e.map(|x| x * x);
    tqlrat(&mut d, &mut e2).then_some(d)
}

/// [`eigenvalues`] of an nalgebra matrix (the lower triangle is read).
pub fn eigenvalues_of(m: &nalgebra::Matrix6<f64>) -> Option<[f64; 6]> {
    eigenvalues(&std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])))
}

/// Householder tridiagonalisation (EISPACK `tred1`, lower triangle). Returns the diagonal `d`
/// and the off-diagonal `e` (`e[i]` couples `i` and `i + 1`; `e[5] = 0`).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn tridiagonalize(m: &[[f64; 6]; 6]) -> ([f64; 6], [f64; 6]) {
    const N: usize = 6;
    let mut a = *m;
    let mut e = [0.0_f64; N];
    for i in (1..N).rev() {
        let l = i - 1;
        if l == 0 {
            e[i] = a[i][0];
            continue;
        }
        let scale: f64 = a[i][..=l].iter().map(|v| v.abs()).sum();
        if scale == 0.0 {
            e[i] = a[i][l];
            continue;
        }
        let inv_scale = 1.0 / scale;
        let mut h = 0.0;
        for k in 0..=l {
            a[i][k] *= inv_scale;
            h += a[i][k] * a[i][k];
        }
        let f = a[i][l];
        let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
        e[i] = scale * g;
        h -= f * g;
        a[i][l] = f - g;
        let inv_h = 1.0 / h;
        let mut f = 0.0;
        for j in 0..=l {
            let mut g = 0.0;
            for k in 0..=j {
                g += a[j][k] * a[i][k];
            }
            for k in j + 1..=l {
                g += a[k][j] * a[i][k];
            }
            e[j] = g * inv_h;
            f += e[j] * a[i][j];
        }
        let hh = 0.5 * f * inv_h;
        for j in 0..=l {
            let f = a[i][j];
            let g = e[j] - hh * f;
            e[j] = g;
            for k in 0..=j {
                a[j][k] -= f * e[k] + g * a[i][k];
            }
        }
    }
    let d = std::array::from_fn(|i| a[i][i]);
    let mut off = [0.0; N];
    off[..N - 1].copy_from_slice(&e[1..]);
    (d, off)
}

/// Rational QL with implicit shifts (EISPACK `tqlrat`) on the diagonal `d` and the squared
/// off-diagonal `e2` (`e2[i]` couples `i` and `i + 1`). Leaves the eigenvalues in `d`,
/// ascending. False when an eigenvalue needs more than [`MAX_ITERS`] iterations.
#[inline(always)]
fn tqlrat(d: &mut [f64; 6], e2: &mut [f64; 6]) -> bool {
    const N: usize = 6;
    let (mut f, mut t, mut b, mut c) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    e2[N - 1] = 0.0;
    for l in 0..N {
        let h = d[l].abs() + e2[l].sqrt();
        if t <= h {
            t = h;
            b = f64::EPSILON * t;
            c = b * b;
        }
        // The first negligible squared off-diagonal at or after l (e2[N - 1] = 0 ends it).
        let mut m = l;
        while e2[m] > c {
            m += 1;
        }
        let mut iters = 0;
        while m != l && iters <= MAX_ITERS {
            if iters == MAX_ITERS {
                return false;
            }
            iters += 1;
            // Shift.
            let s = e2[l].sqrt();
            let g = d[l];
            let p = (d[l + 1] - g) / (2.0 * s);
            // |p| ≤ 1/ε (e2[l] > c), so p² cannot overflow.
            let r = (p * p + 1.0).sqrt();
            d[l] = s / (p + r.copysign(p));
            let h = g - d[l];
            for di in &mut d[l + 1..] {
                *di -= h;
            }
            f += h;
            // Rational QL transformation.
            let mut g = d[m];
            if g == 0.0 {
                g = b;
            }
            let mut h = g;
            let mut s = 0.0;
            for i in (l..m).rev() {
                let p = g * h;
                let r = p + e2[i];
                e2[i + 1] = s * r;
                s = e2[i] / r;
                d[i + 1] = h + s * (h + d[i]);
                g = d[i] - e2[i] / g;
                if g == 0.0 {
                    g = b;
                }
                h = g * p / r;
            }
            e2[l] = s * g;
            d[l] = h;
            // Converged (with EISPACK's guard against underflow in the test).
            if h == 0.0 || e2[l].abs() <= (c / h).abs() {
                break;
            }
            e2[l] *= h;
            if e2[l] == 0.0 {
                break;
            }
        }
        // Insert d[l] + f among the eigenvalues found so far (ascending).
        let p = d[l] + f;
        let mut i = l;
        while i > 0 && p < d[i - 1] {
            d[i] = d[i - 1];
            i -= 1;
        }
        d[i] = p;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::eigenvalues_of;
    use nalgebra::{Matrix6, SMatrix};

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    fn check(m: &Matrix6<f64>) {
        let ours = eigenvalues_of(m).expect("converges");
        let mut reference: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
        reference.sort_by(f64::total_cmp);
        let norm = reference[5].abs().max(reference[0].abs()).max(1e-300);
        for (a, b) in ours.iter().zip(&reference) {
            assert!(
                (a - b).abs() <= 1e-13 * norm,
                "{ours:?} vs {reference:?} for {m}"
            );
        }
        assert!(ours.windows(2).all(|w| w[0] <= w[1]), "not ascending");
    }

    #[test]
    fn matches_nalgebra_on_gram_matrices_of_every_rank() {
        let mut s = 11u64;
        for case in 0..2000 {
            let mut j = SMatrix::<f64, 6, 7>::from_fn(|_, _| lcg(&mut s));
            // Rank-deficient and nearly rank-deficient Jacobians (repeated columns, zero rows).
            match case % 5 {
                1 => {
                    let c = j.column(0).clone_owned();
                    j.set_column(1, &(c * (1.0 + 1e-7)));
                    j.set_column(2, &(c * 0.999_99));
                }
                2 => j.set_row(3, &SMatrix::<f64, 1, 7>::zeros()),
                3 => {
                    for r in 0..3 {
                        j.set_row(r, &(j.row(r) * 1e4));
                    }
                }
                _ => {}
            }
            check(&(j * j.transpose()));
        }
    }

    #[test]
    fn handles_diagonal_repeated_and_indefinite_matrices() {
        check(&Matrix6::zeros());
        check(&Matrix6::identity());
        check(&Matrix6::from_diagonal(&nalgebra::Vector6::new(
            3.0, -1.0, 0.0, 1e-12, 7.0, 3.0,
        )));
        let mut s = 3u64;
        for _ in 0..500 {
            let a = Matrix6::from_fn(|_, _| lcg(&mut s));
            check(&(a + a.transpose()));
        }
        let mut bad = Matrix6::<f64>::identity();
        bad[(2, 1)] = f64::NAN;
        assert!(eigenvalues_of(&bad).is_none());
    }

    #[test]
    fn the_smallest_eigenvalue_of_a_near_singular_gram_is_accurate() {
        // J with singular values 10, 3, 1, 0.1, 1e-3, 1e-6 in random orthonormal bases:
        // σ_min² = 1e-12 must come out to within ε‖G‖ (1e-14 here).
        let mut s = 5u64;
        let u = Matrix6::from_fn(|_, _| lcg(&mut s)).qr().q();
        let v = SMatrix::<f64, 7, 7>::from_fn(|_, _| lcg(&mut s)).qr().q();
        let mut sig = SMatrix::<f64, 6, 7>::zeros();
        for (i, x) in [10.0, 3.0, 1.0, 0.1, 1e-3, 1e-6].iter().enumerate() {
            sig[(i, i)] = *x;
        }
        let j = u * sig * v.transpose();
        let e = eigenvalues_of(&(j * j.transpose())).expect("converges");
        assert!((e[0] - 1e-12).abs() < 1e-13, "{e:?}");
        assert!((e[5] - 100.0).abs() < 1e-12, "{e:?}");
    }
}
