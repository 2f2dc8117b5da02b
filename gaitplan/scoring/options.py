"""The model's named options (docs/model.md, "Options")."""

from __future__ import annotations

from dataclasses import dataclass

from gaitplan.exceptions import ParameterError
from gaitplan.model.forces import FORCE_CONVENTIONS
from gaitplan.model.methods import METHODS
from gaitplan.scoring.energy import COEFFICIENTS

#: Choices of ``ModelOptions.kinematics``.
KINEMATICS = ("fast", "reference")
#: Choices of ``ModelOptions.model``: the paper's model (sections 1-11), or the physical
#: model (docs/model.md, "Physical model": rigid-body dynamics, drive losses, limits).
MODELS = ("physical", "paper")
#: Most uniform samples a step may have: a saved result holds at most
#: ``gaitplan.scoring.resultfile.MAX_SAMPLES`` (200,000), the phase boundaries included,
#: and an evaluation needs some kB per sample (1e8 samples exhausted 23 GB).
MAX_SAMPLES_PER_STEP = 100_000


@dataclass(frozen=True)
class ModelOptions:
    """The named choices of the model (docs/model.md, "Options"; defaults as decided there).

    Attributes:
        model: "physical" (default: legs' masses, drive losses, actuator and joint
            limits; docs/model.md, "Physical model") or "paper" (the paper's model
            exactly: massless legs, section 8's motor energy, four constraints).
        method: Pattern: "proposed", "fixed", "natural1" or "natural2".
        force_convention: "physical" F = m (xdd, ydd, g) or "as_printed" m (-xdd, -ydd, g).
        coefficients: Energy coefficients "consistent" or "as_printed"
            (docs/model.md, "Energy and MSR").
        regeneration: True: signed energy; False: negative joint power counts as zero.
        n_samples: Uniform samples per step (phase boundaries are added, twice each), 8 to
            :data:`MAX_SAMPLES_PER_STEP`.
        kinematics: "fast" (closed form where the leg allows it) or "reference" (Pinocchio).
    """

    method: str = "proposed"
    force_convention: str = "physical"
    coefficients: str = "consistent"
    regeneration: bool = True
    n_samples: int = 64
    kinematics: str = "fast"
    model: str = "physical"

    def __post_init__(self) -> None:
        choices = {
            "model": MODELS,
            "method": tuple(METHODS),
            "force_convention": FORCE_CONVENTIONS,
            "coefficients": COEFFICIENTS,
            "kinematics": KINEMATICS,
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ParameterError(name, getattr(self, name), " or ".join(map(repr, allowed)))
        if not isinstance(self.regeneration, bool):
            raise ParameterError("regeneration", self.regeneration, "True or False")
        if int(self.n_samples) != self.n_samples or not 8 <= self.n_samples <= MAX_SAMPLES_PER_STEP:
            raise ParameterError(
                "n_samples", self.n_samples, f"an integer in [8, {MAX_SAMPLES_PER_STEP}]"
            )
        if self.model == "physical":
            for name in ("force_convention", "coefficients"):
                if getattr(self, name) == "as_printed":
                    raise ParameterError(
                        name,
                        "as_printed",
                        '"physical"/"consistent" under model="physical" '
                        '(the paper\'s printed reading needs model="paper")',
                    )
