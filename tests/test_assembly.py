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
