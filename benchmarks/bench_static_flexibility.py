"""Static modal flexibility −Σ w φφᵀ/λ at the rail DOFs (the static correction, docs/modal.md): the
three-operand einsum of the previous release against the one real GEMM of this one, on the rail shapes
of a cached basis (default: a basis of the full reproduction's store) or on random data of that size.

    python benchmarks/bench_static_flexibility.py [BASIS.npz]

Prints the float32 GEMM rate of the machine, both times and the largest relative difference."""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from slabtrack.modal.complex import static_modal_flexibility
from timing import gemm_rate


def einsum_reference(phi: np.ndarray, lam: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """The previous release's formula (kept here as the reference)."""
    pair = weight == 2
    Fp = -np.einsum("ir,jr,r->ij", phi[:, pair], phi[:, pair], 1.0 / lam[pair])
    Fr = -np.einsum("ir,jr,r->ij", phi[:, ~pair], phi[:, ~pair], 1.0 / lam[~pair])
    return 2.0 * Fp.real + Fr.real


def main() -> None:
    if len(sys.argv) > 1:
        z = np.load(sys.argv[1])
        rs = z["rail_shapes"]  # (rails, nodes, w/θ, modes)
        phi = rs.reshape(-1, rs.shape[-1])
        lam, weight = z["lam"], z["weight"]
    else:
        rng = np.random.default_rng(1)
        phi = rng.standard_normal((1916, 2400)) + 1j * rng.standard_normal((1916, 2400))
        lam = -rng.random(2400) * 10 + 1j * rng.random(2400) * 6e3
        weight = np.full(2400, 2.0)
    rate = gemm_rate()
    t0 = time.perf_counter()
    new = static_modal_flexibility(phi, lam, weight)
    t_new = time.perf_counter() - t0
    t0 = time.perf_counter()
    old = einsum_reference(phi, lam, weight)
    t_old = time.perf_counter() - t0
    print(json.dumps({"gemm_float32_GFLOPs": round(rate, 1), "n_dofs": phi.shape[0], "n_modes": phi.shape[1],
                      "einsum_s": round(t_old, 2), "gemm_s": round(t_new, 3), "speed_up": round(t_old / t_new, 1),
                      "max_rel_diff": float(abs(new - old).max() / abs(old).max())}))


if __name__ == "__main__":
    main()
