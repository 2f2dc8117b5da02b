"""Shared fixtures: the paper's robot, loaded once per test session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

# Make the test helpers (pinocchio_refs) importable as top-level modules.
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
