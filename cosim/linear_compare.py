"""The linear PID design held against the co-simulation (issue 6).

Three comparisons, each between :mod:`satsta.linear` / :mod:`satsta.pid_design`
and the FMUs of the co-simulation:

FMU-derived linearisation
-------------------------
:func:`fmu_linearize` obtains the model of :func:`satsta.linear.linearize` from
the AUVPlant FMU alone, by central finite differences of its response over one
communication step h (fmpy's FMI 2.0 calls; the FMU can get and set its state):

* State columns: for each of η, ν the FMU is reset and started at x0 ± δ e_i
  (parameters ``eta0``, ``nu0``), stepped once with the trim input, and η, ν
  (and, with the lag, the applied wrench ``tau`` = B f) are read: a column of
  the sampled transition matrix Φ.
* Input columns: from the operating point (saved with ``fmi2GetFMUstate`` and
  restored with ``fmi2SetFMUstate`` before each experiment) ``tau_cmd`` = ±δ e_j
  for one step gives Γ e_j. With the lag a second step with the trim input
  gives Φ Γ e_j, from which the wrench columns of Φ follow (the wrench part of
  Γ is (1 − e^{−h/T}) I, invertible).
* The continuous model: [[A, B], [0, 0]] = logm([[Φ, Γ], [0, I]]) / h, exact for
  a ZOH-sampled linear model; the FMU's RK4 at 1 ms adds errors of order
  (λ·1 ms)⁵, 10⁻¹² here.

The operating point is hover, level, at rest. Without the lag the thrusters get
time constant 0 (they follow the command) and supply the trim τ0 through
``tau_cmd``, exactly as in :func:`satsta.linear.operating_point`. With the lag
the FMU's thrusters start at f = 0 and have no start-force parameter, so the
trim comes from the external wrench ``w_ext`` = τ0 instead; w_ext enters ν̇ as
B f does and f enters the model affinely (ḟ = (f_cmd − f)/T, τ = B f), so the
Jacobian there is the Jacobian at the thruster trim. The lag states are the
applied wrench τ = B f, the states of the analytic lagged model.

Accuracy: the central difference of the quadratic damping −D_q|ν|ν at ν = 0 is
−D_q δ, not 0, so δ must be small; with δ = 1e-7 m (rad, m/s, rad/s) and 1e-3 N
(N m) the Leonard preset's channel coefficients agree with the analytic ones to
about 2e-6 (the yaw damping N_r = 0.35 N m s is the least accurate).

Step responses
--------------
:func:`step_scenario` builds a co-simulation scenario in which the vehicle
first holds its depth and heading (the PID's integral takes up the net
buoyancy, 9 N for Leonard) and then receives a reference *step* (η̇d = η̈d = 0,
so the PID's model feed-forward is zero and the loop is the one
:func:`satsta.loop_analysis.law_loop` analyses). :func:`linear_step` predicts the
normalised response with :func:`simulate_sampled_loop`, the decoupled channel
with its thruster lag sampled exactly as the co-simulation runs it (controller
every ``period``, command held, plant output on the communication grid).

Computational delay: the master steps the controller before the plant (Gauss-
Seidel), so the command computed from η(t_k) acts from t_k on; the co-simulation
has *no* computational delay. The predictions are therefore made without the
delay (``delay=False``); the design's margins (``satsta pid design``) are
quoted with the one-sample delay, the conservative figure for a real vehicle.

Frequency responses
-------------------
:func:`disturbance_scenario` holds the operating point and adds a sinusoidal
body wrench A sin(ωt) on one DOF (``w_ext[3]`` heave force or ``w_ext[6]`` yaw
torque). After the transients have died out the steady-state tracking error is
fitted with a sinusoid at ω over whole periods (:func:`fit_sinusoid`); its
amplitude over A is the measured disturbance-to-error gain. The prediction
(:func:`predicted_gain`) is |G(jω) S(e^{jωh})|: G the rigid-body channel (the
disturbance does not pass through the thrusters), S = 1/(1 + L) with L the
law's sampled loop (ZOH, thruster lag, and optionally the delay). The aliases
of the sampled loop and the 10 ms hold of the disturbance are neglected: below
0.1 % here.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.linalg
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cosim.fmu_files import fmu_path
from cosim.fmu_params import vehicle_parameters
from cosim.runner import build_system, scenario_gains
from cosim.scenario import SCENARIO_DIR, Scenario
from satsta.channels import ChannelParams, channel_params, channel_tf
from satsta.conventions import ETA_NAMES, NU_NAMES, TAU_NAMES, dof_index
from satsta.laws import LAW_NAMES, PidGains
from satsta.linear import operating_point
from satsta.loop_analysis import law_loop
from satsta.vehicle import Vehicle, load_vehicle

#: The two channels of the paper's experiments.
CHANNELS = ("z", "psi")
#: Disturbance amplitudes of the frequency-response runs, N (heave) and N m (yaw):
#: small enough that the thrusters do not saturate and the quadratic damping
#: changes the damping by about 1 % at the largest error (see the report).
DEFAULT_AMPLITUDES = {"z": 2.0, "psi": 0.1}
#: Frequencies of the frequency-response runs, rad/s.
DEFAULT_OMEGAS = (0.2, 0.5, 1.0, 2.0, 4.0, 8.0)
#: Step sizes: small (linear) and large (thrust-limited) depth steps, m; a small yaw step, rad.
SMALL_STEP, LARGE_STEP, SMALL_YAW_STEP = 0.02, 2.0, 0.05
#: A force limit that no run reaches, N (the "limits lifted" plant).
NO_LIMIT = 1.0e6
_EPS_T = 1e-9


# ---------------------------------------------------------------- FMU linearisation


class _PlantFmu:
    """One AUVPlant instance driven through fmpy, reset for every experiment."""

    def __init__(self, path: Path | None = None) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        path = Path(path) if path is not None else fmu_path("AUVPlant")
        md = read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        self._unzipdir = extract(str(path))
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="linearize",
        )
        self.slave.instantiate()
        self.vr = {k: [self.vars[f"{k}[{i}]"].valueReference for i in range(1, 7)]
                   for k in ("eta", "nu", "tau", "tau_cmd", "w_ext")}

    def start(self, params: dict[str, Any], eta0: np.ndarray, nu0: np.ndarray) -> None:
        s = self.slave
        s.reset()
        s.setupExperiment(startTime=0.0)
        values = dict(params)
        for i in range(6):
            values[f"eta0[{i + 1}]"] = float(eta0[i])
            values[f"nu0[{i + 1}]"] = float(nu0[i])
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                s.setReal([v.valueReference], [float(value)])
            elif v.type == "Boolean":
                s.setBoolean([v.valueReference], [bool(value)])
            else:
                s.setInteger([v.valueReference], [int(value)])
        s.enterInitializationMode()
        s.exitInitializationMode()

    def inputs(self, tau_cmd: np.ndarray, w_ext: np.ndarray) -> None:
        self.slave.setReal(self.vr["tau_cmd"], [float(x) for x in tau_cmd])
        self.slave.setReal(self.vr["w_ext"], [float(x) for x in w_ext])

    def state(self, lag: bool) -> np.ndarray:
        names = ("eta", "nu", "tau") if lag else ("eta", "nu")
        return np.concatenate([self.slave.getReal(self.vr[n]) for n in names])

    def close(self) -> None:
        import shutil

        try:
            self.slave.terminate()
            self.slave.freeInstance()
        finally:
            shutil.rmtree(self._unzipdir, ignore_errors=True)


def fmu_linearize(
    vehicle: Vehicle,
    depth: float = 0.0,
    heading: float = 0.0,
    *,
    thruster_lag: bool = False,
    step: float = 0.01,
    internal_step: float = 0.001,
    state_delta: float = 1e-7,
    input_delta: float = 1e-3,
    plant_fmu: Path | None = None,
) -> control.StateSpace:
    """The hover linearisation of ``vehicle`` obtained from the AUVPlant FMU (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its FMU parameters are set from it).
    depth, heading : float
        The operating point (hover, level, at rest).
    thruster_lag : bool
        Include the thruster lag (requires one time constant for all thrusters).
    step : float
        Communication step h of the experiments, s.
    internal_step : float
        The FMU's RK4 step, s.
    state_delta, input_delta : float
        Finite-difference steps of the states and of the commanded wrench.
    plant_fmu : Path, optional
        An FMU with AUVPlant's interface (default: the installed one).

    Returns
    -------
    control.StateSpace
        States, inputs and outputs named and ordered as by
        :func:`satsta.linear.linearize` with the same ``thruster_lag``.

    Raises
    ------
    ValueError
        If ``thruster_lag`` is asked with unequal or zero thruster time constants.
    """
    op = operating_point(vehicle, depth, heading)
    tcs = np.array([t.time_constant for t in vehicle.thrusters])
    if thruster_lag and not (np.all(tcs == tcs[0]) and tcs[0] > 0.0):
        raise ValueError("thruster_lag: the FMU-derived model needs one positive time "
                         f"constant for all thrusters, got {tcs.tolist()}")
    if thruster_lag:
        trim_cmd, trim_ext = np.zeros(6), op.tau  # module docstring: w_ext trims
        params_vehicle = vehicle
    else:
        trim_cmd, trim_ext = op.tau, np.zeros(6)
        params_vehicle = vehicle.replace(thrusters=tuple(
            dataclasses.replace(t, time_constant=0.0) for t in vehicle.thrusters))
    params = vehicle_parameters(params_vehicle) | {"internal_step": internal_step}
    n = 18 if thruster_lag else 12
    x0 = np.concatenate([op.eta, op.nu])
    phi = np.zeros((n, n))
    gamma = np.zeros((n, 6))
    fmu = _PlantFmu(plant_fmu)
    try:
        for i in range(12):
            ends = []
            for sign in (1.0, -1.0):
                x = x0.copy()
                x[i] += sign * state_delta
                fmu.start(params, x[:6], x[6:])
                fmu.inputs(trim_cmd, trim_ext)
                fmu.slave.doStep(0.0, step)
                ends.append(fmu.state(thruster_lag))
            phi[:, i] = (ends[0] - ends[1]) / (2.0 * state_delta)
        fmu.start(params, op.eta, op.nu)
        fmu.inputs(trim_cmd, trim_ext)
        saved = fmu.slave.getFMUstate()
        second = np.zeros((n, 6))
        for j in range(6):
            first_ends, second_ends = [], []
            for sign in (1.0, -1.0):
                fmu.slave.setFMUstate(saved)
                cmd = trim_cmd.copy()
                cmd[j] += sign * input_delta
                fmu.inputs(cmd, trim_ext)
                fmu.slave.doStep(0.0, step)
                first_ends.append(fmu.state(thruster_lag))
                fmu.inputs(trim_cmd, trim_ext)
                fmu.slave.doStep(step, step)
                second_ends.append(fmu.state(thruster_lag))
            gamma[:, j] = (first_ends[0] - first_ends[1]) / (2.0 * input_delta)
            second[:, j] = (second_ends[0] - second_ends[1]) / (2.0 * input_delta)
        fmu.slave.freeFMUstate(saved)
    finally:
        fmu.close()
    if thruster_lag:
        # second = Φ Γ: solve for the wrench columns of Φ.
        rest = second - phi[:, :12] @ gamma[:12]
        phi[:, 12:] = np.linalg.solve(gamma[12:].T, rest.T).T
    aug = np.zeros((n + 6, n + 6))
    aug[:n, :n], aug[:n, n:], aug[n:, n:] = phi, gamma, np.eye(6)
    log = np.real(scipy.linalg.logm(aug)) / step
    a, b = log[:n, :n], log[:n, n:]
    states = [*ETA_NAMES, *NU_NAMES] + (list(TAU_NAMES) if thruster_lag else [])
    c = np.zeros((6, n))
    c[:, :6] = np.eye(6)
    return control.ss(a, b, c, np.zeros((6, 6)), states=states,
                      inputs=[f"{t}_cmd" for t in TAU_NAMES], outputs=list(ETA_NAMES),
                      name=f"{vehicle.name}_fmu_linear")


def model_channel(sys: control.StateSpace, dof: int | str) -> ChannelParams:
    """The decoupled channel read off a hover linearisation's A and B.

    Inertia 1/B[ν_j, τ_j] (1/A[ν_j, τ_j] with the lag), damping −A[ν_j, ν_j]·inertia,
    stiffness −A[ν_j, η_j]·inertia, lag −1/A[τ_j, τ_j] (0 without the lag).

    Parameters
    ----------
    sys : control.StateSpace
        From :func:`fmu_linearize` or :func:`satsta.linear.linearize` (level hover).
    dof : int or str
        The DOF.

    Returns
    -------
    ChannelParams
    """
    j = dof_index(dof)
    a, b = np.asarray(sys.A), np.asarray(sys.B)
    lagged = a.shape[0] > 12
    inertia = 1.0 / (a[6 + j, 12 + j] if lagged else b[6 + j, j])
    return ChannelParams(
        dof=j,
        inertia=float(inertia),
        damping=float(-a[6 + j, 6 + j] * inertia),
        stiffness=float(-a[6 + j, j] * inertia),
        time_constant=float(-1.0 / a[12 + j, 12 + j]) if lagged else 0.0,
    )


# ---------------------------------------------------------------- linear sampled loop


def simulate_sampled_loop(
    channel: ChannelParams,
    gains: PidGains,
    t: np.ndarray,
    period: float,
    *,
    reference: Callable[[float], float] | None = None,
    disturbance: Callable[[float], float] | None = None,
    delay: bool = False,
) -> np.ndarray:
    """The linear channel under the law's PID, sampled as the co-simulation samples it.

    Plant: (inertia s² + damping s + stiffness) η = τ + d, with τ the thruster
    lag's output of the command (τ̇ = (u − τ)/T, none if T = 0) and d the
    disturbance; exact ZOH discretisation on the uniform grid ``t`` (the
    co-simulation's communication step), the disturbance held over each step as
    the master holds ``w_ext``. Controller: every ``period`` (a whole number of
    grid steps) u = Kp e + Ki I − Kd η̇, I ← I + period·e, e = r − η, held until
    the next sample (with ``delay``, applied one sample later). Deviation
    variables: the operating point is 0.

    Parameters
    ----------
    channel : ChannelParams
        The decoupled channel.
    gains : PidGains
        The law's gains (the channel's DOF is used).
    t : ndarray
        Uniform time grid starting at 0, s.
    period : float
        Controller sample period, s.
    reference, disturbance : callable, optional
        r(t) (m or rad) and d(t) (N or N m); default 0.
    delay : bool
        One sample of computational delay.

    Returns
    -------
    ndarray
        η at the grid times.
    """
    j = channel.dof
    kp, ki, kd = float(gains.kp[j]), float(gains.ki[j]), float(gains.kd[j])
    dt = float(t[1] - t[0])
    ratio = round(period / dt)
    if ratio < 1 or abs(ratio * dt - period) > 1e-9 * period:
        raise ValueError(f"period: {period} s is not a whole number of grid steps ({dt} s)")
    m, d, k, lag = channel.inertia, channel.damping, channel.stiffness, channel.time_constant
    if lag > 0.0:
        a = np.array([[0.0, 1.0, 0.0], [-k / m, -d / m, 1.0 / m], [0.0, 0.0, -1.0 / lag]])
        b = np.array([[0.0, 0.0], [0.0, 1.0 / m], [1.0 / lag, 0.0]])
    else:
        a = np.array([[0.0, 1.0], [-k / m, -d / m]])
        b = np.array([[0.0, 0.0], [1.0 / m, 1.0 / m]])
    nx = a.shape[0]
    big = np.zeros((nx + 2, nx + 2))
    big[:nx, :nx], big[:nx, nx:] = a * dt, b * dt
    e = scipy.linalg.expm(big)
    ad, bd = e[:nx, :nx], e[:nx, nx:]
    x = np.zeros(nx)
    integral = 0.0
    u = pending = 0.0
    out = np.zeros(t.size)
    for n, tn in enumerate(t):
        out[n] = x[0]
        if n % ratio == 0:
            err = (reference(tn) if reference else 0.0) - x[0]
            new = kp * err + ki * integral - kd * x[1]
            integral += period * err
            if delay:
                u, pending = pending, new
            else:
                u = new
        if n + 1 < t.size:
            dist = disturbance(tn) if disturbance else 0.0
            x = ad @ x + bd @ np.array([u, dist])
    return out


# ---------------------------------------------------------------- scenarios


@dataclass(frozen=True, eq=False)
class StepReference:
    """A reference that holds ``initial`` and steps DOF ``dof`` by ``size`` at ``t_step``.

    Duck-types :class:`satsta.trajectory.Trajectory` for the co-simulation's
    reference block: ``evaluate(t)`` gives (ηd, η̇d, η̈d) with η̇d = η̈d = 0.
    """

    initial: np.ndarray
    dof: int
    size: float
    t_step: float
    t_final: float

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ηd, η̇d, η̈d) at time ``t``: shape (6,) for a scalar, ``np.shape(t) + (6,)``."""
        tt = np.asarray(t, dtype=float)
        eta = np.broadcast_to(np.asarray(self.initial, dtype=float), (*tt.shape, 6)).copy()
        eta[..., self.dof] += np.where(tt >= self.t_step - _EPS_T, self.size, 0.0)
        zeros = np.zeros_like(eta)
        return eta, zeros, zeros.copy()

    __call__ = evaluate


