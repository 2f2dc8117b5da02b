"""The kernels compiled ahead of time (gaitplan/kernels/aot.py) against numba's JIT.

The session's fixture (conftest.py) has built both modules where the toolchain allows;
these tests then load them. A build failure is simulated where the toolchain is taken
away, and its fallback checked.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from gaitplan import kernels
from gaitplan.kernels import aot, paper_layout, physical_layout
from gaitplan.scoring import fused
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import default_bounds

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")


@pytest.fixture(scope="module")
def problems(kernel_problems) -> dict[str, Problem]:
    return kernel_problems


def _built(model: str):
    entry = aot.entry(model)
    if entry is None:
        pytest.skip(f"no ahead-of-time {model} kernel here (toolchain): the JIT runs it")
    return entry


def _args(problem: Problem, speed: float, k: int, seed: int):
    """The kernel's arguments for k candidates over the search box (some pruned by GC,
    some with a motion), and its model."""
    bounds = default_bounds(problem)
    rng = np.random.default_rng(seed)
    S = rng.uniform(*bounds.step_length, k)
    bottom, top = problem.com_height_range()
    z = rng.uniform(max(bounds.com_height[0], bottom), top + 0.05, k)  # some beyond reach
    inputs = fused.fused_inputs(problem)
    if isinstance(inputs, fused.PhysicalInputs):
        rest = (*inputs.arrays, inputs.never_stop, inputs.regeneration, inputs.n_samples, False)
        return "physical", (speed, S, z, *rest)
    return "paper", (speed, S, z, inputs.params, inputs.regeneration, inputs.n_samples, False)


def _layout(model: str):
    return physical_layout if model == "physical" else paper_layout


@pytest.mark.parametrize("name", ["paper/paper", "paper/physical", "anthropometric/physical",
                                  "talos/physical"])  # fmt: skip
def test_the_compiled_module_gives_the_jits_output_bit_for_bit(problems, name):
    """Every output column (worst values and times of every constraint, energy, status, MSR)
    of the ahead-of-time module equals numba's JIT of the same kernel exactly, over a
    seeded sample with candidates both pruned and with a motion."""
    import importlib

    model, args = _args(problems[name], 0.5, 24, seed=len(name))
    layout = _layout(model)
    jit = importlib.import_module(f"gaitplan.kernels.{model}")._score_all
    a = np.full((24, layout.N_OUT), -7.0)
    b = np.full((24, layout.N_OUT), -7.0)
    layout.score_batch(_built(model), *args, a)
    layout.score_batch(jit, *args, b)
    if model == "paper":  # GC fails on some, holds on others
        reached = a[:, layout.OK_ + layout.GEOMETRY] == 1.0
    else:  # pruned by GC, or with a motion
        reached = a[:, layout.STATUS] == layout.OK
    assert reached.any() and not reached.all()
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("position", "bad"),
    [
        (1, np.arange(3, dtype=np.int64)),  # S: int64, the item size of float64
        (1, np.linspace(0.2, 0.4, 6)[::2]),  # S: strided
        (3, np.zeros((2, 3))),  # params: rank 2
        (1, [0.2, 0.3, 0.4]),  # S: a list
    ],
)
def test_an_argument_of_another_type_is_refused_before_the_kernel_runs(problems, position, bad):
    """A compiled signature would read any buffer of the right item size as its own: the
    module's entry refuses it, naming the argument, and writes nothing into out."""
    _, args = _args(problems["paper/paper"], 0.5, 3, seed=1)
    args = list(args)
    args[position] = bad
    out = np.full((3, paper_layout.N_OUT), -7.0)
    name = aot.SIGNATURES["paper"][position][0]
    with pytest.raises(TypeError, match=rf"argument {name} must be"):
        paper_layout.score_batch(_built("paper"), *args, out)
    assert (out == -7.0).all()


@pytest.fixture()
def fresh_cache(tmp_path, monkeypatch):
    """An empty cache folder for the compiled modules (numba's own cache untouched) and no
    entry looked up yet in this process."""
    root = tmp_path / "aot"
    monkeypatch.setattr(aot, "cache_root", lambda: root)
    aot.entry.cache_clear()
    kernels.scorer.cache_clear()
    yield root
    aot.entry.cache_clear()
    kernels.scorer.cache_clear()


