//! Thin wrappers over faer for the dense linear algebra of the models: square matrices
//! stored column-major in a `Vec<f64>` (so fitted models are plain data that clone,
//! compare and serialise), viewed as faer matrices for the heavy kernels.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::triangular::BlockStructure;
use faer::{Accum, MatMut, MatRef, Par};

/// The parallelism of faer's dense kernels. Under the `parallel` feature: rayon with a
/// *fixed* split into [`PAR_DEGREE`] parts (faer splits its blocked algorithms by the
/// requested degree, not by the threads that happen to run them, so the rounding, and
/// the result, is the same on any number of threads); sequential otherwise.
#[inline]
pub(crate) fn par() -> Par {
    #[cfg(feature = "parallel")]
    {
        Par::rayon(PAR_DEGREE)
    }
    #[cfg(not(feature = "parallel"))]
    {
        Par::Seq
    }
}

/// The fixed parallel degree of faer's kernels under the `parallel` feature.
#[cfg(feature = "parallel")]
pub(crate) const PAR_DEGREE: usize = 4;

/// A column-major view of `a` (`rows x cols`).
#[inline]
pub(crate) fn view(a: &[f64], rows: usize, cols: usize) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(&a[..rows * cols], rows, cols)
}

/// A mutable column-major view of `a` (`rows x cols`).
#[inline]
pub(crate) fn view_mut(a: &mut [f64], rows: usize, cols: usize) -> MatMut<'_, f64> {
    MatMut::from_column_major_slice_mut(&mut a[..rows * cols], rows, cols)
}

/// Scratch memory for faer's in-place Cholesky and inverse, grown on demand.
#[derive(Default)]
pub(crate) struct Scratch {
    buf: Option<(usize, MemBuffer)>,
}

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scratch").finish_non_exhaustive()
    }
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Scratch::default()
    }
}

impl Scratch {
    fn stack(&mut self, req: faer::dyn_stack::StackReq) -> &mut MemStack {
        let bytes = req.unaligned_bytes_required();
        let grow = match &self.buf {
            Some((have, _)) => *have < bytes,
            None => true,
        };
        if grow {
            self.buf = Some((bytes, MemBuffer::new(req)));
        }
        let (_, buf) = self.buf.as_mut().expect("allocated above");
        MemStack::new(buf)
    }
}

/// Overwrites the lower triangle of `a` (`n x n`) with its Cholesky factor `L`
/// (`A = L L'`). Returns `false` if `A` is not numerically positive definite (then the
/// lower triangle holds garbage). The strict upper triangle is used as workspace.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize, scratch: &mut Scratch) -> bool {
    if n == 0 {
        return true;
    }
    let par = par();
    let req = llt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default());
    let stack = scratch.stack(req);
    let ok = llt::factor::cholesky_in_place(
        view_mut(a, n, n),
        Default::default(),
        par,
        stack,
        Default::default(),
    )
    .is_ok();
    // faer's factorisation rejects non-positive pivots; also reject non-finite entries
    // (an overflowing kernel) so that callers never see NaN.
    ok && (0..n).all(|i| {
        let d = a[i + i * n];
        d.is_finite() && d > 0.0
    })
}

/// Solves `L X = B` in place (`L` lower triangular `n x n`, `B` `n x m`).
pub(crate) fn solve_lower(l: &[f64], n: usize, b: &mut [f64], m: usize) {
    if n == 0 || m == 0 {
        return;
    }
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        view(l, n, n),
        view_mut(b, n, m),
        par(),
    );
}

/// Solves `L' X = B` in place.
pub(crate) fn solve_lower_transpose(l: &[f64], n: usize, b: &mut [f64], m: usize) {
    if n == 0 || m == 0 {
        return;
    }
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        view(l, n, n).transpose(),
        view_mut(b, n, m),
        par(),
    );
}

/// Solves `L L' X = B` in place.
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64], m: usize) {
    solve_lower(l, n, b, m);
    solve_lower_transpose(l, n, b, m);
}

