"""The project's exceptions, all under one base class.

Each subclass carries the data that explains it, so that a caller (the CLI
included) can report the problem without parsing the message.
"""

from __future__ import annotations

import functools


def _rebuild(cls: type, args: tuple, kwargs: dict) -> GaitplanError:
    return cls(*args, **kwargs)


class GaitplanError(Exception):
    """Base class of every error gaitplan raises on purpose.

    Every subclass pickles with the arguments it was made with (its
    ``__init__`` is wrapped to record them), so that an error raised in a
    worker process comes back to the parent as itself, not as a broken pool.
    """

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        @functools.wraps(init)
        def recording_init(self, *args, **kw):
            # the most derived __init__ runs first and records; super().__init__ calls do not
            if "_init_args" not in self.__dict__:
                self._init_args = (args, kw)
            init(self, *args, **kw)

        cls.__init__ = recording_init

    def __reduce__(self):
        args, kwargs = self.__dict__.get("_init_args", (self.args, {}))
        return (_rebuild, (type(self), tuple(args), dict(kwargs)))


class ParameterError(GaitplanError, ValueError):
    """A parameter is outside its allowed range.

    Attributes:
        field: Name of the offending field (as in the dataclass or CLI option).
        value: The value that was given.
        allowed: Human-readable description of the allowed range.
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is invalid: must be {allowed}")


class UsageError(GaitplanError, ValueError):
    """Options that do not go together, or a required one missing (the message says which)."""


class RobotModelError(GaitplanError):
    """A robot description (URDF, TOML, example-robot-data name) cannot be used.

    Attributes:
        source: The file or name the robot came from.
        reason: What is wrong with it.
    """

    def __init__(self, source: object, reason: str):
        self.source = source
        self.reason = reason
        super().__init__(f"{source}: {reason}")


class UnreachablePoseError(GaitplanError):
    """Inverse kinematics cannot place a foot where it is asked to be.

    Attributes:
        leg: Name of the leg ("left" or "right").
        time: Sample time of the pose [s] (None when not part of a trajectory).
        lacking: Distance the leg lacks to reach the pose [m] (None if unknown).
        residual: Remaining IK error norm when the solver gave up (None if not run).
    """

    def __init__(
        self,
        leg: str,
        time: float | None,
        lacking: float | None = None,
        residual: float | None = None,
    ):
        self.leg = leg
        self.time = time
        self.lacking = lacking
        self.residual = residual
        parts = [f"{leg} leg cannot reach its foot pose"]
        if time is not None:
            parts.append(f"at t = {time:+.4f} s")
        if lacking is not None:
            parts.append(f"(it lacks {lacking * 1000:.1f} mm)")
        if residual is not None:
            parts.append(f"(IK residual {residual:.3e})")
        super().__init__(" ".join(parts))


class ResultFileError(GaitplanError):
    """A saved result (.npz) or an output path cannot be read or written.

    Attributes:
        path: The file concerned.
        reason: What is wrong with it.
    """

    def __init__(self, path: object, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class ViewerError(GaitplanError):
    """The meshcat viewer cannot be started or used (port in use, bad host)."""


class DesignError(GaitplanError):
    """A design-sweep file (``gaitplan sweep DESIGN.toml``) or its result store cannot be used.

    Attributes:
        source: The design file or store concerned.
        reason: What is wrong with it.
    """

    def __init__(self, source: object, reason: str):
        self.source = source
        self.reason = reason
        super().__init__(f"{source}: {reason}")


class ClusterError(GaitplanError):
    """A distributed executor cannot be used (missing package, no scheduler answering).

    Attributes:
        address: The scheduler address (or the executor's name).
        reason: What is wrong.
    """

    def __init__(self, address: object, reason: str):
        self.address = address
        self.reason = reason
        super().__init__(f"{address}: {reason}")
