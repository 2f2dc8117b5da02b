"""What a result needs to be rerun: the problem's settings as JSON, and back (docs/model.md).

:func:`problem_settings` records the package version, the git commit of the
package's repository when there is one, where the robot came from (a built-in
name or a file, with the sha256 of its URDF and SRDF, or the URDF text itself
when it was built in memory) and how it was loaded, the foot, the limits,
every model option, every joint's motor parameters, gravity, W, C, the DSP
ratio and the constraints. :func:`problem_from_settings` builds the same
:class:`~gaitplan.scoring.problem.Problem` from that record, so that
``problem_from_settings(result.settings).evaluate(V, S, z_c)`` reruns a saved
result. The record is plain JSON (str, numbers, bool, None, lists, dicts).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING

from gaitplan.exceptions import ParameterError, RobotModelError
from gaitplan.model.params import BusParams, FootParams, Limits, MotorParams
from gaitplan.robot.biped import Robot
from gaitplan.scoring.constraints import DEFAULT_CONSTRAINTS, Constraint
from gaitplan.scoring.options import ModelOptions

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem

#: Format tag of the settings record.
SETTINGS_FORMAT = "gaitplan.settings/1"


def package_version() -> str:
    """The installed gaitplan's version."""
    from gaitplan import __version__

    return __version__


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """``git rev-parse HEAD`` of the repository holding the package; None when there is none.

    Never raises: no git, no repository, a timeout all give None.
    """
    folder = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(folder), "rev-parse", "HEAD"],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and len(commit) == 40 else None


