"""Robot descriptions: what the pipeline needs about a biped beyond its URDF.

A :class:`RobotDescription` names the URDF (a file, a file inside
example-robot-data, or the paper's biped built in memory), the folders that
resolve its meshes, and what a URDF cannot say: the sole size, the sole and
trunk frames when they cannot be found (see :mod:`gaitplan.robot.biped`), the motor
and gear ratio of each joint (default: the paper's Maxon motor with n = 100; under
the physical model :func:`gaitplan.scoring.problem.default_motor`), the motor of the
physical model when it differs (its drive losses and electrical limits), the DC bus,
and the reference configuration that seeds the IK (an SRDF group state,
``half_sitting`` where there is one).

Build one in Python, load one from a small TOML file (:func:`load_description`)
or take a built-in (:func:`builtin_robots`, listed by ``gaitplan robots``)::

    name = "my_biped"
    urdf = "my_biped.urdf"          # relative to the TOML file
    # example_robot_data = "talos_data/robots/talos_reduced.urdf"  (instead of urdf)
    package_dirs = ["meshes"]       # optional, for the viewer
    srdf = "my_biped.srdf"          # optional; reference = "half_sitting"
    sole_frames = { left = "l_sole", right = "r_sole" }   # optional
    [sole]
    length = 0.2                    # 2a [m]
    width = 0.1                     # 2b [m]
    [motor]                         # every joint (MotorParams fields)
    n = 100
    [motors.l_knee]                 # one joint
    n = 160
    [physical_motor]                # the physical model's motor (default: [motor])
    eta_g = 0.7                     # with its losses and limits (MotorParams fields)
    U_supply = 24.0
    [bus]
    regeneration_efficiency = 0.5   # eps [-]

Nothing is downloaded: example-robot-data must be installed (its share folder
is found with ``importlib.metadata``).
"""

from __future__ import annotations

import dataclasses
import os
import sys
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from gaitplan.exceptions import GaitplanError, ParameterError, RobotModelError
from gaitplan.model.params import BusParams, FootParams, MotorParams
from gaitplan.robot.biped import Robot, load_paper_robot

_TOML_KEYS = {
    "name",
    "description",
    "urdf",
    "example_robot_data",
    "package_dirs",
    "srdf",
    "reference",
    "sole_frames",
    "sole_offsets",
    "trunk_frame",
    "com_frame",
    "closed_form",
    "sole",
    "motor",
    "motors",
    "physical_motor",
    "bus",
}
_PAPER = "paper"


