"""Batched numpy kernels of a planar arm (private): states of shape (..., n), no loop over the batch.

Each function takes the arm's :class:`~impedlib.plants._links.Links` ``p`` and arrays with leading batch
dimensions, already validated and broadcast, and computes the same quantity as the reference
implementation in :mod:`impedlib.plants.planar_arm` (tested to ~1e-12 in ``tests/test_plants_kernels.py``).
Sums over the links are cumulative sums (``_rcumsum`` for "links j..n"), so the cost is O(n) or O(n^2)
numpy operations on the whole batch:

- composite rigid bodies (CRBA) for M and the Newton-Euler recursion (RNEA) for ``M qdd + C qd + g``;
- ``dM_ab/dq_k = [k > min(a, b)] h_m x (P_k + P_m - P_a - P_b)`` with ``m = max(k, a, b)`` (x the planar
  cross product, ``h_m`` the first moment of links m..n about joint m), from which the Christoffel
  symbols follow;
- forward dynamics by M and a batched LAPACK solve for small batches, by the articulated-body recursion of
  ``_scalar.aba`` run on arrays for large ones.
"""

from __future__ import annotations

import numpy as np

from ._scalar import aba

# batches of at least this many states use the vectorised articulated-body recursion
ABA_MIN_BATCH = 256


def rcumsum(x):
    """Reverse cumulative sum along the last axis: ``out[..., j] = sum_{i >= j} x[..., i]``."""
    return np.cumsum(x[..., ::-1], axis=-1)[..., ::-1]


def trig(q):
    """Cosines and sines of the absolute link angles ``phi = cumsum(q)``."""
    phi = np.cumsum(q, axis=-1)
    return np.cos(phi), np.sin(phi)


def positions(p, c, s):
    """Joint positions P_1..P_n (P_1 = base) and the tip, as x, y arrays of shape (..., n + 1)."""
    zeros = np.zeros(c.shape[:-1] + (1,))
    px = np.concatenate([zeros, np.cumsum(p.lengths * c, axis=-1)], axis=-1)
    py = np.concatenate([zeros, np.cumsum(p.lengths * s, axis=-1)], axis=-1)
    return px, py


def composite(p, c, s):
    """First moments h_j (about joint j) and inertias Ic_j (about joint j) of the composite links j..n."""
    mu_next = p.mu_next_arr
    lx = p.lengths * c
    ly = p.lengths * s
    hx = rcumsum(p.mr_arr * c + mu_next * lx)
    hy = rcumsum(p.mr_arr * s + mu_next * ly)
    hx_next = np.concatenate([hx[..., 1:], np.zeros(hx.shape[:-1] + (1,))], axis=-1)
    hy_next = np.concatenate([hy[..., 1:], np.zeros(hy.shape[:-1] + (1,))], axis=-1)
    ic = rcumsum(p.i_joint_arr + mu_next * p.lengths**2 + 2.0 * (hx_next * lx + hy_next * ly))
    return hx, hy, ic


def mass_matrix(p, c, s):
    """M with ``M_kj = Ic_j + h_j . (P_j - P_k)`` for k <= j, shape (..., n, n)."""
    px, py = positions(p, c, s)
    px, py = px[..., :-1], py[..., :-1]
    hx, hy, ic = composite(p, c, s)
    # upper[k, j] = (Ic_j + h_j . P_j) - P_k . h_j, valid for k <= j
    diag = ic + hx * px + hy * py
    pk_hj = np.stack([px, py], axis=-1) @ np.stack([hx, hy], axis=-2)
    out = diag[..., None, :] - pk_hj
    lo_r, lo_c = p.tril
    out[..., lo_r, lo_c] = out[..., lo_c, lo_r]
    return out