def test_a_failed_build_falls_back_to_the_jit_says_why_once_and_is_not_retried(
    problems, fresh_cache, monkeypatch
):
    """Without numba's pycc (a numba that dropped it) the build fails: one
    AheadOfTimeWarning with the reason, the reason kept beside where the module would be,
    nothing else left there; a later process (the entry looked
    up again) does not try again and says nothing, and scores through the JIT."""
    import importlib

    jit = importlib.import_module("gaitplan.kernels.physical")._score_all
    monkeypatch.setitem(sys.modules, "numba.pycc", None)  # import numba.pycc fails
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert aot.entry("physical") is None
    notes = [w for w in caught if issubclass(w.category, aot.AheadOfTimeWarning)]
    assert len(notes) == 1 and "numba.pycc" in str(notes[0].message)
    folder = aot.module_path("physical").parent
    assert sorted(p.name for p in folder.iterdir()) == ["failed.txt"]
    assert "numba.pycc" in (folder / "failed.txt").read_text()
    aot.entry.cache_clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert aot.entry("physical") is None
        assert kernels.scorer("physical").args == (jit,)
        scores = problems["paper/physical"].score(0.4, [0.2, 0.3], [0.8, 0.8])
    assert [w for w in caught if issubclass(w.category, aot.AheadOfTimeWarning)] == []
    assert np.isfinite(scores.msr).all()


def test_a_failed_build_is_tried_again_once_the_c_compiler_changes(fresh_cache, monkeypatch):
    """The failure is kept with the compiler it happened with: the same compiler, no new
    attempt; a compiler installed (or updated) since, one new attempt, whose success
    leaves the module and the JIT is no longer used."""
    attempts = []

    def failing(model, path):
        attempts.append(model)
        return "CompileError: no C compiler"

    monkeypatch.setattr(aot, "build", failing)
    monkeypatch.setattr(aot, "compiler_stamp", lambda: "cc missing")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", aot.AheadOfTimeWarning)
        assert aot.entry("paper") is None
        aot.entry.cache_clear()
        assert aot.entry("paper") is None
    assert attempts == ["paper"]
    failed = aot.module_path("paper").parent / "failed.txt"
    recorded = failed.read_text().splitlines()
    assert recorded == ["CompileError: no C compiler", "compiler: cc missing"]

    monkeypatch.setattr(aot, "compiler_stamp", lambda: "/usr/bin/cc 1765000000000000000")
    monkeypatch.setattr(aot, "build", lambda model, path: attempts.append(model) or None)
    monkeypatch.setattr(aot, "_load", lambda model, path: SimpleNamespace(score_all=print))
    aot.entry.cache_clear()
    assert aot.entry("paper") is not None
    assert attempts == ["paper", "paper"]


def _score_through_the_jit(problem: Problem, then=lambda: None):
    """Score with the kernels' caches cleared, checking that the paper kernel's scorer is
    numba's dispatcher (no module could be had), ``then`` called once that is decided."""
    import importlib

    aot.entry.cache_clear()
    kernels.scorer.cache_clear()
    try:
        assert aot.entry("paper") is None
        then()
        scores = problem.score(0.4, [0.2, 0.3], [0.7, 0.7])
        assert kernels.scorer("paper").args == (
            importlib.import_module("gaitplan.kernels.paper")._score_all,
        )
    finally:
        aot.entry.cache_clear()
        kernels.scorer.cache_clear()
    return scores


def test_a_cache_folder_that_cannot_be_written_falls_back_to_the_jit(
    problems, tmp_path, monkeypatch
):
    """A cache folder that cannot be made (here below a regular file: a read-only cache is
    the same error, which root is exempt from) is a failed build like any other: one
    warning naming the folder, the JIT scores, no exception."""

    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setattr(aot, "cache_root", lambda: blocker / "aot")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scores = _score_through_the_jit(problems["paper/paper"])
    notes = [str(w.message) for w in caught if issubclass(w.category, aot.AheadOfTimeWarning)]
    assert len(notes) == 1 and "cannot write the cache folder" in notes[0]
    assert str(blocker) in notes[0]
    assert np.isfinite(scores.msr).all()
    assert blocker.read_text() == ""


