"""Design files of a sweep: which robot designs, speeds and eta to optimise (docs/model.md).

A design file is TOML::

    robot = "paper"        # a built-in name or a description file (relative to this file)
    model = "physical"     # any model option of `gaitplan evaluate` (its option name)
    speeds = [0.4, 0.8, 1.2]   # [m/s]
    eta = [0.6]                # ZMP allowance factors (a number or a list)
    [vary]                     # the full grid of these is swept
    "motors.n" = [50, 80, 100, 150]   # every joint; or "motors.<joint>.n"
    "geometry.l_thigh" = [0.25, 0.3]  # the generated robot: `gaitplan urdf` options

Every row of the sweep is one design (one value of each varied path) x one
speed x one eta, optimised by :func:`gaitplan.search.optimizer.optimize`.

Parameter paths are found by introspection, so that a field added to a
parameter dataclass is sweepable without touching this module:

* ``<option>``: any option of ``gaitplan evaluate`` and its search box, by its
  argparse name (``mu``, ``samples``, ``s_max``, ...);
* ``motors.<field>`` and ``motors.<joint>.<field>``: a field of the motors
  (:class:`~gaitplan.model.params.MotorParams`, every field of it) of every
  leg joint or of one (``motors.n``, ``motors.left_knee.n``), set on the
  motors the problem resolves from the description;
* ``<table>.<field>``: a field of any other parameter table of the robot
  description that the problem takes (see :func:`parameter_tables`);
* ``geometry.<field>``: a field of :class:`~gaitplan.model.params.BipedParams`
  for the generated robot (``robot = "paper"``), also by the paper's symbol
  (``geometry.l_thigh`` = ``geometry.thigh``).

Each row is keyed by the SHA-256 of its full settings (the robot's content
fingerprint, every model option with its default filled in, the varied values,
speed and eta): the same settings give the same key whatever the file.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import itertools
import json
import os
import socket
import time
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from gaitplan import kernels
from gaitplan.exceptions import DesignError, GaitplanError
from gaitplan.model.params import BipedParams, FootParams

#: The design file's own keys (every model option of ``evaluate`` is a key too).
DESIGN_KEYS = ("robot", "speeds", "eta", "vary")
#: Version of the row settings (part of every row key).
SETTINGS_FORMAT = 1
#: The paper's symbols for the generated robot's lengths (docs/model.md section 1, table 1).
GEOMETRY_SYMBOLS = {
    "l_thigh": "thigh",
    "l_shank": "shank",
    "l_body": "body_offset",
    "l_ankle": "ankle_offset",
    "l_hip": "hip_width",
}
_GEOMETRY = "geometry"
MOTORS = "motors"


# -- the options of `gaitplan evaluate` ------------------------------------------------


@functools.cache
def _option_parser() -> argparse.ArgumentParser:
    from gaitplan.cli.common import add_bounds_arguments, add_model_arguments

    parser = argparse.ArgumentParser(add_help=False)
    add_model_arguments(parser)
    add_bounds_arguments(parser)
    return parser


def option_actions() -> dict[str, argparse.Action]:
    """The model and search-box options of ``evaluate`` by argparse name (robot, eta excluded)."""
    return {a.dest: a for a in _option_parser()._actions if a.dest not in ("robot", "eta", "help")}


def option_defaults() -> dict[str, object]:
    """Every option's default value (robot and eta excluded)."""
    defaults = vars(_option_parser().parse_args([]))
    return {k: v for k, v in defaults.items() if k in option_actions()}


def _typed(name: str, kind, value: object, src: str) -> object:
    """A TOML number or string through an argparse type (which rejects bad values)."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise DesignError(src, f"{name} = {value!r} must be a number or a string")
    try:
        return kind(value if isinstance(value, str) else repr(value))
    except (argparse.ArgumentTypeError, TypeError, ValueError) as exc:
        raise DesignError(src, f"{name} = {value!r}: {exc}") from None


def _option_value(name: str, action: argparse.Action, value: object, src: str) -> object:
    """``value`` of option ``name`` from TOML, checked by the option's own argparse type."""
    if action.nargs == 0:  # a switch (e.g. --no-regeneration): its dest takes a boolean
        if not isinstance(value, bool):
            raise DesignError(src, f"{name} = {value!r} must be true or false")
        return value
    value = _typed(name, action.type or str, value, src)
    if action.choices is not None and value not in action.choices:
        choices = ", ".join(map(repr, action.choices))
        raise DesignError(src, f"{name} = {value!r} must be one of {choices}")
    return value


# -- parameter paths ----------------------------------------------------------------------


