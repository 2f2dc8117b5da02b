#!/usr/bin/env python3
"""Speed of gaitplan, measured in one run (ratios are only meaningful within a run).

Times are medians over repetitions, on the same time grid (the default, which meets
the 0.1 % MSR convergence criterion; 72 samples a step). ``--json`` prints one JSON
object with these keys (README, "Tests and benchmarks", says what bounds each):

Paper model (``model="paper"``), the paper's robot, V = 0.8 m/s:

* ``candidate_ms``: one candidate on the fast path batched over ``--batch`` (40),
  as the optimiser scores it; ``single_candidate_ms``: one candidate alone.
* ``fair_loop_candidate_ms``: a fair per-sample Pinocchio loop (:func:`fair_loop`):
  given q from the closed form, per sample one ``computeJointJacobians``, per leg
  the 6x6 relative Jacobian, one 6x6 solve for qdot and tau = J^T [w F; 0]; then
  the motor power and its integral. Its MSR agrees with the fast path's to 1e-9
  (asserted, ``fair_loop_vs_fast_max_rel_msr_diff``).
* ``speedup``, ``speedup_single``: the fair loop's time over ``candidate_ms`` and
  over ``single_candidate_ms``.
* ``reference_candidate_ms``: the per-sample reference path (a Newton IK per
  sample, ``--kinematics reference``); ``speedup_vs_reference``.
* ``talos_candidate_ms``: Talos under the paper model, batched.
* ``compile_s``, ``cache_load_s``: the compiled scorer's first call in a fresh
  process with an empty cache (compiling: ahead of time where the toolchain allows,
  gaitplan/kernels/aot.py) and with the cache filled; ``aot``: whether that process
  loaded the ahead-of-time module; ``jit_cache_load_s``: the first call with numba's
  JIT instead (``GAITPLAN_AOT=0``), loading numba's disk cache;
  ``numpy_candidate_ms``, ``numpy_single_candidate_ms``: the numpy pipeline.

Physical model (the default), V = 0.5 m/s on Talos:

* ``physical_candidate_ms``: the paper's robot (massless legs), batched.
* ``physical_talos_candidate_ms``, ``physical_talos_single_candidate_ms``: Talos
  (legs with mass), batched and alone.
* ``physical_talos_fair_loop_candidate_ms``: the physical fair per-sample loop
  (:func:`physical_fair_loop`): per sample ``pin.rnea`` and the soles' frame
  Jacobians, then the drive model; its MSR agrees with the fast path's to 1e-9
  (asserted, ``physical_talos_fair_loop_vs_fast_max_rel_msr_diff``).
* ``physical_talos_speedup``, ``physical_talos_speedup_single``: that loop's time
  over the batched and over the lone candidate.
* ``physical_talos_reference_candidate_ms``: one Talos candidate on the per-sample
  reference of the dynamics (``kinematics="reference"``: Newton on the whole-body COM,
  rnea and frame Jacobians per sample); ``physical_talos_speedup_vs_reference`` its
  time over the batched candidate; ``physical_talos_vs_reference_max_rel_msr_diff``
  their MSR agreement.

The keys above are measured on one thread (the fair loops run on one core, and the main
job's workers score on one each). On every thread the library takes by default
(:func:`gaitplan.kernels.threads`, the machine's cores; the batch split between them):

* ``threads``: how many; ``candidate_threads_ms`` (paper model, paper robot, V = 0.8 m/s)
  and ``physical_talos_candidate_threads_ms`` (Talos): a candidate of a batch of
  ``threads_batch`` (384, the optimiser's coarse grid), and ``threads_speedup``,
  ``physical_talos_threads_speedup``: the same batch on one thread over that, timed
  alternately.

The main job, each run a fresh process writing to a temporary folder, the median of
``--main-job-runs`` runs (default 3; the runs in ``<key>_runs``):

* ``main_job_s``: ``scripts/run_opt.py`` with its defaults (the physical model);
* ``main_job_paper_s``: ``scripts/run_opt.py --model paper``.

Design sweeps (``gaitplan sweep``, skipped with ``--no-sweep``): the ``sweep_*`` keys.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from gaitplan import kernels
from gaitplan.robot.kinematics import configuration
from gaitplan.scoring.energy import integrate, specific_resistance, supply_power
from gaitplan.scoring.problem import ModelOptions, Problem

#: Agreement of the fair loop's MSR with the fast path's that the bench asserts [-].
FAIR_LOOP_RTOL = 1e-9
#: Candidates of the threads keys' batch: the optimiser's coarse grid.
THREADS_BATCH = 384


def _median_ms(fn, repeat: int, per: int = 1) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) / per)
    return statistics.median(times) * 1e3


def fair_loop(problem: Problem, speed: float, step_length: float, com_height: float):
    """A function running the fair per-sample Pinocchio loop on one candidate; it returns MSR.

    The pattern's samples and the leg angles q come from the fast path's closed
    form (``problem.evaluate``), outside the timed function. Per sample: one
    ``computeJointJacobians``; per leg the sole's frame Jacobian, the 6x6
    Jacobian of the trunk COM relative to the sole, J = -X(c) J_sole, one 6x6
    solve for qdot and tau = J^T [w F; 0]. Then the supply power and its integral.
    """
    r = problem.evaluate(speed, step_length, com_height)
    robot, model = problem.robot, problem.robot.model
    data = model.createData()
    n = r.t.size
    zeros = np.zeros((n, 3))
    legs = []
    for leg, sole_vel, share in (
        (robot.legs["left"], r.left_sole_vel, r.w_support),
        (robot.legs["right"], r.right_sole_vel, 1.0 - r.w_support),
    ):
        cols = np.array([r.joint_names.index(j) for j in leg.joint_names])
        rhs_v = np.concatenate([r.com_vel - sole_vel, zeros], axis=1)  # (N, 6)
        rhs_f = np.concatenate([share[:, None] * r.force, zeros], axis=1)  # (N, 6)
        legs.append((leg.sole_frame, np.array(leg.v_idx), cols, rhs_v, rhs_f))
    leg_q = {leg.name: r.q[:, [r.joint_names.index(j) for j in leg.joint_names]]
             for leg in robot.legs.values()}  # fmt: skip
    q_full = configuration(robot, r.com, leg_q)
    skews = [pin.skew(c) for c in r.com]  # the trunk COM point, world axes
    coeffs, regeneration = problem.coeffs, problem.options.regeneration

    def run() -> float:
        qd = np.empty_like(r.q)
        tau = np.empty_like(r.q)
        for k in range(n):
            pin.computeJointJacobians(model, data, q_full[k])
            for frame, v_idx, cols, rhs_v, rhs_f in legs:
                J_sole = pin.getFrameJacobian(model, data, frame, pin.WORLD)[:, v_idx]
                J = -J_sole
                J[:3] += skews[k] @ J_sole[3:]
                qd[k, cols] = np.linalg.solve(J, rhs_v[k])
                tau[k, cols] = J.T @ rhs_f[k]
        energy = integrate(supply_power(tau, qd, coeffs, regeneration), r.t)
        return float(specific_resistance(energy, robot.mass, problem.gravity, step_length))

    return run


def physical_fair_loop(problem: Problem, speed: float, step_length: float, com_height: float):
    """A function running the fair per-sample Pinocchio loop of the physical model; it returns MSR.

    The whole-body motion (q, v, a of the free-flyer robot, Pinocchio's order) comes
    from the fast path's ``problem.evaluate``, outside the timed function, as the paper
    loop takes q from the closed form. Per sample: one ``pin.rnea(q, v, a)`` (the
    generalised forces; its base rows are the total ground wrench, which the soles share:
    all on the support sole in SSP, w and 1 - w about the COM in DSP), one
    ``computeJointJacobians`` (with the joint placements), and per sole its frame Jacobian
    (LOCAL_WORLD_ALIGNED) for tau = rnea[legs] - sum J^T f. Then the drive model (docs/model.md,
    "Physical model"), the bus and the integral, vectorised over the samples.
    """
    from gaitplan.model.pattern import SSP
    from gaitplan.scoring.drive import drive_state, step_energy

    r = problem.evaluate(speed, step_length, com_height)
    robot = problem.robot
    model = pin.Model(robot.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -problem.gravity, 0.0, 0.0, 0.0]))
    data = model.createData()
    idx_v = np.array([model.joints[model.getJointId(j)].idx_v for j in r.joint_names])
    soles = [(f, model.frames[f].parentJoint, model.frames[f].placement)
             for f in (robot.legs[n].sole_frame for n in ("left", "right"))]  # fmt: skip
    shares = np.where(r.phase == SSP, 1.0, r.w_support)
    q_full, v_full, a_full, com = r.q_full, r.v_full, r.a_full, r.com
    n = r.t.size
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    drive, bus, regeneration = problem.drive, problem.bus, problem.options.regeneration

    def run() -> float:
        tau = np.empty((n, idx_v.size))
        for k in range(n):
            gen = pin.rnea(model, data, q_full[k], v_full[k], a_full[k]).copy()
            pin.computeJointJacobians(model, data, q_full[k])  # and the joint placements
            root = data.oMi[1]
            f_w = root.rotation @ gen[:3]
            m_o = root.rotation @ gen[3:6] + np.cross(root.translation, f_w)
            n_com = m_o - np.cross(com[k], f_w)
            split = zip(soles, (shares[k], 1.0 - shares[k]), strict=True)
            for (frame, joint, placement), share in split:
                s_pos = (data.oMi[joint] * placement).translation
                f_g = share * f_w
                n_g = share * n_com + np.cross(com[k] - s_pos, f_g)
                J = pin.getFrameJacobian(model, data, frame, LWA)
                gen -= J.T @ np.concatenate([f_g, n_g])
            tau[k] = gen[idx_v]
        qd, qdd = v_full[:, idx_v], a_full[:, idx_v]
        power = drive_state(tau, qd, qdd, drive).power
        energy = step_energy(r.t, power, bus, regeneration)
        return float(specific_resistance(energy, robot.mass, problem.gravity, step_length))

    return run


def bench_candidates(batch: int, repeat: int) -> dict:
    fast = Problem(options=ModelOptions(model="paper"))
    ref = Problem(fast.robot, options=ModelOptions(kinematics="reference", model="paper"))
    rng = np.random.default_rng(0)
    S = rng.uniform(0.1, 0.5, batch)
    z = rng.uniform(0.55, 0.75, batch)
    V = 0.8
    # Same candidates, same time grid: the two paths must agree.
    a = fast.score(V, S[:3], z[:3]).msr
    b = ref.score(V, S[:3], z[:3]).msr
    agreement = float(np.max(np.abs(a - b) / b))
    loops = [fair_loop(fast, V, S[i], z[i]) for i in range(3)]
    fair = max(abs(loop() - m) / m for loop, m in zip(loops, a, strict=True))
    # and where qdot matters: motor friction, no regeneration
    lossy = fast.replace(motors=replace(fast.motors, F_v=1e-4)).with_options(regeneration=False)
    m_lossy = lossy.score(V, S[:3], z[:3]).msr
    fair = float(max(fair, *(abs(fair_loop(lossy, V, S[i], z[i])() - m_lossy[i]) / m_lossy[i]
                             for i in range(3))))  # fmt: skip
    if not fair <= FAIR_LOOP_RTOL:
        raise AssertionError(f"fair loop MSR differs from the fast path's by {fair:.1e}")
    batched = _median_ms(lambda: fast.score(V, S, z), repeat, per=batch)
    single = _median_ms(lambda: fast.score(V, S[:1], z[:1]), repeat)
    fair_ms = _median_ms(loops[0], max(3, repeat // 3))
    reference = _median_ms(lambda: ref.score(V, S[:1], z[:1]), max(3, repeat // 5))
    n = fast.evaluate(V, S[0], z[0]).t.size
    return {
        "samples_per_step": int(n),
        "batch": batch,
        "candidate_ms": batched,
        "single_candidate_ms": single,
        "fair_loop_candidate_ms": fair_ms,
        "reference_candidate_ms": reference,
        "speedup": fair_ms / batched,
        "speedup_single": fair_ms / single,
        "speedup_vs_reference": reference / batched,
        "fair_loop_vs_fast_max_rel_msr_diff": fair,
        "fast_vs_reference_max_rel_msr_diff": agreement,
    }


def bench_threads(repeat: int, batch: int = THREADS_BATCH) -> dict:
    """Batched scoring on every thread the library takes by default
    (:func:`gaitplan.kernels.threads`: the machine's cores; the batch split between them)
    against one thread, the same batch of ``batch`` candidates (the optimiser's coarse grid)
    timed alternately: what a library call of a batch costs a candidate, where the keys
    above are one core's (the fair loops run on one, and the main job's workers score on
    one each)."""
    from gaitplan.robot.descriptions import builtin_robots

    paper = Problem(options=ModelOptions(model="paper"))
    rng = np.random.default_rng(0)
    S, z = rng.uniform(0.1, 0.5, batch), rng.uniform(0.55, 0.75, batch)
    talos = builtin_robots()["talos"].problem()
    _, hi = talos.com_height_range()
    St, zt = rng.uniform(0.1, 0.4, batch), rng.uniform(hi - 0.2, hi - 0.05, batch)
    with kernels.limit_threads(1):
        one = talos.score(0.5, St, zt).msr
    many = talos.score(0.5, St, zt).msr
    if not np.array_equal(one, many, equal_nan=True):
        raise AssertionError("a batch on several threads scored otherwise than on one")

    def pair(score, reps: int) -> tuple[float, float]:
        def one_thread():
            with kernels.limit_threads(1):
                score()

        split, single = [], []
        for _ in range(reps + 1):  # the first pair warms up
            for f, times in ((score, split), (one_thread, single)):
                t0 = time.perf_counter()
                f()
                times.append((time.perf_counter() - t0) * 1e3 / batch)
        return statistics.median(split[1:]), statistics.median(single[1:])

    paper_ms, paper_one = pair(lambda: paper.score(0.8, S, z), repeat)
    talos_ms, talos_one = pair(lambda: talos.score(0.5, St, zt), max(3, repeat // 3))
    return {
        "threads": kernels.threads(),
        "threads_batch": batch,
        "candidate_threads_ms": paper_ms,
        "threads_speedup": paper_one / paper_ms,
        "physical_talos_candidate_threads_ms": talos_ms,
        "physical_talos_threads_speedup": talos_one / talos_ms,
    }


def bench_talos(batch: int, repeat: int) -> dict:
    """Per-candidate time on Talos (example-robot-data), batched, and its MSR agreement
    with the per-sample reference path on the same time grid."""
    from gaitplan.robot.descriptions import builtin_robots

    fast = builtin_robots()["talos"].problem(options=ModelOptions(model="paper"))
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


_FIRST_CALL = (
    "import sys\n"
    "from gaitplan.scoring import fused\n"
    "from gaitplan.scoring.problem import ModelOptions, Problem\n"
    "Problem(options=ModelOptions(model='paper')).score(0.4, [0.3], [0.7])\n"
    "print(fused.compile_seconds(), 'numba' not in sys.modules)\n"
)


def _first_fused_call(cache_dir: str | None, aot: bool = True) -> tuple[float, bool]:
    """Seconds of the first fused call in a fresh process (the kernels' cache in
    ``cache_dir``, else the default one; ``aot`` False: numba's JIT only), and whether it
    ran without importing numba (the ahead-of-time module)."""
    import os

    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    if not aot:
        env["GAITPLAN_AOT"] = "0"
    out = subprocess.run(
        [sys.executable, "-c", _FIRST_CALL], check=True, capture_output=True, text=True, env=env
    ).stdout
    seconds, without_numba = out.strip().splitlines()[-1].split()
    return float(seconds), without_numba == "True"


def bench_fused(batch: int, repeat: int) -> dict:
    """The compiled fused scorer (gaitplan/scoring/fused.py) against the numpy pipeline.

    ``compile_s``: the first fused call of a fresh process with an empty cache
    (compiling the kernel); ``cache_load_s``: the same with the cache filled (what
    every later process pays), ``aot`` whether it loaded the ahead-of-time module,
    ``jit_cache_load_s`` the same through numba's JIT; ``numpy_*``: the numpy pipeline
    on the same candidates.
    """
    from gaitplan import kernels
    from gaitplan.scoring.fused import fused_inputs, numpy_pipeline

    problem = Problem(options=ModelOptions(model="paper"))  # the fused scorer's model
    if not kernels.available() or fused_inputs(problem) is None:
        return {"fused": False}
    rng = np.random.default_rng(0)
    S = rng.uniform(0.1, 0.5, batch)
    z = rng.uniform(0.55, 0.75, batch)
    V = 0.8
    fast = problem.score(V, S, z).msr
    with numpy_pipeline():
        slow = problem.score(V, S, z).msr
        numpy_batched = _median_ms(lambda: problem.score(V, S, z), repeat, per=batch)
        numpy_single = _median_ms(lambda: problem.score(V, S[:1], z[:1]), repeat)
    with tempfile.TemporaryDirectory() as cache:
        compile_s, _ = _first_fused_call(cache)
    cache_load_s, aot = _first_fused_call(None)
    return {
        "fused": True,
        "compile_s": compile_s,
        "cache_load_s": cache_load_s,
        "aot": aot,
        "jit_cache_load_s": _first_fused_call(None, aot=False)[0],
        "numpy_candidate_ms": numpy_batched,
        "numpy_single_candidate_ms": numpy_single,
        "fused_vs_numpy_max_rel_msr_diff": float(np.nanmax(np.abs(fast - slow) / slow)),
    }


def bench_physical(batch: int, repeat: int) -> dict:
    """Per-candidate time under the physical model (whole-body dynamics, drives, limits),
    through its fused kernel (gaitplan/kernels/physical.py): the paper's robot (massless
    legs) batched, and Talos (legs with mass) batched and alone, against the physical fair
    per-sample Pinocchio loop (:func:`physical_fair_loop`, its MSR asserted equal to the
    fast path's to 1e-9) and the per-sample reference of the dynamics
    (``kinematics="reference"``: Newton IK, rnea and frame Jacobians per sample)."""
    from gaitplan.robot.descriptions import builtin_robots

    paper = Problem()
    rng = np.random.default_rng(0)
    S = rng.uniform(0.05, 0.2, batch)
    z = rng.uniform(0.8, 0.84, batch)
    talos = builtin_robots()["talos"].problem()
    ref = talos.with_options(kinematics="reference")
    _, hi = talos.com_height_range()
    St = rng.uniform(0.1, 0.4, batch)
    zt = rng.uniform(hi - 0.2, hi - 0.05, batch)
    V = 0.5
    a, b = talos.score(V, St[:2], zt[:2]).msr, ref.score(V, St[:2], zt[:2]).msr
    loops = [physical_fair_loop(talos, V, St[i], zt[i]) for i in range(2)]
    fair = float(max(abs(loop() - m) / m for loop, m in zip(loops, a, strict=True)))
    if not fair <= FAIR_LOOP_RTOL:
        raise AssertionError(f"physical fair loop MSR differs from the fast path's by {fair:.1e}")
    batched = _median_ms(lambda: talos.score(V, St, zt), max(3, repeat // 3), per=batch)
    single = _median_ms(lambda: talos.score(V, St[:1], zt[:1]), repeat)
    fair_ms = _median_ms(loops[0], max(3, repeat // 10))
    reference = _median_ms(lambda: ref.score(V, St[:1], zt[:1]), 1)
    return {
        "physical_candidate_ms": _median_ms(lambda: paper.score(0.4, S, z), repeat, per=batch),
        "physical_talos_candidate_ms": batched,
        "physical_talos_single_candidate_ms": single,
        "physical_talos_fair_loop_candidate_ms": fair_ms,
        "physical_talos_speedup": fair_ms / batched,
        "physical_talos_speedup_single": fair_ms / single,
        "physical_talos_fair_loop_vs_fast_max_rel_msr_diff": fair,
        "physical_talos_reference_candidate_ms": reference,
        "physical_talos_speedup_vs_reference": reference / batched,
        "physical_talos_vs_reference_max_rel_msr_diff": float(np.max(np.abs(a - b) / b)),
    }


def bench_main_job(model: str, runs: int) -> list[float]:
    """Wall times [s] of ``runs`` runs of the main job (``scripts/run_opt.py --model MODEL``,
    its other defaults), each a fresh process writing to a temporary folder."""
    script = Path(__file__).with_name("run_opt.py")
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, str(script), "--out", tmp, "--quiet", "--model", model],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            times.append(time.perf_counter() - t0)
    return times


# -- design sweeps (gaitplan sweep): Dask against the process pool ---------------------------

#: The small sweep timed: four gear ratios x three speeds, the default time grid.
SWEEP_DESIGN = 'speeds = [0.4, 0.8, 1.2]\n[vary]\n"motors.n" = [60, 80, 100, 150]\n'


def _task_overhead_ms(executor, n: int = 200) -> float:
    """Round trip of a no-op task submitted in bulk [ms a task]."""
    from concurrent.futures import wait

    wait([executor.submit(abs, 0) for _ in range(20)])  # warm up
    t0 = time.perf_counter()
    wait([executor.submit(abs, 0) for _ in range(n)])
    return (time.perf_counter() - t0) / n * 1e3


def bench_sweep(workers: int = 2) -> dict:
    """The same small design sweep on the process pool and on a Dask LocalCluster, both of
    ``workers`` on this machine: throughput [optimisations/s] on warm executors (each run
    twice, the second timed), the per-task overhead of a no-op task, and that overhead
    against the work of one task at the default batching."""
    from gaitplan.search.runner import run_jobs
    from gaitplan.sweeps.design import load_design
    from gaitplan.sweeps.executors import dask_executor, process_pool
    from gaitplan.sweeps.sweep import CONTEXT_KEY, RowJob, default_batch

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.toml"
        path.write_text(SWEEP_DESIGN)
        design = load_design(path)
    rows = design.rows()
    jobs = [RowJob(CONTEXT_KEY, r) for r in rows]
    problems = {CONTEXT_KEY: design.context}
    batch = default_batch(len(rows), workers)
    out: dict = {"sweep_rows": len(rows), "sweep_workers": workers, "sweep_batch": batch}
    msr = {}
    for name, factory in (("processes", process_pool), ("dask", dask_executor)):
        with factory(workers=workers, problems=[design.context]) as (executor, _):
            run_jobs(jobs, problems, executor, chunk_size=batch)  # warm: imports, robots
            t0 = time.perf_counter()
            results = run_jobs(jobs, problems, executor, chunk_size=batch)
            wall = time.perf_counter() - t0
            out[f"sweep_{name}_task_overhead_ms"] = _task_overhead_ms(executor)
        out[f"sweep_{name}_opt_per_s"] = len(rows) / wall
        out[f"sweep_{name}_opt_s"] = statistics.mean(r.seconds for r in results)
        msr[name] = np.array([r.msr for r in results])
    work_ms = batch * out["sweep_dask_opt_s"] * 1e3
    out["sweep_dask_overhead_pct"] = 100 * out["sweep_dask_task_overhead_ms"] / work_ms
    # Infeasible rows have no MSR (NaN): the executors must agree on which rows those are,
    # then on the MSR of the others (a JSON NaN would be no number at all).
    finite = np.isfinite(msr["processes"])
    if not np.array_equal(finite, np.isfinite(msr["dask"])):
        raise SystemExit("bench: the process pool and Dask disagree on which rows are feasible")
    diff = np.abs(msr["dask"][finite] - msr["processes"][finite])
    out["sweep_executors_max_abs_msr_diff"] = float(diff.max()) if diff.size else 0.0
    return out


def _print_sweep(out: dict) -> None:
    print(
        f"design sweep, {out['sweep_rows']} optimisations on {out['sweep_workers']} workers: "
        f"{out['sweep_processes_opt_per_s']:.2f}/s on the process pool, "
        f"{out['sweep_dask_opt_per_s']:.2f}/s on Dask (MSR agree to "
        f"{out['sweep_executors_max_abs_msr_diff']:.1e})"
    )
    print(
        f"  per-task overhead: {out['sweep_processes_task_overhead_ms']:.2f} ms pool, "
        f"{out['sweep_dask_task_overhead_ms']:.2f} ms Dask = {out['sweep_dask_overhead_pct']:.2f} %"
        f" of a task's work at the default batching ({out['sweep_batch']} rows a task)"
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--batch", type=int, default=40, help="candidates per batched call")
    p.add_argument("--repeat", type=int, default=30, help="timed repetitions")
    p.add_argument("--no-main-job", action="store_true", help="skip timing the main job")
    p.add_argument(
        "--main-job-runs", type=int, default=3, help="runs of each main job (the median is kept)"
    )
    p.add_argument("--no-sweep", action="store_true", help="skip the design-sweep executors")
    args = p.parse_args(argv)
    with kernels.limit_threads(1):  # the keys before bench_threads': one core, as the loops
        out = bench_candidates(args.batch, args.repeat)
        out.update(bench_talos(args.batch, args.repeat))
        out.update(bench_fused(args.batch, args.repeat))
        out.update(bench_physical(args.batch, args.repeat))
    out.update(bench_threads(args.repeat))
    if not args.no_main_job:
        for key, model in (("main_job_s", "physical"), ("main_job_paper_s", "paper")):
            runs = bench_main_job(model, args.main_job_runs)
            out[key] = statistics.median(runs)
            out[f"{key}_runs"] = runs
    if not args.no_sweep:
        out.update(bench_sweep())
    if args.json:
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print(f"time grid: {out['samples_per_step']} samples per step")
        print(
            f"fast path, batched x{out['batch']}: {out['candidate_ms']:.3f} ms per candidate "
            f"(alone: {out['single_candidate_ms']:.3f} ms)"
        )
        print(
            f"fair per-sample Pinocchio loop: {out['fair_loop_candidate_ms']:.2f} ms "
            f"(MSR agrees with the fast path to {out['fair_loop_vs_fast_max_rel_msr_diff']:.1e})"
        )
        print(
            f"speedup over the fair loop: {out['speedup']:.0f}x batched, "
            f"{out['speedup_single']:.1f}x alone"
        )
        print(
            f"reference path (Newton IK per sample): {out['reference_candidate_ms']:.2f} ms "
            f"(MSR agree to {out['fast_vs_reference_max_rel_msr_diff']:.1e})"
        )
        print(
            f"Talos: {out['talos_candidate_ms']:.3f} ms per candidate (MSR agree with the "
            f"reference to {out['talos_fast_vs_reference_max_rel_msr_diff']:.1e})"
        )
        if out["fused"]:
            print(
                f"fused kernel: compiled in {out['compile_s']:.1f} s (cache load "
                f"{out['cache_load_s']:.2f} s{', ahead of time' if out['aot'] else ''}; "
                f"numba's JIT {out['jit_cache_load_s']:.2f} s); "
                f"numpy pipeline {out['numpy_candidate_ms']:.3f} ms "
                f"batched, {out['numpy_single_candidate_ms']:.3f} ms alone"
            )
        print(
            f"physical model, batched: {out['physical_candidate_ms']:.3f} ms per candidate "
            f"(paper robot), {out['physical_talos_candidate_ms']:.3f} ms (Talos; MSR agrees with "
            f"the per-sample dynamics to {out['physical_talos_vs_reference_max_rel_msr_diff']:.1e})"
        )
        print(
            f"physical model, Talos alone: {out['physical_talos_single_candidate_ms']:.3f} ms; "
            f"fair per-sample Pinocchio loop {out['physical_talos_fair_loop_candidate_ms']:.1f} ms"
            f" (MSR agrees to {out['physical_talos_fair_loop_vs_fast_max_rel_msr_diff']:.1e}): "
            f"speedup {out['physical_talos_speedup']:.0f}x batched, "
            f"{out['physical_talos_speedup_single']:.0f}x alone"
        )
        print(
            f"batched x{out['threads_batch']} on {out['threads']} threads: "
            f"{out['candidate_threads_ms']:.3f} ms per candidate (paper model; "
            f"{out['threads_speedup']:.2f}x one thread), "
            f"{out['physical_talos_candidate_threads_ms']:.3f} ms (physical model, Talos; "
            f"{out['physical_talos_threads_speedup']:.2f}x)"
        )
        if "main_job_s" in out:
            print(
                f"main job (scripts/run_opt.py), median of {len(out['main_job_s_runs'])} runs: "
                f"{out['main_job_s']:.2f} s wall (physical, the default), "
                f"{out['main_job_paper_s']:.2f} s (--model paper)"
            )
        if "sweep_rows" in out:
            _print_sweep(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
