"""Shared fixtures: the paper's robot, loaded once per test session; the compiled kernels."""

from __future__ import annotations

import fcntl
import os
import sys
from pathlib import Path

import pytest

# Make the test helpers (pinocchio_refs, children) importable as top-level modules.
sys.path.insert(0, str(Path(__file__).parent))

from gaitplan.model.params import BipedParams
from gaitplan.robot.biped import Robot, load_paper_robot
from gaitplan.robot.urdf import paper_biped_urdf


@pytest.fixture(scope="session")
def paper_params() -> BipedParams:
    """The paper's table 1."""
    return BipedParams()


@pytest.fixture(scope="session")
def paper_urdf(paper_params) -> str:
    """URDF text of the paper's biped."""
    return paper_biped_urdf(paper_params)


@pytest.fixture(scope="session")
def paper_robot(paper_params) -> Robot:
    """The paper's biped in Pinocchio (do not mutate)."""
    return load_paper_robot(paper_params)


@pytest.fixture(scope="session")
def kernel_problems():
    """The problems the compiled kernels are checked on: each kernel on the paper's robot
    (paper model, physical model), the anthropometric variant and Talos (physical)."""
    from gaitplan.robot.descriptions import robot_description
    from gaitplan.robot.urdf import paper_biped_urdf
    from gaitplan.scoring.problem import ModelOptions, Problem

    return {
        "paper/paper": Problem(options=ModelOptions(model="paper")),
        "paper/physical": Problem(),
        "anthropometric/physical": Problem(Robot.from_urdf(paper_biped_urdf(anthropometric=True))),
        "talos/physical": robot_description("talos").problem(),
    }


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels(tmp_path_factory) -> None:
    """The compiled kernels of gaitplan.kernels, compiled once per session before any test.

    A kernel's first call compiles it (ahead of time into an extension module, and numba's
    JIT beside it) and caches it on disk (a fresh clone has no cache): every later call, in
    this process or in one a test starts (a pool's worker, the CLI), loads the cache instead
    of compiling again. Parallel test processes (pytest-xdist) take a lock around the first
    call, so that one compiles while the others wait for its cache. Where numba is missing
    there is nothing to compile.
    """
    import gaitplan.kernels as kernels

    if not kernels.available():
        return
    from gaitplan.scoring.problem import ModelOptions, Problem

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # shared by the session's workers
    with open(root / "kernels.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            for model in ("paper", "physical"):
                Problem(options=ModelOptions(model=model)).score(0.4, [0.2], [0.8])
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