@dataclass(frozen=True, eq=False)
class SineDisturbance:
    """A body wrench ``wrench`` sin(ω (t − start)) from ``start`` on.

    Duck-types :class:`cosim.scenario.Push` (``values(t)`` times ``wrench``).
    """

    omega: float
    wrench: np.ndarray
    start: float = 0.0

    def value(self, t: float) -> float:
        """The profile sin(ω (t − start)), 0 before ``start``."""
        return float(self.values(np.array([t]))[0])

    def values(self, t: np.ndarray) -> np.ndarray:
        """The profile at each time of ``t``."""
        t = np.asarray(t, dtype=float)
        return np.where(t >= self.start, np.sin(self.omega * (t - self.start)), 0.0)


def hover_scenario(
    name: str,
    duration: float,
    trajectory: Any,
    *,
    vehicle: str | Vehicle = "leonard",
    plant_vehicle: Vehicle | None = None,
    gains: str | None = None,
    law: str = "pid",
    pushes: tuple = (),
) -> Scenario:
    """A co-simulation scenario at hover: depth and yaw controlled, no payload or current.

    Parameters
    ----------
    name : str
        Scenario name.
    duration : float
        s.
    trajectory : Trajectory or StepReference
        The reference.
    vehicle : str or Vehicle
        The controller's vehicle (and the plant's, unless ``plant_vehicle``).
    plant_vehicle : Vehicle, optional
        A different true vehicle (e.g. with the thrust limits lifted).
    gains : str, optional
        Gain-design name or path; default the vehicle's name.
    law : str
        The law.
    pushes : tuple
        Disturbances (:class:`cosim.scenario.Push` or :class:`SineDisturbance`).

    Returns
    -------
    Scenario
    """
    v = load_vehicle(vehicle) if isinstance(vehicle, str) else vehicle
    return Scenario(
        name=name,
        description=f"{name}: generated by cosim.linear_compare",
        path=SCENARIO_DIR / f"{name}.generated",
        duration=duration,
        plant_vehicle=plant_vehicle or v,
        controller_vehicle=v,
        law=law,
        gains=gains or Path(v.name).stem,
        mask=np.array([n in CHANNELS for n in ETA_NAMES]),
        period=v.control_period,
        trajectory=trajectory,
        pushes=tuple(pushes),
    )


