"""Where the energy goes: each term's and each joint kind's share of J* at an optimum.

The terms are those of the motor model (heat a tau^2, mechanical b tau qdot,
viscous c qdot^2; docs/model.md, "Energy"); a joint kind groups both legs'
joints of the same name.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitplan.studies.records import OptimumRecord


def term_shares(rec: OptimumRecord) -> dict[str, float]:
    """Each term's contribution to J* summed over the joints [-]."""
    return {t: float(np.sum(v)) for t, v in rec.msr_terms().items()}


def joint_groups(joint_names: Sequence[str]) -> list[str]:
    """Joint names without their leg prefix (both legs' joints of a kind grouped)."""
    out = []
    for n in joint_names:
        s = n
        for p in ("left_", "right_", "l_", "r_", "L", "R"):
            if s.startswith(p):
                s = s[len(p) :]
                break
        out.append(s)
    return out


def largest_contributions(rec: OptimumRecord, top: int = 3) -> list[tuple[str, str, float]]:
    """The (joint kind, term, J contribution) with the largest |contribution| at an optimum."""
    return _top(_grouped(rec), top)


def difference_contributions(
    a: OptimumRecord, b: OptimumRecord, top: int = 3
) -> list[tuple[str, str, float]]:
    """Where J(a) - J(b) comes from: the (joint kind, term, delta J) of largest |delta|."""
    ga, gb = _grouped(a), _grouped(b)
    return _top({k: ga[k] - gb.get(k, 0.0) for k in ga}, top)


def _grouped(rec: OptimumRecord) -> dict[tuple[str, str], float]:
    out: dict[tuple[str, str], float] = {}
    if not rec.feasible or not rec.joint_names:
        return out
    kinds = joint_groups(rec.joint_names)
    for t, v in rec.msr_terms().items():
        for kind, x in zip(kinds, v, strict=True):
            out[(kind, t)] = out.get((kind, t), 0.0) + float(x)
    return out


def _top(d: dict[tuple[str, str], float], top: int) -> list[tuple[str, str, float]]:
    items = sorted(d.items(), key=lambda kv: -abs(kv[1]))[:top]
    return [(k[0], k[1], v) for k, v in items]
