"""Stress resultants of the shell parts and surface / principal stresses (docs/stress.md, Model).

:class:`ShellRecovery` is built once per :class:`~slabtrack.fe.model.TrackModel` and maps reduced
displacement vectors (one state or many mode shapes at once) to the resultants
(N_xx, N_yy, N_xy, M_xx, M_yy, M_xy) per unit width at the output points:

* ``points="gauss"``: the 2 × 2 reduced-integration points of each element (the superconvergent
  sampling points of S8R);
* ``points="nodes"``: bilinear extrapolation of the Gauss values to the element nodes, then the
  average over the elements sharing the node.  Panels and roadbed have separate node sets in the
  track model, so a panel joint or the panel–roadbed interface is never smeared.

The element operator comes from :func:`slabtrack.fe.elements.shell8.resultant_operator`; the
gather q_full = T q is restricted to the DOFs the selected elements use.

Sign convention (shell8): M_xx > 0 is sagging (bottom face z = +t/2 in tension); surface stresses
σ = N/t − 6M/t² on the top and N/t + 6M/t² on the bottom face; the maximum principal stress is
σ_I = (σ_x + σ_y)/2 + √(((σ_x − σ_y)/2)² + τ_xy²).

:meth:`ShellRecovery.modal_extras` is the hook handed to :func:`slabtrack.modal.modal_basis`: it
stores the resultants of every *real* mode (the complex ones are ``S_real @ Z``), because the full
Φ is not kept by the basis.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp

from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.elements import shell8
from slabtrack.fe.model import ShellZone, TrackModel
from slabtrack.modal.stream import ModeOperator

#: Components kept per point, in this order (shell8.RESULTANTS without the transverse shears).
COMPONENTS = ("Nxx", "Nyy", "Nxy", "Mxx", "Myy", "Mxy")
N_COMP = len(COMPONENTS)
#: Bump when the recovery changes (part of the modal-cache extras key).
RECOVERY_VERSION = 1
FACES = ("top", "bottom")


def surface_stresses(resultants: np.ndarray, thickness: np.ndarray | float) -> np.ndarray:
    """(σ_x, σ_y, τ_xy) on the top and bottom faces: ``resultants`` (…, 6[, …]) → (…, 2, 3[, …]).

    σ = N/t ∓ 6M/t² (top −, bottom +); ``thickness`` broadcasts against the leading axes."""
    R = np.asarray(resultants)
    t = np.asarray(thickness, dtype=float)
    t = t.reshape(t.shape + (1,) * (R.ndim - 1 - t.ndim))
    N = R[:, 0:3] / t[:, None]
    M = R[:, 3:6] * (6.0 / t**2)[:, None]
    return np.stack([N - M, N + M], axis=1)


def principal_max(sx: np.ndarray, sy: np.ndarray, txy: np.ndarray) -> np.ndarray:
    """Maximum in-plane principal stress σ_I (docs/stress.md, Model)."""
    c = 0.5 * (sx + sy)
    r = np.sqrt((0.5 * (sx - sy)) ** 2 + txy**2)
    return c + r


@dataclass(frozen=True)
class ShellRecovery:
    """Output points of the selected shell parts and the linear map reduced q → resultants."""

    points: str
    parts: tuple[str, ...]
    element_ids: np.ndarray  # (n_el,) rows of model.shell.elements
    xyz: np.ndarray  # (n_pts, 3) output point coordinates
    point_node: np.ndarray  # (n_pts,) shell node id ("nodes") or -1 ("gauss")
    point_panel: np.ndarray  # (n_pts,) panel id along the track, -1 roadbed
    thickness: np.ndarray  # (n_pts,)
    operator: np.ndarray  # (n_el, n_loc * 6, 40)
    averaging: sp.csr_matrix  # (n_pts, n_el * n_loc)
    el_local: np.ndarray  # (n_el, 40) index into ``T_rows`` rows
    T_rows: sp.csr_matrix  # (n_used_full, n_reduced)
    cells: np.ndarray  # (n_cells, 8) point ids of quad8 cells (nodes) or (n_el, 4) quads (gauss)
    element_panel: np.ndarray  # (n_el,)

    @property
    def n_points(self) -> int:
        return int(self.xyz.shape[0])

    @property
    def extras_key(self) -> str:
        """Names the hook output in the modal cache key."""
        return f"stress-resultants-v{RECOVERY_VERSION}-{self.points}-{'+'.join(self.parts)}-{self.n_points}"

    @property
    def is_panel(self) -> np.ndarray:
        return self.point_panel >= 0

    @cached_property
    def matrix(self) -> sp.csr_matrix:
        """The whole recovery as one sparse matrix, (n_pts·6) × n_red, rows point-major: averaging ∘ element
        operators ∘ gather ∘ T.  Why: one sparse product per block of vectors instead of the staged gather
        and the batched 48 × 40 products (reference mesh: 7.2·10⁶ entries; 32 modes in 0.08–0.10 s
        against 0.17 s staged, one core)."""
        n_el, n_rows, _ = self.operator.shape
        rows = np.broadcast_to(np.arange(n_el * n_rows).reshape(n_el, n_rows, 1), self.operator.shape)
        cols = np.broadcast_to(self.el_local[:, None, :], self.operator.shape)
        element = sp.csr_matrix((self.operator.ravel(), (rows.ravel(), cols.ravel())),
                                shape=(n_el * n_rows, self.T_rows.shape[0]))
        # element rows are (element, local point, component): averaging acts per component
        average = sp.kron(self.averaging, sp.identity(N_COMP, format="csr"), format="csr")
        return (average @ element @ self.T_rows).tocsr()

    def resultants(self, q: np.ndarray, *, chunk: int = 64, dtype: Any = np.float64,
                   matrix: sp.csr_matrix | None = None) -> np.ndarray:
        """Resultants of reduced vectors ``q`` (n_red,) → (n_pts, 6) or (n_red, m) → (n_pts, 6, m).

        ``matrix``: the recovery composed with a basis (``q`` its coordinates), default :attr:`matrix`."""
        R = self.matrix if matrix is None else matrix
        q = np.asarray(q)
        single = q.ndim == 1
        Q = q[:, None] if single else q
        m = Q.shape[1]
        out_dtype = np.result_type(dtype, Q.dtype) if np.iscomplexobj(Q) else np.dtype(dtype)
        out = np.empty((self.n_points, N_COMP, m), dtype=out_dtype)
        for s in range(0, m, chunk):  # float64 products, stored in ``dtype`` a chunk at a time
            blk = Q[:, s : s + chunk]
            out[:, :, s : s + chunk] = (R @ blk).reshape(self.n_points, N_COMP, blk.shape[1])
        return out[:, :, 0] if single else out

    def modal_extras(self, dtype: Any = np.float32) -> ModeOperator:
        """The streamed hook for :func:`slabtrack.modal.modal_basis`: per-real-mode resultants
        (n_pts, 6, n_real), computed from column blocks of Φ as they are expanded (the full Φ is
        never formed, :mod:`slabtrack.modal.stream`).  Composed with a parity-class basis V_χ, the
        matrix takes the class coordinates directly (R V_χ: no n_red × block product per block)."""
        shapes = {"stress_resultants": (self.n_points, N_COMP)}

        def operator(R: sp.csr_matrix | None) -> ModeOperator:
            def apply(block: np.ndarray) -> dict[str, np.ndarray]:
                return {"stress_resultants": self.resultants(block, dtype=dtype, matrix=R)}

            return ModeOperator(shapes=shapes, dtype=np.dtype(dtype), apply=apply, block=32,
                                compose=lambda V: operator((self.matrix if R is None else R) @ V))

        return operator(None)


def _select_elements(shell: ShellZone, parts: tuple[str, ...]) -> np.ndarray:
    is_panel = np.asarray(shell.is_panel, dtype=bool)
    mask = np.zeros(is_panel.size, dtype=bool)
    if "panel" in parts:
        mask |= is_panel
    if "roadbed" in parts:
        mask |= ~is_panel
    return np.flatnonzero(mask)


def shell_recovery(model: TrackModel, points: str = "nodes", parts: tuple[str, ...] = ("panel", "roadbed")) -> ShellRecovery:
    """Build the recovery of ``model`` (needs ``model.shell``, see ``fe.track3d``)."""
    shell = model.shell
    if shell is None:
        raise SlabtrackInputError("track", "stress recovery needs a 3D track model with shell parts")
    if points not in ("nodes", "gauss"):
        raise SlabtrackInputError("stress.points", f"must be 'nodes' or 'gauss', got {points!r}")
    parts = tuple(parts)
    els = _select_elements(shell, parts)
    if els.size == 0:
        raise SlabtrackInputError("stress.parts", f"no shell elements in parts {parts}")
    nodes = np.asarray(shell.nodes, dtype=float)
    conn = np.asarray(shell.elements, dtype=np.int64)[els]
    xy = nodes[conn][..., :2]
    t_el = np.asarray(shell.thickness, dtype=float)[els]
    E_el = np.asarray(shell.E, dtype=float)[els]
    nu_el = np.asarray(shell.nu, dtype=float)[els]
    pid_el = np.asarray(shell.panel_id, dtype=np.int64)[els]
    op = shell8.resultant_operator(xy, t_el, E_el, nu_el, at=points)[:, :, :N_COMP, :]
    n_el, n_loc = op.shape[:2]
    op = np.ascontiguousarray(op.reshape(n_el, n_loc * N_COMP, 40))

    if points == "nodes":
        used, local = np.unique(conn.ravel(), return_inverse=True)
        n_pts = used.size
        cols = np.arange(n_el * 8)
        cnt = np.bincount(local, minlength=n_pts).astype(float)
        A = sp.csr_matrix((1.0 / cnt[local], (local, cols)), shape=(n_pts, n_el * 8))
        xyz = nodes[used]
        point_node = used
        point_el = np.zeros(n_pts, dtype=np.int64)
        point_el[local] = np.repeat(np.arange(n_el), 8)
        cells = local.reshape(n_el, 8)
    else:
        n_pts = n_el * 4
        A = sp.identity(n_pts, format="csr")
        Ng, _ = shell8.shape_functions(shell8.GAUSS2_XI)
        gxy = np.einsum("pn,enb->epb", Ng, xy).reshape(-1, 2)
        z = np.repeat(nodes[conn[:, 0], 2], 4)
        xyz = np.column_stack([gxy, z])
        point_node = -np.ones(n_pts, dtype=np.int64)
        point_el = np.repeat(np.arange(n_el), 4)
        cells = np.arange(n_pts).reshape(n_el, 4)

    el_dofs = np.asarray(shell.element_dofs, dtype=np.int64)[els]
    used_dofs, inv = np.unique(el_dofs.ravel(), return_inverse=True)
    if model.T is not None:
        T_rows = sp.csr_matrix(model.T)[used_dofs]
    else:
        T_rows = sp.csr_matrix((np.ones(used_dofs.size), (np.arange(used_dofs.size), used_dofs)),
                               shape=(used_dofs.size, model.n_dofs))
    return ShellRecovery(
        points=points, parts=parts, element_ids=els, xyz=xyz, point_node=point_node,
        point_panel=pid_el[point_el], thickness=t_el[point_el], operator=op, averaging=A.tocsr(),
        el_local=inv.reshape(n_el, 40), T_rows=T_rows.tocsr(), cells=cells, element_panel=pid_el,
    )
