"""The kernels compiled ahead of time: extension modules that load without numba.

Numba's JIT costs every process about a second before its first score: importing
numba, then loading the kernel from its disk cache (numba's lowering registries,
and SciPy, which numba imports to find a BLAS). The main job pays it serially
before its pool forks. So the first use of a kernel also builds it ahead of time
(``numba.pycc``, into an extension module of its own) and later processes load
that module in milliseconds, never importing numba.

* The module exports the kernel's loop (``_score_all``, called through numba's
  dispatcher, so with the kernel's own compile options) for the one signature the
  scorer uses. Its arguments are checked here (dtype, rank, C order) before each
  call: a compiled signature reinterprets what it is given.
* It is cached beside numba's cache (``NUMBA_CACHE_DIR``, else the package's
  ``__pycache__`` where writable, else the user's cache folder), in a folder named
  by a digest of the kernel's sources, numba's and llvmlite's releases and the NumPy
  and Python versions; a build goes to a temporary file renamed into place, so concurrent
  processes never load a partial one. On Linux it is compiled for this machine's CPU
  (as numba's JIT compiles: AVX and the like where the CPU has them, about 10 % faster
  than the platform's generic CPU, the same results to the bit), and the folder's name
  carries a key of the CPU (:func:`cpu_key`), so that the machines of a cluster sharing
  one cache each build and keep the module of their own CPU; elsewhere for the generic
  CPU of the platform.
* Where the build fails (no C compiler, numba without ``pycc``), the reason is
  written in that folder, said once in a :class:`AheadOfTimeWarning`, and the
  scorer uses numba's JIT, as it does with ``GAITPLAN_AOT=0``. Later processes do not
  try again until the C compiler changes (one installed, or updated: its path and
  modification time are written with the reason).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
import sys
import sysconfig
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from gaitplan.kernels import paper_layout, physical_layout
from gaitplan.kernels.paper_layout import B1, F8, I8

#: Set to "0" to use numba's JIT only (no ahead-of-time build or load).
ENV = "GAITPLAN_AOT"

#: Each kernel's ``_score_all`` arguments: (name, dtype, rank; 0 a scalar).
SIGNATURES = {"paper": paper_layout.ARGUMENTS, "physical": physical_layout.ARGUMENTS}
#: The source files each kernel's compiled code depends on (in gaitplan/kernels).
_SOURCES = {
    "paper": ("paper.py", "paper_layout.py", "aot.py"),
    "physical": (
        "physical.py",
        "physical_common.py",
        "physical_lanes.py",
        "physical_layout.py",
        "paper.py",
        "paper_layout.py",
        "aot.py",
    ),
}
_HERE = Path(__file__).resolve().parent
_BUILDING = threading.Lock()


class AheadOfTimeWarning(UserWarning):
    """The ahead-of-time build failed; the kernel runs through numba's JIT (slower start)."""


def enabled() -> bool:
    """False where ``GAITPLAN_AOT=0`` asks for numba's JIT only."""
    return os.environ.get(ENV, "1").strip() != "0"


def module_name(model: str) -> str:
    """The extension module's name (its init function's) for ``model``'s kernel."""
    return f"_gaitplan_{model}_kernel"


