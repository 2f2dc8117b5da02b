"""The registry of COM/ZMP patterns, by the name used on the command line (``--method``)."""

from __future__ import annotations

from gaitplan.exceptions import ParameterError
from gaitplan.model.natural import Natural1Pattern, Natural2Pattern
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import GaitBatch, StepPattern
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern

#: name -> pattern class; every class implements :class:`~gaitplan.model.pattern.StepPattern`.
METHODS: dict[str, type[StepPattern]] = {
    cls.name: cls for cls in (ProposedPattern, FixedZMPPattern, Natural1Pattern, Natural2Pattern)
}


def make_pattern(method: str, gait: GaitParams | GaitBatch, foot: FootParams) -> StepPattern:
    """The pattern called ``method`` for ``gait`` (one gait or a batch)."""
    try:
        cls = METHODS[method]
    except KeyError:
        raise ParameterError("method", method, " or ".join(map(repr, METHODS))) from None
    return cls(gait, foot)