@dataclass(frozen=True)
class RobotDescription:
    """A biped for the whole pipeline.

    Attributes:
        name: Short name (``--robot NAME``).
        urdf: URDF file; None with ``example_robot_data`` or for the paper's biped.
        example_robot_data: Path of the URDF inside example-robot-data's ``robots``
            folder (e.g. "talos_data/robots/talos_reduced.urdf").
        package_dirs: Folders resolving ``package://`` URIs (meshes only); the
            example-robot-data share folder is added for its robots.
        srdf: SRDF file whose group state ``reference`` seeds the IK (paths
            inside example-robot-data when ``example_robot_data`` is set).
        reference: Name of that group state.
        sole_frames: {"left": frame, "right": frame} or two names; None: found.
        sole_offsets: {"left": (x, y, z), "right": ...} [m] from the foot frames.
        trunk_frame: Trunk frame name; None: the root link.
        com_frame: Trunk-COM frame name; None: the whole-body COM.
        sole_length: 2a [m]; None: the footprint found from the foot geometry,
            else the paper's 0.2 m.
        sole_width: 2b [m]; None: likewise, else 0.1 m.
        motor: The motor of every joint; None: the model's default
            (:func:`gaitplan.scoring.problem.default_motor`).
        motors: Per-joint motors {joint name: MotorParams} overriding ``motor``.
        physical_motor: The motor of every joint under the physical model (its
            drive losses and electrical limits), None: ``motor``.
        bus: The drives' DC bus (physical model), None: the paper robot's assumed one.
        closed_form: False forces the numerical leg path.
        description: One line for ``gaitplan robots``.
        source: The TOML file it was read from (None for a built-in or one built in Python).
    """

    name: str
    urdf: str | None = None
    example_robot_data: str | None = None
    package_dirs: tuple[str, ...] = ()
    srdf: str | None = None
    reference: str = "half_sitting"
    sole_frames: Mapping[str, str] | tuple[str, str] | None = None
    sole_offsets: Mapping[str, tuple[float, float, float]] | None = None
    trunk_frame: str | None = None
    com_frame: str | None = None
    sole_length: float | None = None  # 2a [m]
    sole_width: float | None = None  # 2b [m]
    motor: MotorParams | None = None
    motors: Mapping[str, MotorParams] = field(default_factory=dict)
    physical_motor: MotorParams | None = None
    bus: BusParams | None = None
    closed_form: bool = True
    description: str = ""
    source: str | None = None

    def __post_init__(self) -> None:
        if self.urdf is not None and self.example_robot_data is not None:
            raise RobotModelError(self.name, "give either urdf or example_robot_data, not both")
        for name in ("sole_length", "sole_width"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, int | float) and not isinstance(value, bool) and value > 0
            ):
                raise ParameterError(name, value, "a length > 0 [m]")
        for name in ("motor", "physical_motor"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, MotorParams):
                raise ParameterError(name, value, "a MotorParams")
        if self.bus is not None and not isinstance(self.bus, BusParams):
            raise ParameterError("bus", self.bus, "a BusParams")
        for joint, m in self.motors.items():
            if not isinstance(m, MotorParams):
                raise ParameterError(f"motors[{joint!r}]", m, "a MotorParams")

    # -- files ----------------------------------------------------------------
    def urdf_path(self) -> Path | None:
        """The URDF file (None for the paper's biped, built in memory)."""
        if self.example_robot_data is not None:
            return (
                example_robot_data_dir()
                / "example-robot-data"
                / "robots"
                / (self.example_robot_data)
            )
        return Path(self.urdf) if self.urdf is not None else None

    def srdf_path(self) -> Path | None:
        """The SRDF file, if any."""
        if self.srdf is None:
            return None
        if self.example_robot_data is not None:
            return example_robot_data_dir() / "example-robot-data" / "robots" / self.srdf
        return Path(self.srdf)

    def mesh_dirs(self) -> list[str]:
        """Package folders for the meshes."""
        dirs = [str(d) for d in self.package_dirs]
        if self.example_robot_data is not None:
            dirs.append(str(example_robot_data_dir()))
        return dirs

    # -- the pipeline ---------------------------------------------------------
    def load(self) -> Robot:
        """The :class:`~gaitplan.robot.biped.Robot` (Pinocchio model, legs found)."""
        path = self.urdf_path()
        if path is None:
            robot = load_paper_robot()
        else:
            robot = Robot.from_urdf(
                path,
                self.mesh_dirs(),
                sole_frames=self.sole_frames,
                trunk_frame=self.trunk_frame,
                com_frame=self.com_frame,
                sole_offsets=self.sole_offsets,
                srdf=self.srdf_path(),
                reference=self.reference,
            )
        robot.allow_closed_form = bool(self.closed_form)
        robot.origin["description"] = self.name if self.source is None else str(self.source)
        unknown = set(self.motors) - set(robot.joint_names)
        if unknown:
            raise RobotModelError(
                self.name, f"motors for joints that are not in the model: {sorted(unknown)}"
            )
        return robot

    def foot(self, robot: Robot, eta: float = FootParams().eta) -> FootParams:
        """The sole and its AZR: the description's size, else the footprint, else the paper's."""
        paper = FootParams()
        length = self.sole_length or (robot.footprint[0] if robot.footprint else None)
        width = self.sole_width or (robot.footprint[1] if robot.footprint else None)
        return FootParams(
            half_length=length / 2 if length else paper.half_length,
            half_width=width / 2 if width else paper.half_width,
            eta=eta,
        )

    def joint_motors(
        self, joint_names: tuple[str, ...], model: str = "physical"
    ) -> list[MotorParams] | None:
        """One motor per joint of ``joint_names`` (e.g. ``Problem.joint_names``) under
        ``model`` ("physical" or "paper"); None when the description gives no motor
        (the problem's default then applies)."""
        base = self.motor
        if model == "physical" and self.physical_motor is not None:
            base = self.physical_motor
        if base is None and not self.motors:
            return None
        base = base if base is not None else MotorParams()
        return [self.motors.get(j, base) for j in joint_names]

    def problem(self, robot: Robot | None = None, *, eta: float | None = None, **kwargs):
        """A :class:`~gaitplan.scoring.problem.Problem` for this robot.

        Args:
            robot: The loaded robot (default: :meth:`load`).
            eta: ZMP allowance factor (default the paper's 0.6).
            **kwargs: Other ``Problem`` arguments (limits, options, step_width, ...);
                ``foot`` and ``motors`` default to this description's.
        """
        from gaitplan.scoring.problem import Problem

        robot = robot if robot is not None else self.load()
        if "foot" not in kwargs:
            kwargs["foot"] = self.foot(robot, FootParams().eta if eta is None else eta)
        if "motors" not in kwargs:
            options = kwargs.get("options")
            model = options.model if options is not None else "physical"
            kwargs["motors"] = self.joint_motors(robot.leg_joint_names, model)
        if "bus" not in kwargs:
            kwargs["bus"] = self.bus
        return Problem(robot, **kwargs)


