"""The plain-arithmetic helpers of fieldahrs.linalg against numpy (to 1e-12) and known answers."""
import math

import numpy as np
import pytest

from fieldahrs.linalg import ldlt_pd, ldlt_solve, sym3_eigh, sym3_eigvals


def _upper(A):
    return tuple(float(A[i, j]) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)))


def _check_decomposition(A, w, V):
    V = np.array(V).reshape(3, 3)
    scale = max(1.0, np.abs(A).max())
    np.testing.assert_allclose(V @ np.diag(w) @ V.T, A, atol=1e-12 * scale, rtol=0)
    np.testing.assert_allclose(V.T @ V, np.eye(3), atol=1e-12, rtol=0)
    assert w[0] <= w[1] <= w[2]


@pytest.mark.parametrize("seed", range(200))
def test_sym3_eigh_against_numpy(seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-3, 3)
    A = M + M.T
    w, V = sym3_eigh(*_upper(A))
    scale = max(1.0, np.abs(A).max())
    np.testing.assert_allclose(w, np.linalg.eigvalsh(A), atol=1e-12 * scale, rtol=0)
    _check_decomposition(A, w, V)


def test_sym3_eigh_diagonal_is_exact():
    w, V = sym3_eigh(3.0, 0.0, 0.0, -1.0, 0.0, 2.0)
    assert w == [-1.0, 2.0, 3.0]
    assert V == [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]


@pytest.mark.parametrize("d", [(1.0, 2.0, 3.0), (2.0, 2.0, 5.0), (4.0, 4.0, 4.0), (0.0, 0.0, 1e-3), (-1.0, 1.0, 1.0)])
def test_sym3_eigh_rotated_diagonal(d):
    """R diag(d) R^T: repeated eigenvalues included; the eigenvectors span the eigenspaces."""
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    A = Q @ np.diag(d) @ Q.T
    A = 0.5 * (A + A.T)
    w, V = sym3_eigh(*_upper(A))
    np.testing.assert_allclose(w, sorted(d), atol=1e-14)
    _check_decomposition(A, w, V)


def test_sym3_identity_and_zero():
    assert sym3_eigvals(1.0, 0.0, 0.0, 1.0, 0.0, 1.0) == [1.0, 1.0, 1.0]
    assert sym3_eigvals(0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == [0.0, 0.0, 0.0]


def test_sym3_nonfinite_terminates():
    w, V = sym3_eigh(math.nan, 1.0, 0.0, 1.0, 0.0, 1.0)
    assert not all(math.isfinite(x) for x in w)
    w, V = sym3_eigh(math.inf, 1.0, 2.0, 1.0, 3.0, 1.0)
    assert len(w) == 3


def test_sym3_huge_ratio():
    """theta beyond 1e150 takes the t = 1/(2 theta) branch."""
    A = np.array([[1e300, 1e-20, 0.0], [1e-20, -1e300, 0.0], [0.0, 0.0, 0.0]])
    w, V = sym3_eigh(*_upper(A))
    assert w == [-1e300, 0.0, 1e300]


@pytest.mark.parametrize("n", [1, 3, 6, 9])
@pytest.mark.parametrize("seed", range(20))
def test_ldlt_pd_decides_smallest_eigenvalue(n, seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, 2 * n))
    A = M @ M.T / (2 * n)
    lam = np.linalg.eigvalsh(A)[0]
    a = A.ravel().tolist()
    for t in (lam * (1 - 1e-6) - 1e-12, lam * (1 + 1e-6) + 1e-12, 0.0, -1.0, lam + 1.0):
        assert ldlt_pd(a, n, t) == (lam > t)


def test_ldlt_pd_known():
    assert ldlt_pd([2.0, 1.0, 1.0, 2.0], 2)                 # eigenvalues 1, 3
    assert ldlt_pd([2.0, 1.0, 1.0, 2.0], 2, 0.999)
    assert not ldlt_pd([2.0, 1.0, 1.0, 2.0], 2, 1.001)
    assert not ldlt_pd([1.0, 1.0, 1.0, 1.0], 2)             # singular
    assert not ldlt_pd([math.nan, 0.0, 0.0, 1.0], 2)


@pytest.mark.parametrize("seed", range(50))
def test_ldlt_solve_against_numpy(seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(3, 3))
    A = M @ M.T + 0.1 * np.eye(3)
    y = rng.normal(size=3)
    x = ldlt_solve(A.ravel().tolist(), 3, y.tolist())
    np.testing.assert_allclose(A @ np.array(x), y, atol=1e-12 * np.linalg.cond(A))
    np.testing.assert_allclose(x, np.linalg.solve(A, y), rtol=1e-12 * np.linalg.cond(A), atol=1e-13)


def test_ldlt_solve_known_and_indefinite():
    assert ldlt_solve([4.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0], 3, [4.0, 2.0, 3.0]) == [1.0, 1.0, 3.0]
    assert ldlt_solve([1.0, 2.0, 2.0, 1.0], 2, [1.0, 1.0]) is None
