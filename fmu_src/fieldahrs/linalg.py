r"""Small dense linear algebra in plain arithmetic: floats and :mod:`math` only, a fixed order.

The reference kernels cannot use numpy's ``eigh``/``eigvalsh``/``solve`` (LAPACK, BLAS, fused
multiply-adds: not the rounding of a plain C loop).  These are what FMQ and its ellipsoid fit need,
written so that their C twins (``fmu_src/native/linalg.c``, prefix ``fa_``) give the same floats bit
for bit: every sum in index order, every matrix a flat row-major list.

* :func:`sym3_eigh` -- eigenvalues (ascending) and eigenvectors of a symmetric 3x3 matrix by the
  cyclic Jacobi method;
* :func:`ldlt_pd` -- whether a symmetric n x n matrix :math:`A - tI` is positive definite, by its
  :math:`LDL^T` factorisation (all pivots > 0), which decides :math:`\lambda_{min}(A) > t` without
  computing an eigenvalue;
* :func:`ldlt_solve` -- :math:`A^{-1} y` for a symmetric positive definite A by the same
  factorisation.

Jacobi
------
A plane rotation :math:`J(p, q, \vartheta)` annihilates :math:`a_{pq}`; with
:math:`\vartheta = (a_{qq} - a_{pp})/(2a_{pq})`, :math:`t = \mathrm{sgn}\,\vartheta/(|\vartheta| +
\sqrt{\vartheta^2 + 1})` (the smaller root, :math:`|t| \le 1`), :math:`c = 1/\sqrt{t^2 + 1}`,
:math:`s = tc`, :math:`\tau = s/(1 + c)`:

.. math:: a_{pp} \leftarrow a_{pp} - t a_{pq},\quad a_{qq} \leftarrow a_{qq} + t a_{pq},\quad
          a_{rp} \leftarrow a_{rp} - s(a_{rq} + \tau a_{rp}),\quad
          a_{rq} \leftarrow a_{rq} + s(a_{rp} - \tau a_{rq})

(Numerical Recipes §11.1; the same on the columns of V).  Sweeps visit (0,1), (0,2), (1,2) until
every off-diagonal element is zero; after four sweeps an element negligible against both its
diagonal elements (:math:`|a_{pp}| + 100|a_{pq}| = |a_{pp}|` in floating point, the same for q) is
set to zero, so the loop ends after a few sweeps (at most :data:`JACOBI_SWEEPS`).  The method is
backward stable for every symmetric input, repeated eigenvalues included (a multiple eigenvalue
gets some orthonormal basis of its eigenspace).
"""
from __future__ import annotations

import math

__all__ = ["sym3_eigh", "sym3_eigvals", "ldlt_pd", "ldlt_solve", "norm2", "norm3", "JACOBI_SWEEPS"]

#: most Jacobi sweeps (a 3x3 converges in 4-6; non-finite input stops here)
JACOBI_SWEEPS = 50
# the index pairs of one sweep, and the third index of each
_PAIRS = ((0, 1, 2), (0, 2, 1), (1, 2, 0))


def sym3_eigh(a00, a01, a02, a11, a12, a22, vectors=True):
    r"""Eigenvalues and eigenvectors of the symmetric 3x3 matrix of upper triangle
    (a00, a01, a02, a11, a12, a22) by cyclic Jacobi (module docstring).

    Returns ``(w, V)``: w the three eigenvalues ascending (a list), V the eigenvectors as the
    columns of a row-major 9-list (``V[3 * i + k]`` is component i of eigenvector k), so that
    :math:`A = V\,\mathrm{diag}(w)\,V^T`.  Equal eigenvalues keep their Jacobi order (a stable
    sort).  Non-finite input gives non-finite output after :data:`JACOBI_SWEEPS` sweeps.
    ``vectors=False`` skips the accumulation of V (the same eigenvalues; V is then not meaningful).
    """
    a = [a00, a01, a02, a01, a11, a12, a02, a12, a22]
    v = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    sweep = 0
    while sweep < JACOBI_SWEEPS:
        if a[1] == 0.0 and a[2] == 0.0 and a[5] == 0.0:
            break
        for p, q, r in _PAIRS:
            apq = a[3 * p + q]
            if apq == 0.0:
                continue
            app, aqq = a[4 * p], a[4 * q]
            g = 100.0 * abs(apq)
            if sweep >= 4 and abs(app) + g == abs(app) and abs(aqq) + g == abs(aqq):
                a[3 * p + q] = a[3 * q + p] = 0.0
                continue
            theta = (aqq - app) / (2.0 * apq)
            if abs(theta) > 1e150:           # theta² would overflow: t = 1/(2 theta)
                t = 0.5 / theta
            else:
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            tau = s / (1.0 + c)
            h = t * apq
            a[4 * p] = app - h
            a[4 * q] = aqq + h
            a[3 * p + q] = a[3 * q + p] = 0.0
            arp, arq = a[3 * r + p], a[3 * r + q]
            a[3 * r + p] = a[3 * p + r] = arp - s * (arq + arp * tau)
            a[3 * r + q] = a[3 * q + r] = arq + s * (arp - arq * tau)
            for i in range(3 if vectors else 0):
                vp, vq = v[3 * i + p], v[3 * i + q]
                v[3 * i + p] = vp - s * (vq + vp * tau)
                v[3 * i + q] = vq + s * (vp - vq * tau)
        sweep += 1
    w = [a[0], a[4], a[8]]
    order = [0, 1, 2]
    # stable insertion sort of three
    if w[order[1]] < w[order[0]]:
        order[0], order[1] = order[1], order[0]
    if w[order[2]] < w[order[1]]:
        order[1], order[2] = order[2], order[1]
        if w[order[1]] < w[order[0]]:
            order[0], order[1] = order[1], order[0]
    ws = [w[order[0]], w[order[1]], w[order[2]]]
    vs = [v[3 * i + order[k]] for i in range(3) for k in range(3)]
    return ws, vs