# -- example-robot-data and the built-ins --------------------------------------------


def example_robot_data_dir() -> Path:
    """The share folder of the installed example-robot-data (the ``package://`` root).

    Raises:
        RobotModelError: example-robot-data is not installed.
    """
    import importlib.metadata  # here: its import costs every start about 30 ms

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise RobotModelError(
            "example-robot-data", "not installed (pip install example-robot-data)"
        ) from None
    for f in dist.files or ():
        if str(f).endswith("example-robot-data/package.xml"):
            return Path(dist.locate_file(f)).parent.parent
    raise RobotModelError("example-robot-data", "installed, but its package.xml is missing")


def builtin_robots() -> dict[str, RobotDescription]:
    """The built-in robots by name: the paper's biped and four example-robot-data bipeds.

    Sole sizes of Talos, Romeo and iCub are approximate footprints of their
    feet (the URDFs give meshes only); G1's comes from its contact spheres.
    """
    return {
        _PAPER: RobotDescription(
            name=_PAPER,
            description="the paper's 12-DOF biped (table 1), built in memory",
        ),
        "talos": RobotDescription(
            name="talos",
            example_robot_data="talos_data/robots/talos_reduced.urdf",
            srdf="talos_data/srdf/talos.srdf",
            sole_length=0.21,
            sole_width=0.13,
            description="PAL Talos (90 kg), hips yaw-roll-pitch, closed-form legs",
        ),
        "romeo": RobotDescription(
            name="romeo",
            example_robot_data="romeo_description/urdf/romeo.urdf",
            srdf="romeo_description/srdf/romeo.srdf",
            sole_length=0.22,
            sole_width=0.12,
            description="Aldebaran Romeo (40 kg), hips yaw-roll-pitch, closed-form legs",
        ),
        "g1": RobotDescription(
            name="g1",
            example_robot_data="g1_description/urdf/g1_29dof_rev_1_0.urdf",
            description="Unitree G1 (33 kg), hips pitch-roll-yaw, soles from contact spheres",
        ),
        "icub": RobotDescription(
            name="icub",
            example_robot_data="icub_description/robots/icub_reduced.urdf",
            srdf="icub_description/srdf/icub.srdf",
            sole_length=0.12,
            sole_width=0.06,
            description="IIT iCub (28 kg), hips pitch-roll-yaw, axes not aligned",
        ),
    }