def file_sha256(path: str | Path) -> str | None:
    """The sha256 (hex) of a file's bytes; None when it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def robot_settings(robot: Robot) -> dict:
    """Where the robot came from and how it was loaded (see ``Robot.origin``)."""
    origin = dict(robot.origin)
    text = origin.get("urdf_text")
    urdf, srdf = origin.get("urdf"), origin.get("srdf")
    if text:
        urdf_sha256 = hashlib.sha256(text.encode("utf-8")).hexdigest()
    else:
        urdf_sha256 = file_sha256(urdf) if urdf else None
    return {
        "name": robot.model.name,
        "description": origin.get("description"),
        "source": robot.source,
        "urdf": urdf,
        "urdf_sha256": urdf_sha256,
        "urdf_text": text,
        "srdf": srdf,
        "srdf_sha256": file_sha256(srdf) if srdf else None,
        "reference": origin.get("reference"),
        "sole_frames": origin.get("sole_frames"),
        "trunk_frame": origin.get("trunk_frame"),
        "com_frame": origin.get("com_frame"),
        "sole_offsets": origin.get("sole_offsets"),
        "closed_form": bool(robot.allow_closed_form),
        "mass": float(robot.mass),
    }


def _constraint_settings(c: Constraint) -> dict:
    return {
        "class": f"{type(c).__module__}:{type(c).__qualname__}",
        "fields": dataclasses.asdict(c),
    }


def problem_settings(problem: Problem) -> dict:
    """Everything needed to rebuild ``problem`` (module docstring), JSON-ready.

    Keys: format, gaitplan_version, git_commit, robot, foot, limits, options,
    n_samples, motors (one entry per joint of ``problem.joint_names``: joint and
    the :class:`~gaitplan.model.params.MotorParams` fields), bus, gravity,
    step_width, clearance, dsp_ratio, constraints.
    """
    motors = problem.motors
    if isinstance(motors, MotorParams):
        motors = [motors] * len(problem.joint_names)
    return {
        "format": SETTINGS_FORMAT,
        "gaitplan_version": package_version(),
        "git_commit": git_commit(),
        "robot": robot_settings(problem.robot),
        "foot": dataclasses.asdict(problem.foot),
        "limits": dataclasses.asdict(problem.limits),
        "options": dataclasses.asdict(problem.options),
        "n_samples": problem.options.n_samples,
        "motors": [
            {"joint": j, **dataclasses.asdict(m)}
            for j, m in zip(problem.joint_names, motors, strict=True)
        ],
        "bus": dataclasses.asdict(problem.bus),
        "gravity": problem.gravity,
        "step_width": problem.step_width,
        "clearance": problem.clearance,
        "dsp_ratio": problem.dsp_ratio,
        "constraints": [_constraint_settings(c) for c in problem.constraints],
    }


def _load_robot(rec: dict) -> Robot:
    """The robot of a :func:`robot_settings` record, checked against its recorded hashes."""
    text, urdf = rec.get("urdf_text"), rec.get("urdf")
    if not text and not urdf:
        raise RobotModelError(str(rec.get("source")), "the settings record no URDF to load it from")
    if not text:
        digest = file_sha256(urdf)
        if digest is None:
            raise RobotModelError(urdf, "the robot's URDF recorded in the settings is missing")
        if rec.get("urdf_sha256") and digest != rec["urdf_sha256"]:
            raise RobotModelError(urdf, "the URDF changed since the settings were recorded")
    srdf = rec.get("srdf")
    if srdf and rec.get("srdf_sha256") and file_sha256(srdf) != rec["srdf_sha256"]:
        raise RobotModelError(srdf, "the SRDF changed since the settings were recorded")
    robot = Robot.from_urdf(
        text or urdf,
        sole_frames=rec.get("sole_frames"),
        trunk_frame=rec.get("trunk_frame"),
        com_frame=rec.get("com_frame"),
        sole_offsets=rec.get("sole_offsets"),
        srdf=srdf,
        reference=rec.get("reference") or "half_sitting",
    )
    robot.allow_closed_form = bool(rec.get("closed_form", True))
    if rec.get("description") is not None:
        robot.origin["description"] = rec["description"]
    return robot


#: The package a saved file's constraint classes must come from. A file that named any
#: module would have it imported, i.e. its code run (a .py beside the file is on the path).
_CONSTRAINT_PACKAGE = "gaitplan.scoring.constraints"


def _load_constraint(rec: dict) -> Constraint:
    if not isinstance(rec, dict) or not isinstance(rec.get("fields", {}), dict):
        raise ParameterError("settings constraints", rec, "a {class, fields} record")
    module, _, name = str(rec.get("class", "")).partition(":")
    if module != _CONSTRAINT_PACKAGE and not module.startswith(_CONSTRAINT_PACKAGE + "."):
        raise ParameterError(
            "settings constraints",
            rec.get("class"),
            f"a Constraint class of {_CONSTRAINT_PACKAGE} (a saved file may name no other code)",
        )
    try:
        cls = importlib.import_module(module)
        for part in name.split("."):
            cls = getattr(cls, part)
    except (ImportError, AttributeError, ValueError):
        raise ParameterError(
            "settings constraints", rec.get("class"), "an importable Constraint class"
        ) from None
    if not (isinstance(cls, type) and issubclass(cls, Constraint)):
        raise ParameterError("settings constraints", rec.get("class"), "a Constraint class")
    return cls(**rec.get("fields", {}))


def problem_from_settings(settings: dict) -> Problem:
    """The :class:`~gaitplan.scoring.problem.Problem` that :func:`problem_settings` recorded.

    Raises:
        ParameterError: not a settings record, or a field out of range.
        RobotModelError: the robot's files are missing or changed (sha256) since.
    """
    from gaitplan.scoring.problem import Problem

    if not isinstance(settings, dict) or settings.get("format") != SETTINGS_FORMAT:
        got = settings.get("format") if isinstance(settings, dict) else type(settings).__name__
        raise ParameterError("settings", got, f"a {SETTINGS_FORMAT!r} record")
    try:
        motors = [
            MotorParams(**{k: v for k, v in m.items() if k != "joint"}) for m in settings["motors"]
        ]
        records = settings.get("constraints")
        constraints = (
            DEFAULT_CONSTRAINTS if records is None else tuple(_load_constraint(r) for r in records)
        )
        problem = Problem(
            _load_robot(settings["robot"]),
            foot=FootParams(**settings["foot"]),
            limits=Limits(**settings["limits"]),
            motors=motors,
            options=ModelOptions(**settings["options"]),
            step_width=settings["step_width"],
            clearance=settings["clearance"],
            dsp_ratio=settings["dsp_ratio"],
            gravity=settings["gravity"],
            constraints=constraints,
            bus=BusParams(**settings["bus"]) if "bus" in settings else None,
        )
    except (KeyError, TypeError) as exc:
        raise ParameterError("settings", str(exc), "a complete settings record") from None
    joints = [m["joint"] for m in settings["motors"]]
    if list(problem.joint_names) != joints:
        raise ParameterError("settings motors", joints, f"one per joint {problem.joint_names}")
    return problem