@functools.cache
def cpu_key() -> str:
    """12 hex digits naming what the module is compiled for: on Linux this machine's CPU
    (the first processor's model name and flags in /proc/cpuinfo, the features LLVM's host
    target reads), "generic" elsewhere or where that cannot be read."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return "generic"
    first = text.split("\n\n", 1)[0]
    fields = [line.split(":", 1) for line in first.splitlines() if ":" in line]
    seen = {k.strip(): v.strip() for k, v in fields}
    keyed = [seen.get(name, "") for name in ("vendor_id", "model name", "flags", "Features")]
    if not any(keyed):
        return "generic"
    return hashlib.sha256("\0".join(keyed).encode()).hexdigest()[:12]


def digest(model: str) -> str:
    """SHA-256 of what the compiled module depends on: its sources, the toolchain and the
    CPU it is compiled for."""
    h = hashlib.sha256()
    h.update(cpu_key().encode() + b"\0")
    _hash_files(h, jit_sources(model))
    for dist in ("numba", "llvmlite"):
        h.update(_release(dist) + b"\0")
    parts = (np.__version__, sys.version, platform.machine(), sysconfig.get_platform())
    h.update("\0".join(map(str, parts)).encode())
    return h.hexdigest()


def key_jit_cache(namespace: dict, sources) -> None:
    """Key numba's disk cache of a kernel module by the contents of every file it compiles
    in (``sources``: paths), not only its own: numba keys each cached function by its own
    file's modification time and size, so the physical kernel, which inlines the paper
    kernel's helpers, and both kernels, which read their layout modules' constants, would
    otherwise load code compiled from the old version of those files after an edit (and the
    ahead-of-time build, which compiles through the JIT, would build that stale code).

    Called at the end of the kernel module's import (``namespace``: its globals): where the
    digest of ``sources`` differs from the one kept beside the module's cache files, every
    cached function of the module is flushed (compiled anew on first use) and the digest
    kept. Nothing is compiled or loaded here."""
    from numba.core.dispatcher import Dispatcher

    module = namespace["__name__"]
    caches = [
        obj._cache
        for obj in namespace.values()
        if isinstance(obj, Dispatcher)
        and obj.py_func.__module__ == module
        and hasattr(obj._cache, "cache_path")  # cache=True
    ]
    if not caches:
        return
    h = hashlib.sha256()
    _hash_files(h, sources)
    key = h.hexdigest()
    stamp = Path(caches[0].cache_path) / f"{module}.sources.sha256"
    try:
        if stamp.read_text() == key:
            return
    except OSError:
        pass
    for cache in caches:
        cache.flush()
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_name(f".{stamp.name}.{os.getpid()}")
        tmp.write_text(key)
        os.replace(tmp, stamp)
    except OSError:
        pass  # not kept: the next import flushes again (slower, never stale)


def _hash_files(h, paths) -> None:
    """Feed each file's name and contents to the hash ``h``."""
    for path in map(Path, paths):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")


def jit_sources(model: str) -> list[Path]:
    """The files ``model``'s kernel compiles in (those of its ahead-of-time digest)."""
    return [_HERE / name for name in _SOURCES[model]]


def _release(package: str) -> bytes:
    """What identifies the installed release of ``package`` (numba, llvmlite): its
    ``_version.py`` (versioneer's, holding the version and the revision it was built from),
    found without importing the package; else its version from the installed metadata
    (``importlib.metadata``, whose import alone costs a start about 30 ms)."""
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        try:
            return (Path(spec.origin).parent / "_version.py").read_bytes()
        except OSError:
            pass
    from importlib import metadata

    return metadata.version(package).encode()


def cache_root() -> Path:
    """Where the compiled modules live (module docstring)."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return Path(env) / "gaitplan-aot"
    in_tree = _HERE / "__pycache__"
    try:
        in_tree.mkdir(exist_ok=True)
        if os.access(in_tree, os.W_OK):
            return in_tree / "aot"
    except OSError:
        pass
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "gaitplan" / "aot"


def module_path(model: str) -> Path:
    """The compiled module's file for the current sources and toolchain."""
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    folder = f"{model}-{cpu_key()}-{digest(model)[:24]}"
    return cache_root() / folder / f"{module_name(model)}{suffix}"


@functools.cache
def entry(model: str):
    """``model``'s ``_score_all`` from its compiled module, argument-checked; built first
    where it is missing. None where it cannot be had (the caller uses numba's JIT)."""
    if not enabled():
        return None
    try:
        path = module_path(model)
    except (OSError, RuntimeError, ImportError):
        return None  # (RuntimeError: Path.home() where no home folder can be found;
        # ImportError: numba or llvmlite not installed, PackageNotFoundError among them)
    failed = path.parent / "failed.txt"
    if not path.exists():
        if _failed_with_this_compiler(failed):
            return None
        reason = build(model, path)
        if reason is not None:
            _record_failure(failed, reason)
            warnings.warn(
                f"gaitplan: the {model} kernel's ahead-of-time build failed ({reason}); "
                "numba's JIT runs it (about a second more at each start)",
                AheadOfTimeWarning,
                stacklevel=2,
            )
            return None
    try:
        module = _load(model, path)
    except (ImportError, OSError) as exc:
        warnings.warn(
            f"gaitplan: cannot load {path} ({exc}); numba's JIT runs the {model} kernel",
            AheadOfTimeWarning,
            stacklevel=2,
        )
        return None
    return _checked(model, module.score_all)