@dataclass(frozen=True)
class ParameterPath:
    """One varied parameter of a design file.

    Attributes:
        name: The dotted path as written (the CSV column).
        kind: "option" (a model option), "table" (a parameter table of the robot
            description, e.g. its motors) or "geometry" (a BipedParams field of
            the generated robot).
        field: The option name or the dataclass field (aliases resolved).
        table: The table's name (e.g. "motors") for kind "table".
        joint: The joint of a one-joint motors path; None: every leg joint.
    """

    name: str
    kind: str
    field: str
    table: str | None = None
    joint: str | None = None

    @property
    def canonical(self) -> str:
        """The path with aliases resolved (part of the row key)."""
        if self.kind == "option":
            return self.field
        if self.kind == _GEOMETRY:
            return f"{_GEOMETRY}.{self.field}"
        joint = f"{self.joint}." if self.joint else ""
        return f"{self.table}.{joint}{self.field}"


def _dataclass_in(hint: object) -> type | None:
    """The dataclass a type hint names (``X``, ``X | None``, ``Mapping[str, X]``), if any."""
    for t in (hint, *typing.get_args(hint)):
        if isinstance(t, type) and dataclasses.is_dataclass(t):
            return t
    return None


def parameter_tables() -> dict[str, type]:
    """The robot description's parameter tables a sweep may vary: {name: dataclass}.

    ``motors`` (the per-joint motors' class, from the description's ``motors``
    field), and every other dataclass-valued field of
    :class:`~gaitplan.robot.descriptions.RobotDescription` that the
    :class:`~gaitplan.scoring.problem.Problem` also takes (a drive's DC bus,
    say) -- except other fields of the motors' class, which ``motors.*``
    covers. Paths set the values the problem resolves from the description
    (``motors.n`` the gear ratio of every leg joint whatever the model).
    """
    import inspect

    from gaitplan.robot.descriptions import RobotDescription
    from gaitplan.scoring.problem import Problem

    hints = typing.get_type_hints(RobotDescription)
    motor_class = _dataclass_in(hints[MOTORS])
    out: dict[str, type] = {MOTORS: motor_class}
    takes = set(inspect.signature(Problem.__init__).parameters)
    for f in dataclasses.fields(RobotDescription):
        cls = _dataclass_in(hints[f.name])
        if cls is not None and cls is not motor_class and f.name in takes:
            out[f.name] = cls
    return out


def _field_names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def _coerce(cls: type, field: str, value: object, name: str, src: str) -> object:
    """``value`` for dataclass ``cls``'s ``field``, converted as its annotation says and checked."""
    hint = typing.get_type_hints(cls)[field]
    allowed = set(typing.get_args(hint)) | {hint}
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if float in allowed and is_number:
        value = float(value)
    elif not any(isinstance(value, t) for t in allowed if isinstance(t, type)):
        raise DesignError(src, f"{name} = {value!r} must be of type {hint}")
    try:
        if cls is BipedParams:
            BipedParams(**{field: value})
        else:
            dataclasses.replace(cls(), **{field: value})
    except GaitplanError as exc:
        raise DesignError(src, f"{name}: {exc}") from None
    return value


@dataclass(frozen=True)
class ParameterSpace:
    """What a design file may vary for one robot (found by introspection).

    Attributes:
        joints: The leg joints of the robot (for one-joint motors paths).
        generated: The robot is the generated paper biped (``geometry.*`` paths).
    """

    joints: tuple[str, ...]
    generated: bool

    def allowed(self) -> str:
        """The allowed paths, for an error message."""
        parts = []
        for table, cls in parameter_tables().items():
            fields = ", ".join(_field_names(cls))
            if table == MOTORS:
                parts.append(
                    f"{table}.<field> (every leg joint) or {table}.<joint>.<field> with field "
                    f"one of {fields} and joint one of {', '.join(self.joints)}"
                )
            else:
                parts.append(f"{table}.<field> with field one of {fields}")
        if self.generated:
            alias = {v: k for k, v in GEOMETRY_SYMBOLS.items()}
            names = [f"{n} ({alias[n]})" if n in alias else n for n in _field_names(BipedParams)]
            parts.append(f"{_GEOMETRY}.<field> with field one of {', '.join(names)}")
        parts.append(f"a model option: {', '.join(option_actions())}")
        return "; ".join(parts)

    def parse(self, name: str, src: str) -> ParameterPath:
        """The :class:`ParameterPath` of ``name``.

        Raises:
            DesignError: an unknown path, naming the allowed ones.
        """
        parts = name.split(".")
        tables = parameter_tables()
        path = None
        if len(parts) == 1 and name in option_actions():
            path = ParameterPath(name, "option", name)
        elif parts[0] in tables and len(parts) in ((2, 3) if parts[0] == MOTORS else (2,)):
            joint = parts[1] if len(parts) == 3 else None
            if parts[-1] in _field_names(tables[parts[0]]) and joint in (None, *self.joints):
                path = ParameterPath(name, "table", parts[-1], table=parts[0], joint=joint)
        elif parts[0] == _GEOMETRY and len(parts) == 2 and self.generated:
            field = GEOMETRY_SYMBOLS.get(parts[1], parts[1])
            if field in _field_names(BipedParams):
                path = ParameterPath(name, _GEOMETRY, field)
        if path is None:
            raise DesignError(src, f"unknown parameter path {name!r}; allowed: {self.allowed()}")
        return path

    def value(self, path: ParameterPath, value: object, src: str) -> object:
        """One value of ``path``, converted and checked."""
        if path.kind == "option":
            return _option_value(path.name, option_actions()[path.field], value, src)
        if path.kind == _GEOMETRY:
            return _coerce(BipedParams, path.field, value, path.name, src)
        return _coerce(parameter_tables()[path.table], path.field, value, path.name, src)


