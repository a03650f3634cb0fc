"""Reports of co-simulation runs: the paper's metrics, Tables 2 and 3, Figures 7–10, files.

A run of one control law in one scenario is a :class:`RunResult`; a campaign is
``results[scenario][law] -> RunResult``. From it this module computes the
paper's criteria, RMSE (43) and INT (44), via :mod:`satsta.metrics`, sets them
beside the values the paper published (Tables 2 and 3), draws one figure per
scenario laid out like the paper's Figures 7–10 and writes everything to a
report directory.

Every file is written atomically (temporary file in the same directory, then
:func:`os.replace`), and :func:`write_report` renders all tables and figures in
memory before it writes anything, so a failure while rendering leaves the files
of an earlier report exactly as they were.

Units: SI inside (m, rad, N, N m, N s, N m s); degrees only in the yaw columns
of the tables and in the figures, as in the paper.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cosim.files import write_bytes_atomic, write_text_atomic
from satsta.conventions import ETA_NAMES, ETA_UNITS, TAU_NAMES, TAU_UNITS, wrap_angle
from satsta.metrics import TrackingMetrics, tracking_metrics

if TYPE_CHECKING:  # matplotlib is imported lazily: the CLI's table commands do not need it.
    from matplotlib.figure import Figure

__all__ = [
    "FIGURE_DPI",
    "LAW_COLORS",
    "LAW_TITLES",
    "PAPER",
    "PAPER_CASES",
    "DepthYawMetrics",
    "EstimateTrack",
    "RunResult",
    "depth_yaw",
    "estimate_figure",
    "estimate_tracks",
    "has_estimates",
    "metrics",
    "paper_values",
    "png_bytes",
    "scenario_figure",
    "table2_markdown",
    "table3_markdown",
    "table_csv",
    "write_metrics_json",
    "write_report",
    "write_run_csv",
]

#: Column order and display names of the laws, as in the paper's Tables 2 and 3.
LAW_TITLES: dict[str, str] = {
    "sta": "STA",
    "sat-sta": "Sat-STA",
    "asta": "Adaptive STA",
    "pid": "PID",
}

#: Line colours of the paper's Figures 7–10 (captions): Sat-STA red, STA blue,
#: adaptive STA green, PID yellow. Pure yellow is unreadable on white, so PID is
#: drawn in goldenrod.
LAW_COLORS: dict[str, str] = {
    "sat-sta": "#d62728",
    "sta": "#1f77b4",
    "asta": "#2ca02c",
    "pid": "#daa520",
}
# Laws the paper does not have (a user's variant) cycle through these.
_OTHER_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#17becf")

#: The paper's scenario (case) numbers of Tables 2 and 3, §5.4–5.7.
PAPER_CASES: dict[str, int] = {"nominal": 1, "parametric": 2, "payload": 3, "disturbance": 4}

_FIGURE_TITLES = {
    "nominal": "Scenario 1: nominal case (cf. paper Fig. 7)",
    "parametric": "Scenario 2: parametric uncertainties (cf. paper Fig. 8)",
    "payload": "Scenario 3: payload change (cf. paper Fig. 9)",
    "disturbance": "Scenario 4: external disturbances (cf. paper Fig. 10)",
}

#: Resolution of the PNG figures written by :func:`write_report`.
FIGURE_DPI = 120

# Indices into η (x, y, z, φ, θ, ψ) and into the wrench (X, Y, Z, K, M, N).
Z, PSI = 2, 5
_INT_UNITS = tuple(f"{u} s" for u in TAU_UNITS)
_FIXED_COLUMNS = tuple(
    f"{name}[{i}]" for name in ("eta", "eta_d", "tau_cmd") for i in range(1, 7)
)
# Scenario and law names become file names: keep them to one safe path component
# (no separators, not hidden, no "..").
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
_DASH = "–"


@dataclass(frozen=True)
class DepthYawMetrics:
    """The four numbers the paper reports per scenario and law.

    Attributes
    ----------
    rmse_z_m : float
        RMSE (43) of the depth error [m] (Table 2).
    rmse_psi_deg : float
        RMSE (43) of the yaw error [deg] (Table 2).
    int_z : float
        INT (44) of the heave force Z [N s] (Table 3).
    int_psi : float
        INT (44) of the yaw torque N [N m s] (Table 3).
    """

    rmse_z_m: float
    rmse_psi_deg: float
    int_z: float
    int_psi: float


def _p(rmse_z_m: float, rmse_psi_deg: float, int_z: float, int_psi: float) -> DepthYawMetrics:
    return DepthYawMetrics(rmse_z_m, rmse_psi_deg, int_z, int_psi)


#: Published values, typed from the paper (Guerrero et al., "Saturated STA-based
#: sliding-mode tracking control of AUVs"), Table 2 (RMSE: z in m, ψ in deg) and
#: Table 3 (INT), rows = cases 1–4 of §5.4–5.7. Case 4 (disturbance) has Sat-STA
#: only: the disturbances were applied by hand and could not be repeated (§5.7).
#: Table 3's header reads "z (m) ψ (deg)", copied from Table 2 by mistake: INT (44)
#: integrates |τ| over time, so its units are force-time and torque-time, N s for
#: z and N m s for ψ (the paper states no unit; these follow from eq. (44)).
PAPER: dict[str, dict[str, DepthYawMetrics]] = {
    "nominal": {  # case 1
        "sta": _p(0.0099, 0.5592, 3814, 566),
        "sat-sta": _p(0.0051, 0.0438, 4084, 553),
        "asta": _p(0.0084, 0.8943, 4250, 490),
        "pid": _p(0.0083, 0.2964, 2980, 388),
    },
    "parametric": {  # case 2
        "sta": _p(0.0261, 0.4648, 7333, 513),
        "sat-sta": _p(0.0166, 0.1208, 6585, 494),
        "asta": _p(0.0333, 0.5274, 9662, 459),
        "pid": _p(0.0319, 0.2747, 7605, 540),
    },
    "payload": {  # case 3
        "sta": _p(0.0031, 0.3723, 2101, 445),
        "sat-sta": _p(0.0024, 0.0374, 2323, 474),
        "asta": _p(0.0060, 0.3985, 2313, 375),
        "pid": _p(0.0058, 0.3607, 2104, 567),
    },
    "disturbance": {  # case 4
        "sat-sta": _p(0.0044, 0.4067, 3538, 542),
    },
}


def paper_values(scenario: str, law: str) -> DepthYawMetrics | None:
    """The paper's published values for ``scenario`` and ``law``, or None if it has none."""
    return PAPER.get(scenario, {}).get(law)