def rnea(p, c, s, qd, qdd, grav):
    """Planar recursive Newton-Euler: ``M qdd + C qd + g`` (gravity ``grav``; ``qdd`` None for zero)."""
    w = np.cumsum(qd, axis=-1)
    w2 = w * w
    lx = p.lengths * c
    ly = p.lengths * s
    rx = p.com * c
    ry = p.com * s
    if qdd is None:
        al = None
        dax = -w2 * lx
        day = -w2 * ly
        acx_rel = -w2 * rx
        acy_rel = -w2 * ry
    else:
        al = np.cumsum(qdd, axis=-1)
        dax = -al * ly - w2 * lx
        day = al * lx - w2 * ly
        acx_rel = -al * ry - w2 * rx
        acy_rel = al * rx - w2 * ry
    # acceleration of joint i (exclusive cumulative sum); the base accelerates up at grav (gravity)
    apx = np.cumsum(dax, axis=-1) - dax
    apy = np.cumsum(day, axis=-1) - day + grav
    acx = apx + acx_rel
    acy = apy + acy_rel
    fx = p.masses * acx
    fy = p.masses * acy
    # force transmitted from link i to link i+1: sum of m a_c over the links beyond i
    fnx = rcumsum(fx) - fx
    fny = rcumsum(fy) - fy
    terms = p.masses * (rx * acy - ry * acx) + (lx * fny - ly * fnx)
    if al is not None:
        terms = terms + p.inertias * al
    return rcumsum(terms)


def gravity(p, q):
    """``g_k = sum_{i >= k} grav_coef_i cos(phi_i)``."""
    return rcumsum(p.grav_coef_arr * np.cos(np.cumsum(q, axis=-1)))


def jacobian(p, c, s):
    """``J[..., :, k] = z x (p_tip - P_k)``, shape (..., 2, n)."""
    rx = rcumsum(p.lengths * c)
    ry = rcumsum(p.lengths * s)
    return np.stack([-ry, rx], axis=-2)


def jt_f(p, c, s, f):
    """``J^T f`` without forming J, shape (..., n)."""
    rx = rcumsum(p.lengths * c)
    ry = rcumsum(p.lengths * s)
    return -ry * f[..., 0:1] + rx * f[..., 1:2]


def jacobian_dot(p, c, s, qd):
    """``Jdot[..., :, k] = -sum_{a >= k} omega_a L_a e_a``, shape (..., 2, n)."""
    w = np.cumsum(qd, axis=-1)
    return np.stack([-rcumsum(w * p.lengths * c), -rcumsum(w * p.lengths * s)], axis=-2)


def end_effector(p, c, s):
    """Tip position, shape (..., 2)."""
    return np.stack([np.sum(p.lengths * c, axis=-1), np.sum(p.lengths * s, axis=-1)], axis=-1)


def end_effector_velocity(p, c, s, qd):
    """Tip velocity ``J qd``, shape (..., 2)."""
    w = np.cumsum(qd, axis=-1)
    return np.stack([-np.sum(w * p.lengths * s, axis=-1), np.sum(w * p.lengths * c, axis=-1)], axis=-1)


def dmass(p, c, s):
    """``dM_ab/dq_k`` as an array of shape (..., n, n, n) (indices a, b, k)."""
    n = p.n
    if p.dmass_index is None:
        a, b, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
        m = np.maximum(k, np.maximum(a, b))
        p.dmass_index = (a, b, k, m, k > np.minimum(a, b))
    a, b, k, m, active = p.dmass_index
    px, py = positions(p, c, s)
    hx, hy, _ = composite(p, c, s)
    vx = px[..., k] + px[..., m] - px[..., a] - px[..., b]
    vy = py[..., k] + py[..., m] - py[..., a] - py[..., b]
    return np.where(active, hx[..., m] * vy - hy[..., m] * vx, 0.0)


def dmass_slices(p, c, s):
    """Yield ``(k, dM/dq_k)`` with each slice of shape (..., n, n) (None when zero): O(n^2) memory per state.

    Same formula as :func:`dmass`, one derivative index at a time (the full (..., n, n, n) tensor of a
    large batch does not fit in memory for n ~ 20). With ``m = max(k, a, b)``, entries with
    ``max(a, b) > k`` have ``m = max(a, b)``, so their k-independent part is computed once.
    """
    n = p.n
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    ab_max, ab_min = np.maximum(a, b), np.minimum(a, b)
    px, py = positions(p, c, s)
    hx, hy, _ = composite(p, c, s)
    pab_x = px[..., a] + px[..., b]
    pab_y = py[..., a] + py[..., b]
    hx_m, hy_m = hx[..., ab_max], hy[..., ab_max]
    base = hx_m * (py[..., ab_max] - pab_y) - hy_m * (px[..., ab_max] - pab_x)
    for k in range(n):
        active = k > ab_min
        if not np.any(active):
            yield k, None
            continue
        hk, gk = hx[..., k, None, None], hy[..., k, None, None]
        xk, yk = px[..., k, None, None], py[..., k, None, None]
        far = base + hx_m * yk - hy_m * xk                            # max(a, b) > k: m = max(a, b)
        near = 2.0 * (hk * yk - gk * xk) - hk * pab_y + gk * pab_x     # max(a, b) <= k: m = k
        yield k, np.where(active, np.where(ab_max > k, far, near), 0.0)


