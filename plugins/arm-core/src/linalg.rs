//! Dense symmetric positive definite algebra on fixed-size stack storage of
//! dimension ≤ MAX_DOF, used with a run-time size n (no heap, no generics).

use crate::params::MAX_DOF;

/// Square matrix storage; only the leading n×n block is used.
pub type Mat = [[f64; MAX_DOF]; MAX_DOF];
/// Vector storage; only the leading n entries are used.
pub type Vect = [f64; MAX_DOF];

/// Zero matrix.
pub const ZERO_MAT: Mat = [[0.0; MAX_DOF]; MAX_DOF];

/// Cholesky factor L (lower, A = L Lᵀ) of the leading n×n block of `a`.
/// Reads only the lower triangle of `a`. Stores 1/L_ii on the diagonal of `l`
/// (the solves multiply instead of dividing). Fails if `a` is not positive definite.
#[inline(always)]
pub fn cholesky(a: &Mat, n: usize, l: &mut Mat) -> Result<(), usize> {
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(j);
        }
        let inv = 1.0 / d.sqrt();
        l[j][j] = inv;
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    Ok(())
}

/// Solves (L Lᵀ) x = b in place, with `l` from [`cholesky`].
#[inline(always)]
pub fn chol_solve(l: &Mat, n: usize, b: &mut Vect) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s * l[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k][i] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

/// LDLᵀ factors of the leading n×n block of the symmetric positive definite
/// `a` (reads its lower triangle): the unit lower L below the diagonal of
/// `f`, 1/D_jj on it. The integrator's stages factor and solve one after the
/// other, so the factorization's latency is on the step's critical path:
/// without [`cholesky`]'s square root per column and with no scaling by the
/// diagonal inside the solves' recurrences, both chains are shorter.
/// Fails if `a` is not positive definite.
#[inline(always)]
pub fn ldlt(a: &Mat, n: usize, f: &mut Mat) -> Result<(), usize> {
    // u[k] = L_ik D_kk for the current row i, kept so that each product
    // L_ik D_kk L_jk is one multiplication.
    for i in 0..n {
        let mut u = [0.0; MAX_DOF];
        for j in 0..i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= u[k] * f[j][k];
            }
            u[j] = s;
            f[i][j] = s * f[j][j];
        }
        let mut d = a[i][i];
        for k in 0..i {
            d -= u[k] * f[i][k];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(i);
        }
        f[i][i] = 1.0 / d;
    }
    Ok(())
}

/// Solves (L D Lᵀ) x = b in place, with `f` from [`ldlt`].
#[inline(always)]
pub fn ldlt_solve(f: &Mat, n: usize, b: &mut Vect) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= f[i][k] * b[k];
        }
        b[i] = s;
    }
    for i in 0..n {
        b[i] *= f[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= f[k][i] * b[k];
        }
        b[i] = s;
    }
}

/// y = A x for a full (both triangles filled) matrix.
#[inline(always)]
pub fn mat_vec(a: &Mat, n: usize, x: &Vect, y: &mut Vect) {
    for i in 0..n {
        let mut s = 0.0;
        for k in 0..n {
            s += a[i][k] * x[k];
        }
        y[i] = s;
    }
}

/// (y1, y2) = (A x1, A x2) in one pass over A, each sum in the order
/// [`mat_vec`] takes (so the results are its results to the bit).
#[inline(always)]
pub fn mat_vec2(a: &Mat, n: usize, x: (&Vect, &Vect), y: (&mut Vect, &mut Vect)) {
    for i in 0..n {
        let (mut s1, mut s2) = (0.0, 0.0);
        for k in 0..n {
            s1 += a[i][k] * x.0[k];
            s2 += a[i][k] * x.1[k];
        }
        y.0[i] = s1;
        y.1[i] = s2;
    }
}

