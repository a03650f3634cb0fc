"""Reports of co-simulation runs: the paper's Tables 2 and 3 beside ours, Figures 7–10, files.

A set of runs is ``results[scenario][law] -> RunResult`` (:mod:`cosim.results`).
From it :func:`write_report` writes the whole report of them: Tables 2
and 3 in Markdown (:func:`table2_markdown`, :func:`table3_markdown`), their
data as CSV (:func:`table_csv`), the criteria of all six DOFs as JSON
(:func:`write_metrics_json`), one figure per scenario laid out like the
paper's Figures 7–10 (:func:`scenario_figure`), the estimator's estimates
against the truth where it ran (:func:`estimate_figure`) and every run as CSV
(:func:`write_run_csv`).

Modules: :mod:`~cosim.report.paper` (the paper's published values and its
order of cases and laws), :mod:`~cosim.report.tables`,
:mod:`~cosim.report.runs` (a run's CSV), :mod:`~cosim.report.figures` (what
every figure shares, :func:`png_bytes`), :mod:`~cosim.report.scenario_figures`,
:mod:`~cosim.report.estimates` and :mod:`~cosim.report.estimate_figures`,
:mod:`~cosim.report.files` (atomic writing), :mod:`~cosim.report.folder`
(:func:`write_report`); and, imported on their own as they need
python-control, :mod:`~cosim.report.pid_figures` (a PID design),
:mod:`~cosim.report.linear_figures` and :mod:`~cosim.report.linear_compare`
(``satsta compare-linear``).

Units: SI inside (m, rad, N, N m, N s, N m s); degrees only in the yaw columns
of the tables and in the figures, as in the paper. matplotlib is imported when
the first figure is drawn, not with this package.
"""

from cosim.report.estimate_figures import estimate_figure
from cosim.report.estimates import EstimateTrack, estimate_tracks, has_estimates
from cosim.report.figures import FIGURE_DPI, png_bytes
from cosim.report.files import write_bytes_atomic, write_text_atomic
from cosim.report.folder import write_report
from cosim.report.paper import LAW_COLORS, LAW_TITLES, PAPER, PAPER_CASES, paper_values
from cosim.report.runs import write_run_csv
from cosim.report.scenario_figures import scenario_figure
from cosim.report.tables import (
    metrics_table,
    table2_markdown,
    table3_markdown,
    table_csv,
    write_metrics_json,
)
from cosim.results import DepthYawMetrics, RunResult, depth_yaw, metrics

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
    "metrics_table",
    "paper_values",
    "png_bytes",
    "scenario_figure",
    "table2_markdown",
    "table3_markdown",
    "table_csv",
    "write_bytes_atomic",
    "write_metrics_json",
    "write_report",
    "write_run_csv",
    "write_text_atomic",
]