def coriolis_matrix(p, c, s, qd):
    """Christoffel ``C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k / 2``, one dM/dq_k at a time."""
    # t1 = sum_k S_k qd_k;  t2[:, j] = S_j qd  (dM_ik/dq_j qd_k);  t3 = t2^T  (dM_jk/dq_i qd_k)
    t1 = np.zeros(qd.shape + (p.n,))
    t2 = np.zeros(qd.shape + (p.n,))
    for k, dm_k in dmass_slices(p, c, s):
        if dm_k is not None:
            t1 += dm_k * qd[..., k, None, None]
            t2[..., :, k] = (dm_k @ qd[..., None])[..., 0]
    return 0.5 * (t1 + t2 - np.swapaxes(t2, -1, -2))


def mass_matrix_dot(p, c, s, qd):
    """``Mdot = sum_k dM/dq_k qd_k``, one dM/dq_k at a time."""
    out = np.zeros(qd.shape + (p.n,))
    for k, dm_k in dmass_slices(p, c, s):
        if dm_k is not None:
            out += dm_k * qd[..., k, None, None]
    return out


def mass_matrix_at(p, q):
    """M at q (a sequence or an array of shape (..., n)), trig included."""
    return mass_matrix(p, *trig(np.asarray(q, dtype=float)))


def jacobian_at(p, q):
    """J at q (a sequence or an array of shape (..., n)), trig included."""
    return jacobian(p, *trig(np.asarray(q, dtype=float)))


def end_effector_at(p, q):
    """Tip position at q (an array of shape (..., n)), trig included."""
    return end_effector(p, *trig(q))


def coriolis_at(p, q, qd):
    """``C qd`` at q, qd (sequences or arrays of shape (..., n)), by RNEA without gravity."""
    return rnea(p, *trig(np.asarray(q, dtype=float)), np.asarray(qd, dtype=float), None, 0.0)


def forward_dynamics(p, q, qd, tau, f):
    """qdd for broadcast states (``f`` None or (..., 2)): ABA for large batches, else M and a solve."""
    c, s = trig(q)
    if q.size >= ABA_MIN_BATCH * p.n:
        # large batches: O(n) articulated-body recursion, vectorised over the batch
        tau_eff = tau - p.damping * qd if p.has_damping else tau
        if f is not None:
            tau_eff = tau_eff + jt_f(p, c, s, f)
        tau_eff = np.broadcast_to(tau_eff, q.shape)
        n = p.n
        out = aba(p, [c[..., i] for i in range(n)], [s[..., i] for i in range(n)],
                  [qd[..., i] for i in range(n)], [tau_eff[..., i] for i in range(n)])
        return np.stack(out, axis=-1)
    # small batches: composite-rigid-body mass matrix and a batched LAPACK solve
    M = mass_matrix(p, c, s)
    rhs = tau - rnea(p, c, s, qd, None, p.gravity)
    if p.has_damping:
        rhs = rhs - p.damping * qd
    if f is not None:
        rhs = rhs + jt_f(p, c, s, f)
    if p.n == 2:
        a = M[..., 0, 0]
        b = M[..., 0, 1]
        d = M[..., 1, 1]
        det = a * d - b * b
        r1 = rhs[..., 0]
        r2 = rhs[..., 1]
        return np.stack([(d * r1 - b * r2) / det, (a * r2 - b * r1) / det], axis=-1)
    return np.linalg.solve(M, rhs[..., None])[..., 0]
