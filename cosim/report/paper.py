"""What the paper publishes and how it lays it out: Tables 2 and 3, case numbers, law order.

Guerrero et al., "Saturated STA-based sliding-mode tracking control of AUVs":
the values of its Tables 2 and 3 (:data:`PAPER`), its four cases (§5.4–5.7,
:data:`PAPER_CASES`), its column order and names of the laws
(:data:`LAW_TITLES`) and the line colours of its Figures 7–10
(:data:`LAW_COLORS`). Every table and figure of the report orders and names
scenarios and laws through this module.
"""

from __future__ import annotations

from cosim.results import DepthYawMetrics

__all__ = ["LAW_COLORS", "LAW_TITLES", "PAPER", "PAPER_CASES", "case_label", "figure_title",
           "law_colors", "law_order", "paper_values", "scenario_order"]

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


def _p(rmse_z_m: float, rmse_psi_deg: float, int_z: float, int_psi: float) -> DepthYawMetrics:
    return DepthYawMetrics(rmse_z_m, rmse_psi_deg, int_z, int_psi)


#: Published values, typed from the paper, Table 2 (RMSE: z in m, ψ in deg) and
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


def scenario_order(scenarios: list[str]) -> list[str]:
    """The paper's cases in their order first, then the others as given."""
    paper = sorted((s for s in scenarios if s in PAPER_CASES), key=PAPER_CASES.__getitem__)
    return paper + [s for s in scenarios if s not in PAPER_CASES]


def law_order(laws: list[str]) -> list[str]:
    """The paper's laws in its column order, then any others as given."""
    return [law for law in LAW_TITLES if law in laws] + [law for law in laws
                                                          if law not in LAW_TITLES]


def case_label(scenario: str) -> str:
    """``"1 (nominal)"`` for a case of the paper, else the scenario's name."""
    case = PAPER_CASES.get(scenario)
    return f"{case} ({scenario})" if case is not None else scenario


def figure_title(scenario: str) -> str:
    """The title of a scenario's figure, naming the paper's figure it stands beside."""
    return _FIGURE_TITLES.get(scenario, f"Scenario: {scenario}")


def law_colors(laws: list[str]) -> dict[str, str]:
    """A colour per law: the paper's for its four, distinct others for the rest."""
    others = iter(_OTHER_COLORS * (1 + len(laws) // len(_OTHER_COLORS)))
    return {law: LAW_COLORS[law] if law in LAW_COLORS else next(others) for law in laws}
