"""Finite elements: reference element definitions (``fe.elements``), vectorised assembly, meshes, MPC."""
