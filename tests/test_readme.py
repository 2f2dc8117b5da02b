"""The README's code blocks run, so that they cannot rot (issue 12, item 7).

Every ```python block is executed in a fresh namespace in a temporary folder. Every ```sh
block made only of `gaitplan ...` and `python scripts/...` commands is run line by line,
in order, in one temporary folder where the repository's `examples`, `robots` and
`scripts` are linked (the README's relative paths), with small arguments: the main job
at one speed, and browser playback written as HTML instead of served. Each command runs
in this process as its program would (``python -m gaitplan`` / the script as ``__main__``,
its exit code that of ``sys.exit``): what is tested is the commands, not the interpreter's
start (tests/test_cli.py starts the real programs).
"""

from __future__ import annotations

import functools
import re
import runpy
import shlex
import sys
from pathlib import Path

import pytest

import gaitplan.cli.common

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```(\w*)\n(.*?)^```", README, flags=re.S | re.M)
PYTHON = [body for lang, body in BLOCKS if lang == "python"]
COMMAND = re.compile(r"^(gaitplan |python scripts/)")
SHELL = [
    body
    for lang, body in BLOCKS
    if lang == "sh" and all(COMMAND.match(ln) for ln in body.splitlines() if ln.strip())
]


def test_the_readme_has_blocks_to_run():
    assert len(PYTHON) >= 2 and len(SHELL) >= 1


def test_the_readme_test_command_is_what_ci_runs():
    """The README's command that installs and runs the tests is, verbatim, a line of .ci/run."""
    (command,) = [ln for lang, body in BLOCKS if lang == "sh" for ln in body.splitlines()
                  if "pytest" in ln]  # fmt: skip
    assert command in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()


@pytest.mark.parametrize("index", range(len(PYTHON)))
def test_python_block_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(PYTHON[index], f"README.md python block {index + 1}", "exec"), {})


def _small(argv: list[str]) -> list[str]:
    """The same command with small arguments (one speed; playback to an HTML file)."""
    out = list(argv)
    if "--speeds" in out:
        out[out.index("--speeds") + 1] = "0.4"
    if out[:2] == ["gaitplan", "play"] and "--html" not in out:
        out += ["--html", "played.html"]
    return out


def _exit_code(argv: list[str], monkeypatch) -> int:
    """Run ``gaitplan ...`` or ``python scripts/X.py ...`` in this process; its exit code.

    The entry points end their process with ``exit_program`` (os._exit, past the
    interpreter's teardown); here it must return to the test instead, as ``sys.exit``.
    """
    monkeypatch.setattr(gaitplan.cli.common, "exit_program", sys.exit)
    if argv[0] == "gaitplan":
        monkeypatch.setattr(sys, "argv", argv)
        run = functools.partial(runpy.run_module, "gaitplan", run_name="__main__")
    else:
        script = str(ROOT / argv[1])
        monkeypatch.setattr(sys, "argv", [script, *argv[2:]])
        run = functools.partial(runpy.run_path, script, run_name="__main__")
    try:
        run()
    except SystemExit as exc:
        return 0 if exc.code is None else exc.code
    return 0


@pytest.mark.parametrize("index", range(len(SHELL)))
def test_shell_block_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    for folder in ("examples", "robots", "scripts"):
        (tmp_path / folder).symlink_to(ROOT / folder, target_is_directory=True)
    for line in SHELL[index].splitlines():
        if not line.strip():
            continue
        code = _exit_code(_small(shlex.split(line, comments=True)), monkeypatch)
        assert code == 0, f"{line}\n{capsys.readouterr().err}"
        capsys.readouterr()