/// Eigen-decomposition of the leading n×n block of the symmetric `a`:
/// a = V diag(λ) Vᵀ with orthonormal columns of V. Householder
/// tridiagonalization and implicit QR (nalgebra), on a fixed-size matrix for
/// the arm's sizes: about a fifth of the work of cyclic Jacobi at n = 9, and
/// deterministic, so a restored run repeats it bit for bit.
pub fn sym_eigen(a: &Mat, n: usize, values: &mut Vect, vectors: &mut Mat) {
    let mut write = |value: &dyn Fn(usize) -> f64, vector: &dyn Fn(usize, usize) -> f64| {
        for i in 0..n {
            values[i] = value(i);
            for j in 0..n {
                vectors[i][j] = vector(i, j);
            }
        }
    };
    // nalgebra's decomposition needs a concrete size: one copy per arm size.
    macro_rules! fixed {
        ($n:literal) => {{
            let m = nalgebra::SMatrix::<f64, $n, $n>::from_fn(|i, j| a[i][j]);
            let e = nalgebra::SymmetricEigen::new(m);
            write(&|i| e.eigenvalues[i], &|i, j| e.eigenvectors[(i, j)]);
        }};
    }
    match n {
        9 => fixed!(9),
        6 => fixed!(6),
        3 => fixed!(3),
        12 => fixed!(12),
        _ => {
            let e = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]));
            write(&|i| e.eigenvalues[i], &|i, j| e.eigenvectors[(i, j)]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Hilbert-like symmetric matrix plus `diag(i)` on the diagonal.
    fn test_matrix(n: usize, diag: impl Fn(usize) -> f64) -> Mat {
        let mut a = ZERO_MAT;
        for i in 0..n {
            for j in 0..n {
                a[i][j] = 1.0 / (1.0 + (i + j) as f64) + if i == j { diag(i) } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_solves_spd_system_and_rejects_indefinite() {
        let n = 5;
        let mut a = test_matrix(n, |_| 1.0);
        let mut l = ZERO_MAT;
        cholesky(&a, n, &mut l).unwrap();
        let x: Vect = std::array::from_fn(|i| (i as f64).sin());
        let mut b = [0.0; MAX_DOF];
        mat_vec(&a, n, &x, &mut b);
        chol_solve(&l, n, &mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
        a[2][2] = -1.0;
        assert_eq!(cholesky(&a, n, &mut l), Err(2));
    }

    #[test]
    fn ldlt_factors_and_solves_spd_systems_and_rejects_indefinite() {
        for n in [1, 5, 9, 12] {
            // Diagonal from 10⁻⁴ to 10²: the arm's M spans such a range.
            let mut a = test_matrix(n, |i| 1e-4 * 10f64.powi(i as i32 % 7));
            let mut f = ZERO_MAT;
            ldlt(&a, n, &mut f).unwrap();
            // L D Lᵀ gives back A.
            for i in 0..n {
                for j in 0..=i {
                    let l = |r: usize, c: usize| if r == c { 1.0 } else { f[r][c] };
                    let r: f64 = (0..=j).map(|k| l(i, k) * l(j, k) / f[k][k]).sum();
                    assert!(
                        (r - a[i][j]).abs() < 1e-13 * (1.0 + a[i][j].abs()),
                        "n {n} ({i}, {j})"
                    );
                }
            }
            let x: Vect = std::array::from_fn(|i| (i as f64).sin());
            let mut b = [0.0; MAX_DOF];
            mat_vec(&a, n, &x, &mut b);
            ldlt_solve(&f, n, &mut b);
            for i in 0..n {
                assert!(
                    (b[i] - x[i]).abs() < 1e-9,
                    "n {n}: x[{i}] {} vs {}",
                    b[i],
                    x[i]
                );
            }
            if n > 2 {
                a[2][2] = -1.0;
                assert_eq!(ldlt(&a, n, &mut f), Err(2));
            }
        }
    }

    #[test]
    fn mat_vec2_gives_mat_vec_s_results_to_the_bit() {
        let n = 9;
        let a = test_matrix(n, |i| 1.0 + i as f64);
        let x1: Vect = std::array::from_fn(|i| (0.37 * i as f64).sin() * 1e3);
        let x2: Vect = std::array::from_fn(|i| (1.3 * i as f64).cos() * 1e-4);
        let (mut y1, mut y2, mut z1, mut z2) = (
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
            [0.0; MAX_DOF],
        );
        mat_vec(&a, n, &x1, &mut y1);
        mat_vec(&a, n, &x2, &mut y2);
        mat_vec2(&a, n, (&x1, &x2), (&mut z1, &mut z2));
        for i in 0..n {
            assert_eq!(y1[i].to_bits(), z1[i].to_bits(), "row {i}, first");
            assert_eq!(y2[i].to_bits(), z2[i].to_bits(), "row {i}, second");
        }
    }

    #[test]
    fn sym_eigen_reconstructs_the_matrix() {
        // Every fixed size and the general fallback (5).
        for n in [3, 5, 6, 9, 12] {
            let a = test_matrix(n, |i| (i * i) as f64);
            let (mut lam, mut v) = ([0.0; MAX_DOF], ZERO_MAT);
            sym_eigen(&a, n, &mut lam, &mut v);
            for i in 0..n {
                for j in 0..n {
                    let r: f64 = (0..n).map(|k| v[i][k] * lam[k] * v[j][k]).sum();
                    assert!(
                        (r - a[i][j]).abs() < 1e-12,
                        "n {n} ({i}, {j}): {r} vs {}",
                        a[i][j]
                    );
                    let o: f64 = (0..n).map(|k| v[k][i] * v[k][j]).sum();
                    assert!((o - if i == j { 1.0 } else { 0.0 }).abs() < 1e-13, "n {n}");
                }
            }
        }
    }
}
