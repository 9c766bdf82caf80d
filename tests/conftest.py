"""Shared fixtures: the paper's gripper and bodies, and a flat 6-cup grasp."""

import numpy as np
import pytest

from polypus.geometry.bodies import box
from polypus.gripper import Gripper


@pytest.fixture(scope="session")
def paper_gripper() -> Gripper:
    return Gripper()


@pytest.fixture(scope="session")
def paper_box():
    return box((0.61, 0.50, 0.10), 5.0)


@pytest.fixture(scope="session")
def flat_cups():
    """The six coplanar cups of Case I: points and normals in the object frame [m]."""
    x = np.array([-0.2625, -0.1775, -0.0925, 0.0925, 0.1775, 0.2625])
    p_G = np.column_stack([x, np.full(6, 0.25), np.zeros(6)])
    n_G = np.tile([0.0, 1.0, 0.0], (6, 1))
    return p_G, n_G


@pytest.fixture(scope="session", autouse=True)
def fast_kernels_compiled():
    """Compile (or load) the fast solver's kernels first, so that the solver "auto" names the same solver
    in every test whatever ran before (a small job takes Clarabel only while they are not compiled:
    tests/mvf/test_registry.py tests that rule with the kernels reported missing)."""
    from polypus.mvf import resolve_solver

    if resolve_solver("auto") == "fast":
        from polypus.mvf.fast.readiness import compile_kernels

        compile_kernels()