def _load(model: str, path: Path):
    loader = importlib.machinery.ExtensionFileLoader(module_name(model), str(path))
    spec = importlib.util.spec_from_file_location(module_name(model), path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _checked(model: str, fn):
    """``fn`` behind a check of its arguments against :data:`SIGNATURES` (a compiled
    signature reads any array of the right item size as its own type and layout).

    The arrays a problem packs once (the robot's, passed at every call) are checked at
    their first call only: the last array checked at each position is kept, and the same
    object there again is not checked again (gaitplan never reassigns an array's dtype,
    shape or strides in place, the only ways its checked properties could change)."""
    arrays = tuple(
        (i, name, dtype, rank) for i, (name, dtype, rank) in enumerate(SIGNATURES[model]) if rank
    )
    n_args = len(SIGNATURES[model])
    ndarray = np.ndarray
    checked = [None] * n_args
    at = {name: i for i, (name, _, _) in enumerate(SIGNATURES[model])}
    i_samples, i_work, i_iwork = at["n_samples"], at["work"], at["iwork"]

    def sizes_ok(args) -> bool:
        """The scratch of score_batch's sizes at least, and paper's params whole: what the
        loop reshapes, the only thing in it that could raise (without the GIL)."""
        n_samples = args[i_samples]
        if not (isinstance(n_samples, (int, np.integer)) and n_samples >= 1):
            return False
        if model == "paper":
            if args[at["params"]].shape[0] < paper_layout.N_PARAMS:
                return False
            need = paper_layout.scratch_sizes(n_samples)
        else:
            need = physical_layout.scratch_sizes(n_samples, args[at["jp"]].shape[1])
        return args[i_work].shape[0] >= need[0] and args[i_iwork].shape[0] >= need[1]

    def score_all(*args):
        if len(args) != n_args:
            raise TypeError(f"{model} kernel: {len(args)} arguments, expected {n_args}")
        for i, name, dtype, rank in arrays:
            a = args[i]
            if a is checked[i]:
                continue
            # flags.carray: C-ordered, aligned and writeable
            if not (
                type(a) is ndarray
                and (a.dtype is dtype or a.dtype == dtype)
                and a.ndim == rank
                and a.flags.carray
            ):
                raise TypeError(
                    f"{model} kernel: argument {name} must be a writeable, aligned, "
                    f"C-ordered {dtype} array of rank {rank}"
                )
            checked[i] = a
        if not sizes_ok(args):
            raise ValueError(
                f"{model} kernel: n_samples must be >= 1 and work, iwork (and paper's params) "
                "at least as large as score_batch makes them"
            )
        fn(*args)

    return score_all


def _numba_signature(model: str) -> str:
    kinds = {F8: "f8", B1: "b1", I8: "i8"}
    args = []
    for _, dtype, rank in SIGNATURES[model]:
        dims = "" if rank == 0 else "[" + ", ".join([":"] * (rank - 1) + ["::1"]) + "]"
        args.append(kinds[dtype] + dims)
    return f"void({', '.join(args)})"


def build(model: str, path: Path) -> str | None:
    """Compile ``model``'s kernel into the extension module ``path``; None on success,
    else the reason it failed (nothing is then left at ``path``). One build at a time in a
    process (pycc's scratch is found through ``tempfile.tempdir``, which this sets)."""
    with _BUILDING:
        if path.exists():  # built by another thread meanwhile
            return None
        return _build(model, path)


#: A build's scratch folder older than this [s] is left by a killed process.
STALE_BUILD_S = 3600.0


def _remove_stale_builds(folder: Path) -> None:
    """Remove the scratch folders (``.build-*``) that killed builds left in ``folder``
    (a running build's is younger than :data:`STALE_BUILD_S`)."""
    now = time.time()
    for stale in folder.glob(".build-*"):
        try:
            if now - stale.stat().st_mtime > STALE_BUILD_S:
                shutil.rmtree(stale, ignore_errors=True)
        except OSError:
            pass


def _build(model: str, path: Path) -> str | None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_builds(path.parent)
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=path.parent))
    except OSError as exc:
        return f"cannot write the cache folder {path.parent} ({exc.strerror or exc})"
    before = tempfile.tempdir
    try:
        tempfile.tempdir = str(tmp)  # pycc's own scratch too, removed below whatever happens
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pycc's pending deprecation
            from numba import types
            from numba.pycc import CC

            kernel = importlib.import_module(f"gaitplan.kernels.{model}")
            names = ", ".join(name for name, _, _ in SIGNATURES[model])
            ptr = types.voidptr
            namespace = {
                "_score_all": kernel._score_all,
                "_save": types.ExternalFunction("PyEval_SaveThread", ptr()),
                "_restore": types.ExternalFunction("PyEval_RestoreThread", types.void(ptr)),
            }
            # The exported function calls the dispatcher, which compiles _score_all with its
            # own options (no reference counting, numpy's error model), with the GIL released
            # (as the JIT's nogil=True): the loop touches no Python object, and it raises
            # nothing given scratch of score_batch's sizes (an error would return past
            # _restore, without the GIL), which _checked requires before each call.
            exec(f"def score_all({names}):\n    state = _save()\n    _score_all({names})\n"
                 "    _restore(state)\n", namespace)  # fmt: skip
            cc = CC(module_name(model))
            cc.output_dir = str(tmp)
            cc.verbose = False
            if cpu_key() != "generic":
                cc.target_cpu = "host"
            cc.export("score_all", _numba_signature(model))(namespace["score_all"])
            cc.compile()
        built = tmp / path.name
        if not built.exists():
            return f"pycc wrote no {path.name}"
        os.replace(built, path)
    except Exception as exc:  # any failure of the build means the JIT runs instead
        return f"{type(exc).__name__}: {exc}".strip()[:300]
    finally:
        tempfile.tempdir = before
        shutil.rmtree(tmp, ignore_errors=True)
    _prune(model, keep=path.parent)
    return None


