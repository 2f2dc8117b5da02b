"""gaitplan.bytecode: the command-line programs cache gaitplan's bytecode where Python
would not (PYTHONDONTWRITEBYTECODE), fresh against the sources, never half-written."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gaitplan import bytecode


def _stamp(source: Path) -> bytes:
    """The header Python checks a cached module against: its magic number, flags 0 (time
    stamp invalidation), the source's time stamp and size."""
    st = source.stat()
    return (
        importlib.util.MAGIC_NUMBER
        + (0).to_bytes(4, "little")
        + (int(st.st_mtime) & 0xFFFFFFFF).to_bytes(4, "little")
        + (st.st_size & 0xFFFFFFFF).to_bytes(4, "little")
    )


def _cached(source: Path) -> Path:
    return Path(importlib.util.cache_from_source(str(source)))


@pytest.fixture
def package(tmp_path, monkeypatch):
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "__init__.py").write_text("A = 1\n")
    (root / "sub" / "__init__.py").write_text("")
    (root / "sub" / "mod.py").write_text("def f():\n    return 2\n")
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    monkeypatch.delenv(bytecode.ENV, raising=False)
    return root


def _sources(root: Path) -> list[Path]:
    return sorted(root.rglob("*.py"))


def test_every_module_cached_with_its_sources_stamp(package):
    assert not any(_cached(s).exists() for s in _sources(package))
    assert bytecode.cache(package)
    for source in _sources(package):
        assert _cached(source).read_bytes()[:16] == _stamp(source)


def test_a_changed_source_is_cached_again_and_the_others_are_left(package):
    bytecode.cache(package)
    mod = package / "sub" / "mod.py"
    other = _cached(package / "__init__.py")
    before = other.stat().st_mtime_ns
    mod.write_text("def f():\n    return 3  # changed\n")
    os.utime(mod, (mod.stat().st_atime + 10, mod.stat().st_mtime + 10))
    assert _cached(mod).read_bytes()[:16] != _stamp(mod)  # stale now
    assert bytecode.cache(package)
    assert _cached(mod).read_bytes()[:16] == _stamp(mod)
    assert other.stat().st_mtime_ns == before  # fresh: not written again


def test_a_module_that_does_not_compile_fails_alone(package):
    bad = package / "sub" / "bad.py"
    bad.write_text("def (:\n")
    assert not bytecode.cache(package)
    assert not _cached(bad).exists()
    assert _cached(package / "sub" / "mod.py").exists()


def test_off_where_asked_or_where_python_caches_itself(package, monkeypatch):
    monkeypatch.setenv(bytecode.ENV, "0")
    assert bytecode.cache(package)
    assert not any(_cached(s).exists() for s in _sources(package))
    monkeypatch.delenv(bytecode.ENV)
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    assert bytecode.cache(package)
    assert not any(_cached(s).exists() for s in _sources(package))


def test_a_program_exits_with_gaitplans_bytecode_cached(tmp_path):
    """A command-line program (exit_program) under PYTHONDONTWRITEBYTECODE leaves every
    gaitplan module cached (here under a PYTHONPYCACHEPREFIX of the test's own)."""
    prefix = tmp_path / "prefix"
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPYCACHEPREFIX": str(prefix)}
    env.pop(bytecode.ENV, None)
    code = "from gaitplan.cli.common import exit_program; exit_program(3)"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    sources = sorted(bytecode.PACKAGE.rglob("*.py"))
    sources = [s for s in sources if "__pycache__" not in s.parts]
    assert sources
    for source in sources:
        assert _prefixed(prefix, source).read_bytes()[:16] == _stamp(source), source


def _prefixed(prefix: Path, source: Path) -> Path:
    """Where Python caches ``source``'s bytecode under ``PYTHONPYCACHEPREFIX=prefix``."""
    tag = sys.implementation.cache_tag
    return prefix / source.parent.relative_to(source.anchor) / f"{source.stem}.{tag}.pyc"
