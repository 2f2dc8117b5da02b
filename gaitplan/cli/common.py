"""What the subcommands share: the model options, output options, the search box, the parser."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

from gaitplan.cli.types import (
    fraction,
    non_negative_float,
    npz_path,
    open_interval_fraction,
    positive_float,
    positive_int,
)
from gaitplan.exceptions import GaitplanError, UsageError

EXIT_ERROR = 2


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Options that choose the pattern, the model readings and the limits."""
    from gaitplan.model.forces import FORCE_CONVENTIONS
    from gaitplan.model.methods import METHODS
    from gaitplan.model.params import (
        DEFAULT_CLEARANCE,
        DEFAULT_DSP_RATIO,
        DEFAULT_STEP_WIDTH,
        FootParams,
        Limits,
        MotorParams,
    )
    from gaitplan.scoring.energy import COEFFICIENTS
    from gaitplan.scoring.options import KINEMATICS, MODELS, ModelOptions

    foot, lim, mot, opt = FootParams(), Limits(), MotorParams(), ModelOptions()
    g = p.add_argument_group("pattern and model")
    g.add_argument(
        "--model",
        choices=MODELS,
        default="physical",
        help="physical (default: the legs' masses, drive losses, joint and actuator "
        "limits) or paper (the paper's model exactly: massless legs, four constraints)",
    )
    g.add_argument(
        "--robot",
        default=None,
        metavar="NAME|FILE.toml|FILE.urdf",
        help="the biped: a built-in name (see 'gaitplan robots'), a TOML description or a "
        "URDF file (default: the paper's)",
    )
    add_sole_arguments(g)
    g.add_argument(
        "--eta",
        type=fraction,
        default=foot.eta,
        metavar="E",
        help=f"ZMP allowance factor in [0, 1) (default {foot.eta:g})",
    )
    g.add_argument(
        "--method",
        choices=tuple(METHODS),
        default=opt.method,
        help=f"COM/ZMP pattern (default {opt.method})",
    )
    g.add_argument(
        "--force-convention",
        choices=FORCE_CONVENTIONS,
        default=opt.force_convention,
        help="leg force F = m(xdd, ydd, g) (physical) or the paper's printed "
        f"m(g - rdd) (as_printed) (default {opt.force_convention})",
    )
    g.add_argument(
        "--coefficients",
        choices=COEFFICIENTS,
        default=opt.coefficients,
        help="energy coefficients derived from the motor model (consistent) or "
        f"as printed in the paper's eq. 9 (default {opt.coefficients})",
    )
    g.add_argument(
        "--no-regeneration",
        dest="regeneration",
        action="store_false",
        help="negative joint power counts as zero (drives cannot regenerate)",
    )
    g.add_argument(
        "--viscous-friction",
        type=non_negative_float,
        default=None,
        metavar="FV",
        help=f"motor viscous friction F_v [N m s/rad] of every joint (default: the robot's, "
        f"{mot.F_v:g} for the paper's)",
    )
    g.add_argument(
        "--leg-margin",
        type=fraction,
        default=lim.leg_margin,
        metavar="M",
        help=f"GC: |hip - ankle| <= (1 - M) leg length (default {lim.leg_margin:g})",
    )
    g.add_argument(
        "--mu",
        type=positive_float,
        default=lim.mu,
        help=f"friction coefficient (default {lim.mu:g})",
    )
    g.add_argument(
        "--yaw-max",
        type=positive_float,
        default=lim.yaw_max,
        metavar="Y",
        help=f"yaw moment limit [N m] (default {lim.yaw_max:g})",
    )
    g.add_argument(
        "--step-width",
        type=non_negative_float,
        default=None,
        metavar="W",
        help="step width W [m] (default: the robot's stance width, "
        f"{DEFAULT_STEP_WIDTH:g} for the paper's)",
    )
    g.add_argument(
        "--clearance",
        type=non_negative_float,
        default=DEFAULT_CLEARANCE,
        metavar="C",
        help=f"swing foot clearance C [m] (default {DEFAULT_CLEARANCE:g})",
    )
    g.add_argument(
        "--dsp-ratio",
        type=open_interval_fraction,
        default=DEFAULT_DSP_RATIO,
        metavar="R",
        help=f"double-support share of the step (default {DEFAULT_DSP_RATIO:g})",
    )
    g.add_argument(
        "--samples",
        type=positive_int,
        default=opt.n_samples,
        metavar="N",
        help=f"uniform time samples per step, phase boundaries added (default {opt.n_samples})",
    )
    g.add_argument(
        "--kinematics",
        choices=KINEMATICS,
        default=opt.kinematics,
        help=f"closed-form fast path or per-sample Pinocchio reference (default {opt.kinematics})",
    )


