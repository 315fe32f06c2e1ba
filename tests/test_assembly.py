"""Vectorised assembly and master–slave elimination against hand-built dense references."""

import numpy as np
import scipy.sparse as sp

from slabtrack.fe.assembly import assemble, reduce_with_transformation, transformation_matrix


def test_assemble_matches_dense_loop():
    rng = np.random.default_rng(0)
    ke = rng.standard_normal((5, 3, 3))
    dofs = rng.integers(-1, 7, size=(5, 3))
    dense = np.zeros((7, 7))
    for e in range(5):  # the slow reference the vectorised code must match
        for a in range(3):
            for b in range(3):
                if dofs[e, a] >= 0 and dofs[e, b] >= 0:
                    dense[dofs[e, a], dofs[e, b]] += ke[e, a, b]
    np.testing.assert_allclose(assemble(ke, dofs, 7).toarray(), dense)


def test_mpc_elimination_of_two_springs():
    # Two unit springs in series 0-1-2, DOF 0 fixed and DOF 2 tied to DOF 1 (q2 = q1): a single spring.
    k = np.array([[1.0, -1.0], [-1.0, 1.0]])
    K = assemble(np.stack([k, k]), np.array([[0, 1], [1, 2]]), 3)
    T, retained = transformation_matrix(3, [2], [1], [1.0], fixed_dofs=[0])
    Kr = reduce_with_transformation(K, T)
    assert list(retained) == [1]
    np.testing.assert_allclose(Kr.toarray(), [[1.0]])
    assert sp.issparse(Kr)


def test_assembler_in_reduced_numbering_matches_full_assembly_then_reduction():
    """Reference: full assembly followed by Tᵀ K T (the dense-loop-checked path above) — the
    accumulator that assembles directly in the reduced numbering, with MPC slaves and fixed DOFs,
    gives the same matrices."""
    from slabtrack.fe.assembly import SystemAssembler

    rng = np.random.default_rng(3)
    n = 12
    ke = rng.standard_normal((9, 4, 4))
    ke = ke + ke.transpose(0, 2, 1)
    dofs = np.stack([rng.choice(n, 4, replace=False) for _ in range(9)])
    T, retained = transformation_matrix(n, [10, 11], [2, 3], [0.5, -2.0], fixed_dofs=[0, 7])
    asm = SystemAssembler(n, retained, slaves=[10, 11])
    asm.add(dofs, K=ke, M=2.0 * ke, damping=0.1)
    K, C, M = asm.matrices(T)
    Kref = reduce_with_transformation(assemble(ke, dofs, n), T).toarray()
    np.testing.assert_allclose(K.toarray(), Kref, atol=1e-12)
    np.testing.assert_allclose(C.toarray(), 0.1 * Kref, atol=1e-12)
    np.testing.assert_allclose(M.toarray(), 2.0 * Kref, atol=1e-12)


def test_shift_factor_satisfies_the_factorisation_protocol():
    """Reference: Sylvester's law of inertia — the Sturm count ``nu`` of K − σM equals the number
    of generalised eigenvalues below σ (numpy eigvalsh of the dense pencil)."""
    from slabtrack.fe.model import ShiftFactorisation
    from slabtrack.modal.factor import ShiftFactor

    n = 30
    K = sp.diags([0.1 * np.ones(n - 1), np.arange(1.0, n + 1), 0.1 * np.ones(n - 1)], [-1, 0, 1], format="csc")
    M = sp.identity(n, format="csc")
    sigma = 10.5
    fac = ShiftFactor(K, M, sigma, backend="superlu")
    assert isinstance(fac, ShiftFactorisation)
    assert fac.nu == int(np.sum(np.linalg.eigvalsh(K.toarray()) < sigma)) == 10
    b = np.arange(n, dtype=float)
    np.testing.assert_allclose((K - sigma * M) @ fac.solve(b), b, atol=1e-10)
