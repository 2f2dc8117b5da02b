"""``gaitplan play`` and ``scripts/play.py``: a walk in meshcat, or standalone HTML."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from gaitplan.cli.common import (
    add_sole_arguments,
    check_sole,
    description_from_args,
    given_options,
    refuse_beside_result,
    track_given,
)
from gaitplan.cli.types import fraction, positive_float, positive_int
from gaitplan.exceptions import GaitplanError, UsageError, ViewerError
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.walk import Walk
from gaitplan.viz.viewer import (
    RobotVisual,
    export_html,
    gait_walk,
    legend_text,
    result_walk,
    show_walk,
)


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 < value < 65536:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port (1..65535)")
    return value


def configure_play_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the options of ``gaitplan play`` to ``parser``."""
    from gaitplan.model.methods import METHODS
    from gaitplan.scoring.options import MODELS

    parser.add_argument(
        "result", nargs="?", help="a saved result (.npz from evaluate --save or run_opt.py)"
    )
    gait = parser.add_argument_group("gait (when no result file is given)")
    gait.add_argument("--speed", type=positive_float, help="V [m/s]")
    gait.add_argument("--step-length", type=positive_float, help="S [m]")
    gait.add_argument("--com-height", type=positive_float, help="z_c [m]")
    gait.add_argument(
        "--eta",
        type=fraction,
        default=None,
        help=f"ZMP allowance [0, 1) (default {FootParams().eta:g})",
    )
    gait.add_argument(
        "--robot",
        default=None,
        metavar="NAME|FILE.toml|FILE.urdf",
        help="the biped: a built-in name (gaitplan robots), a TOML description or a URDF "
        "file (default: the paper's)",
    )
    add_sole_arguments(gait)
    gait.add_argument(
        "--method", choices=tuple(METHODS), default=None, help="COM/ZMP pattern (default proposed)"
    )
    parser.add_argument(
        "--model",
        choices=MODELS,
        default=None,
        help="physical (the walk's COM is the whole body's: the trunk placed so) or paper "
        "(the trunk's COM, the paper's lumped model) (default: the result file's, else physical)",
    )
    parser.add_argument(
        "--steps", type=positive_int, default=6, help="steps in the walk (default 6)"
    )
    parser.add_argument(
        "--speed-factor", type=positive_float, default=1.0, help="1 = real time, 0.5 = half speed"
    )
    parser.add_argument("--no-loop", action="store_true", help="play once instead of looping")
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on (127.0.0.1)")
    parser.add_argument("--port", type=_port, default=None, help="web port (first free from 7000)")
    parser.add_argument("--html", metavar="FILE", help="write a standalone HTML file and exit")
    parser.add_argument(
        "--serve-for",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="stop serving after this long (default: until Ctrl-C)",
    )
    parser.set_defaults(handler=run_play)
    track_given(parser)
    return parser


#: Options that may go beside a saved result: how to show it, and ``--robot`` (the robot
#: to draw it on); the gait options are fixed by the file.
_BESIDE_RESULT = ("--robot", "--model", "--steps", "--speed-factor", "--no-loop", "--host",
                  "--port", "--html", "--serve-for")  # fmt: skip


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``play`` on the ``gaitplan`` CLI's subparsers."""
    parser = subparsers.add_parser(
        "play",
        help="play a walk in meshcat in the browser, or export it as standalone HTML",
        description="Play a walk of several steps in meshcat (robot, COM and ZMP paths, "
        "footprints and allowable ZMP regions, a moving ZMP marker).",
    )
    return configure_play_parser(parser)


def _walk_from_args(
    args: argparse.Namespace, visual: RobotVisual, foot: FootParams | None = None
) -> Walk:
    """The walk to play: from the result file, or from the gait options on the robot's own
    stance width and sole (``foot``, default the paper's sole with ``--eta``)."""
    if args.result is not None:
        return result_walk(args.result, n_steps=args.steps, robot=visual.robot)
    missing = [
        opt
        for opt, value in (
            ("--speed", args.speed),
            ("--step-length", args.step_length),
            ("--com-height", args.com_height),
        )
        if value is None
    ]
    if missing:
        raise UsageError(
            f"missing {', '.join(missing)}: play needs a result file (.npz) or all of "
            "--speed, --step-length and --com-height"
        )
    gait = GaitParams(
        args.speed, args.step_length, args.com_height, step_width=visual.robot.stance_width
    )
    foot = foot if foot is not None else FootParams(eta=_eta(args))
    return gait_walk(gait, foot, args.method or "proposed", n_steps=args.steps)


def _eta(args: argparse.Namespace) -> float:
    """``--eta``, else the paper's 0.6."""
    return FootParams().eta if args.eta is None else args.eta


def _result_model(path: str | None) -> str:
    """The model a result file was computed under ("physical" without a file)."""
    if path is None:
        return "physical"
    from gaitplan.scoring.results import EvalResult

    return EvalResult.load(path).options.model


def run_play(args: argparse.Namespace, out=None, err=None) -> int:
    """The ``play`` command; returns the exit code.

    0 on success and after Ctrl-C (the server process is ended either way), 2 for
    bad input with one line on ``err``, 130 for Ctrl-C before the URL was printed.
    """
    out = out if out is not None else sys.stdout
    err = err if err is not None else sys.stderr
    try:
        return _play(args, out)
    except GaitplanError as exc:
        print(f"{getattr(args, 'prog', 'gaitplan play')}: error: {exc}", file=err)
        return 2
    except KeyboardInterrupt:  # while loading or drawing: nothing is left running
        return 130


def _play(args: argparse.Namespace, out) -> int:
    given = given_options(args)
    if args.result is not None:
        refuse_beside_result(args.result, given, _BESIDE_RESULT)
    foot = None
    if getattr(args, "robot", None) is None:
        visual = RobotVisual.load()
    else:
        description = description_from_args(args)
        robot = description.load()
        check_sole(description, robot)
        visual = RobotVisual.load(robot, package_dirs=description.mesh_dirs())
        foot = description.foot(robot, _eta(args))
    walk = _walk_from_args(args, visual, foot)
    model = args.model or _result_model(args.result)
    loop = not args.no_loop
    if args.html is not None:
        path, info = export_html(
            args.html, walk, visual, speed_factor=args.speed_factor, loop=loop, model=model
        )
        print(f"wrote {path} ({info.n_frames} frames, {info.duration:.1f} s a loop)", file=out)
        return 0
    with show_walk(
        walk,
        visual,
        host=args.host,
        port=args.port,
        speed_factor=args.speed_factor,
        loop=loop,
        model=model,
    ) as viewer:
        if viewer.server.skipped:
            used = ", ".join(map(str, viewer.server.skipped))
            print(f"port(s) {used} in use; serving on port {viewer.server.port}", file=out)
        deadline = None if args.serve_for is None else time.monotonic() + args.serve_for
        try:  # the URL is printed inside: Ctrl-C once it is shown always ends with status 0
            print(f"colours: {legend_text()}", file=out)
            print(f"open {viewer.url}  (Ctrl-C to stop)", file=out, flush=True)
            while deadline is None or time.monotonic() < deadline:
                if not viewer.server.running:
                    raise ViewerError("the meshcat server process ended unexpectedly")
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
    return 0


def play_main(argv: Sequence[str] | None = None) -> int:
    """``scripts/play.py``: the ``play`` command on its own."""
    parser = configure_play_parser(
        argparse.ArgumentParser(prog="play.py", description="Play a gaitplan walk in meshcat.")
    )
    args = parser.parse_args(argv)
    args.prog = parser.prog
    return run_play(args)