def step_scenario(
    size: float,
    dof: str = "z",
    *,
    depth: float = 0.5,
    t_step: float = 20.0,
    after: float = 20.0,
    **options: Any,
) -> Scenario:
    """Hold depth ``depth`` and heading 0 for ``t_step`` s, then step ``dof`` by ``size``.

    The hold lets the PID's integral take up the net buoyancy before the step.
    ``options`` go to :func:`hover_scenario`.
    """
    initial = np.array([0.0, 0.0, depth, 0.0, 0.0, 0.0])
    ref = StepReference(initial, dof_index(dof), float(size), t_step, t_step + after)
    return hover_scenario(f"step_{dof}_{size:g}", t_step + after, ref, **options)


def disturbance_scenario(
    dof: str,
    omega: float,
    amplitude: float,
    duration: float,
    *,
    depth: float = 0.5,
    **options: Any,
) -> Scenario:
    """Hold depth ``depth`` and heading 0 against ``amplitude`` sin(ωt) on ``dof``'s wrench."""
    j = dof_index(dof)
    wrench = np.zeros(6)
    wrench[j] = amplitude
    ref = StepReference(np.array([0.0, 0.0, depth, 0.0, 0.0, 0.0]), j, 0.0, math.inf, duration)
    return hover_scenario(f"sine_{dof}_{omega:g}", duration, ref,
                          pushes=(SineDisturbance(omega, wrench),), **options)


