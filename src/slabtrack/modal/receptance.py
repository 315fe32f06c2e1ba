"""Rail receptances (point and transfer FRFs) by complex modal superposition and by direct solve
(docs/modal.md, Receptances; docs/verification.md F7–F8).

* Direct: ``H(ω) = n_rᵀ (K − ω²M + iωC)⁻¹ n_f`` (one sparse complex LU per frequency).
* Modal: ``H(ω) = Σ_r n_rᵀφ_r φ_rᵀn_f / (iω − λ_r)`` over *both* members of every conjugate pair
  (only Im λ > 0 is stored, the partner contributes φ̄φ̄ᵀ/(iω − λ̄)); optional static correction
  ``+ n_rᵀ R n_f`` with the residual flexibility R of the truncated modes.

A point x on a rail is mapped to its DOFs with the Rayleigh–Timoshenko ``N_w`` of the element
containing it (docs/modal.md, Rayleigh–Timoshenko rail element) — the same weights as for the wheel–rail contact point.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.fe.elements.beam import rail_point_weights
from slabtrack.fe.model import TrackModel
from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.figures import save_png
from slabtrack.modal.basis import ModalBasis


def _rail_EI_kGA(model_or_basis) -> tuple[float, float]:
    if isinstance(model_or_basis, TrackModel):
        from slabtrack.modal.solve import rail_properties

        EI, kGA = rail_properties(model_or_basis)
    else:
        EI, kGA = model_or_basis.meta.get("rail_EI"), model_or_basis.meta.get("rail_kappa_GA")
    if EI is None or kGA is None:
        raise ValueError("rail EI and kappa_GA are not recorded (model.rail_section, inputs['track'] or basis.meta)")
    return float(EI), float(kGA)


def rail_point_vector(model: TrackModel, x: float, rail: int = 0) -> sp.csr_matrix:
    """Sparse (1, n_dofs) row ``n`` with ``w(x) = n q`` on ``rail`` (N_w of the RT element)."""
    r = model.rails[rail]
    EI, kGA = _rail_EI_kGA(model)
    nodes, N = rail_point_weights(r.x, x, EI, kGA)
    dofs = np.array([r.w_dofs[nodes[0]], r.theta_dofs[nodes[0]], r.w_dofs[nodes[1]], r.theta_dofs[nodes[1]]])
    ok = dofs >= 0
    return sp.csr_matrix((N[ok], (np.zeros(ok.sum(), int), dofs[ok])), shape=(1, model.n_dofs))


def receptance_direct(
    model: TrackModel, x_response: float, x_force: float, freqs_hz: np.ndarray, rail_response: int = 0,
    rail_force: int = 0,
) -> np.ndarray:
    """Direct-solve receptance (m/N) at each frequency."""
    nr = rail_point_vector(model, x_response, rail_response)
    nf = rail_point_vector(model, x_force, rail_force)
    f = nf.toarray().ravel().astype(complex)
    K, C, M = (sp.csc_matrix(A) for A in (model.K, model.C, model.M))
    out = np.empty(len(freqs_hz), dtype=complex)
    for i, fr in enumerate(np.asarray(freqs_hz, dtype=float)):
        w = 2 * np.pi * fr
        A = (K - w * w * M + 1j * w * C).tocsc()
        u = sla.splu(A, permc_spec="MMD_AT_PLUS_A").solve(f)
        out[i] = (nr @ u)[0]
    return out


def rail_point_shapes(basis: ModalBasis, x: float, rail: int = 0) -> np.ndarray:
    """Complex modal deflections φ_r(x) of ``rail`` at ``x``, (n_modes,)."""
    EI, kGA = _rail_EI_kGA(basis)
    nodes, N = rail_point_weights(basis.rail_x, x, EI, kGA)
    s = basis.rail_shapes[rail]
    return N[0] * s[nodes[0], 0] + N[1] * s[nodes[0], 1] + N[2] * s[nodes[1], 0] + N[3] * s[nodes[1], 1]


def _residual_term(basis: ModalBasis, model: TrackModel, x_r: float, x_f: float, rail_r: int, rail_f: int) -> float:
    if basis.residual_flexibility is None or basis.residual_dofs is None:
        raise ValueError("the basis has no residual flexibility (modal.static_correction = false)")
    pos = np.full(model.n_dofs, -1, dtype=np.int64)
    pos[basis.residual_dofs] = np.arange(basis.residual_dofs.size)
    a = rail_point_vector(model, x_r, rail_r).tocoo()
    b = rail_point_vector(model, x_f, rail_f).tocoo()
    R = basis.residual_flexibility[np.ix_(pos[a.col], pos[b.col])]
    return float(a.data @ R @ b.data)


def receptance_modal(
    basis: ModalBasis, x_response: float, x_force: float, freqs_hz: np.ndarray, rail_response: int = 0,
    rail_force: int = 0, static_correction: bool = False, model: TrackModel | None = None,
) -> np.ndarray:
    """Complex-modal receptance (m/N); ``static_correction`` adds the residual flexibility (needs
    ``model`` for the DOF map)."""
    pr = rail_point_shapes(basis, x_response, rail_response)
    pf = rail_point_shapes(basis, x_force, rail_force)
    iw = 2j * np.pi * np.asarray(freqs_hz, dtype=float)[:, None]
    lam = basis.lam[None, :]
    pair = (basis.weight == 2)[None, :]
    H = (pr * pf)[None, :] / (iw - lam) + pair * (np.conj(pr * pf))[None, :] / (iw - np.conj(lam))
    out = H.sum(axis=1)
    if static_correction:
        if model is None:
            raise ValueError("static_correction needs the model")
        out = out + _residual_term(basis, model, x_response, x_force, rail_response, rail_force)
    return out


def plot_receptance(freqs_hz: np.ndarray, curves: dict[str, np.ndarray], title: str = "rail receptance",
                    path: str | Path | None = None, *, axes=None):
    """Bode plot of receptances: |H| (m/N, log–log) above the phase (°).

    Parameters
    ----------
    freqs_hz : numpy.ndarray
        Frequencies, Hz.
    curves : dict of str to numpy.ndarray
        Complex receptances (m/N) per label, one value per frequency.
    title : str
        Title of the magnitude panel.
    path : str or Path, optional
        Write the figure there (PNG, atomically); None: only return it.
    axes : pair of matplotlib.axes.Axes, optional
        The magnitude and phase axes to draw into (e.g. ``plt.subplots(2, 1, sharex=True)[1]`` in a
        notebook); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn (that of ``axes[0]`` when ``axes`` is given); the backend is never switched.
    """
    from slabtrack.io.figures import subplots

    if axes is None:
        fig, (ax1, ax2) = subplots(2, 1, figsize=(7, 6), sharex=True)
    else:
        ax1, ax2 = axes
        fig = ax1.figure
    for name, H in curves.items():
        ax1.loglog(freqs_hz, np.abs(H), label=name)
        ax2.semilogx(freqs_hz, np.degrees(np.angle(H)), label=name)
    ax1.set_ylabel("|H| (m/N)")
    ax2.set_ylabel("phase (°)")
    ax2.set_xlabel("frequency (Hz)")
    ax1.set_title(title)
    ax1.grid(True, which="both", alpha=0.3)
    ax2.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    if path is not None:
        save_png(fig, path)
    return fig


def write_receptance(
    out_dir: str | Path, freqs_hz: np.ndarray, curves: dict[str, np.ndarray], title: str = "rail receptance",
    header: str = "",
) -> tuple[Path, Path]:
    """Write ``receptance.csv`` (f, |H|, phase per curve) and ``receptance.png`` atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["f_hz"]
    data = [np.asarray(freqs_hz, dtype=float)]
    for name, H in curves.items():
        cols += [f"{name}_abs_m_per_N", f"{name}_phase_deg", f"{name}_re_m_per_N", f"{name}_im_m_per_N"]
        data += [np.abs(H), np.degrees(np.angle(H)), H.real, H.imag]
    table = np.column_stack(data)
    lines = [f"# {line}" for line in header.splitlines() if line]
    lines.append(",".join(cols))
    lines += [",".join(f"{v:.10g}" for v in row) for row in table]
    csv_path = write_text_atomic(out / "receptance.csv", "\n".join(lines) + "\n")
    png_path = out / "receptance.png"
    plot_receptance(freqs_hz, curves, title, png_path)
    return csv_path, png_path
