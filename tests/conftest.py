"""Shared test fixtures."""

import pytest


@pytest.fixture(scope="module")
def one_blas_thread():
    """Single-threaded BLAS for a module (on a shared machine threaded BLAS thrashes; restored after).

    Use with ``pytestmark = pytest.mark.usefixtures("one_blas_thread")``."""
    from slabtrack.modal.blas import blas_threads

    with blas_threads(1):
        yield
