"""Tables of the paper's criteria: RMSE (43) and INT (44) per law, depth and yaw."""

from __future__ import annotations

import math

# The law names and their order live in cosim.report, beside the paper's Tables 2 and 3;
# re-exported here so that existing imports keep working.
from cosim.report import LAW_TITLES, PSI, Z
from satsta.metrics import TrackingMetrics

__all__ = ["LAW_TITLES", "metrics_table"]


def metrics_table(metrics: dict[str, TrackingMetrics]) -> str:
    """A Markdown table, one row per law: RMSE of z (m) and ψ (deg), INT of Z and N."""
    lines = [
        "| law | RMSE z (m) | RMSE ψ (deg) | INT Z (N s) | INT N (N m s) |",
        "|---|---:|---:|---:|---:|",
    ]
    for law, title in LAW_TITLES.items():
        if law not in metrics:
            continue
        m = metrics[law]
        lines.append(
            f"| {title} | {m.rmse[Z]:.4f} | {math.degrees(m.rmse[PSI]):.4f} "
            f"| {m.int[Z]:.0f} | {m.int[PSI]:.1f} |"
        )
    return "\n".join(lines)
