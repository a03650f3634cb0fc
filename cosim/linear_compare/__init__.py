"""The linear PID design held against the co-simulation: the computations.

Three comparisons, each between :mod:`satsta.linear` / :mod:`satsta.pid_design`
and the FMUs of the co-simulation:

- the FMU-derived linearisation (:mod:`cosim.linearize`) against the analytic one;
- step responses (:mod:`cosim.linear_compare.steps`): the co-simulated PID
  against the linear prediction (:mod:`cosim.linear_compare.sampled_loop`),
  small and large depth steps, with and without thrust limits;
- frequency responses (:mod:`cosim.linear_compare.frequency`): the measured
  disturbance-to-error gain of the four laws against the PID's predicted |G S|.

The scenarios they co-simulate are in :mod:`cosim.linear_compare.scenarios`;
their figures, tables and files in :mod:`cosim.report.linear_compare`
(``satsta compare-linear``).
"""

from cosim.linear_compare.frequency import (
    DEFAULT_AMPLITUDES,
    DEFAULT_OMEGAS,
    FrequencyComparison,
    compare_frequency,
    fit_sinusoid,
    linear_gain,
    measure_gain,
)
from cosim.linear_compare.sampled_loop import pid_loops, predicted_gain, simulate_sampled_loop
from cosim.linear_compare.scenarios import (
    CHANNELS,
    NO_LIMIT,
    SineDisturbance,
    StepReference,
    disturbance_scenario,
    hover_scenario,
    step_scenario,
    with_thrust_limits,
    without_quadratic_damping,
)
from cosim.linear_compare.steps import (
    LARGE_STEP,
    SMALL_STEP,
    SMALL_YAW_STEP,
    StepComparison,
    StepRun,
    compare_step,
    cosim_step,
    linear_step,
)

__all__ = [
    "CHANNELS",
    "DEFAULT_AMPLITUDES",
    "DEFAULT_OMEGAS",
    "LARGE_STEP",
    "NO_LIMIT",
    "SMALL_STEP",
    "SMALL_YAW_STEP",
    "FrequencyComparison",
    "SineDisturbance",
    "StepComparison",
    "StepReference",
    "StepRun",
    "compare_frequency",
    "compare_step",
    "cosim_step",
    "disturbance_scenario",
    "fit_sinusoid",
    "hover_scenario",
    "linear_gain",
    "linear_step",
    "measure_gain",
    "pid_loops",
    "predicted_gain",
    "simulate_sampled_loop",
    "step_scenario",
    "with_thrust_limits",
    "without_quadratic_damping",
]