def robot_description(name_or_path: str | os.PathLike[str]) -> RobotDescription:
    """A built-in robot by name, a description from a TOML file, or a URDF file.

    A ``.urdf`` file is loaded as Pinocchio users load one: its legs, soles and
    trunk are found from the kinematic tree (as for the built-ins), the sole size
    from the foot geometry (else give it with ``sole_length``/``sole_width``, the
    CLI's ``--sole-length``/``--sole-width``).

    Raises:
        RobotModelError: neither a built-in name nor a TOML or URDF file.
    """
    builtins = builtin_robots()
    text = str(name_or_path)
    if text in builtins:
        return builtins[text]
    path = Path(text)
    if path.suffix.lower() == ".urdf":
        if not path.is_file():
            raise RobotModelError(text, "no such URDF file")
        return RobotDescription(name=path.stem, urdf=str(path))
    if path.suffix == ".toml" or path.is_file():
        return load_description(path)
    raise RobotModelError(
        text, f"not a built-in robot ({', '.join(builtins)}) nor a .toml or .urdf file"
    )


def load_robot(name_or_path: str | os.PathLike[str]) -> Robot:
    """The :class:`~gaitplan.robot.biped.Robot` of :func:`robot_description`."""
    return robot_description(name_or_path).load()


# -- TOML -------------------------------------------------------------------------


def _toml_module():
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    try:  # Python 3.10: the backport, if installed
        import tomli
    except ImportError:
        return None
    return tomli