def compiler_stamp() -> str:
    """The C compiler a build calls (``CC``, else Python's own ``CC``), with its file's
    modification time, or "missing" where it is not on the PATH: a build that failed is
    tried again once this changes (a compiler installed or updated since)."""
    cc = (os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc").split()[0]
    found = shutil.which(cc)
    if found is None:
        return f"{cc} missing"
    try:
        return f"{found} {os.stat(found).st_mtime_ns}"
    except OSError:
        return f"{found} unreadable"


_COMPILER = "compiler: "


def _failed_with_this_compiler(failed: Path) -> bool:
    """True where ``failed`` records a build that failed with the compiler there is now."""
    try:
        lines = failed.read_text().splitlines()
    except OSError:
        return False
    return f"{_COMPILER}{compiler_stamp()}" in lines


def _record_failure(failed: Path, reason: str) -> None:
    """Keep why the build failed, and with which compiler (:func:`compiler_stamp`)."""
    try:
        failed.parent.mkdir(parents=True, exist_ok=True)
        tmp = failed.with_name(f".failed-{os.getpid()}")
        tmp.write_text(f"{reason}\n{_COMPILER}{compiler_stamp()}\n")
        os.replace(tmp, failed)
    except OSError:
        pass


def _prune(model: str, keep: Path) -> None:
    """Remove the folders of this kernel's earlier builds for this CPU (other digests, and
    those named without a CPU key); the modules of other CPUs sharing the cache stay."""
    mine = f"{model}-{cpu_key()}-"
    for old in keep.parent.glob(f"{model}-*"):
        legacy = old.name.count("-") == 1  # named before the CPU key was
        if old != keep and (legacy or old.name.startswith(mine)) and old.is_dir():
            shutil.rmtree(old, ignore_errors=True)