def test_no_home_folder_to_cache_in_falls_back_to_the_jit(problems, monkeypatch):
    """Where the cache would go below the home folder and none can be found (Path.home()
    raises RuntimeError), the JIT scores, without an exception."""
    from pathlib import Path

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(aot, "_HERE", Path("/proc/no-such-folder"))  # not writable
    monkeypatch.setattr(Path, "home", staticmethod(no_home))
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    scores = _score_through_the_jit(problems["paper/paper"], then=monkeypatch.undo)
    assert np.isfinite(scores.msr).all()


def test_a_killed_builds_scratch_is_removed_by_the_next_build(tmp_path):
    """A build killed mid-way (SIGKILL) leaves its scratch folder; the next build in that
    folder removes it once it is older than any running build's, and leaves a young one."""
    old, young = tmp_path / ".build-old", tmp_path / ".build-young"
    for folder in (old, young):
        (folder / "pycc").mkdir(parents=True)
    then = os.stat(old).st_mtime - aot.STALE_BUILD_S - 60
    os.utime(old, (then, then))
    aot._remove_stale_builds(tmp_path)
    assert not old.exists() and young.exists()


def test_gaitplan_aot_0_runs_the_jit(fresh_cache, monkeypatch):
    """GAITPLAN_AOT=0: no build, nothing written to the cache, the JIT's dispatcher runs."""
    import importlib

    monkeypatch.setenv(aot.ENV, "0")
    assert aot.entry("paper") is None
    score = kernels.scorer("paper")
    assert score.args == (importlib.import_module("gaitplan.kernels.paper")._score_all,)
    assert not fresh_cache.exists()


