"""Inner time-stepping loop of the vehicle–modal-track interaction (docs/dynamics.md, Model).

One step n → n+1 (h fixed) of the equivalent moving-Hertz-force ODE
    η̇_r = λ_r η_r + Σ_j G_rj(t) F_j,   M ẍ + C ẋ + K x = f_ext − Hᵀ F,
    F_j = C_H ⟨δ_j⟩^{3/2},  δ_j = (H x)_j − w_j − r_j,  w_j = Σ_r weight_r Re(G_rj η_r):

* track modes: exact exponential integration with the modal load u_r = Σ_j G_rj F_j interpolated
  linearly over the step (first-order hold):  η⁺ = e^{λh} η + a1 u_n + a2 u_{n+1}, with
  a1 = h (z e^z − e^z + 1)/z², a2 = h (e^z − 1 − z)/z², z = λh.  Exact for every mode however stiff,
  so the step is set by accuracy only;
* vehicle: Newmark average acceleration (β = ¼, γ = ½);
* contact: at the new time both states are affine in F_{n+1}, so δ = d − A F(δ) with the 4 × 4 (or 2 × 2)
  compliance A = A_vehicle + A_track(t_{n+1}); solved by Newton on δ (F convex and monotone in δ, A
  positive definite).  Contact loss (δ ≤ 0 → F = 0) is allowed.

``G_rj(t)`` = N_w(ξ_j(t)) · φ_r at the two rail nodes of the element under contact j; the shape-function
weights and element nodes per step are computed outside (with ``fe.elements.beam.rail_point_weights``).

Two implementations with identical arithmetic order up to round-off: :func:`passage_loop_numba`
(compiled, explicit loops; the production path) and :func:`passage_loop_numpy` (vectorised NumPy,
the fallback if numba is missing, and the test oracle).
"""

from __future__ import annotations

import numpy as np

from slabtrack.jit import HAVE_NUMBA, njit  # noqa: F401  (HAVE_NUMBA re-exported)