def with_thrust_limits(vehicle: Vehicle, f_max: float = NO_LIMIT) -> Vehicle:
    """``vehicle`` with every thruster limited to ±``f_max`` (lift the limits: a huge value)."""
    return vehicle.replace(thrusters=tuple(
        dataclasses.replace(t, f_min=-f_max, f_max=f_max) for t in vehicle.thrusters))


def without_quadratic_damping(vehicle: Vehicle, dof: int | str) -> Vehicle:
    """``vehicle`` with the quadratic damping of ``dof`` set to 0."""
    dq = np.array(vehicle.quadratic_damping, dtype=float)
    dq[dof_index(dof)] = 0.0
    return vehicle.replace(quadratic_damping=dq)


# ---------------------------------------------------------------- step responses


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
    after = res.t >= ref.t_step - _EPS_T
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


# ---------------------------------------------------------------- frequency responses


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
    window = (res.t >= t0 - _EPS_T) & (res.t <= t1 + _EPS_T)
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
    window = (t >= t0 - _EPS_T) & (t <= t1 + _EPS_T)
    return fit_sinusoid(t[window], -z[window], omega)


def predicted_gain(
    vehicle: Vehicle,
    gains: PidGains,
    dof: str,
    omegas: Sequence[float] | np.ndarray,
    *,
    discrete: bool = True,
    delay: bool = False,
    loop: control.LTI | None = None,
) -> np.ndarray:
    """|G(jω) S(ω)|: the disturbance-to-error gain of the law's linear loop.

    G is the rigid-body channel (no thruster lag: the disturbance acts on the
    body); S = 1/(1 + L) with L of :func:`satsta.loop_analysis.law_loop`
    (``discrete``: sampled with ZOH, evaluated at e^{jωh}; ``delay``: with the
    one-sample delay). ``loop``: that L, if already at hand (``discrete`` and
    ``delay`` are then ignored).
    """
    w = np.asarray(omegas, dtype=float)
    g = channel_tf(vehicle, dof, thruster_lag=False)
    if loop is None:
        loop = law_loop(vehicle, gains, dof, discrete=discrete, delay=delay).loop
    continuous = control.isctime(loop, strict=True)
    point = 1j * w if continuous else np.exp(1j * w * float(loop.dt))
    lw = np.atleast_1d(np.squeeze(loop(point)))
    gw = np.atleast_1d(np.squeeze(g(1j * w)))
    return np.abs(gw / (1.0 + lw))