class _Default:
    """An option's default as argparse fills it in: the user did not give the option."""

    __slots__ = ("value",)

    def __init__(self, value: object):
        self.value = value

    def __repr__(self) -> str:
        return repr(self.value)


def track_given(parser: argparse.ArgumentParser) -> None:
    """Let :func:`given_options` tell the options the user gave from argparse's defaults.

    Every option's default is wrapped; an option given on the command line, even at its
    default value (``--eta 0.6``), replaces the wrapper by its value. The handler must call
    :func:`given_options` before it reads ``args``.
    """
    options = {}
    for action in parser._actions:  # argparse has no public list of a parser's actions
        if action.option_strings and action.default is not argparse.SUPPRESS:
            action.default = _Default(action.default)
            options[action.dest] = max(action.option_strings, key=len)
    parser.set_defaults(_tracked_options=options)


def given_options(args: argparse.Namespace) -> tuple[str, ...]:
    """The options given on the command line of a :func:`track_given` parser (long names, in
    the parser's order); the wrapped defaults in ``args`` are replaced by their values.

    Calling it again returns the same options.
    """
    tracked = vars(args).pop("_tracked_options", None)
    if tracked is not None:
        given = []
        for dest, option in tracked.items():
            value = getattr(args, dest)
            if isinstance(value, _Default):
                setattr(args, dest, value.value)
            else:
                given.append(option)
        args.given_options = tuple(given)
    return args.given_options


def refuse_beside_result(path: str, given: Sequence[str], allowed: Sequence[str]) -> None:
    """Refuse options a saved result fixes (its gait and model), given beside its file.

    ``allowed`` are the options that do not describe the gait or the model (e.g. the
    output's); ``--sole-length`` and ``--sole-width`` also pass beside ``--robot``, whose
    sole they describe (a URDF without foot geometry needs them to load).

    Raises:
        UsageError: naming every such option, e.g. ``--model, --eta: ...``.
    """
    soles = ("--sole-length", "--sole-width") if "--robot" in given else ()
    fixed = [opt for opt in given if opt not in allowed and opt not in soles]
    if fixed:
        raise UsageError(
            f"{', '.join(fixed)}: a result file ({path}) fixes its gait and model; "
            "give either the file or these options, not both"
        )


def add_sole_arguments(g) -> None:
    """``--sole-length`` and ``--sole-width``: the sole of a robot whose URDF has no sole."""
    for what, letter in (("length", "2a"), ("width", "2b")):
        g.add_argument(
            f"--sole-{what}",
            type=positive_float,
            default=None,
            metavar="M",
            help=f"sole {what} {letter} [m] (default: the robot description's, else the "
            "footprint of the URDF's foot geometry; required for a URDF without one)",
        )


def description_from_args(args: argparse.Namespace):
    """The robot description of ``--robot`` with ``--sole-length``/``--sole-width`` applied."""
    import dataclasses

    from gaitplan.robot.descriptions import robot_description

    description = robot_description(args.robot or "paper")
    changes = {
        f"sole_{what}": getattr(args, f"sole_{what}")
        for what in ("length", "width")
        if getattr(args, f"sole_{what}", None) is not None
    }
    return dataclasses.replace(description, **changes) if changes else description


def check_sole(description, robot) -> None:
    """Refuse a URDF robot whose sole size is known neither from its geometry nor the options.

    Raises:
        UsageError: naming the missing ``--sole-length``/``--sole-width``.
    """
    if description.urdf is None or robot.footprint is not None:
        return
    missing = [
        f"--sole-{w}" for w in ("length", "width") if getattr(description, f"sole_{w}") is None
    ]
    if missing:
        raise UsageError(
            f"{description.urdf}: the URDF has no foot geometry to take the sole size from; "
            f"give {' and '.join(missing)} [m]"
        )


