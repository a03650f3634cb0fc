"""Step responses: the co-simulated PID against the linear prediction of the same step.

:func:`linear_step` predicts the normalised response of a step scenario
(:func:`cosim.linear_compare.scenarios.step_scenario`) with
:func:`cosim.linear_compare.sampled_loop.simulate_sampled_loop`;
:func:`cosim_step` co-simulates it; :func:`compare_step` does both, also with
the thrust limits lifted and without the quadratic damping, to tell the
sources of a difference apart.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from cosim.linear_compare.sampled_loop import simulate_sampled_loop
from cosim.linear_compare.scenarios import (
    TIME_TOLERANCE,
    StepReference,
    step_scenario,
    with_thrust_limits,
    without_quadratic_damping,
)
from cosim.runner import build_system, scenario_gains
from cosim.scenario import Scenario
from satsta.channels import channel_params
from satsta.loop_analysis import law_loop
from satsta.vehicle import load_vehicle

__all__ = ["LARGE_STEP", "SMALL_STEP", "SMALL_YAW_STEP", "StepComparison", "StepRun",
           "compare_step", "cosim_step", "linear_step"]

#: Step sizes: small (linear) and large (thrust-limited) depth steps, m; a small yaw step, rad.
SMALL_STEP, LARGE_STEP, SMALL_YAW_STEP = 0.02, 2.0, 0.05


@dataclass(frozen=True, eq=False)
class StepRun:
    """A step response, normalised: y = (η_j − η_j(t_step)) / size against t − t_step.

    Attributes
    ----------
    label : str
        What was run.
    t, y : ndarray
        Time since the step (s) and the normalised response.
    overshoot, settling_time, rise_time : float
        ``control.step_info`` of (t, y) with the final value 1 (percent, s, s).
    thrust_peak : float
        Largest |thruster force| after the step, N (NaN for a linear prediction).
    thrust_limit : float
        The thrusters' smallest |limit|, N (NaN for a linear prediction).
    """

    label: str
    t: np.ndarray
    y: np.ndarray
    overshoot: float
    settling_time: float
    rise_time: float
    thrust_peak: float = math.nan
    thrust_limit: float = math.nan

    @property
    def saturated(self) -> bool:
        """Some thruster reached its limit (to 0.1 %)."""
        return bool(self.thrust_peak >= 0.999 * self.thrust_limit)


def _step_info(label: str, t: np.ndarray, y: np.ndarray, **extra: float) -> StepRun:
    info = control.step_info(y, T=t, yfinal=1.0)
    return StepRun(label, t, y, float(info["Overshoot"]), float(info["SettlingTime"]),
                   float(info["RiseTime"]), **extra)


def cosim_step(s: Scenario, law: str = "pid") -> StepRun:
    """Co-simulate step scenario ``s`` (:func:`step_scenario`) and normalise its response."""
    ref: StepReference = s.trajectory
    j = ref.dof
    n_thr = len(s.plant_vehicle.thrusters)
    record = [f"plant.eta[{j + 1}]"] + [f"plant.thrust[{i}]" for i in range(1, n_thr + 1)]
    res = build_system(s, law, record=record).run(s.duration)
    after = res.t >= ref.t_step - TIME_TOLERANCE
    t = res.t[after] - ref.t_step
    eta = res[record[0]][after]
    thrust = np.column_stack([res[n] for n in record[1:]])[after]
    limit = min(min(-th.f_min, th.f_max) for th in s.plant_vehicle.thrusters)
    return _step_info(f"co-simulation ({law})", t, (eta - eta[0]) / ref.size,
                      thrust_peak=float(np.abs(thrust).max()), thrust_limit=float(limit))


def linear_step(s: Scenario, delay: bool = False) -> StepRun:
    """The linear prediction of step scenario ``s``: the designed PID on the decoupled channel."""
    ref: StepReference = s.trajectory
    gains = scenario_gains(s)["pid"]
    channel = channel_params(s.plant_vehicle, ref.dof)
    t = np.arange(round((s.duration - ref.t_step) / s.communication_step) + 1) \
        * s.communication_step
    y = simulate_sampled_loop(channel, gains, t, s.period, reference=lambda _t: 1.0,
                              delay=delay)
    return _step_info("linear prediction" + (" (with delay)" if delay else ""), t, y)


@dataclass(frozen=True, eq=False)
class StepComparison:
    """Linear prediction and co-simulations of one depth (or yaw) step.

    ``runs`` maps a label to its :class:`StepRun`; ``linear`` is the prediction
    and ``law_loop`` the analysis of :func:`satsta.loop_analysis.law_loop` (discrete,
    without the delay) of the same loop, at the controller's samples.
    """

    size: float
    dof: str
    linear: StepRun
    runs: dict[str, StepRun]
    law_loop: Any


def compare_step(size: float, dof: str = "z", *, vehicle: str = "leonard",
                 variants: Sequence[str] = ("preset",), **options: Any) -> StepComparison:
    """Step ``dof`` by ``size`` in co-simulation and compare with the linear prediction.

    ``variants``: ``"preset"`` (the plant as is), ``"no-limits"`` (thrust limits
    lifted, :data:`NO_LIMIT`) and ``"no-limits-linear-damping"`` (also without the
    quadratic damping of ``dof``).
    """
    v = load_vehicle(vehicle)
    plants = {
        "preset": v,
        "no-limits": with_thrust_limits(v),
        "no-limits-linear-damping": without_quadratic_damping(with_thrust_limits(v), dof),
    }
    runs = {}
    for name in variants:
        s = step_scenario(size, dof, vehicle=v, plant_vehicle=plants[name], **options)
        runs[name] = cosim_step(s)
    s = step_scenario(size, dof, vehicle=v, **options)
    loop = law_loop(v, scenario_gains(s)["pid"], dof, delay=False)
    return StepComparison(size, dof, linear_step(s), runs, loop)
