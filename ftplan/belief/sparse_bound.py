"""The collapsed variational bound of Titsias (2009) (SGPR / VFE) and its analytic gradient in
the log hyperparameters, for the Matern-5/2 ARD kernel with the inducing inputs Z held.

With Kuu = K(Z, Z) + j I = Lz Lz^T, Phi = Lz^-1 Kuf (M, n), beta = 1 / sigma_n^2,
A = I + beta Phi Phi^T = La La^T, b = beta Phi r (r = y - m(X)) and a = A^-1 b:

    F = -n/2 log 2 pi + n/2 log beta - sum log diag La - beta/2 |r|^2 + 1/2 b^T a
        - beta/2 (tr Knn - ||Phi||_F^2)                       (Titsias 2009, eq. 9)

The gradient, dF = tr(Guu^T dKuu) + tr(Guf^T dKuf) - beta/2 d tr Knn, with (derived from the
unwhitened form, B = Kuu + beta Kuf Kfu = Lz A Lz^T)

    Guf = beta Lz^-T [(I - A^-1) Phi + a (r - Phi^T a)^T]
    Guu = Lz^-T [1/2 (I - A^-1) - 1/2 a a^T - 1/2 (A - I)] Lz^-1
    dF/dbeta = n/(2 beta) - (M - tr A^-1)/(2 beta) - 1/2 |r - Phi^T a|^2 - 1/2 (tr Knn - ||Phi||^2)

and dK/d log l_k = s2 (5/3)(1 + sqrt5 r) exp(-sqrt5 r) (dz_k / l_k)^2 (as belief/hyper.py),
dK/d log s2 = K, d/d log sigma_n^2 = -beta d/dbeta. The data enter in column blocks, so the
fit never holds an (M, n) array.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack

from ftplan.belief.hyper import _unpack
from ftplan.belief.kernel import broad_terms

_SQRT5 = math.sqrt(5.0)
_COLUMNS = 4096  # data columns per block


def _matern_parts(
    a: np.ndarray, b: np.ndarray, s2: float, broad: tuple[float, float] = (0.0, 5.0)
) -> tuple[np.ndarray, np.ndarray]:
    """(K, E) between length-scaled a and b: K = s2 k52(r), E = s2 (5/3)(1 + sqrt5 r) e^-sqrt5r
    (so dK/d log l_k = E o (a_k - b_k)^2); with the broad part (kappa, rho) of belief/kernel.py
    K gains s2 kappa k52(r / rho) and E its kappa / rho^2 share."""
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * (a @ b.T)
    np.maximum(d2, 0.0, out=d2)
    r5 = np.sqrt(5.0 * d2)
    e = np.exp(-r5)
    k = s2 * (1.0 + r5 + (5.0 / 3.0) * d2) * e
    g = s2 * (5.0 / 3.0) * (1.0 + r5) * e
    if broad[0] > 0:
        kb, gb = broad_terms(r5, s2, *broad)
        k += kb
        g += gb
    return k, g


def _ls_grad(m: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """sum_ij m_ij (a_ik - b_jk)^2 for every k, as one gemm."""
    return (
        (a * a * m.sum(1)[:, None]).sum(0)
        + (b * b * m.sum(0)[:, None]).sum(0)
        - 2.0 * (a * (m @ b)).sum(0)
    )


def inducing_cholesky(
    kuu: np.ndarray, jitter: tuple[float, ...], s2: float
) -> tuple[np.ndarray, float]:
    """Lower factor of K(Z, Z) + j s2 I for the first relative jitter j that works."""
    eye = np.eye(kuu.shape[0])
    for j in jitter:
        try:
            return sla.cholesky(kuu + j * s2 * eye, lower=True, check_finite=False), j * s2
        except np.linalg.LinAlgError:
            continue
    raise np.linalg.LinAlgError("K(Z, Z) is not positive definite even with jitter")


def collapsed_bound_and_grad(
    theta: np.ndarray,
    z: np.ndarray,
    resid: np.ndarray,
    noise: float | None,
    jitter: float,
    *,
    inducing: np.ndarray,
    with_grad: bool = True,
    broad: tuple[float, float] = (0.0, 5.0),
) -> tuple[float, np.ndarray]:
    """F(theta) and dF/dtheta; theta = [log l, log s2, (log sigma_n^2)] as belief/hyper.py, z the
    scaled fitting inputs, inducing the scaled Z. `jitter` is relative to s2 (added to Kuu).
    broad: the kernel's (kappa, rho) (belief/kernel.py); dK/d log s2 is still K.
    Raises np.linalg.LinAlgError where Kuu or A is not positive definite."""
    n, d = z.shape
    h = _unpack(theta, d, noise)
    ls, s2, beta = h.length_scales, h.signal_variance, 1.0 / h.noise_variance
    zu = inducing / ls
    m = zu.shape[0]
    kuu, euu = _matern_parts(zu, zu, s2, broad)
    s2_total = s2 * (1.0 + broad[0])  # k(x, x)
    np.fill_diagonal(kuu, s2_total)
    lz = sla.cholesky(kuu + jitter * s2 * np.eye(m), lower=True, check_finite=False)
    blocks = []
    ppt = np.zeros((m, m))
    pr = np.zeros(m)
    phi_f2 = 0.0
    for lo in range(0, n, _COLUMNS):
        zf = z[lo : lo + _COLUMNS] / ls
        kuf, euf = _matern_parts(zu, zf, s2, broad)
        phi = sla.solve_triangular(lz, kuf, lower=True, check_finite=False)
        ppt += phi @ phi.T
        pr += phi @ resid[lo : lo + _COLUMNS]
        phi_f2 += float(np.einsum("ij,ij->", phi, phi))
        blocks.append((lo, zf, kuf, euf, phi) if n <= 4 * _COLUMNS else (lo, zf, None, None, None))
    amat = np.eye(m) + beta * ppt
    la = sla.cholesky(amat, lower=True, check_finite=False)
    b = beta * pr
    a = sla.cho_solve((la, True), b, check_finite=False)
    rr = float(resid @ resid)
    trace = n * s2_total - phi_f2
    f = (
        -0.5 * n * math.log(2.0 * math.pi)
        + 0.5 * n * math.log(beta)
        - float(np.log(np.diag(la)).sum())
        - 0.5 * beta * rr
        + 0.5 * float(b @ a)
        - 0.5 * beta * trace
    )
    if not with_grad:
        return f, np.zeros_like(theta)
    ainv, info = lapack.dpotri(la, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError("A^-1 from its factor failed")
    ainv = np.tril(ainv) + np.tril(ainv, -1).T
    i_ainv = np.eye(m) - ainv
    g_ls = np.zeros(d)
    g_s2 = 0.0
    fit_err2 = 0.0
    for lo, zf, kuf, euf, phi in blocks:
        if kuf is None:
            kuf, euf = _matern_parts(zu, zf, s2, broad)
            phi = sla.solve_triangular(lz, kuf, lower=True, check_finite=False)
        e_r = resid[lo : lo + _COLUMNS] - phi.T @ a
        fit_err2 += float(e_r @ e_r)
        hmat = beta * (i_ainv @ phi + np.outer(a, e_r))
        guf = sla.solve_triangular(lz, hmat, lower=True, trans="T", check_finite=False)
        g_ls += _ls_grad(guf * euf, zu, zf)
        g_s2 += float(np.einsum("ij,ij->", guf, kuf))
    inner = 0.5 * (i_ainv - np.outer(a, a) - (amat - np.eye(m)))
    tmp = sla.solve_triangular(lz, inner, lower=True, trans="T", check_finite=False)
    guu = sla.solve_triangular(lz, tmp.T, lower=True, trans="T", check_finite=False).T
    guu = 0.5 * (guu + guu.T)
    g_ls += _ls_grad(guu * euu, zu, zu)
    # the jitter is relative to s2, so d Kuu / d log s2 = Kuu + j s2 I
    g_s2 += float(np.einsum("ij,ij->", guu, kuu)) + jitter * s2 * float(np.trace(guu))
    g_s2 -= 0.5 * beta * n * s2_total
    grad = [*g_ls, g_s2]
    if noise is None:
        df_dbeta = (
            0.5 * n / beta - 0.5 * (m - float(np.trace(ainv))) / beta - 0.5 * fit_err2 - 0.5 * trace
        )
        grad.append(-beta * df_dbeta)
    return f, np.array(grad, float)
