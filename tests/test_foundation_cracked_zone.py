"""A beam on a Winkler bed with a softer (cracked) middle zone: per-element bending stiffness in the 2D
builder (``BeamLayer.EI_elements``), the FE base of partly cracked panels.

Reference: the closed form of a two-stiffness infinite beam on elastic foundation under a central point
load P (Hetényi 1946): |x| < c with EI₂: w = Σ a_j Re/Im e^{λx}, λ = β₂(±1 + i); |x| > c with EI₁: the
decaying e^{−β₁ξ}(b₁ cos β₁ξ + b₂ sin β₁ξ); w'(0) = 0, EI₂ w‴(0⁺) = P/2, and w, w', EI w'', EI w‴ continuous
at x = c (six equations, six constants)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.fe.elements.beam import rt_shape_psi, shear_parameter
from slabtrack.fe.track2d import BeamLayer, Support, build_beam_track


def two_stiffness_beam(P, k, EI1, EI2, c):
    b1, b2 = (k / (4 * EI1)) ** 0.25, (k / (4 * EI2)) ** 0.25
    lam_in = [b2 * (1 + 1j), b2 * (-1 + 1j)]
    lam_out = b1 * (-1 + 1j)

    def inner(x, n):  # n-th derivative of the 4 inner basis functions at x
        return np.array([f(lam**n * np.exp(lam * x)) for lam in lam_in for f in (np.real, np.imag)])

    def outer(xi, n):
        v = lam_out**n * np.exp(lam_out * xi)
        return np.array([v.real, v.imag])

    A = np.zeros((6, 6))
    rhs = np.zeros(6)
    A[0, :4] = inner(0.0, 1)
    A[1, :4] = EI2 * inner(0.0, 3)
    rhs[1] = P / 2
    for r, (n, scale_in, scale_out) in enumerate([(0, 1, 1), (1, 1, 1), (2, EI2, EI1), (3, EI2, EI1)]):
        A[2 + r, :4] = scale_in * inner(c, n)
        A[2 + r, 4:] = -scale_out * outer(0.0, n)
    coef = np.linalg.solve(A, rhs)

    def deriv(x, n):
        x = np.abs(np.asarray(x, dtype=float))
        vin = np.einsum("j...,j->...", np.array([f(lam**n * np.exp(lam * x)) for lam in lam_in
                                                 for f in (np.real, np.imag)]), coef[:4])
        v = lam_out**n * np.exp(lam_out * (x - c))
        vout = coef[4] * v.real + coef[5] * v.imag
        return np.where(x <= c, vin, vout)

    return (lambda x: deriv(x, 0)), (lambda x: np.where(np.abs(x) <= c, EI2, EI1) * deriv(x, 2))


def test_cracked_middle_zone_against_the_two_stiffness_closed_form():
    """130 m slab beam (uncracked EI₁ of 1.3 × 0.26 m at 31 GPa, κGA → ∞) on 130 MN/m², EI₂ = EI₁/3 over a
    2.6 m middle zone, P = 100 kN at the centre: w(0) within 0.2 %, EI w'' at element midpoints within
    1 % of its peak; and the uniform beam (EI₂ = EI₁) against Pβ/2k."""
    E, b, h, kb, P = 31e9, 1.3, 0.26, 130e6, 100e3
    EI1 = E * b * h**3 / 12
    xc, c = 65.0, 1.3
    rail = BeamLayer("rail", EI=1.0, kappa_GA=1e9, m=0.0, m_r2=0.0)
    for EI2 in (EI1, EI1 / 3):
        n_bays, per = 200, 4
        x = np.arange(n_bays * per + 1) * 0.65 / per
        xm = 0.5 * (x[1:] + x[:-1])
        EIe = np.where(np.abs(xm - xc) < c, EI2, EI1)
        slab = BeamLayer("slab", EI=EI1, kappa_GA=1e16, m=1.0, m_r2=0.0, EI_elements=EIe)
        model = build_beam_track(n_bays=n_bays, seat_spacing=0.65, elements_per_bay=per, rail=rail, pad_k=34e6,
                                 pad_c=0.0, layers=[slab], interfaces=[], foundation=Support(kb, 0.0))
        beam = model.parts.beams["slab"]
        i0 = int(np.argmin(np.abs(x - xc)))
        f = np.zeros(model.n_dofs)
        f[beam.w_dofs[i0]] = P
        q = sla.spsolve(model.K.tocsc(), f)
        w_ref, m_ref = two_stiffness_beam(P, kb, EI1, EI2, c)
        if EI2 == EI1:
            beta = (kb / (4 * EI1)) ** 0.25
            assert float(w_ref(0.0)) == pytest.approx(P * beta / (2 * kb), rel=1e-12)
        assert q[beam.w_dofs[i0]] == pytest.approx(float(w_ref(0.0)), rel=2e-3)

        def val(d, q=q):
            return np.where(d >= 0, q[np.maximum(d, 0)], 0.0)

        L = np.diff(x)
        Phi = shear_parameter(L, EIe, 1e16)
        ue = np.stack([val(beam.w_dofs[:-1]), val(beam.theta_dofs[:-1]), val(beam.w_dofs[1:]),
                       val(beam.theta_dofs[1:])], axis=1)
        dpsi = (np.einsum("ei,ei->e", rt_shape_psi(0.51, L, Phi), ue)
                - np.einsum("ei,ei->e", rt_shape_psi(0.49, L, Phi), ue)) / (0.02 * L)
        sel = np.abs(xm - xc) < 8.0
        M_ref = m_ref(xm[sel] - xc)
        np.testing.assert_allclose(EIe[sel] * dpsi[sel], M_ref, atol=0.01 * np.abs(M_ref).max())