/// Overwrites the lower triangle of `l` (a Cholesky factor `L`, `n x n`) with that of
/// `(L L')^{-1} = L^-T L^-1`; `tmp` (`n x n`) receives `L^-1`.
pub(crate) fn cholesky_inverse_in_place(l: &mut [f64], tmp: &mut [f64], n: usize) {
    if n == 0 {
        return;
    }
    let par = par();
    faer::linalg::triangular_inverse::invert_lower_triangular(
        view_mut(tmp, n, n),
        view(l, n, n),
        par,
    );
    let inv = view(tmp, n, n);
    faer::linalg::matmul::triangular::matmul(
        view_mut(l, n, n),
        BlockStructure::TriangularLower,
        Accum::Replace,
        inv.transpose(),
        BlockStructure::TriangularUpper,
        inv,
        BlockStructure::TriangularLower,
        1.0,
        par,
    );
}

/// `dst_lower += alpha * A A'` on the lower triangle (`A` is `n x m`).
pub(crate) fn add_outer_lower(dst: &mut [f64], n: usize, a: &[f64], m: usize, alpha: f64) {
    if n == 0 || m == 0 {
        return;
    }
    let a = view(a, n, m);
    faer::linalg::matmul::triangular::matmul(
        view_mut(dst, n, n),
        BlockStructure::TriangularLower,
        Accum::Add,
        a,
        BlockStructure::Rectangular,
        a.transpose(),
        BlockStructure::Rectangular,
        alpha,
        par(),
    );
}

/// `C = alpha * A' B` (`A` is `k x m`, `B` is `k x p`, `C` is `m x p`).
pub(crate) fn matmul_tn(c: &mut [f64], a: &[f64], b: &[f64], k: usize, m: usize, p: usize) {
    if m == 0 || p == 0 {
        return;
    }
    if k == 0 {
        c[..m * p].fill(0.0);
        return;
    }
    faer::linalg::matmul::matmul(
        view_mut(c, m, p),
        Accum::Replace,
        view(a, k, m).transpose(),
        view(b, k, p),
        1.0,
        par(),
    );
}

/// Sum of `log L_ii` (half the log-determinant of `L L'`).
pub(crate) fn half_log_det(l: &[f64], n: usize) -> f64 {
    (0..n).map(|i| l[i + i * n].ln()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                let d = i as f64 - j as f64;
                a[i + j * n] = (-0.5 * d * d / 4.0).exp() + if i == j { 0.1 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_solve_and_inverse_agree_with_the_matrix() {
        let n = 40;
        let a = spd(n);
        let mut l = a.clone();
        // Garbage above the diagonal must not matter.
        for j in 0..n {
            for i in 0..j {
                l[i + j * n] = f64::NAN;
            }
        }
        let mut s = Scratch::default();
        assert!(cholesky_in_place(&mut l, n, &mut s));
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        cholesky_solve(&l, n, &mut x, 1);
        for i in 0..n {
            let r: f64 = (0..n).map(|j| a[i + j * n] * x[j]).sum();
            assert!((r - b[i]).abs() < 1e-10);
        }
        let mut inv = l.clone();
        let mut tmp = vec![0.0; n * n];
        cholesky_inverse_in_place(&mut inv, &mut tmp, n);
        // (A^-1 A)_{00..} = I using the lower triangle of the inverse only.
        let sym = |i: usize, j: usize| {
            if i >= j {
                inv[i + j * n]
            } else {
                inv[j + i * n]
            }
        };
        for i in 0..n {
            for k in 0..n {
                let v: f64 = (0..n).map(|j| sym(i, j) * a[j + k * n]).sum();
                assert!((v - f64::from(u8::from(i == k))).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_reported() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut a, 2, &mut Scratch::default()));
        let mut a = vec![f64::INFINITY, 0.0, 0.0, 1.0];
        assert!(!cholesky_in_place(&mut a, 2, &mut Scratch::default()));
    }
}