def sym3_eigvals(a00, a01, a02, a11, a12, a22):
    """The eigenvalues (ascending) of :func:`sym3_eigh` (without its eigenvectors)."""
    return sym3_eigh(a00, a01, a02, a11, a12, a22, False)[0]


def ldlt_factor(A, n, shift=0.0):
    r""":math:`A - \mathrm{shift}\cdot I = LDL^T` (A symmetric n x n, a row-major list; only its
    lower triangle is read):

    .. math:: d_j = a_{jj} - s - \sum_{k<j} l_{jk}^2 d_k,\qquad
              l_{ij} = \Big(a_{ij} - \sum_{k<j} l_{ik} l_{jk} d_k\Big)/d_j \quad (i > j).

    Returns ``(L, d)`` (L unit lower triangular, row-major, its diagonal and upper part left 0), or
    None at the first pivot that is not > 0 (NaN included).  Allocates its n x n work list."""
    L = [0.0] * (n * n)
    d = [0.0] * n
    for j in range(n):
        dj = A[j * n + j] - shift
        for k in range(j):
            dj -= L[j * n + k] * L[j * n + k] * d[k]
        if not dj > 0.0:
            return None
        d[j] = dj
        for i in range(j + 1, n):
            lij = A[i * n + j]
            for k in range(j):
                lij -= L[i * n + k] * L[j * n + k] * d[k]
            L[i * n + j] = lij / dj
    return L, d


def ldlt_pd(A, n, shift=0.0):
    r"""Whether :math:`A - \mathrm{shift}\cdot I` is positive definite: exactly when every pivot
    of :func:`ldlt_factor` is > 0 (Sylvester), i.e. when the smallest eigenvalue of A exceeds
    ``shift``."""
    return ldlt_factor(A, n, shift) is not None


def ldlt_solve(A, n, y):
    r""":math:`x = A^{-1}y` for a symmetric positive definite A (n x n row-major list, lower triangle
    read) by :func:`ldlt_factor`, forward substitution :math:`Lz = y`, :math:`z \leftarrow D^{-1}z`,
    back substitution :math:`L^Tx = z`.  Returns the list x, or None if a pivot is not > 0 (A not
    positive definite)."""
    f = ldlt_factor(A, n)
    if f is None:
        return None
    L, d = f
    z = [0.0] * n
    for i in range(n):
        zi = y[i]
        for k in range(i):
            zi -= L[i * n + k] * z[k]
        z[i] = zi
    for i in range(n):
        z[i] = z[i] / d[i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        xi = z[i]
        for k in range(i + 1, n):
            xi -= L[k * n + i] * x[k]
        x[i] = xi
    return x


def lowpass3(v, o, a, x, y, z):
    r"""One first-order low-pass step of the 3-vector ``v[o:o+3]`` towards (x, y, z), in place:
    :math:`v \leftarrow v + \alpha\,(u - v)` with :math:`\alpha` = ``a`` (e.g. Δt/(τ + Δt)),
    each component rounded as written (C twin ``fa_lowpass3``)."""
    v[o] = v[o] + a * (x - v[o])
    v[o + 1] = v[o + 1] + a * (y - v[o + 1])
    v[o + 2] = v[o + 2] + a * (z - v[o + 2])


def norm2(x, y) -> float:
    r"""|(x, y)| = :math:`\sqrt{x x + y y}`, rounded as written: two IEEE products, one sum, one
    square root, no fused multiply-add and no scaling (C twin ``fa_norm2``).  The same float on every
    machine and with every numpy, BLAS and Python build (``math.hypot``'s algorithm changed between
    Python releases); it overflows to inf only beyond 1e154, far outside any field in µT."""
    return math.sqrt(x * x + y * y)


def norm3(x, y, z) -> float:
    r"""|(x, y, z)| = :math:`\sqrt{(x x + y y) + z z}`, rounded as written, summed left to right, no
    fused multiply-add (C twin ``fa_norm3``).  Deliberately not ``numpy.linalg.norm``, whose last bit
    depends on the BLAS it was built with (OpenBLAS's x86-64 dot fuses the multiply-adds, others do
    not)."""
    return math.sqrt(x * x + y * y + z * z)
