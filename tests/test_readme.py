"""The README's code blocks run, so that they cannot rot (issue 12, item 7).

Every ```python block is executed in a fresh namespace in a temporary folder. Every ```sh
block made only of `gaitplan ...` and `python scripts/...` commands is run line by line,
in order, in one temporary folder where the repository's `examples`, `robots` and
`scripts` are linked (the README's relative paths), with small arguments: the main job
at one speed, and browser playback written as HTML instead of served.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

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
    if out[0] == "gaitplan":
        return [sys.executable, "-m", "gaitplan", *out[1:]]
    return [sys.executable, str(ROOT / out[1]), *out[2:]]


@pytest.mark.parametrize("index", range(len(SHELL)))
def test_shell_block_runs(index, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    for folder in ("examples", "robots", "scripts"):
        (tmp_path / folder).symlink_to(ROOT / folder, target_is_directory=True)
    for line in SHELL[index].splitlines():
        if not line.strip():
            continue
        argv = _small(shlex.split(line, comments=True))
        proc = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)  # fmt: skip
        assert proc.returncode == 0, f"{line}\n{proc.stderr}"