def pid_loops(vehicle: Vehicle, gains: PidGains, dof: str) -> dict[str, control.LTI]:
    """The law's loop L on ``dof``: ``"sampled"`` (ZOH, no delay, as the co-simulation
    runs it), ``"delay"`` (ZOH and one sample of delay) and ``"continuous"``."""
    return {
        "sampled": law_loop(vehicle, gains, dof, delay=False).loop,
        "delay": law_loop(vehicle, gains, dof, delay=True).loop,
        "continuous": law_loop(vehicle, gains, dof, discrete=False).loop,
    }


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


# ---------------------------------------------------------------- figures and report


def _figure(**kwargs: Any) -> Figure:
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _unit(dof: str) -> str:
    return "m/N" if dof == "z" else "rad/(N m)"


def step_figure(comps: Sequence[StepComparison]) -> Figure:
    """Normalised step responses, one panel per step: linear prediction against co-simulation."""
    fig = _figure(figsize=(5.5 * len(comps), 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(comps), sharey=True))
    styles = {"preset": "-", "no-limits": "--", "no-limits-linear-damping": ":"}
    labels = {"preset": "co-simulation, preset", "no-limits": "co-sim., thrust limits lifted",
              "no-limits-linear-damping": "co-sim., no limits, no quadratic damping"}
    for ax, comp in zip(axes, comps, strict=True):
        unit = "m" if comp.dof == "z" else "rad"
        ax.plot(comp.linear.t, comp.linear.y, color="black", lw=2.0, label="linear prediction")
        for name, run in comp.runs.items():
            ax.plot(run.t, run.y, styles.get(name, "-"), color="#daa520" if name == "preset"
                    else None, label=f"{labels.get(name, name)}"
                    + (" (thrust saturates)" if run.saturated else ""))
        ax.axhline(1.0, color="grey", lw=0.6)
        ax.set_title(f"PID, {comp.dof} step of {comp.size:g} {unit}"
                     + (f" ({math.degrees(comp.size):.3g} deg)" if comp.dof == "psi" else ""))
        ax.set_xlabel("time since the step (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0].set_ylabel("normalised response")
    return fig


def frequency_figure(comp: FrequencyComparison) -> Figure:
    """Measured |e|/A of the laws against the predicted |G S| of the designed PID."""
    from cosim.report import LAW_COLORS, LAW_TITLES

    fig = _figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.subplots()
    w = np.logspace(math.log10(comp.omegas.min() / 2), math.log10(comp.omegas.max() * 2), 300)
    ax.loglog(w, comp.predicted_curve(w), color="black", lw=2.0,
              label="PID, predicted |G S| (sampled, ZOH)")
    ax.loglog(w, comp.predicted_curve(w, "delay"), "--", color="black", lw=1.0,
              label="PID, predicted, with one-sample delay")
    ax.loglog(w, comp.predicted_curve(w, "continuous"), ":", color="grey",
              label="PID, predicted, continuous loop")
    markers = {"pid": "o", "sat-sta": "s", "sta": "^", "asta": "v"}
    for law, g in comp.measured.items():
        ax.loglog(comp.omegas, g, markers.get(law, "x"), color=LAW_COLORS.get(law),
                  ms=7, mfc="none" if law != "pid" else LAW_COLORS.get(law),
                  label=f"{LAW_TITLES.get(law, law)}, co-simulation")
    name = "heave force" if comp.dof == "z" else "yaw torque"
    ax.set_title(f"{comp.dof}: tracking error per unit {name} (A = {comp.amplitude:g})")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel(f"|e| / A ({_unit(comp.dof)})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def step_table(comps: Sequence[StepComparison]) -> str:
    """Markdown: overshoot and settling time, linear against co-simulation."""
    lines = ["| step | run | overshoot (%) | settling 2 % (s) | rise (s) | peak thrust (N) |",
             "|---|---|---|---|---|---|"]
    for c in comps:
        unit = "m" if c.dof == "z" else "rad"
        head = f"{c.dof} {c.size:g} {unit}"
        lines.append(f"| {head} | linear prediction | {c.linear.overshoot:.2f} | "
                     f"{c.linear.settling_time:.2f} | {c.linear.rise_time:.2f} | |")
        for name, r in c.runs.items():
            sat = " (saturated)" if r.saturated else ""
            lines.append(f"| {head} | co-simulation, {name} | {r.overshoot:.2f} | "
                         f"{r.settling_time:.2f} | {r.rise_time:.2f} | {r.thrust_peak:.1f}{sat} |")
    return "\n".join(lines)


def frequency_table(comp: FrequencyComparison) -> str:
    """Markdown: measured against predicted |e|/A at each frequency."""
    laws = list(comp.measured)
    head = ("| ω (rad/s) | predicted | pred. with delay | linear sim. | "
            + " | ".join(f"{law} measured" for law in laws) + " | PID error |")
    lines = [head, "|" + "---|" * (5 + len(laws))]
    rel = comp.relative_error() if "pid" in comp.measured else np.full(comp.omegas.size, np.nan)
    for i, w in enumerate(comp.omegas):
        cells = [f"{w:g}", f"{comp.predicted[i]:.4g}", f"{comp.predicted_delay[i]:.4g}",
                 f"{comp.linear_simulation[i]:.4g}"]
        cells += [f"{comp.measured[law][i]:.4g}" for law in laws]
        cells.append(f"{100 * rel[i]:+.2f} %")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_compare_linear(
    out: Path | str,
    *,
    vehicle: str = "leonard",
    laws: Sequence[str] = LAW_NAMES,
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Run every comparison and write figures, a markdown summary and JSON into ``out``.

    Files: ``compare_linear_step.png``, ``compare_linear_freq_z.png``,
    ``compare_linear_freq_psi.png``, ``compare_linear.md``, ``compare_linear.json``.
    """
    from cosim.report.files import write_bytes_atomic, write_text_atomic

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    v = load_vehicle(vehicle)
    small = compare_step(SMALL_STEP, "z", vehicle=vehicle)
    large = compare_step(LARGE_STEP, "z", vehicle=vehicle,
                         variants=("preset", "no-limits", "no-limits-linear-damping"))
    yaw = compare_step(SMALL_YAW_STEP, "psi", vehicle=vehicle)
    steps = [small, large, yaw]
    if progress is not None:
        progress("steps")
    freq = {dof: compare_frequency(dof, omegas, laws=laws, vehicle=vehicle, progress=progress)
            for dof in CHANNELS}
    fmu_sys = fmu_linearize(v, 0.5, 0.0, thruster_lag=True)
    lin_rows = []
    for dof in CHANNELS:
        a, b = channel_params(v, dof), model_channel(fmu_sys, dof)
        for field in ("inertia", "damping", "time_constant"):
            x, y = getattr(a, field), getattr(b, field)
            lin_rows.append((dof, field, x, y, y / x - 1.0))
    paths = []

    def put(name: str, data: bytes) -> None:
        write_bytes_atomic(out / name, data)
        paths.append(out / name)

    from cosim.report import png_bytes

    put("compare_linear_step.png", png_bytes(step_figure(steps)))
    for dof, comp in freq.items():
        put(f"compare_linear_freq_{dof}.png", png_bytes(frequency_figure(comp)))
    md = [f"# Linear PID design against the co-simulation ({v.name})", "",
          "## FMU-derived linearisation (hover, 0.5 m, with thruster lag)", "",
          "| channel | coefficient | analytic | FMU | relative difference |",
          "|---|---|---|---|---|"]
    md += [f"| {d} | {f} | {x:.9g} | {y:.9g} | {r:+.2e} |" for d, f, x, y, r in lin_rows]
    md += ["", "## Step responses", "", step_table(steps), "",
           "![steps](compare_linear_step.png)", ""]
    for dof, comp in freq.items():
        md += [f"## Disturbance rejection, {dof} (|e|/A in {_unit(dof)}, A = "
               f"{comp.amplitude:g})", "", frequency_table(comp), "",
               "Predicted: |G S| of the sampled loop without the computational delay (the "
               "co-simulation has none); with delay: the same with one sample of delay; linear "
               "sim.: the measurement repeated on the linear sampled loop. The sliding-mode laws "
               "are not linear: theirs is the component of the error at ω.", "",
               f"![{dof}](compare_linear_freq_{dof}.png)", ""]
    put("compare_linear.md", "\n".join(md).encode("utf-8"))
    doc = {
        "vehicle": v.name,
        "linearisation": [dict(zip(("dof", "coefficient", "analytic", "fmu", "relative"), r,
                                   strict=True)) for r in lin_rows],
        "steps": [{"dof": c.dof, "size": c.size,
                   "linear": {"overshoot": c.linear.overshoot,
                              "settling_time": c.linear.settling_time},
                   "cosim": {k: {"overshoot": r.overshoot, "settling_time": r.settling_time,
                                 "thrust_peak": r.thrust_peak, "saturated": r.saturated}
                             for k, r in c.runs.items()}} for c in steps],
        "frequency": {dof: {"amplitude": c.amplitude, "omega": c.omegas.tolist(),
                            "predicted": c.predicted.tolist(),
                            "predicted_delay": c.predicted_delay.tolist(),
                            "linear_simulation": c.linear_simulation.tolist(),
                            "measured": {k: g.tolist() for k, g in c.measured.items()}}
                      for dof, c in freq.items()},
    }
    write_text_atomic(out / "compare_linear.json", json.dumps(doc, indent=2) + "\n")
    paths.append(out / "compare_linear.json")
    return paths
