"""Frequency responses: the disturbance-to-error gain, co-simulated and predicted.

A disturbance scenario (:func:`cosim.linear_compare.scenarios.disturbance_scenario`)
holds the operating point against A sin(ωt). After the transients have died
out the steady-state tracking error is fitted with a sinusoid at ω over whole
periods (:func:`fit_sinusoid`); its amplitude over A is the measured
disturbance-to-error gain (:func:`measure_gain`). The prediction is
:func:`cosim.linear_compare.sampled_loop.predicted_gain`; the aliases of the
sampled loop and the 10 ms hold of the disturbance are neglected: below 0.1 %
here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from cosim.linear_compare.sampled_loop import pid_loops, predicted_gain, simulate_sampled_loop
from cosim.linear_compare.scenarios import TIME_TOLERANCE, disturbance_scenario
from cosim.runner import build_system, scenario_gains
from satsta.channels import channel_params
from satsta.conventions import dof_index
from satsta.laws import PidGains
from satsta.vehicle import Vehicle, load_vehicle

__all__ = ["DEFAULT_AMPLITUDES", "DEFAULT_OMEGAS", "FrequencyComparison", "compare_frequency",
           "fit_sinusoid", "linear_gain", "measure_gain"]

#: Disturbance amplitudes of the frequency-response runs, N (heave) and N m (yaw):
#: small enough that the thrusters do not saturate and the quadratic damping
#: changes the damping by about 1 % at the largest error (see the report).
DEFAULT_AMPLITUDES = {"z": 2.0, "psi": 0.1}
#: Frequencies of the frequency-response runs, rad/s.
DEFAULT_OMEGAS = (0.2, 0.5, 1.0, 2.0, 4.0, 8.0)


def fit_sinusoid(t: np.ndarray, y: np.ndarray, omega: float) -> complex:
    """Least-squares fit y ≈ c + Re(X e^{jωt}); returns the phasor X (amplitude |X|)."""
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(coef[0], coef[1])


def _window(omega: float, settle: float, min_window: float) -> tuple[float, float]:
    period = 2.0 * math.pi / omega
    periods = max(2, math.ceil(min_window / period))
    return settle, settle + periods * period


def _whole_periods(t: float, period: float) -> float:
    """The first multiple of ``period`` at or after ``t`` (a run must end on a sample)."""
    return round(math.ceil(t / period - 1e-9) * period, 9)


def measure_gain(
    dof: str,
    omega: float,
    amplitude: float,
    law: str = "pid",
    *,
    settle: float = 20.0,
    min_window: float = 10.0,
    vehicle: str = "leonard",
    **options: Any,
) -> tuple[complex, float]:
    """Co-simulated disturbance-to-error response of ``law`` at ``omega``.

    Returns
    -------
    (complex, float)
        The error phasor over the disturbance amplitude (e = ηd − η) and the
        largest |thruster force| in the measurement window, N.
    """
    t0, t1 = _window(omega, settle, min_window)
    v = load_vehicle(vehicle) if isinstance(vehicle, str) else vehicle
    s = disturbance_scenario(dof, omega, amplitude, _whole_periods(t1, v.control_period),
                             vehicle=v, law=law, **options)
    j = dof_index(dof)
    n_thr = len(s.plant_vehicle.thrusters)
    record = ([f"plant.eta[{j + 1}]", f"ref.eta_d[{j + 1}]"]
              + [f"plant.thrust[{i}]" for i in range(1, n_thr + 1)])
    res = build_system(s, law, record=record).run(s.duration)
    window = (res.t >= t0 - TIME_TOLERANCE) & (res.t <= t1 + TIME_TOLERANCE)
    err = res[record[1]][window] - res[record[0]][window]
    thrust = np.column_stack([res[n] for n in record[2:]])[window]
    return fit_sinusoid(res.t[window], err, omega) / amplitude, float(np.abs(thrust).max())


def linear_gain(dof: str, omega: float, *, vehicle: str = "leonard", settle: float = 20.0,
                min_window: float = 10.0, delay: bool = False) -> complex:
    """The same measurement as :func:`measure_gain` on :func:`simulate_sampled_loop`."""
    v = load_vehicle(vehicle)
    s = disturbance_scenario(dof, omega, 1.0, 1.0, vehicle=v)
    gains = scenario_gains(s)["pid"]
    t0, t1 = _window(omega, settle, min_window)
    t = np.arange(math.ceil(t1 / 0.01) + 1) * 0.01
    z = simulate_sampled_loop(channel_params(v, dof), gains, t, v.control_period,
                              disturbance=lambda tt: math.sin(omega * tt), delay=delay)
    window = (t >= t0 - TIME_TOLERANCE) & (t <= t1 + TIME_TOLERANCE)
    return fit_sinusoid(t[window], -z[window], omega)


@dataclass(frozen=True, eq=False)
class FrequencyComparison:
    """Measured and predicted disturbance-to-error gains of one channel.

    Attributes
    ----------
    dof : str
        ``"z"`` or ``"psi"``.
    amplitude : float
        Disturbance amplitude, N or N m.
    omegas : ndarray
        rad/s.
    measured : dict
        Law → |e|/A at each ω (co-simulation).
    thrust_peak : dict
        Law → largest |thruster force| at each ω, N.
    predicted : ndarray
        |G S| of the sampled loop without the delay (as the co-simulation runs).
    predicted_delay, predicted_continuous : ndarray
        With the one-sample delay; and of the continuous loop.
    linear_simulation : ndarray
        The measurement repeated on :func:`simulate_sampled_loop` (PID).
    vehicle : Vehicle
        The vehicle (plant and controller model).
    gains : PidGains
        The designed PID.
    loops : dict
        :func:`pid_loops` of the designed PID.
    """

    dof: str
    amplitude: float
    omegas: np.ndarray
    measured: dict[str, np.ndarray]
    thrust_peak: dict[str, np.ndarray]
    predicted: np.ndarray
    predicted_delay: np.ndarray
    predicted_continuous: np.ndarray
    linear_simulation: np.ndarray
    vehicle: Vehicle
    gains: PidGains
    loops: dict[str, control.LTI]

    def predicted_curve(self, omegas: np.ndarray, which: str = "sampled") -> np.ndarray:
        """|G S| at ``omegas`` for one of :attr:`loops`."""
        return predicted_gain(self.vehicle, self.gains, self.dof, omegas,
                              loop=self.loops[which])

    def relative_error(self, law: str = "pid") -> np.ndarray:
        """measured / predicted − 1 at each ω."""
        return self.measured[law] / self.predicted - 1.0


def compare_frequency(
    dof: str,
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    amplitude: float | None = None,
    laws: Sequence[str] = ("pid",),
    *,
    vehicle: str = "leonard",
    progress: Callable[[str], None] | None = None,
    **options: Any,
) -> FrequencyComparison:
    """Measure |e|/A of ``laws`` at ``omegas`` and predict it for the designed PID."""
    v = load_vehicle(vehicle)
    amp = DEFAULT_AMPLITUDES[dof] if amplitude is None else float(amplitude)
    w = np.asarray(omegas, dtype=float)
    measured, peaks = {}, {}
    for law in laws:
        gains, thrust = [], []
        for x in w:
            g, f = measure_gain(dof, x, amp, law, vehicle=vehicle, **options)
            gains.append(abs(g))
            thrust.append(f)
            if progress is not None:
                progress(f"{dof} {law} {x:g} rad/s")
        measured[law], peaks[law] = np.array(gains), np.array(thrust)
    s = disturbance_scenario(dof, 1.0, amp, 1.0, vehicle=v)
    pid = scenario_gains(s)["pid"]
    loops = pid_loops(v, pid, dof)
    return FrequencyComparison(
        dof=dof,
        amplitude=amp,
        omegas=w,
        measured=measured,
        thrust_peak=peaks,
        predicted=predicted_gain(v, pid, dof, w, loop=loops["sampled"]),
        predicted_delay=predicted_gain(v, pid, dof, w, loop=loops["delay"]),
        predicted_continuous=predicted_gain(v, pid, dof, w, loop=loops["continuous"]),
        linear_simulation=np.array([abs(linear_gain(dof, x, vehicle=vehicle)) for x in w]),
        vehicle=v,
        gains=pid,
        loops=loops,
    )
