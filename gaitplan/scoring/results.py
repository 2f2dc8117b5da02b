"""Results of scoring: batched :class:`Scores`, one step's :class:`EvalResult` (docs/model.md).

:class:`EvalResult` saves to a lossless .npz (:meth:`EvalResult.save`) and
exports its samples to CSV (:meth:`EvalResult.to_csv`).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from gaitplan.fileio import atomic_write
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.resultfile import RESULT_FORMAT, read_result


class NamedRows(Mapping):
    """A read-only mapping of names to the rows of a 2-D array (a row is a view of it, made
    when asked for): what the compiled scorer's columns give as ``Scores.ok`` and the
    other per-constraint maps, without a dict of views built at every call, which cost
    more than the kernel itself for a lone candidate.

    ``index`` maps each name to its row (shared by every call of one problem).
    """

    __slots__ = ("_index", "_rows")

    def __init__(self, index: Mapping[str, int], rows: np.ndarray):
        self._index = index
        self._rows = rows

    def __getitem__(self, name: str) -> np.ndarray:
        return self._rows[self._index[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __repr__(self) -> str:
        return f"NamedRows({dict(self)!r})"


@dataclass(frozen=True)
class Scores:
    """Scores of K candidates, arrays of shape (K,).

    ``ok``, ``worst``, ``time`` and ``margin`` map each of the problem's
    constraints, by name and in the problem's order, to (K,) arrays; ``margin``
    is the normalised slack (>= 0 where the constraint holds). ``msr`` and
    ``energy`` are NaN where there is no motion (the legs cannot reach).
    """

    step_length: np.ndarray  # [m]
    com_height: np.ndarray  # [m]
    msr: np.ndarray  # [-]
    energy: np.ndarray  # [J]
    feasible: np.ndarray  # bool
    ok: Mapping[str, np.ndarray]
    worst: Mapping[str, np.ndarray]
    time: Mapping[str, np.ndarray]
    margin: Mapping[str, np.ndarray]

    def feasible_msr(self) -> np.ndarray:
        """J where the candidate is feasible, +inf elsewhere (what a search minimises)."""
        return np.where(self.feasible, self.msr, np.inf)

    @staticmethod
    def concatenate(parts: Sequence[Scores]) -> Scores:
        """Join scores of several batches in order."""

        def cat(get):
            return np.concatenate([get(p) for p in parts])

        names = list(parts[0].ok)

        def cat_dict(name):
            return {n: cat(lambda p, n=n: getattr(p, name)[n]) for n in names}

        return Scores(
            step_length=cat(lambda p: p.step_length),
            com_height=cat(lambda p: p.com_height),
            msr=cat(lambda p: p.msr),
            energy=cat(lambda p: p.energy),
            feasible=cat(lambda p: p.feasible),
            ok=cat_dict("ok"),
            worst=cat_dict("worst"),
            time=cat_dict("time"),
            margin=cat_dict("margin"),
        )


@dataclass(frozen=True)
class ConstraintSummary:
    """One constraint of one candidate: whether it holds, its worst value and when.

    ``worst`` and ``limit`` are in ``unit``; ``margin`` is the normalised slack
    (NaN in files written before it was recorded, as are the empty ``symbol``
    and ``unit``).
    """

    ok: bool
    worst: float  # in the constraint's unit (see gaitplan.scoring.constraints)
    limit: float
    time: float  # [s], time of the worst sample
    margin: float = math.nan  # [-]
    symbol: str = ""
    unit: str = ""
    quantity: str = ""  # what worst is, in words

    def as_dict(self) -> dict:
        return {
            "ok": bool(self.ok),
            "worst": json_number(self.worst),
            "limit": json_number(self.limit),
            "time": json_number(self.time),
            "margin": json_number(self.margin),
            "symbol": self.symbol,
            "unit": self.unit,
            "quantity": self.quantity,
        }


def _empty() -> np.ndarray:
    """Default of the arrays that files of earlier formats do not hold."""
    return np.zeros((0, 0))


@dataclass(frozen=True)
class EvalResult:
    """One evaluated step (left foot supporting, t from -T/2 to T/2; docs/model.md, "Frames").

    Sample arrays have N rows; a phase boundary appears twice (left and right limits).
    Joint arrays have 12 columns in the order of ``joint_names``.
    """

    # the candidate
    speed: float  # V [m/s]
    step_length: float  # S [m]
    com_height: float  # z_c [m]
    step_width: float  # W [m]
    clearance: float  # C [m]
    dsp_ratio: float  # [-]
    eta: float  # [-]
    sole_half_length: float  # a [m]
    sole_half_width: float  # b [m]
    mass: float  # [kg]
    gravity: float  # [m/s^2]
    options: ModelOptions
    robot_name: str
    joint_names: tuple[str, ...]
    # scores
    msr: float  # J [-]
    energy_J: float  # E [J]
    feasible: bool
    constraints: dict[str, ConstraintSummary]
    joint_heat: np.ndarray  # (12,) [J]
    joint_mechanical: np.ndarray  # (12,) [J]
    joint_viscous: np.ndarray  # (12,) [J]
    joint_energy: np.ndarray  # (12,) [J]
    # trajectories
    t: np.ndarray  # (N,) [s]
    phase: np.ndarray  # (N,) 0 first DSP, 1 SSP, 2 last DSP
    com: np.ndarray  # (N, 3) [m]
    com_vel: np.ndarray  # (N, 3) [m/s]
    com_acc: np.ndarray  # (N, 3) [m/s^2]
    zmp: np.ndarray  # (N, 2) [m]
    left_sole: np.ndarray  # (N, 3) [m]
    right_sole: np.ndarray  # (N, 3) [m]
    left_sole_vel: np.ndarray  # (N, 3) [m/s]
    right_sole_vel: np.ndarray  # (N, 3) [m/s]
    w_support: np.ndarray  # (N,) share of the force on the support (left) leg [-]
    force: np.ndarray  # (N, 3) total leg force on the trunk COM [N]
    q: np.ndarray  # (N, 12) [rad]
    qd: np.ndarray  # (N, 12) [rad/s]
    tau: np.ndarray  # (N, 12) [N m]
    power: np.ndarray  # (N, 12) electrical power per joint [W]
    # provenance
    settings: dict = field(default_factory=dict)  # problem_settings of its problem
    # whole body and drives (docs/model.md, "Physical model"; under the paper's model the
    # lumped model's; empty in files written before they were recorded)
    qdd: np.ndarray = field(default_factory=_empty)  # (N, 12) [rad/s^2]
    current: np.ndarray = field(default_factory=_empty)  # (N, 12) motor current [A]
    voltage: np.ndarray = field(default_factory=_empty)  # (N, 12) motor voltage [V]
    motor_speed: np.ndarray = field(default_factory=_empty)  # (N, 12) n qd [rad/s]
    base: np.ndarray = field(default_factory=_empty)  # (N, 3) root link origin [m]
    zmp_mb: np.ndarray = field(default_factory=_empty)  # (N, 2) multibody ZMP [m]
    # ground wrenches [f; m about the sole centre], world axes, (N, 6) [N, N m]
    wrench_left: np.ndarray = field(default_factory=_empty)
    wrench_right: np.ndarray = field(default_factory=_empty)
    q_full: np.ndarray = field(
        default_factory=_empty
    )  # (N, nq) Pinocchio configuration, free-flyer root
    v_full: np.ndarray = field(default_factory=_empty)  # (N, nv) [m/s, rad/s]
    a_full: np.ndarray = field(default_factory=_empty)  # (N, nv) [m/s^2, rad/s^2]
    limits: dict = field(default_factory=dict)  # name -> {ok, worst, limit, enforced}
    joints: dict = field(default_factory=dict)  # joint -> quantity -> {value, limit, margin}
    # the drive's losses besides heat and viscous friction (docs/model.md, "Physical model":
    # drives), per joint [J]; zero under the paper's model, empty in files of earlier formats
    joint_gear: np.ndarray = field(default_factory=_empty)  # (12,) gear loss [J]
    joint_rotor: np.ndarray = field(default_factory=_empty)  # (12,) rotor kinetic energy [J]
    joint_coulomb: np.ndarray = field(default_factory=_empty)  # (12,) Coulomb friction [J]

    @property
    def period(self) -> float:
        """T = S / V [s]."""
        return self.step_length / self.speed

    def infeasible_because(self) -> list[str]:
        """Why the gait is infeasible: the violated constraints, and ``"msr not finite"``
        when the energy per metre is not a finite number; empty when it is feasible."""
        why = [name for name, c in self.constraints.items() if not c.ok]
        if not math.isfinite(self.msr):
            why.append("msr not finite")
        return why

    @property
    def zmp_deviation(self) -> float:
        """Largest distance between the multibody and the planned ZMP over the step [m]
        (NaN when not recorded)."""
        if self.zmp_mb.size == 0 or not np.isfinite(self.zmp_mb).all():
            return math.nan
        return float(np.hypot(*(self.zmp_mb - self.zmp).T).max())

    def summary(self) -> dict:
        """JSON-ready scores and parameters (no trajectories)."""
        return {
            "robot": self.robot_name,
            "speed": self.speed,
            "step_length": self.step_length,
            "com_height": self.com_height,
            "step_time": self.period,
            "eta": self.eta,
            "options": asdict(self.options),
            "msr": json_number(self.msr),
            "energy_J": json_number(self.energy_J),
            "feasible": bool(self.feasible),
            "infeasible_because": self.infeasible_because(),
            "constraints": {n: c.as_dict() for n, c in self.constraints.items()},
            "limits": self.limits,
            "joints": self.joints,
            "zmp_multibody_deviation_m": json_number(self.zmp_deviation),
            "joint_energy_J": {
                name: {
                    "total": json_number(self.joint_energy[i]),
                    "heat": json_number(self.joint_heat[i]),
                    "mechanical": json_number(self.joint_mechanical[i]),
                    "viscous": json_number(self.joint_viscous[i]),
                    **{
                        term: json_number(getattr(self, f"joint_{term}")[i])
                        for term in ("gear", "rotor", "coulomb")
                        if getattr(self, f"joint_{term}").size
                    },
                }
                for i, name in enumerate(self.joint_names)
            },
        }

    # -- files ------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a lossless .npz (arrays as they are, the rest as JSON), atomically."""
        stored = _ARRAYS + _PHYSICAL_ARRAYS
        meta = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in stored}
        meta["options"] = asdict(self.options)
        meta["constraints"] = {n: asdict(c) for n, c in self.constraints.items()}
        meta["joint_names"] = list(self.joint_names)
        meta["format"] = RESULT_FORMAT
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        # the physical arrays where this result holds them (not in results rebuilt from
        # files of earlier formats)
        arrays.update({n: getattr(self, n) for n in _PHYSICAL_ARRAYS if getattr(self, n).size})
        path = Path(path)

        def write(f):
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)

        return atomic_write(path, write, binary=True)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> EvalResult:
        """Read a file written by :meth:`save`, every member and field checked first.

        Files of the first format (before the settings were recorded) load with
        empty ``settings``.

        Raises:
            ResultFileError: not such a file, or a member or field is not what it
                should be (see :mod:`gaitplan.scoring.resultfile`).
        """
        return cls(**read_result(path, cls, _ARRAYS, optional=_PHYSICAL_ARRAYS))

    def csv_columns(self) -> list[str]:
        """Column names of :meth:`to_csv`."""
        return step_csv_columns(self.joint_names)

    def csv_table(self) -> np.ndarray:
        """The sampled step as an (N, columns) array in the order of :meth:`csv_columns`."""
        return np.column_stack(
            [
                self.t,
                self.com,
                self.com_vel[:, :2],
                self.com_acc[:, :2],
                self.zmp,
                self.left_sole,
                self.right_sole,
                self.w_support,
                self.q,
                self.qd,
                self.tau,
                *(self._samples(name, k) for name, k in _CSV_PHYSICAL),
            ]
        )

    def _samples(self, name: str, columns: int) -> np.ndarray:
        """The (N, columns) array ``name``, NaN when this result does not hold it."""
        value = getattr(self, name)
        if value.size == 0:
            return np.full((self.t.size, columns), np.nan)
        return value

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the sampled step, one row per sample, SI units, atomically.

        Values are written with 17 significant digits (``repr``), so reading the
        CSV back gives the arrays exactly.
        """
        table = self.csv_table()
        cols = self.csv_columns()

        def write(f):
            w = csv.writer(f)
            w.writerow(cols)
            for row in table:
                w.writerow([repr(float(v)) for v in row])

        return atomic_write(path, write)


def step_csv_columns(joint_names: Sequence[str]) -> list[str]:
    """The step CSV's column names for these joints (README, "Command line"; a contract)."""
    cols = ["t", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_ax", "com_ay"]
    cols += ["zmp_x", "zmp_y", "left_sole_x", "left_sole_y", "left_sole_z"]
    cols += ["right_sole_x", "right_sole_y", "right_sole_z", "w_support"]
    for prefix in ("q", "qd", "tau"):
        cols += [f"{prefix}_{j}" for j in joint_names]
    cols += ["base_x", "base_y", "base_z", "zmp_mb_x", "zmp_mb_y"]
    for side in ("left", "right"):
        cols += [f"{k}_{side}_{a}" for k in ("f", "m") for a in "xyz"]
    for prefix in ("qdd", "i", "u"):
        cols += [f"{prefix}_{j}" for j in joint_names]
    return cols


#: Arrays of the physical model (absent from files of formats 1 and 2).
_PHYSICAL_ARRAYS = (
    "qdd",
    "current",
    "voltage",
    "motor_speed",
    "base",
    "zmp_mb",
    "wrench_left",
    "wrench_right",
    "q_full",
    "v_full",
    "a_full",
    "joint_gear",
    "joint_rotor",
    "joint_coulomb",
)
#: The physical arrays in the CSV, after the paper's columns, with their column counts.
_CSV_PHYSICAL = (
    ("base", 3),
    ("zmp_mb", 2),
    ("wrench_left", 6),
    ("wrench_right", 6),
    ("qdd", 12),
    ("current", 12),
    ("voltage", 12),
)

#: The array fields of an EvalResult (stored as .npz arrays; the rest goes in its JSON).
_ARRAYS = (
    "joint_heat",
    "joint_mechanical",
    "joint_viscous",
    "joint_energy",
    "t",
    "phase",
    "com",
    "com_vel",
    "com_acc",
    "zmp",
    "left_sole",
    "right_sole",
    "left_sole_vel",
    "right_sole_vel",
    "w_support",
    "force",
    "q",
    "qd",
    "tau",
    "power",
)


def json_number(x: float) -> float | None:
    """x as a float for JSON, None where it is not finite (JSON has no NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None