# -- the design --------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepContext:
    """What every task of a sweep shares: the robot and the fixed options.

    Small and hashable: it travels with each task, and workers build (and
    cache) robots and problems from it.

    Attributes:
        robot: A built-in robot name or the absolute path of a description file.
        options: Every option of ``evaluate`` (defaults filled in), as (name, value).
        paths: The varied parameters, in the design file's order.
    """

    robot: str
    options: tuple[tuple[str, object], ...]
    paths: tuple[ParameterPath, ...]


@dataclass(frozen=True)
class Row:
    """One optimisation of a sweep: a design point x a speed x an eta.

    Attributes:
        key: SHA-256 of the row's full settings (the store's key).
        point: The varied values, in the order of ``SweepContext.paths``.
        speed: V [m/s].
        eta: ZMP allowance factor [-].
    """

    key: str
    point: tuple
    speed: float
    eta: float


@dataclass(frozen=True)
class RowResult:
    """The optimum of one :class:`Row` (NaN lengths and MSR where infeasible)."""

    key: str
    step_length: float  # S* [m]
    com_height: float  # z_c* [m]
    msr: float  # J* [-]
    feasible: bool
    binding: tuple[str, ...]
    message: str
    n_evaluations: int
    seconds: float  # wall time of the optimisation [s]
    worker: str  # host:pid that computed it


@dataclass(frozen=True)
class Design:
    """A parsed design file (see the module docstring).

    Attributes:
        source: The design file.
        context: What the tasks share.
        values: Each varied path's values, in the order of ``context.paths``.
        speeds: V values [m/s].
        etas: ZMP allowance factors [-].
        fingerprint: The robot's content fingerprint (part of every row key).
    """

    source: str
    context: SweepContext
    values: tuple[tuple, ...]
    speeds: tuple[float, ...]
    etas: tuple[float, ...]
    fingerprint: Mapping[str, str]

    @property
    def paths(self) -> tuple[ParameterPath, ...]:
        return self.context.paths

    def points(self) -> list[tuple]:
        """Every design point (the full grid of the varied values, last path fastest)."""
        return list(itertools.product(*self.values))

    def identity(self) -> dict:
        """What makes two design files the same sweep: the robot and the varied paths.

        A store holds the rows of one identity; editing values, speeds, eta or
        fixed options keeps it (new rows are computed, done ones kept).
        """
        return {"robot": self.context.robot, "vary": sorted(p.canonical for p in self.paths)}

    def settings(self, point: tuple, speed: float, eta: float) -> dict:
        """The full settings of one row (hashed into its key)."""
        options = dict(self.context.options)
        params = {}
        for path, value in zip(self.paths, point, strict=True):
            if path.kind == "option":
                options[path.field] = value
            else:
                params[path.canonical] = value
        return {
            "format": SETTINGS_FORMAT,
            "robot": dict(self.fingerprint),
            "options": options,
            "params": params,
            "speed": speed,
            "eta": eta,
        }

    def rows(self) -> list[Row]:
        """Every row: design points in grid order, then speeds, then etas."""
        out = []
        for point in self.points():
            for speed in self.speeds:
                for eta in self.etas:
                    out.append(Row(row_key(self.settings(point, speed, eta)), point, speed, eta))
        return out


