#!/usr/bin/env python3
"""Speed of gaitplan, measured in one run (ratios are only meaningful within a run).

Times, on the same time grid (the default, which meets the 0.1 % MSR
convergence criterion):

* one candidate on the fast path, as the optimiser scores it (batched over
  ``--batch`` candidates; per-candidate median), and alone;
* one candidate on the per-sample Pinocchio reference path;
* the whole main job (``scripts/run_opt.py`` with its defaults, in a fresh
  process, writing to a temporary folder).

``--json`` prints one JSON object with at least candidate_ms,
reference_candidate_ms, speedup and main_job_s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitplan.scoring.problem import ModelOptions, Problem


def _median_ms(fn, repeat: int, per: int = 1) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) / per)
    return statistics.median(times) * 1e3


def bench_candidates(batch: int, repeat: int) -> dict:
    fast = Problem()
    ref = Problem(fast.robot, options=ModelOptions(kinematics="reference"))
    rng = np.random.default_rng(0)
    S = rng.uniform(0.1, 0.5, batch)
    z = rng.uniform(0.55, 0.75, batch)
    V = 0.8
    # Same candidates, same time grid: the two paths must agree.
    a = fast.score(V, S[:3], z[:3]).msr
    b = ref.score(V, S[:3], z[:3]).msr
    agreement = float(np.max(np.abs(a - b) / b))
    batched = _median_ms(lambda: fast.score(V, S, z), repeat, per=batch)
    single = _median_ms(lambda: fast.score(V, S[:1], z[:1]), repeat)
    reference = _median_ms(lambda: ref.score(V, S[:1], z[:1]), max(3, repeat // 5))
    n = fast.evaluate(V, S[0], z[0]).t.size
    return {
        "samples_per_step": int(n),
        "batch": batch,
        "candidate_ms": batched,
        "single_candidate_ms": single,
        "reference_candidate_ms": reference,
        "speedup": reference / batched,
        "speedup_single": reference / single,
        "fast_vs_reference_max_rel_msr_diff": agreement,
    }


def bench_talos(batch: int, repeat: int) -> dict:
    """Per-candidate time on Talos (example-robot-data), batched, and its MSR agreement
    with the per-sample reference path on the same time grid."""
    from gaitplan.robot.descriptions import builtin_robots

    fast = builtin_robots()["talos"].problem()
    ref = fast.with_options(kinematics="reference")
    _, hi = fast.com_height_range()
    rng = np.random.default_rng(0)
    S = rng.uniform(0.1, 0.4, batch)
    z = rng.uniform(hi - 0.2, hi - 0.05, batch)
    a, b = fast.score(0.5, S[:2], z[:2]).msr, ref.score(0.5, S[:2], z[:2]).msr
    return {
        "talos_candidate_ms": _median_ms(lambda: fast.score(0.5, S, z), repeat, per=batch),
        "talos_fast_vs_reference_max_rel_msr_diff": float(np.max(np.abs(a - b) / b)),
    }


def bench_main_job() -> float:
    script = Path(__file__).with_name("run_opt.py")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, str(script), "--out", tmp, "--quiet"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        return time.perf_counter() - t0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--batch", type=int, default=40, help="candidates per batched call")
    p.add_argument("--repeat", type=int, default=30, help="timed repetitions")
    p.add_argument("--no-main-job", action="store_true", help="skip timing the main job")
    args = p.parse_args(argv)
    out = bench_candidates(args.batch, args.repeat)
    out.update(bench_talos(args.batch, args.repeat))
    if not args.no_main_job:
        out["main_job_s"] = bench_main_job()
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"time grid: {out['samples_per_step']} samples per step")
        print(
            f"fast path, batched x{out['batch']}: {out['candidate_ms']:.3f} ms per candidate "
            f"(alone: {out['single_candidate_ms']:.3f} ms)"
        )
        print(f"reference path (per-sample Pinocchio): {out['reference_candidate_ms']:.2f} ms")
        print(
            f"speedup: {out['speedup']:.0f}x batched, {out['speedup_single']:.1f}x alone "
            f"(MSR agree to {out['fast_vs_reference_max_rel_msr_diff']:.1e})"
        )
        print(
            f"Talos: {out['talos_candidate_ms']:.3f} ms per candidate (MSR agree with the "
            f"reference to {out['talos_fast_vs_reference_max_rel_msr_diff']:.1e})"
        )
        if "main_job_s" in out:
            print(f"main job (scripts/run_opt.py, defaults): {out['main_job_s']:.2f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