def problem_from_args(args: argparse.Namespace, description=None, robot=None):
    """The :class:`~gaitplan.scoring.problem.Problem` that the model options describe.

    ``description`` (a :class:`~gaitplan.robot.descriptions.RobotDescription`) and
    ``robot`` (its loaded :class:`~gaitplan.robot.biped.Robot`) replace the ones
    ``args.robot`` names, e.g. a description with other motors (design sweeps).
    """
    import dataclasses

    from gaitplan.model.params import Limits
    from gaitplan.scoring.problem import ModelOptions, default_motor

    if args.method == "proposed" and args.eta == 0.0:
        raise UsageError(
            "--eta 0 leaves the proposed pattern no allowable ZMP region to move in; "
            "for the ZMP fixed at the ankle (eta = 0) use --method fixed"
        )
    options = ModelOptions(
        model=args.model,
        method=args.method,
        force_convention=args.force_convention,
        coefficients=args.coefficients,
        regeneration=args.regeneration,
        n_samples=args.samples,
        kinematics=args.kinematics,
    )
    if description is None:
        description = description_from_args(args)
    if robot is None:
        robot = description.load()
    check_sole(description, robot)
    motors = description.joint_motors(robot.leg_joint_names, options.model)
    if args.viscous_friction is not None:
        if motors is None:
            motors = [default_motor(robot, options)] * len(robot.leg_joint_names)
        motors = [dataclasses.replace(m, F_v=args.viscous_friction) for m in motors]
    return description.problem(
        robot,
        eta=args.eta,
        limits=Limits(mu=args.mu, yaw_max=args.yaw_max, leg_margin=args.leg_margin),
        motors=motors,
        options=options,
        step_width=args.step_width,
        clearance=args.clearance,
        dsp_ratio=args.dsp_ratio,
    )


def check_outputs(*paths: str | None) -> None:
    """Fail before any work when an output file's folder does not exist or is not writable."""
    import os
    from pathlib import Path

    from gaitplan.exceptions import ResultFileError

    for path in paths:
        if path is None:
            continue
        folder = Path(path).parent if str(Path(path).parent) else Path(".")
        if not folder.is_dir():
            raise ResultFileError(path, f"folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise ResultFileError(path, f"folder {folder} is not writable")


def emit_json(obj: dict) -> None:
    import json

    sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")


def add_speed_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--speed", type=positive_float, required=True, metavar="V", help="mean forward speed [m/s]"
    )


def add_output_arguments(p: argparse.ArgumentParser, what: str) -> None:
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    o.add_argument("--save", type=npz_path, metavar="FILE.npz", help=f"save {what} (lossless .npz)")
    o.add_argument("--csv", metavar="FILE", help=f"write {what}, sampled, as CSV")


def save_outputs(result, args: argparse.Namespace) -> list:
    """Write ``--save`` and ``--csv`` of an EvalResult; the paths written, in order.

    A gait without a joint motion (its legs cannot reach) is refused: its file would hold
    NaN. Both are written and synced to temporary files before either is renamed into
    place (:func:`gaitplan.fileio.write_together`), so a failure writing the second
    (a full disk) leaves neither new file, and any old files at those paths intact.
    """
    import numpy as np

    from gaitplan.fileio import write_together

    if (args.save or args.csv) and not np.isfinite(result.q).all():
        # no motion (its legs cannot reach): the joint columns would be NaN, and neither
        # play nor export could read the file back
        raise UsageError(
            f"{'--save' if args.save else '--csv'}: the gait has no joint motion to write "
            f"(infeasible: {', '.join(result.infeasible_because())}; its legs cannot reach)"
        )
    written = []
    with write_together():
        if args.save:
            written.append(result.save(args.save))
        if args.csv:
            written.append(result.to_csv(args.csv))
    return written


def report_written(paths: Sequence, args: argparse.Namespace) -> None:
    """One ``wrote FILE`` line per file written: on stdout, or on stderr under ``--json``."""
    stream = sys.stderr if getattr(args, "json", False) else sys.stdout
    for path in paths:
        print(f"wrote {path}", file=stream)