def load_description(path: str | os.PathLike[str]) -> RobotDescription:
    """Read a robot description from a TOML file (format in the module docstring).

    Relative paths (urdf, srdf, package_dirs) are relative to the file's folder.

    Raises:
        RobotModelError: missing or unparseable file, an unknown key or a bad value,
            named with the file.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise RobotModelError(src, "no such robot description file")
    toml = _toml_module()
    if toml is None:
        raise RobotModelError(src, "reading TOML needs Python 3.11+ or the tomli package")
    try:
        data = toml.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, toml.TOMLDecodeError) as exc:
        raise RobotModelError(src, f"not a readable TOML file: {exc}") from None
    unknown = set(data) - _TOML_KEYS
    if unknown:
        raise RobotModelError(
            src, f"unknown keys {sorted(unknown)}; allowed: {', '.join(sorted(_TOML_KEYS))}"
        )
    _check_toml_types(src, data)
    base = path.parent

    def rel(value: object, key: str) -> str:
        if not isinstance(value, str):
            raise RobotModelError(src, f"{key} must be a string (a path)")
        p = Path(value)
        return str(p if p.is_absolute() else base / p)

    kw: dict = {"name": data.get("name", path.stem), "source": str(path.resolve())}
    for key in ("description", "reference", "trunk_frame", "com_frame"):
        if key in data:
            if not isinstance(data[key], str):
                raise RobotModelError(src, f"{key} must be a string")
            kw[key] = data[key]
    if "example_robot_data" in data:
        kw["example_robot_data"] = str(data["example_robot_data"])
        if "srdf" in data:
            kw["srdf"] = str(data["srdf"])
    elif "srdf" in data:
        kw["srdf"] = rel(data["srdf"], "srdf")
    if "urdf" in data:
        kw["urdf"] = rel(data["urdf"], "urdf")
    if "package_dirs" in data:
        dirs = data["package_dirs"]
        if not isinstance(dirs, list):
            raise RobotModelError(src, "package_dirs must be a list of folders")
        kw["package_dirs"] = tuple(rel(d, "package_dirs") for d in dirs)
    if "sole_frames" in data:
        sf = data["sole_frames"]
        kw["sole_frames"] = dict(sf) if isinstance(sf, dict) else tuple(sf)
    if "sole_offsets" in data:
        kw["sole_offsets"] = {k: tuple(v) for k, v in dict(data["sole_offsets"]).items()}
    if "closed_form" in data:
        if not isinstance(data["closed_form"], bool):
            raise RobotModelError(src, "closed_form must be true or false")
        kw["closed_form"] = data["closed_form"]
    sole = data.get("sole", {})
    if not isinstance(sole, dict) or set(sole) - {"length", "width"}:
        raise RobotModelError(src, "[sole] takes only length and width [m]")
    for key in ("length", "width"):
        if key in sole:
            kw[f"sole_{key}"] = sole[key]
    try:
        if "motor" in data:
            kw["motor"] = _motor(data["motor"], MotorParams(), src, "[motor]")
        base = kw.get("motor") or MotorParams()
        kw["motors"] = {
            joint: _motor(values, base, src, f"[motors.{joint}]")
            for joint, values in dict(data.get("motors", {})).items()
        }
        if "physical_motor" in data:
            kw["physical_motor"] = _motor(data["physical_motor"], base, src, "[physical_motor]")
        if "bus" in data:
            bus = data["bus"]
            if not isinstance(bus, dict) or set(bus) - {"regeneration_efficiency"}:
                raise RobotModelError(src, "[bus] takes only regeneration_efficiency")
            kw["bus"] = BusParams(**bus)
        return RobotDescription(**kw)
    except GaitplanError as exc:
        if isinstance(exc, RobotModelError) and exc.source == src:
            raise
        raise RobotModelError(src, str(exc)) from None


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_toml_types(src: str, data: dict) -> None:
    """Refuse a TOML description whose keys have the wrong type, naming the file and key.

    Raises:
        RobotModelError: a wrong-typed value, or neither ``urdf`` nor ``example_robot_data``.
    """

    def bad(key: str, expected: str) -> RobotModelError:
        return RobotModelError(src, f"{key} must be {expected}")

    for key in ("name", "description", "urdf", "example_robot_data", "srdf", "reference",
                "trunk_frame", "com_frame"):  # fmt: skip
        if key in data and not isinstance(data[key], str):
            raise bad(key, "a string")
    if "urdf" not in data and "example_robot_data" not in data:
        raise RobotModelError(
            src, "no urdf (a URDF file) nor example_robot_data (a path in example-robot-data)"
        )
    dirs = data.get("package_dirs", [])
    if not isinstance(dirs, list) or not all(isinstance(d, str) for d in dirs):
        raise bad("package_dirs", "a list of folders (strings)")
    if "sole_frames" in data:
        sf = data["sole_frames"]
        if isinstance(sf, dict):
            if set(sf) != {"left", "right"} or not all(isinstance(v, str) for v in sf.values()):
                raise bad("sole_frames", '{ left = "frame", right = "frame" }')
        elif not (isinstance(sf, list) and len(sf) == 2 and all(isinstance(v, str) for v in sf)):
            raise bad("sole_frames", '{ left = "frame", right = "frame" } or two frame names')
    if "sole_offsets" in data:
        so = data["sole_offsets"]
        if not isinstance(so, dict) or not set(so) <= {"left", "right"}:
            raise bad("sole_offsets", "{ left = [x, y, z], right = [x, y, z] } [m]")
        for side, v in so.items():
            if not (isinstance(v, list) and len(v) == 3 and all(_is_number(x) for x in v)):
                raise bad(f"sole_offsets.{side}", "three numbers [x, y, z] [m]")
    if "closed_form" in data and not isinstance(data["closed_form"], bool):
        raise bad("closed_form", "true or false")
    sole = data.get("sole", {})
    if not isinstance(sole, dict):
        raise bad("sole", "a table with length and width [m]")
    for key in ("length", "width"):
        if key in sole and not (_is_number(sole[key]) and sole[key] > 0):
            raise bad(f"sole.{key}", "a number > 0 [m]")
    motors = data.get("motors", {})
    if not isinstance(motors, dict):
        raise bad("motors", "a table of per-joint tables ([motors.<joint>])")
    hints = typing.get_type_hints(MotorParams)
    for where, values in [("motor", data.get("motor", {}))] + [
        (f"motors.{joint}", v) for joint, v in motors.items()
    ]:
        if not isinstance(values, dict):
            raise bad(where, "a table of motor fields")
        for key, value in values.items():
            hint = hints.get(key)
            if hint is float and not _is_number(value):
                raise bad(f"{where}.{key}", "a number")
            if hint in (str, bool) and not isinstance(value, hint):
                raise bad(f"{where}.{key}", "a string" if hint is str else "true or false")


def _motor(values: object, base: MotorParams, src: str, where: str) -> MotorParams:
    names = {f.name for f in dataclasses.fields(MotorParams)}
    if not isinstance(values, dict) or set(values) - names:
        raise RobotModelError(src, f"{where} takes only {', '.join(sorted(names))}")
    return dataclasses.replace(base, **values)