@dataclass
class RunResult:
    """One law run through one scenario, as recorded by the co-simulation master.

    Attributes
    ----------
    scenario : str
        "nominal", "parametric", "payload", "disturbance", "windup" or a user name.
    law : str
        "sat-sta", "sta", "asta", "pid" (or a user's law name).
    t : ndarray, shape (n,)
        Time stamps [s], strictly increasing.
    eta : ndarray, shape (n, 6)
        Actual pose [x, y, z, φ, θ, ψ] [m, rad].
    eta_d : ndarray, shape (n, 6)
        Desired pose [m, rad].
    tau_cmd : ndarray, shape (n, 6)
        Commanded earth-frame wrench J⁻ᵀτ [N, N m], zero-order held: the value at
        ``t[k]`` applies until ``t[k + 1]``.
    extra : dict of str to ndarray, shape (n,)
        Any other recorded signal by name, e.g. ``"plant.tau[3]"``.

    Raises
    ------
    ValueError
        If a shape does not match; the message names the run and the signal.
    """

    scenario: str
    law: str
    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    eta_d: NDArray[np.float64]
    tau_cmd: NDArray[np.float64]
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Check shapes here, where the run is built, rather than deep inside a
        # metric or a plot where the message could not say which run is wrong.
        self.t = np.asarray(self.t, dtype=float)
        if self.t.ndim != 1 or self.t.shape[0] < 2:
            raise ValueError(f"{self.name}: t must be 1-D with at least 2 samples, "
                             f"got shape {self.t.shape}")
        n = self.t.shape[0]
        for name in ("eta", "eta_d", "tau_cmd"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (n, 6):
                raise ValueError(f"{self.name}: {name} must have shape ({n}, 6), "
                                 f"got {value.shape}")
            setattr(self, name, value)
        extra = {}
        for key, signal in self.extra.items():
            value = np.asarray(signal, dtype=float)
            if value.shape != (n,):
                raise ValueError(f"{self.name}: extra signal {key!r} must have shape ({n},), "
                                 f"got {value.shape}")
            extra[str(key)] = value
        self.extra = extra

    @property
    def name(self) -> str:
        """``"<scenario>/<law>"``, for messages."""
        return f"run {self.scenario}/{self.law}"


Results = Mapping[str, Mapping[str, RunResult]]


def metrics(run: RunResult) -> TrackingMetrics:
    """RMSE (43) and INT (44) per DOF of one run, in SI units.

    The error is ``eta_d - eta`` with wrapped angles; INT integrates ``|tau_cmd|``
    as a zero-order hold, which is exact for a sampled controller's output (see
    :func:`satsta.metrics.tracking_metrics`).

    Raises
    ------
    ValueError
        On non-finite samples or non-increasing time; the message names the run.
    """
    try:
        return tracking_metrics(run.t, run.eta_d, run.eta, run.tau_cmd)
    except ValueError as exc:
        raise ValueError(f"{run.name}: {exc}") from exc


def depth_yaw(m: TrackingMetrics) -> DepthYawMetrics:
    """The depth and yaw entries of ``m`` in the paper's units (m, deg, N s, N m s)."""
    return DepthYawMetrics(
        rmse_z_m=float(m.rmse[Z]),
        rmse_psi_deg=math.degrees(float(m.rmse[PSI])),
        int_z=float(m.int[Z]),
        int_psi=float(m.int[PSI]),
    )


# --------------------------------------------------------------------------- tables


def _check(results: Results) -> dict[str, dict[str, RunResult]]:
    """Plain dicts of ``results``, with each run's names agreeing with its keys."""
    checked: dict[str, dict[str, RunResult]] = {}
    for scenario, runs in results.items():
        checked[scenario] = {}
        for law, run in runs.items():
            if not isinstance(run, RunResult):
                raise TypeError(f"results[{scenario!r}][{law!r}] is a {type(run).__name__}, "
                                "not a RunResult")
            if (run.scenario, run.law) != (scenario, law):
                # A mislabelled run would silently land in the wrong table cell.
                raise ValueError(f"results[{scenario!r}][{law!r}] holds {run.name}")
            checked[scenario][law] = run
    return checked


def _all_metrics(results: Results) -> dict[str, dict[str, TrackingMetrics]]:
    return {s: {law: metrics(run) for law, run in runs.items()}
            for s, runs in _check(results).items()}


def _scenario_order(scenarios: list[str]) -> list[str]:
    """The paper's cases in their order first, then the others as given."""
    paper = sorted((s for s in scenarios if s in PAPER_CASES), key=PAPER_CASES.__getitem__)
    return paper + [s for s in scenarios if s not in PAPER_CASES]


def _law_order(laws: list[str]) -> list[str]:
    """The paper's laws in its column order, then any others as given."""
    return [law for law in LAW_TITLES if law in laws] + [law for law in laws
                                                          if law not in LAW_TITLES]


def _case_label(scenario: str) -> str:
    case = PAPER_CASES.get(scenario)
    return f"{case} ({scenario})" if case is not None else scenario


def _cell(ours: float | None, paper: float | None, fmt: str) -> str:
    text = _DASH if ours is None else format(ours, fmt)
    return text if paper is None else f"{text} ({format(paper, fmt)})"


def _markdown(
    all_metrics: dict[str, dict[str, TrackingMetrics]],
    caption: str,
    attrs: tuple[str, str],
    units: tuple[str, str],
    fmts: tuple[str, str],
    notes: list[str],
) -> str:
    scenarios = _scenario_order(list(all_metrics))
    seen = [law for s in scenarios for law in all_metrics[s]]
    # Always the paper's four column groups, so the layout matches the paper's tables.
    laws = _law_order(list(dict.fromkeys([*LAW_TITLES, *seen])))
    header = ["Case"] + [f"{LAW_TITLES.get(law, law)} {dof} ({unit})"
                         for law in laws for dof, unit in zip(("z", "ψ"), units, strict=True)]
    lines = [caption, "", "| " + " | ".join(header) + " |",
             "|---|" + "---:|" * (len(header) - 1)]
    for scenario in scenarios:
        row = [_case_label(scenario)]
        for law in laws:
            m = all_metrics[scenario].get(law)
            ours = None if m is None else depth_yaw(m)
            paper = paper_values(scenario, law)
            for attr, fmt in zip(attrs, fmts, strict=True):
                row.append(_cell(None if ours is None else getattr(ours, attr),
                                 None if paper is None else getattr(paper, attr), fmt))
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    lines.extend(notes)
    return "\n".join(lines) + "\n"


_CELL_NOTE = (f"Each cell: this reproduction (the paper's value); {_DASH} where there is "
              "no run or no published value. Cases 1–4 are the paper's §5.4–5.7.")


def _table2(all_metrics: dict[str, dict[str, TrackingMetrics]]) -> str:
    return _markdown(
        all_metrics,
        "**Table 2.** RMSE (43) of the depth and yaw tracking errors.",
        ("rmse_z_m", "rmse_psi_deg"), ("m", "deg"), (".4f", ".4f"),
        [_CELL_NOTE],
    )


def _table3(all_metrics: dict[str, dict[str, TrackingMetrics]]) -> str:
    return _markdown(
        all_metrics,
        "**Table 3.** Energy consumption: INT (44) of the heave force Z and the yaw torque N.",
        ("int_z", "int_psi"), ("N s", "N m s"), (".0f", ".0f"),
        [_CELL_NOTE, "",
         "Units: the paper's Table 3 header repeats Table 2's \"z (m) ψ (deg)\", but INT "
         "(44) integrates |τ| over time, so it is in N s (force Z) and N m s (torque N). "
         "Ours integrates the commanded earth-frame wrench J⁻ᵀτ as a zero-order hold."],
    )


def table2_markdown(results: Results) -> str:
    """Table 2 of the paper (RMSE of z in m and ψ in deg) with our values beside it.

    Parameters
    ----------
    results : mapping
        ``results[scenario][law] -> RunResult``.

    Returns
    -------
    str
        A Markdown table: one row per scenario (the paper's cases 1–4 first, in
        order, then any other scenario such as "windup"), one z and one ψ column
        per law (STA, Sat-STA, Adaptive STA, PID, then any other law). Each cell
        reads "ours (paper)", e.g. "0.0043 (0.0051)"; "–" marks a missing run.
    """
    return _table2(_all_metrics(results))


def table3_markdown(results: Results) -> str:
    """Table 3 of the paper (INT of Z in N s and N in N m s) with our values beside it.

    Laid out as :func:`table2_markdown`. The paper's header says "z (m) ψ (deg)";
    the units are in fact N s and N m s (see :data:`PAPER`).
    """
    return _table3(_all_metrics(results))


_CSV_FIELDS = ("rmse_z_m", "rmse_psi_deg", "int_z", "int_psi")


def _table_csv(all_metrics: dict[str, dict[str, TrackingMetrics]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["scenario", "law", *_CSV_FIELDS, *(f"paper_{f}" for f in _CSV_FIELDS)])
    for scenario in _scenario_order(list(all_metrics)):
        runs = all_metrics[scenario]
        for law in _law_order(list(runs)):
            ours = depth_yaw(runs[law])
            paper = paper_values(scenario, law)
            writer.writerow([
                scenario, law,
                # repr: the shortest text that reads back as the same float.
                *(repr(getattr(ours, f)) for f in _CSV_FIELDS),
                *("" if paper is None else repr(float(getattr(paper, f))) for f in _CSV_FIELDS),
            ])
    return buf.getvalue()


def table_csv(results: Results) -> str:
    """The data of Tables 2 and 3 as CSV text, one row per scenario × law.

    Columns: ``scenario, law, rmse_z_m, rmse_psi_deg, int_z, int_psi`` (ours;
    INT in N s and N m s) and the same four prefixed ``paper_``, empty where the
    paper has no value. Numbers are written at full precision.
    """
    return _table_csv(_all_metrics(results))


# -------------------------------------------------------------------------- figures


def _law_colors(laws: list[str]) -> dict[str, str]:
    others = iter(_OTHER_COLORS * (1 + len(laws) // len(_OTHER_COLORS)))
    return {law: LAW_COLORS[law] if law in LAW_COLORS else next(others) for law in laws}


def _yaw_deg(psi: NDArray[np.float64], psi_ref: NDArray[np.float64]) -> NDArray[np.float64]:
    """ψ in degrees, drawn continuously next to the unwrapped reference ``psi_ref``.

    Unwrapping the actual and desired yaw independently could leave them 360°
    apart; placing ψ at the wrapped error from the unwrapped reference keeps the
    two curves together and free of ±180° jumps.
    """
    return np.degrees(np.unwrap(psi_ref) - wrap_angle(psi_ref - psi))


def scenario_figure(runs: Mapping[str, RunResult], title: str) -> Figure:
    """One scenario's runs drawn like the paper's Figures 7–10.

    Parameters
    ----------
    runs : mapping of law to RunResult
        The runs to compare (the laws of one scenario).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        3 rows × 2 columns: depth (left) and yaw (right); top the desired (black
        dashed) and actual trajectories, middle the tracking errors
        ``eta_d - eta``, bottom the commanded force Z and torque N (drawn as the
        zero-order hold they are). Sat-STA red, STA blue, adaptive STA green,
        PID gold; one legend for the whole figure. Built on the Figure API, so no
        pyplot state is touched and no display is needed.

    Raises
    ------
    ValueError
        If ``runs`` is empty.
    """
    from matplotlib.figure import Figure

    if not runs:
        raise ValueError(f"scenario_figure({title!r}): no runs to draw")
    laws = _law_order(list(runs))
    colors = _law_colors(laws)
    fig = Figure(figsize=(11.0, 8.5), layout="constrained")
    axs = fig.subplots(3, 2, sharex=True)
    (ax_z, ax_psi), (ax_ez, ax_epsi), (ax_fz, ax_tn) = axs

    ref = runs[laws[0]]
    psi_ref = ref.eta_d[:, PSI]
    for law in laws:
        run = runs[law]
        style = {"color": colors[law], "linewidth": 1.2, "label": LAW_TITLES.get(law, law),
                 # The proposed law on top of the others, as the paper's figures show it.
                 "zorder": 2.5 if law == "sat-sta" else 2.0}
        e = run.eta_d - run.eta
        e_psi = np.asarray(wrap_angle(e[:, PSI]))
        same_ref = run.eta_d.shape == ref.eta_d.shape and np.allclose(run.eta_d, ref.eta_d)
        # A run on another time grid or reference keeps its own continuous yaw branch.
        yaw_ref = psi_ref if same_ref else run.eta_d[:, PSI]
        ax_z.plot(run.t, run.eta[:, Z], **style)
        ax_psi.plot(run.t, _yaw_deg(run.eta[:, PSI], yaw_ref), **style)
        ax_ez.plot(run.t, e[:, Z], **style)
        ax_epsi.plot(run.t, np.degrees(e_psi), **style)
        ax_fz.step(run.t, run.tau_cmd[:, Z], where="post", **style)
        ax_tn.step(run.t, run.tau_cmd[:, PSI], where="post", **style)
        if not same_ref:
            # Normally every law tracks the same reference and it is drawn once;
            # if one differs, draw it too rather than hide the difference.
            ax_z.plot(run.t, run.eta_d[:, Z], "--", color="black", linewidth=0.8, zorder=3)
            ax_psi.plot(run.t, np.degrees(np.unwrap(run.eta_d[:, PSI])), "--", color="black",
                        linewidth=0.8, zorder=3)
    desired = {"color": "black", "linestyle": "--", "linewidth": 1.4, "label": "desired",
               "zorder": 3.0}
    ax_z.plot(ref.t, ref.eta_d[:, Z], **desired)
    ax_psi.plot(ref.t, np.degrees(np.unwrap(psi_ref)), **desired)

    ax_z.set_title("depth")
    ax_psi.set_title("yaw")
    ax_z.set_ylabel("depth z (m)")
    ax_psi.set_ylabel("yaw ψ (deg)")
    ax_ez.set_ylabel("depth error (m)")
    ax_epsi.set_ylabel("yaw error (deg)")
    ax_fz.set_ylabel("force Z (N)")
    ax_tn.set_ylabel("torque N (N m)")
    for ax in axs.flat:
        ax.grid(True, linewidth=0.4, alpha=0.6)
    for ax in axs[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = ax_z.get_legend_handles_labels()
    # The desired line first, as the paper's captions list it.
    order = [labels.index("desired")] + [i for i, lab in enumerate(labels) if lab != "desired"]
    # Below the axes: constrained layout stacks an "outside upper" legend on the title.
    fig.legend([handles[i] for i in order], [labels[i] for i in order],
               loc="outside lower center", ncols=len(order), frameon=False)
    fig.suptitle(title)
    return fig


# ---------------------------------------------------------------- estimate figure

#: The signals the navigation block (:mod:`cosim.navigation`) records, which
#: :func:`estimate_figure` needs beside the plant's pose and body velocity.
_NAV_NEEDED = ("nav.eta_hat[3]", "nav.eta_hat[6]", "nav.eta_hat_dot[3]", "nav.eta_hat_dot[6]",
               "nav.sigma_eta_hat[3]", "nav.sigma_eta_hat[6]", "nav.sigma_eta_hat_dot[3]",
               "nav.sigma_eta_hat_dot[6]", *(f"plant.nu[{i}]" for i in range(1, 7)))


@dataclass(frozen=True)
class EstimateTrack:
    """One estimated quantity of a run beside its truth, in SI units.

    Attributes
    ----------
    label, unit : str
        What it is ("depth z", ...) and its SI unit.
    truth, estimate, sigma : ndarray, shape (n,)
        The plant's value, the filter's estimate and the filter's 1σ. Angles:
        ``estimate`` is placed on the branch of ``truth`` (the error is wrapped).
    measured : ndarray, shape (n,) or None
        The sensor's latest sample, held between samples, where the quantity is
        measured directly (depth, heading), else None.
    """

    label: str
    unit: str
    truth: NDArray[np.float64]
    estimate: NDArray[np.float64]
    sigma: NDArray[np.float64]
    measured: NDArray[np.float64] | None = None


def has_estimates(run: RunResult) -> bool:
    """Whether ``run`` recorded the navigation block's estimates (``estimator = "ekf"``)."""
    return all(name in run.extra for name in _NAV_NEEDED)


def estimate_tracks(run: RunResult) -> dict[str, EstimateTrack]:
    """Depth, yaw, heave rate and yaw rate of ``run``: truth, estimate, 1σ, measurement.

    The truth is the plant's: z and ψ from its pose, ż and ψ̇ from J(η)ν with
    its recorded body velocity ``plant.nu`` (exactly the plant's η̇ of eq. (2)).

    Returns
    -------
    dict
        ``{"z", "psi", "z_dot", "psi_dot"}`` to :class:`EstimateTrack`.

    Raises
    ------
    ValueError
        If the run has no estimates (it was not run with the estimator).
    """
    missing = [n for n in _NAV_NEEDED if n not in run.extra]
    if missing:
        raise ValueError(f"{run.name}: no estimates recorded (missing {missing[0]!r}; "
                         "run it with estimator='ekf')")
    e = run.extra
    phi, theta = run.eta[:, 3], run.eta[:, 4]
    u, v, w, _p, q, r = (e[f"plant.nu[{i}]"] for i in range(1, 7))
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    z_dot = -st * u + ct * sf * v + ct * cf * w
    psi_dot = (sf * q + cf * r) / ct
    psi = run.eta[:, PSI]

    def on_branch(angle: NDArray[np.float64]) -> NDArray[np.float64]:
        return psi + np.asarray(wrap_angle(angle - psi))

    heading = e.get("nav.heading_meas")
    return {
        "z": EstimateTrack("depth z", "m", run.eta[:, Z], e["nav.eta_hat[3]"],
                           e["nav.sigma_eta_hat[3]"], e.get("nav.depth_meas")),
        "psi": EstimateTrack("yaw ψ", "rad", psi, on_branch(e["nav.eta_hat[6]"]),
                             e["nav.sigma_eta_hat[6]"],
                             None if heading is None else on_branch(heading)),
        "z_dot": EstimateTrack("heave rate ż", "m/s", z_dot, e["nav.eta_hat_dot[3]"],
                               e["nav.sigma_eta_hat_dot[3]"]),
        "psi_dot": EstimateTrack("yaw rate dψ/dt", "rad/s", psi_dot, e["nav.eta_hat_dot[6]"],
                                 e["nav.sigma_eta_hat_dot[6]"]),
    }


def _sample_instants(held: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where a held measurement takes a new value (its sample instants, approximately)."""
    new = np.ones(held.shape, dtype=bool)
    new[1:] = held[1:] != held[:-1]
    return new


def estimate_figure(run: RunResult, title: str | None = None) -> Figure:
    """The filter's estimates against the plant's truth, with the ±3σ band.

    Parameters
    ----------
    run : RunResult
        A run with the estimator in the loop (see :func:`has_estimates`).
    title : str, optional
        Figure title (default: the scenario and law).

    Returns
    -------
    matplotlib.figure.Figure
        2 × 2 axes: depth, yaw (top), heave rate, yaw rate (bottom). In each the
        truth (black, label ``"truth"``), the estimate (label ``"estimate"``), the
        ±3σ band around the estimate (a ``fill_between``, label ``"±3σ"``) and,
        for depth and yaw, the sensor's samples (grey dots, label
        ``"measured"``). Yaw in degrees, yaw rate in deg/s; built on the Figure
        API (no pyplot state).

    Raises
    ------
    ValueError
        If the run has no estimates.
    """
    from matplotlib.figure import Figure

    tracks = estimate_tracks(run)
    fig = Figure(figsize=(11.0, 7.0), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    color = _law_colors([run.law])[run.law]
    panels = (("z", 1.0, "depth z (m)"), ("psi", math.degrees(1.0), "yaw ψ (deg)"),
              ("z_dot", 1.0, "heave rate ż (m/s)"), ("psi_dot", math.degrees(1.0),
                                                      "yaw rate dψ/dt (deg/s)"))
    for ax, (key, scale, ylabel) in zip(axs.flat, panels, strict=True):
        tr = tracks[key]
        est, band = tr.estimate * scale, 3.0 * tr.sigma * scale
        ax.fill_between(run.t, est - band, est + band, color=color, alpha=0.25,
                        linewidth=0.0, label="±3σ")
        if tr.measured is not None:
            new = _sample_instants(tr.measured)
            ax.plot(run.t[new], tr.measured[new] * scale, ".", color="0.55", markersize=2.0,
                    label="measured", zorder=1.5)
        ax.plot(run.t, est, color=color, linewidth=1.0, label="estimate", zorder=2.5)
        ax.plot(run.t, tr.truth * scale, color="black", linewidth=0.9, label="truth",
                zorder=3.0)
        ax.set_title(tr.label)
        ax.set_ylabel(ylabel)
        ax.grid(True, linewidth=0.4, alpha=0.6)
    for ax in axs[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = axs[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), frameon=False)
    fig.suptitle(title or f"{run.scenario}: {LAW_TITLES.get(run.law, run.law)}, "
                 "EKF estimates vs truth (±3σ)")
    return fig


def _figure_title(scenario: str) -> str:
    return _FIGURE_TITLES.get(scenario, f"Scenario: {scenario}")


def png_bytes(fig: Figure) -> bytes:
    """The figure as PNG bytes at :data:`FIGURE_DPI`, ready for an atomic write."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=FIGURE_DPI)
    return buf.getvalue()


# ---------------------------------------------------------------------------- files


def _run_csv(run: RunResult) -> str:
    names = sorted(run.extra)
    for name in names:
        # The header is a plain comma-separated line (numpy.genfromtxt reads it back),
        # so a name must not need CSV quoting, nor shadow a fixed column.
        if any(c in name for c in ',"\r\n') or name != name.strip() or not name:
            raise ValueError(f"{run.name}: extra signal name {name!r} cannot be a CSV column "
                             "(empty, surrounding blanks, comma, quote or line break)")
        if name in _FIXED_COLUMNS or name == "t":
            raise ValueError(f"{run.name}: extra signal name {name!r} clashes with a "
                             "standard column")
    header = ",".join(["t", *_FIXED_COLUMNS, *names])
    data = np.column_stack([run.t, run.eta, run.eta_d, run.tau_cmd,
                            *(run.extra[name] for name in names)])
    buf = io.StringIO()
    # %.17g: every float64 reads back bit for bit.
    np.savetxt(buf, data, fmt="%.17g", delimiter=",", header=header, comments="")
    return buf.getvalue()


def write_run_csv(path: Path | str, run: RunResult) -> None:
    """Write every signal of ``run`` to a CSV file, atomically.

    Columns: ``t``, ``eta[1]``…``eta[6]``, ``eta_d[1]``…``eta_d[6]``,
    ``tau_cmd[1]``…``tau_cmd[6]`` (1-based, as the FMU variables), then the
    ``extra`` signals sorted by name; one header line, SI units (angles in rad),
    full float64 precision.

    Raises
    ------
    ValueError
        If an extra signal's name cannot be a plain CSV column or clashes with a
        standard one.
    """
    write_text_atomic(Path(path), _run_csv(run))


def _metrics_json(all_metrics: dict[str, dict[str, TrackingMetrics]],
                  runs: dict[str, dict[str, RunResult]]) -> str:
    scenarios: dict[str, Any] = {}
    for scenario in _scenario_order(list(all_metrics)):
        scenarios[scenario] = {}
        for law in _law_order(list(all_metrics[scenario])):
            m, run = all_metrics[scenario][law], runs[scenario][law]
            paper = paper_values(scenario, law)
            scenarios[scenario][law] = {
                "duration_s": float(run.t[-1] - run.t[0]),
                "samples": int(run.t.shape[0]),
                "rmse": {dof: float(v) for dof, v in zip(ETA_NAMES, m.rmse, strict=True)},
                "int": {w: float(v) for w, v in zip(TAU_NAMES, m.int, strict=True)},
                "paper_units": vars(depth_yaw(m)),
                "paper": None if paper is None else {k: float(v) for k, v in vars(paper).items()},
            }
    doc = {
        "description": "RMSE (43) of eta_d - eta (angles wrapped) and INT (44) of the "
                       "commanded earth-frame wrench (zero-order hold), per DOF; "
                       "'paper_units' gives z and psi as in the paper's Tables 2 and 3, "
                       "'paper' the published values where there are any.",
        "units": {
            "rmse": dict(zip(ETA_NAMES, ETA_UNITS, strict=True)),
            "int": dict(zip(TAU_NAMES, _INT_UNITS, strict=True)),
            "paper_units": {"rmse_z_m": "m", "rmse_psi_deg": "deg", "int_z": "N s",
                            "int_psi": "N m s"},
        },
        "scenarios": scenarios,
    }
    return json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def write_metrics_json(path: Path | str, results_or_run: Results | RunResult) -> None:
    """Write the metrics of a campaign (or of one run) to a JSON file, atomically.

    Layout: ``{"description", "units", "scenarios": {scenario: {law: {...}}}}``
    where each run has ``duration_s``, ``samples``, ``rmse`` (per DOF x…psi, in
    m and rad), ``int`` (per wrench component X…N, in N s and N m s),
    ``paper_units`` (z and ψ as in Tables 2 and 3: m, deg, N s, N m s) and
    ``paper`` (the published values, or null).
    """
    if isinstance(results_or_run, RunResult):
        run = results_or_run
        results_or_run = {run.scenario: {run.law: run}}
    runs = _check(results_or_run)
    write_text_atomic(Path(path), _metrics_json(_all_metrics(runs), runs))


def _file_names(runs: dict[str, dict[str, RunResult]]) -> dict[tuple[str, str], str]:
    """The run CSV name of each (scenario, law), checking names are safe and distinct."""
    names: dict[tuple[str, str], str] = {}
    taken: dict[str, tuple[str, str]] = {}
    for scenario in runs:
        if not _SAFE_NAME.fullmatch(scenario):
            raise ValueError(f"scenario name {scenario!r} cannot be a file name: use letters, "
                             "digits and _ . + - (not first)")
        for law in runs[scenario]:
            if not _SAFE_NAME.fullmatch(law):
                raise ValueError(f"law name {law!r} (scenario {scenario!r}) cannot be a file "
                                 "name: use letters, digits and _ . + - (not first)")
            name = f"{scenario}_{law}.csv"
            # casefold: on a case-insensitive file system "A" and "a" are one file.
            other = taken.setdefault(name.casefold(), (scenario, law))
            if other != (scenario, law):
                raise ValueError(f"runs {other[0]}/{other[1]} and {scenario}/{law} would both "
                                 f"be written to runs/{name}")
            names[(scenario, law)] = name
    scenarios = [s.casefold() for s in runs]
    if len(set(scenarios)) != len(scenarios):
        raise ValueError(f"scenario names {list(runs)} differ only in case: their figures "
                         "would overwrite each other")
    return names


def _index(scenarios: list[str], runs: dict[str, dict[str, RunResult]],
           csv_names: dict[tuple[str, str], str]) -> str:
    lines = [
        "# Report",
        "",
        "The paper's criteria, RMSE (43) and INT (44), beside its Tables 2 and 3, and one "
        "figure per scenario laid out like its Figures 7–10.",
        "",
        "- [Table 2: RMSE](table2.md)",
        "- [Table 3: INT](table3.md)",
        "- [tables.csv](tables.csv): both tables as data",
        "- [metrics.json](metrics.json): RMSE and INT of all six DOFs",
    ]
    for scenario in scenarios:
        lines += ["", f"## {_figure_title(scenario)}", "",
                  f"![{scenario}]({scenario}.png)", "",
                  "Runs: " + ", ".join(
                      f"[{LAW_TITLES.get(law, law)}](runs/{csv_names[(scenario, law)]})"
                      for law in _law_order(list(runs[scenario])))]
        estimated = [law for law in _law_order(list(runs[scenario]))
                     if has_estimates(runs[scenario][law])]
        if estimated:
            lines += ["", "Estimates vs truth (EKF in the loop, ±3σ): " + ", ".join(
                f"[{LAW_TITLES.get(law, law)}]({scenario}_{law}_estimate.png)"
                for law in estimated)]
    return "\n".join(lines) + "\n"


def write_report(out_dir: Path | str, results: Results) -> list[Path]:
    """Write the whole report of a campaign to ``out_dir``.

    Files: ``table2.md``, ``table3.md``, ``tables.csv``, ``metrics.json``, one
    figure ``<scenario>.png`` per scenario (scenarios with no run are skipped),
    ``<scenario>_<law>_estimate.png`` per run with the estimator in the loop
    (:func:`estimate_figure`),
    ``runs/<scenario>_<law>.csv`` per run and ``index.md`` linking them, written
    last.

    Everything small (tables, JSON, figures) is rendered in memory before the
    first file is written, so a failure there leaves ``out_dir`` untouched; each
    file is written atomically, so none is ever half-written. Files of earlier
    reports that this one does not produce are left alone.

    Parameters
    ----------
    out_dir : path
        Directory, created if needed.
    results : mapping
        ``results[scenario][law] -> RunResult``. Scenario and law names become
        file names, so they must be letters, digits and ``_ . + -``.

    Returns
    -------
    list of Path
        The files written, in the order written.

    Raises
    ------
    ValueError
        On an unsafe or colliding name, a mislabelled run or invalid samples.
    """
    out = Path(out_dir)
    runs = _check(results)
    runs = {s: r for s, r in runs.items() if r}
    csv_names = _file_names(runs)
    all_metrics = _all_metrics(runs)
    scenarios = _scenario_order(list(runs))

    texts = {
        "table2.md": _table2(all_metrics),
        "table3.md": _table3(all_metrics),
        "tables.csv": _table_csv(all_metrics),
        "metrics.json": _metrics_json(all_metrics, runs),
    }
    # Look scenario_figure up at call time (module global) so that it can be replaced.
    figures = {f"{s}.png": png_bytes(scenario_figure(runs[s], _figure_title(s))) for s in scenarios}
    for s in scenarios:
        for law in _law_order(list(runs[s])):
            if has_estimates(runs[s][law]):
                name = f"{s}_{law}_estimate.png"
                if name.casefold() in {n.casefold() for n in figures}:
                    raise ValueError(f"the estimate figure of run {s}/{law} would overwrite "
                                     f"the figure {name}")
                figures[name] = png_bytes(estimate_figure(runs[s][law]))

    (out / "runs").mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, text in texts.items():
        write_text_atomic(out / name, text)
        written.append(out / name)
    for name, png in figures.items():
        write_bytes_atomic(out / name, png)
        written.append(out / name)
    for scenario in scenarios:
        for law in _law_order(list(runs[scenario])):
            path = out / "runs" / csv_names[(scenario, law)]
            write_run_csv(path, runs[scenario][law])
            written.append(path)
    write_text_atomic(out / "index.md", _index(scenarios, runs, csv_names))
    written.append(out / "index.md")
    return written