def add_bounds_arguments(p: argparse.ArgumentParser) -> None:
    from gaitplan.search.optimizer import Bounds

    b = Bounds()
    g = p.add_argument_group(
        "search box (defaults: the paper's box, scaled to another robot's reach)"
    )
    for flag, default, metavar, what in (
        ("--s-min", b.step_length[0], "S", "smallest step length"),
        ("--s-max", b.step_length[1], "S", "largest step length"),
        ("--z-min", b.com_height[0], "Z", "lowest COM height"),
        ("--z-max", b.com_height[1], "Z", "highest COM height"),
    ):
        g.add_argument(
            flag,
            type=positive_float,
            default=None,
            metavar=metavar,
            help=f"{what} [m] (default {default:g} for the paper's robot)",
        )


def bounds_from_args(args: argparse.Namespace, problem):
    """The search box: the options given, the rest from the robot's default box."""
    from gaitplan.search.optimizer import Bounds, default_bounds

    d = default_bounds(problem)
    pick = [v if v is not None else dv for v, dv in zip(
        (args.s_min, args.s_max, args.z_min, args.z_max), (*d.step_length, *d.com_height),
        strict=True,
    )]  # fmt: skip
    return Bounds((pick[0], pick[1]), (pick[2], pick[3]))


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str):
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def dispatch(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the chosen handler; returns the exit status.

    No arguments at all print the usage (exit 2). A
    :class:`~gaitplan.exceptions.GaitplanError` becomes one line on stderr,
    ``<prog>: error: ...`` with the same prefix as argparse's usage errors
    (``gaitplan evaluate: error: ...``), and exit status 2; Ctrl-C or SIGTERM one
    line and 128 + the signal number (130, 143). A reader that closes stdout
    early (``gaitplan evaluate ... | head -3``) ends the command quietly, with the
    shell's SIGPIPE status 141.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv and parser.prog == "gaitplan":
        parser.print_help(sys.stderr)
        return EXIT_ERROR
    prog = parser.prog
    try:
        args = parser.parse_args(argv)
        command = getattr(args, "command", None)
        prog = args.prog = f"{parser.prog} {command}" if command else parser.prog
        status = int(args.handler(args))
        sys.stdout.flush()
        return status
    except GaitplanError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt as exc:
        return interrupted(prog, exc)
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE


def interrupted(prog: str, exc: KeyboardInterrupt) -> int:
    """Say on stderr that ``prog`` was interrupted (Ctrl-C, or a signal that
    :func:`gaitplan.interrupts.signals_raise` turns into one); its exit status (130, 143)."""
    from gaitplan.interrupts import exit_status

    print(f"{prog}: interrupted ({str(exc) or 'SIGINT'})", file=sys.stderr)
    return exit_status(exc)


#: Exit status when stdout's reader went away (128 + SIGPIPE, as the shell reports it).
EXIT_BROKEN_PIPE = 141


def exit_program(status: int) -> NoReturn:
    """End a command-line program with ``status``, without the interpreter's teardown.

    For the ``if __name__ == "__main__"`` blocks and the console script only, once the
    command has returned (its pools shut down, its files closed): the streams are
    flushed and the ``atexit`` handlers run as at a normal exit, then the process ends
    with :func:`os._exit`. Python's own teardown would free the run's millions of
    objects one by one (about half a second after a main job, in ``free``), memory the
    system takes back at once. Where a thread other than the main one is still running
    (non-daemon), the normal exit runs instead, which waits for it; but not for the manager
    threads of process pools, which the commands have shut down or, interrupted, killed:
    the normal exit's join of such a thread after its workers were killed can raise in
    ``concurrent.futures.process._python_exit`` (a traceback after the one-line message)
    or block for good (CPython 3.11; seen once each in 5 runs of the suite). Before it ends,
    gaitplan's bytecode is cached where Python would not cache it (:mod:`gaitplan.bytecode`).
    """
    import atexit
    import os
    import threading
    from concurrent.futures import process

    manager = getattr(process, "_ExecutorManagerThread", ())
    live = [t for t in threading.enumerate() if t is not threading.main_thread()]
    if any(t.is_alive() and not t.daemon and not isinstance(t, manager) for t in live):
        sys.exit(status)
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        status = status or EXIT_BROKEN_PIPE
    sys.stderr.flush()
    atexit._run_exitfuncs()
    from gaitplan import bytecode

    bytecode.cache()  # once: later runs import gaitplan without compiling it
    os._exit(status)


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush cannot fail again."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    finally:
        os.close(devnull)