def test_the_module_path_follows_the_sources(tmp_path, monkeypatch):
    """An edit of any source the kernel depends on names another module (a stale build is
    never loaded); the other model's path, which does not depend on it, stays."""
    import shutil

    copy = tmp_path / "kernels"
    shutil.copytree(aot._HERE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(aot, "_HERE", copy)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    before = {m: aot.module_path(m) for m in ("paper", "physical")}
    (copy / "physical.py").write_text((copy / "physical.py").read_text() + "\n# edit\n")
    assert aot.module_path("physical") != before["physical"]
    assert aot.module_path("paper") == before["paper"]
    (copy / "paper_layout.py").write_text((copy / "paper_layout.py").read_text() + "#\n")
    assert aot.module_path("paper") != before["paper"]


def test_each_cpu_keeps_its_own_module_in_a_shared_cache(tmp_path, monkeypatch):
    """The module is compiled for this machine's CPU, so its folder names the CPU; a build
    removes this CPU's earlier builds (and those named before the key) but never the module
    another CPU sharing the cache built."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    key = aot.cpu_key()
    assert key == "generic" or len(key) == 12
    keep = aot.module_path("paper").parent
    assert keep.name.startswith(f"paper-{key}-")
    root = keep.parent
    other_cpu = root / ("paper-000000000000-" + "a" * 24)
    earlier = root / (f"paper-{key}-" + "b" * 24)
    legacy = root / ("paper-" + "c" * 24)
    physical = root / (f"physical-{key}-" + "d" * 24)
    for folder in (keep, other_cpu, earlier, legacy, physical):
        folder.mkdir(parents=True)
    aot._prune("paper", keep=keep)
    assert keep.exists() and other_cpu.exists() and physical.exists()
    assert not earlier.exists() and not legacy.exists()


def test_a_process_that_scores_through_the_module_never_imports_numba_or_scipy():
    """The point of the build: a fresh process scoring both models loads the modules and
    imports neither numba nor SciPy (numba's JIT imports SciPy to find a BLAS), nor
    importlib.metadata (the toolchain's release is read from its files)."""
    for model in ("paper", "physical"):
        _built(model)
    code = (
        "import sys\n"
        "from gaitplan.scoring.problem import ModelOptions, Problem\n"
        "for m in ('paper', 'physical'):\n"
        "    Problem(options=ModelOptions(model=m)).score(0.4, [0.2], [0.8])\n"
        "heavy = ('numba', 'scipy', 'llvmlite', 'importlib.metadata')\n"
        "print(' '.join(m for m in heavy if m in sys.modules))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != aot.ENV}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "", out.stdout


def test_the_toolchains_release_is_read_without_importing_it():
    """The module's digest keys numba's and llvmlite's installed release (their versioneer
    files, holding the version the installed metadata gives) without importing either."""
    code = (
        "import sys\n"
        "from importlib import metadata\n"
        "from gaitplan.kernels import aot\n"
        "for dist in ('numba', 'llvmlite'):\n"
        "    assert metadata.version(dist).encode() in aot._release(dist), dist\n"
        "print(' '.join(m for m in ('numba', 'llvmlite') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout


@pytest.mark.parametrize(
    ("name", "short"),
    [("paper/paper", s) for s in ("work", "iwork", "params", "n_samples")]
    + [("talos/physical", s) for s in ("work", "iwork", "n_samples")],  # (reshapes no input)
)
def test_scratch_smaller_than_score_batchs_is_refused_before_the_kernel_runs(problems, name, short):
    """The module's loop runs without the GIL, where an error cannot be raised: its entry
    refuses what the loop would fail on (scratch smaller than score_batch makes it, paper's
    params cut short, no samples) with a ValueError, and writes nothing into out."""
    model, args = _args(problems[name], 0.5, 3, seed=2)
    layout = _layout(model)
    names = [n for n, _, _ in aot.SIGNATURES[model]]
    if model == "paper":
        size, isize = layout.scratch_sizes(args[names.index("n_samples")])
    else:
        jp = args[names.index("jp")]
        size, isize = layout.scratch_sizes(args[names.index("n_samples")], jp.shape[1])
    args = list(args)
    work, iwork = np.zeros(size), np.zeros(isize, dtype=np.int64)
    if short == "work":
        work = np.zeros(size - 1)
    elif short == "iwork":
        iwork = np.zeros(isize - 1, dtype=np.int64)
    elif short == "params":
        args[names.index("params")] = args[names.index("params")][:-1].copy()
    else:
        args[names.index("n_samples")] = 0
    out = np.full((3, layout.N_OUT), -7.0)
    with pytest.raises(ValueError, match="score_batch"):
        _built(model)(*args, out, work, iwork)
    assert (out == -7.0).all()
    if short in ("work", "iwork"):  # the sizes score_batch makes pass
        _built(model)(*args, out, np.zeros(size), np.zeros(isize, dtype=np.int64))
        assert (out[:, layout.STATUS] != -7.0).all()


_HELPER = "import numba as nb\n\n\n@nb.njit(inline='always')\ndef value():\n    return {v}\n"
_KERNEL = (
    "import numba as nb\n\nimport helper\nfrom gaitplan.kernels import aot\n\n\n"
    "@nb.njit(cache=True)\ndef score():\n    return helper.value()\n\n\n"
    "aot.key_jit_cache(globals(), [helper.__file__, __file__])\n"
)


def test_jit_cache_sees_edits_of_the_modules_it_inlines(tmp_path):
    """numba keys a cached function by its own file alone: a kernel that inlines another
    module's helper (as physical.py does paper.py's) must not load code compiled from that
    helper's old version once it is edited (aot.key_jit_cache flushes the cache)."""
    (tmp_path / "kernel.py").write_text(_KERNEL)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.getcwd()])}
    env.pop("NUMBA_DISABLE_JIT", None)

    def run() -> str:
        code = "import kernel; print(kernel.score())"
        done = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)  # fmt: skip
        assert done.returncode == 0, done.stderr
        return done.stdout.strip()

    (tmp_path / "helper.py").write_text(_HELPER.format(v=1))
    assert run() == "1"
    assert run() == "1"  # from the cache
    (tmp_path / "helper.py").write_text(_HELPER.format(v=2))  # kernel.py untouched
    assert run() == "2"
    assert run() == "2"