def row_key(settings: Mapping) -> str:
    """SHA-256 (hex) of the canonical JSON of a row's settings."""
    text = json.dumps(settings, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _sha256(path: Path | None) -> str | None:
    if path is None or not path.is_file():
        return None
    return hashlib.sha256(path.read_bytes()).hexdigest()


def robot_fingerprint(robot: str) -> dict[str, str]:
    """A built-in robot's name, or the SHA-256 of a description file and of its URDF and SRDF."""
    from gaitplan.robot.descriptions import builtin_robots

    if robot in builtin_robots():
        return {"builtin": robot}
    desc = _description(robot)
    out = {"description_sha256": _sha256(Path(robot))}
    for name, path in (("urdf_sha256", desc.urdf_path()), ("srdf_sha256", desc.srdf_path())):
        digest = _sha256(path)
        if digest is not None:
            out[name] = digest
    return out


def _unique_list(value: object, name: str, src: str) -> list:
    if not isinstance(value, list):
        raise DesignError(src, f"{name} must be a list of values, got {value!r}")
    if not value:
        raise DesignError(src, f"{name} is an empty list: give at least one value")
    seen = []
    for v in value:
        if v in seen:
            raise DesignError(src, f"{name} gives {v!r} twice")
        seen.append(v)
    return value


def load_design(path: str | os.PathLike[str]) -> Design:
    """Read and check a design file (format in the module docstring).

    Everything that can be checked without optimising is: keys, option values,
    parameter paths (against the robot, which is loaded once), every value,
    and the problem of the first design point.

    Raises:
        DesignError: naming the file and the bad key, path or value.
    """
    from gaitplan.cli.types import fraction, positive_float
    from gaitplan.robot.descriptions import _toml_module, builtin_robots

    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise DesignError(src, "no such design file")
    toml = _toml_module()
    if toml is None:
        raise DesignError(src, "reading TOML needs Python 3.11+ or the tomli package")
    try:
        data = toml.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, toml.TOMLDecodeError) as exc:
        raise DesignError(src, f"not a readable TOML file: {exc}") from None
    actions = option_actions()
    unknown = set(data) - set(DESIGN_KEYS) - set(actions)
    if unknown:
        allowed = ", ".join([*DESIGN_KEYS, *actions])
        raise DesignError(src, f"unknown keys {sorted(unknown)}; allowed: {allowed}")

    robot = data.get("robot", "paper")
    if not isinstance(robot, str):
        raise DesignError(src, f"robot = {robot!r} must be a built-in name or a file")
    if robot not in builtin_robots():
        file = Path(robot)
        robot = str((file if file.is_absolute() else path.parent / file).resolve())
    try:
        description = _description(robot)
        loaded = _robot(robot, ())
    except GaitplanError as exc:
        raise DesignError(src, f"robot: {exc}") from None
    space = ParameterSpace(
        joints=loaded.leg_joint_names,
        generated=description.urdf_path() is None,
    )

    options = option_defaults()
    for key in set(data) & set(actions):
        options[key] = _option_value(key, actions[key], data[key], src)

    if "speeds" not in data:
        raise DesignError(src, "speeds is missing: give the speeds [m/s] as a list")
    speeds = tuple(
        _typed("speeds", positive_float, v, src)
        for v in _unique_list(data["speeds"], "speeds", src)
    )
    raw_eta = data.get("eta", [FootParams().eta])
    raw_eta = raw_eta if isinstance(raw_eta, list) else [raw_eta]
    etas = tuple(_typed("eta", fraction, v, src) for v in _unique_list(raw_eta, "eta", src))

    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise DesignError(src, "[vary] must be a table of parameter path = [values]")
    paths, values, seen = [], [], {}
    for name, raw in vary.items():
        p = space.parse(name, src)
        if p.canonical in seen:
            raise DesignError(src, f"{name!r} and {seen[p.canonical]!r} are the same parameter")
        seen[p.canonical] = name
        if p.kind == "option" and p.field in data:
            raise DesignError(src, f"{name} is both fixed and varied")
        paths.append(p)
        values.append(tuple(space.value(p, v, src) for v in _unique_list(raw, name, src)))

    context = SweepContext(robot=robot, options=tuple(sorted(options.items())), paths=tuple(paths))
    design = Design(
        source=src,
        context=context,
        values=tuple(values),
        speeds=speeds,
        etas=etas,
        fingerprint=robot_fingerprint(robot),
    )
    try:  # the first design point's problem: catches what only the whole can check
        design_problem(context, design.points()[0], etas[0])
    except GaitplanError as exc:
        raise DesignError(src, str(exc)) from None
    return design


