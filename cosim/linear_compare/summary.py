"""Every comparison of one vehicle at once: what ``satsta compare-linear`` reports."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from cosim.linear_compare.frequency import DEFAULT_OMEGAS, FrequencyComparison, compare_frequency
from cosim.linear_compare.scenarios import CHANNELS
from cosim.linear_compare.steps import (
    LARGE_STEP,
    SMALL_STEP,
    SMALL_YAW_STEP,
    StepComparison,
    compare_step,
)
from cosim.linearize import fmu_linearize, model_channel
from satsta.channels import channel_params
from satsta.laws import LAW_NAMES
from satsta.vehicle import load_vehicle

__all__ = ["LINEARISATION_DEPTH", "CoefficientRow", "LinearComparison", "compare_all"]

#: Depth of the hover at which the FMU-derived and the analytic models are compared, m.
LINEARISATION_DEPTH = 0.5


@dataclass(frozen=True)
class CoefficientRow:
    """One channel coefficient, analytic (:func:`satsta.linear.channel_params`) and FMU-derived."""

    dof: str
    coefficient: str
    analytic: float
    fmu: float

    @property
    def relative(self) -> float:
        """fmu / analytic − 1."""
        return self.fmu / self.analytic - 1.0


@dataclass(frozen=True, eq=False)
class LinearComparison:
    """The three comparisons of one vehicle.

    Attributes
    ----------
    vehicle : str
        The vehicle's name.
    linearisation : list of CoefficientRow
        Inertia, damping and lag of each channel, with the thruster lag, at
        :data:`LINEARISATION_DEPTH`.
    steps : list of StepComparison
        A small and a large depth step (the large one also without thrust limits
        and quadratic damping) and a small yaw step.
    frequency : dict
        Channel to its :class:`FrequencyComparison`.
    """

    vehicle: str
    linearisation: list[CoefficientRow]
    steps: list[StepComparison]
    frequency: dict[str, FrequencyComparison]


def compare_all(
    vehicle: str = "leonard",
    laws: Sequence[str] = LAW_NAMES,
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    progress: Callable[[str], None] | None = None,
) -> LinearComparison:
    """Run the step and frequency comparisons of ``laws`` and the linearisation's.

    ``progress(label)`` is called after the steps and after each frequency run.
    """
    v = load_vehicle(vehicle)
    steps = [
        compare_step(SMALL_STEP, "z", vehicle=vehicle),
        compare_step(LARGE_STEP, "z", vehicle=vehicle,
                     variants=("preset", "no-limits", "no-limits-linear-damping")),
        compare_step(SMALL_YAW_STEP, "psi", vehicle=vehicle),
    ]
    if progress is not None:
        progress("steps")
    freq = {dof: compare_frequency(dof, omegas, laws=laws, vehicle=vehicle, progress=progress)
            for dof in CHANNELS}
    fmu_sys = fmu_linearize(v, LINEARISATION_DEPTH, 0.0, thruster_lag=True)
    rows = []
    for dof in CHANNELS:
        a, b = channel_params(v, dof), model_channel(fmu_sys, dof)
        rows += [CoefficientRow(dof, name, getattr(a, name), getattr(b, name))
                 for name in ("inertia", "damping", "time_constant")]
    return LinearComparison(v.name, rows, steps, freq)