def foh_coefficients(lam: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """e^{λh} and the first-order-hold weights a1, a2 (series for |λh| < 1e-4 to avoid cancellation)."""
    z = np.asarray(lam, dtype=complex) * h
    E = np.exp(z)
    small = np.abs(z) < 1e-4
    zs = np.where(small, 1.0, z)
    a2 = h * (E - 1.0 - zs) / zs**2
    a1 = h * (zs * E - E + 1.0) / zs**2
    # series: a2 = h (1/2 + z/6 + z²/24), a1 = h (1/2 + z/3 + z²/8)
    a2 = np.where(small, h * (0.5 + z / 6 + z**2 / 24), a2)
    a1 = np.where(small, h * (0.5 + z / 3 + z**2 / 8), a1)
    return E, a1, a2


# ---------------------------------------------------------------------------------------------------
# compiled kernel


@njit(cache=True)
def _solve_small(A, b):  # pragma: no cover - compiled
    """Gaussian elimination with partial pivoting for the tiny contact systems."""
    n = b.size
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = M[i, k] / M[k, k]
            for j in range(k, n):
                M[i, j] -= f * M[k, j]
            x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= M[k, j] * x[j]
        x[k] = s / M[k, k]
    return x


@njit(cache=True)
def contact_newton(d, A, c_h, delta0, tol, maxit):  # pragma: no cover - compiled
    """Solve δ + A f(δ) = d, f(δ) = C_H⟨δ⟩^{3/2}; returns (δ, F, iterations)."""
    nc = d.size
    delta = delta0.copy()
    F = np.empty(nc)
    J = np.empty((nc, nc))
    res = np.empty(nc)
    for it in range(maxit):
        for j in range(nc):
            dp = delta[j] if delta[j] > 0.0 else 0.0
            F[j] = c_h * dp * np.sqrt(dp)
        for i in range(nc):
            s = delta[i] - d[i]
            for j in range(nc):
                s += A[i, j] * F[j]
            res[i] = s
        for j in range(nc):
            dp = delta[j] if delta[j] > 0.0 else 0.0
            g = 1.5 * c_h * np.sqrt(dp)
            for i in range(nc):
                J[i, j] = A[i, j] * g + (1.0 if i == j else 0.0)
        step = _solve_small(J, res)
        err = 0.0
        for j in range(nc):
            delta[j] -= step[j]
            if abs(step[j]) > err:
                err = abs(step[j])
        if err < tol:
            for j in range(nc):
                dp = delta[j] if delta[j] > 0.0 else 0.0
                F[j] = c_h * dp * np.sqrt(dp)
            return delta, F, it + 1
    for j in range(nc):
        dp = delta[j] if delta[j] > 0.0 else 0.0
        F[j] = c_h * dp * np.sqrt(dp)
    return delta, F, maxit + 1


@njit(cache=True)
def _build_G(G, shapes, enode, Nw, rail_of, n):  # pragma: no cover - compiled
    """G_jm = N_w(ξ_j) · φ_m at the element nodes under contact j at step n (in place)."""
    nc, nm = G.shape
    for j in range(nc):
        rho = rail_of[j]
        i0 = enode[n, j]
        n0, n1, n2, n3 = Nw[n, j, 0], Nw[n, j, 1], Nw[n, j, 2], Nw[n, j, 3]
        for m in range(nm):
            G[j, m] = (n0 * shapes[rho, i0, 0, m] + n1 * shapes[rho, i0, 1, m]
                       + n2 * shapes[rho, i0 + 1, 0, m] + n3 * shapes[rho, i0 + 1, 1, m])


@njit(cache=True)
def passage_loop_numba(E, a1, a2, wgt, shapes, enode, Nw, rail_of, r, Rres, Keff_inv, M, C, fext, H, c_h, h,
                       eta0, x0, v0, acc0, stride, tol, maxit):  # pragma: no cover - compiled
    """Compiled time loop; see the module docstring.  Shapes: E, a1, a2, wgt (nm,); shapes
    (n_rails, n_nodes, 2, nm) complex; enode (ns+1, nc) int; Nw (ns+1, nc, 4); rail_of (nc,) int;
    r (ns+1, nc); Rres (ns+1, nc, nc) the static correction of the truncated modes at the contacts
    (quasi-static flexibility added to the track compliance; zeros for none); vehicle matrices (nv, nv);
    H (nc, nv).  Returns F, δ, w (ns+1, nc), x_v (ns+1, nv),
    η every ``stride`` steps, the number of steps whose Newton did not converge, and the final η, ẋ, ẍ
    (so that a long run can be done in chunks)."""
    ns = r.shape[0] - 1
    nc = r.shape[1]
    nm = E.size
    nv = M.shape[0]
    F_out = np.empty((ns + 1, nc))
    d_out = np.empty((ns + 1, nc))
    w_out = np.empty((ns + 1, nc))
    x_out = np.empty((ns + 1, nv))
    n_out = ns // stride + 1
    eta_out = np.empty((n_out, nm), dtype=np.complex128)
    KiHT = Keff_inv @ H.T
    Av = H @ KiHT
    G = np.empty((nc, nm), dtype=np.complex128)
    eta = eta0.copy()
    ep = np.empty(nm, dtype=np.complex128)
    u = np.zeros(nm, dtype=np.complex128)
    At = np.empty((nc, nc))
    wpred = np.empty(nc)
    x = x0.copy()
    v = v0.copy()
    a = acc0.copy()

    # step 0: rail displacement, forces from the state given
    _build_G(G, shapes, enode, Nw, rail_of, 0)
    for j in range(nc):
        s = 0.0
        for m in range(nm):
            s += wgt[m] * (G[j, m] * eta[m]).real
        w_out[0, j] = s
    # the static correction needs F_0, which needs w: one Newton solve at t = 0
    hx = H @ x
    d0 = hx - w_out[0] - r[0]
    delta, F0, _ = contact_newton(d0, Rres[0].copy(), c_h, d0.copy(), tol, maxit)
    for j in range(nc):
        for k in range(nc):
            w_out[0, j] += Rres[0, j, k] * F0[k]
    for j in range(nc):
        dl = hx[j] - w_out[0, j] - r[0, j]
        d_out[0, j] = dl
        dp = dl if dl > 0.0 else 0.0
        F_out[0, j] = c_h * dp * np.sqrt(dp)
    x_out[0] = x
    eta_out[0] = eta
    for m in range(nm):
        s = 0.0j
        for j in range(nc):
            s += G[j, m] * F_out[0, j]
        u[m] = s
    delta = d_out[0].copy()
    n_fail = 0
    c4 = 4.0 / (h * h)
    c2 = 2.0 / h
    for n in range(ns):
        _build_G(G, shapes, enode, Nw, rail_of, n + 1)
        for m in range(nm):
            ep[m] = E[m] * eta[m] + a1[m] * u[m]
        for j in range(nc):
            s = 0.0
            for m in range(nm):
                s += wgt[m] * (G[j, m] * ep[m]).real
            wpred[j] = s
            for k in range(j, nc):
                s2 = 0.0
                for m in range(nm):
                    s2 += wgt[m] * (a2[m] * G[j, m] * G[k, m]).real
                At[j, k] = s2 + Rres[n + 1, j, k]
                At[k, j] = s2 + Rres[n + 1, k, j]
        rhs = fext + M @ (c4 * x + (2.0 * c2) * v + a) + C @ (c2 * x + v)
        xs = Keff_inv @ rhs
        hs = H @ xs
        dvec = hs - wpred - r[n + 1]
        Atot = Av + At
        delta, F, its = contact_newton(dvec, Atot, c_h, delta, tol, maxit)
        if its > maxit:
            n_fail += 1
        for m in range(nm):
            s = 0.0j
            for j in range(nc):
                s += G[j, m] * F[j]
            u[m] = s
            eta[m] = ep[m] + a2[m] * s
        xn = xs - KiHT @ F
        an = c4 * (xn - x) - (2.0 * c2) * v - a
        v = v + 0.5 * h * (a + an)
        a = an
        x = xn
        F_out[n + 1] = F
        d_out[n + 1] = delta
        w_out[n + 1] = wpred + At @ F
        x_out[n + 1] = x
        if (n + 1) % stride == 0:
            eta_out[(n + 1) // stride] = eta
    return F_out, d_out, w_out, x_out, eta_out, n_fail, eta, v, a


# ---------------------------------------------------------------------------------------------------
# vectorised NumPy fallback / oracle


def contact_newton_np(d, A, c_h, delta0, tol, maxit):
    delta = delta0.copy()
    for it in range(maxit):
        dp = np.maximum(delta, 0.0)
        F = c_h * dp * np.sqrt(dp)
        res = delta - d + A @ F
        J = A * (1.5 * c_h * np.sqrt(dp))[None, :] + np.eye(d.size)
        step = np.linalg.solve(J, res)
        delta = delta - step
        if np.max(np.abs(step)) < tol:
            dp = np.maximum(delta, 0.0)
            return delta, c_h * dp * np.sqrt(dp), it + 1
    dp = np.maximum(delta, 0.0)
    return delta, c_h * dp * np.sqrt(dp), maxit + 1


def passage_loop_numpy(E, a1, a2, wgt, shapes, enode, Nw, rail_of, r, Rres, Keff_inv, M, C, fext, H, c_h, h,
                       eta0, x0, v0, acc0, stride, tol, maxit):
    """Same algorithm and outputs as :func:`passage_loop_numba`, vectorised over the modes."""
    ns, nc = r.shape[0] - 1, r.shape[1]
    nm, nv = E.size, M.shape[0]
    F_out = np.empty((ns + 1, nc))
    d_out = np.empty((ns + 1, nc))
    w_out = np.empty((ns + 1, nc))
    x_out = np.empty((ns + 1, nv))
    eta_out = np.empty((ns // stride + 1, nm), dtype=complex)
    KiHT = Keff_inv @ H.T
    Av = H @ KiHT

    def build_G(n):
        i0 = enode[n]
        sh0 = shapes[rail_of, i0]  # (nc, 2, nm)
        sh1 = shapes[rail_of, i0 + 1]
        N = Nw[n]
        return (N[:, 0, None] * sh0[:, 0] + N[:, 1, None] * sh0[:, 1]
                + N[:, 2, None] * sh1[:, 0] + N[:, 3, None] * sh1[:, 1])

    eta = eta0.astype(complex).copy()
    x, v, a = x0.copy(), v0.copy(), acc0.copy()
    G = build_G(0)
    w_out[0] = (wgt * (G * eta).real).sum(axis=1)
    d0 = H @ x - w_out[0] - r[0]
    _, F0, _ = contact_newton_np(d0, Rres[0], c_h, d0.copy(), tol, maxit)
    w_out[0] = w_out[0] + Rres[0] @ F0
    d_out[0] = H @ x - w_out[0] - r[0]
    F_out[0] = c_h * np.maximum(d_out[0], 0) ** 1.5
    x_out[0] = x
    eta_out[0] = eta
    u = F_out[0] @ G
    delta = d_out[0].copy()
    n_fail = 0
    c4, c2 = 4.0 / h**2, 2.0 / h
    for n in range(ns):
        G = build_G(n + 1)
        ep = E * eta + a1 * u
        wpred = (wgt * (G * ep).real).sum(axis=1)
        At = ((G * (wgt * a2)) @ G.T).real + Rres[n + 1]
        xs = Keff_inv @ (fext + M @ (c4 * x + 2 * c2 * v + a) + C @ (c2 * x + v))
        dvec = H @ xs - wpred - r[n + 1]
        delta, F, its = contact_newton_np(dvec, Av + At, c_h, delta, tol, maxit)
        n_fail += its > maxit
        u = F @ G
        eta = ep + a2 * u
        xn = xs - KiHT @ F
        an = c4 * (xn - x) - 2 * c2 * v - a
        v = v + 0.5 * h * (a + an)
        a, x = an, xn
        F_out[n + 1], d_out[n + 1], w_out[n + 1], x_out[n + 1] = F, delta, wpred + At @ F, x
        if (n + 1) % stride == 0:
            eta_out[(n + 1) // stride] = eta
    return F_out, d_out, w_out, x_out, eta_out, int(n_fail), eta, v, a