# -- building the problems (in each worker, cached) ---------------------------------------


@functools.lru_cache(maxsize=8)
def _description(robot: str):
    from gaitplan.robot.descriptions import robot_description

    return robot_description(robot)


@functools.lru_cache(maxsize=8)
def _robot(robot: str, geometry: tuple[tuple[str, object], ...]):
    """The loaded robot; with ``geometry``, the generated biped with those BipedParams fields."""
    if geometry:
        from gaitplan.robot.biped import load_paper_robot

        return load_paper_robot(BipedParams(**dict(geometry)))
    return _description(robot).load()


def _apply_tables(problem, changes: Sequence[tuple[ParameterPath, object]]):
    """``problem`` with table fields set on the values it resolved (every-joint paths first)."""
    if not changes:
        return problem
    tables = parameter_tables()
    arguments = problem.arguments()
    motors = problem.motors
    motors = list(motors) if isinstance(motors, Sequence) else [motors] * len(problem.joint_names)
    kwargs: dict = {}
    for path, value in sorted(changes, key=lambda c: c[0].joint is not None):
        change = {path.field: value}
        if path.table == MOTORS:
            joints = [problem.joint_names.index(path.joint)] if path.joint else range(len(motors))
            for i in joints:
                motors[i] = dataclasses.replace(motors[i], **change)
            kwargs[MOTORS] = motors
        else:
            base = kwargs.get(path.table, arguments.get(path.table)) or tables[path.table]()
            kwargs[path.table] = dataclasses.replace(base, **change)
    return problem.replace(**kwargs)


@functools.lru_cache(maxsize=16)
def design_problem(context: SweepContext, point: tuple, eta: float):
    """(Problem, Bounds) of one design point at one eta, as ``gaitplan optimize`` builds them.

    Robots are loaded once per process and geometry (cached), never sent with a task.
    """
    from gaitplan.cli.common import bounds_from_args, problem_from_args

    options = dict(context.options)
    geometry, tables = {}, []
    for path, value in zip(context.paths, point, strict=True):
        if path.kind == "option":
            options[path.field] = value
        elif path.kind == _GEOMETRY:
            geometry[path.field] = value
        else:
            tables.append((path, value))
    description = _description(context.robot)
    if geometry:
        params = BipedParams(**geometry)
        description = dataclasses.replace(
            description, sole_length=params.sole_length, sole_width=params.sole_width
        )
    robot = _robot(context.robot, tuple(sorted(geometry.items())))
    args = argparse.Namespace(**options, robot=context.robot, eta=eta)
    problem = _apply_tables(problem_from_args(args, description=description, robot=robot), tables)
    return problem, bounds_from_args(args, problem)


def compute_row(context: SweepContext, row: Row) -> RowResult:
    """Optimise one row (what a worker runs), its problem built from ``context`` (cached).

    BLAS (NumPy's and SciPy's) runs on one thread during the row, as on every
    Dask worker (whose nanny sets OPENBLAS_NUM_THREADS=1): a multi-threaded BLAS
    sums in another order, which moved an optimum's MSR by 6e-11 here, so that
    results would otherwise depend on the executor.

    A row whose design the model refuses (a :class:`GaitplanError`: legs that
    cannot reach the search box, say) is an infeasible row whose message names
    the reason; the sweep goes on with the others.
    """
    import scipy.optimize  # noqa: F401  (loads SciPy's own BLAS first, for the limit to cover it)
    from threadpoolctl import threadpool_limits

    from gaitplan.search.optimizer import optimize

    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        with threadpool_limits(limits=1, user_api="blas"), kernels.limit_threads(1):
            problem, bounds = design_problem(context, row.point, row.eta)
            opt = optimize(problem, row.speed, bounds=bounds, keep_result=False)
    except GaitplanError as exc:
        # A design the model refuses (legs that cannot reach the search box, a motor
        # table the robot rejects, ...) is an answer for this row, not the sweep's end.
        nan = float("nan")
        return RowResult(
            key=row.key,
            step_length=nan,
            com_height=nan,
            msr=nan,
            feasible=False,
            binding=(),
            message=f"not optimised: {exc}",
            n_evaluations=0,
            seconds=time.perf_counter() - t0,
            worker=worker,
        )
    return RowResult(
        key=row.key,
        step_length=opt.step_length,
        com_height=opt.com_height,
        msr=opt.msr,
        feasible=bool(opt.feasible),
        binding=tuple(opt.binding),
        message=opt.message,
        n_evaluations=int(opt.n_evaluations),
        seconds=time.perf_counter() - t0,
        worker=worker,
    )
