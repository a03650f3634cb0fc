"""The report of the linear comparison: its tables, a Markdown summary, JSON, and the files.

:func:`write_compare_linear` runs :func:`cosim.linear_compare.summary.compare_all`
and writes ``compare_linear_step.png``, ``compare_linear_freq_z.png``,
``compare_linear_freq_psi.png``, ``compare_linear.md`` and
``compare_linear.json``, all rendered in memory before the first is written.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from cosim.linear_compare import DEFAULT_OMEGAS, FrequencyComparison, StepComparison
from cosim.linear_compare.summary import LINEARISATION_DEPTH, LinearComparison, compare_all
from cosim.report.figures import png_bytes
from cosim.report.files import write_bytes_atomic
from cosim.report.linear_figures import frequency_figure, gain_unit, step_figure
from satsta.laws import LAW_NAMES

__all__ = ["compare_linear_json", "compare_linear_markdown", "frequency_table",
           "render_compare_linear", "step_table", "write_compare_linear"]

_NOTE = ("Predicted: |G S| of the sampled loop without the computational delay (the "
         "co-simulation has none); with delay: the same with one sample of delay; linear "
         "sim.: the measurement repeated on the linear sampled loop. The sliding-mode laws "
         "are not linear: theirs is the component of the error at ω.")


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



def compare_linear_markdown(c: LinearComparison) -> str:
    """``compare_linear.md``: the linearisation, step and frequency tables, with the figures."""
    md = [f"# Linear PID design against the co-simulation ({c.vehicle})", "",
          f"## FMU-derived linearisation (hover, {LINEARISATION_DEPTH:g} m, with thruster lag)",
          "", "| channel | coefficient | analytic | FMU | relative difference |",
          "|---|---|---|---|---|"]
    md += [f"| {r.dof} | {r.coefficient} | {r.analytic:.9g} | {r.fmu:.9g} | {r.relative:+.2e} |"
           for r in c.linearisation]
    md += ["", "## Step responses", "", step_table(c.steps), "",
           "![steps](compare_linear_step.png)", ""]
    for dof, comp in c.frequency.items():
        md += [f"## Disturbance rejection, {dof} (|e|/A in {gain_unit(dof)}, A = "
               f"{comp.amplitude:g})", "", frequency_table(comp), "", _NOTE, "",
               f"![{dof}](compare_linear_freq_{dof}.png)", ""]
    return "\n".join(md)


def compare_linear_json(c: LinearComparison) -> str:
    """``compare_linear.json``: the numbers of the three comparisons."""
    doc = {
        "vehicle": c.vehicle,
        "linearisation": [{"dof": r.dof, "coefficient": r.coefficient, "analytic": r.analytic,
                           "fmu": r.fmu, "relative": r.relative} for r in c.linearisation],
        "steps": [{"dof": s.dof, "size": s.size,
                   "linear": {"overshoot": s.linear.overshoot,
                              "settling_time": s.linear.settling_time},
                   "cosim": {k: {"overshoot": r.overshoot, "settling_time": r.settling_time,
                                 "thrust_peak": r.thrust_peak, "saturated": r.saturated}
                             for k, r in s.runs.items()}} for s in c.steps],
        "frequency": {dof: {"amplitude": f.amplitude, "omega": f.omegas.tolist(),
                            "predicted": f.predicted.tolist(),
                            "predicted_delay": f.predicted_delay.tolist(),
                            "linear_simulation": f.linear_simulation.tolist(),
                            "measured": {k: g.tolist() for k, g in f.measured.items()}}
                      for dof, f in c.frequency.items()},
    }
    return json.dumps(doc, indent=2) + "\n"


def render_compare_linear(c: LinearComparison) -> dict[str, bytes]:
    """Every file of the report by name, rendered in memory, in the order written."""
    files = {"compare_linear_step.png": png_bytes(step_figure(c.steps))}
    for dof, comp in c.frequency.items():
        files[f"compare_linear_freq_{dof}.png"] = png_bytes(frequency_figure(comp))
    files["compare_linear.md"] = compare_linear_markdown(c).encode("utf-8")
    files["compare_linear.json"] = compare_linear_json(c).encode("utf-8")
    return files


def write_compare_linear(
    out: Path | str,
    *,
    vehicle: str = "leonard",
    laws: Sequence[str] = LAW_NAMES,
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Run every comparison and write figures, a Markdown summary and JSON into ``out``.

    Returns
    -------
    list of Path
        The files written (see the module docstring), in the order written.
    """
    out = Path(out)
    files = render_compare_linear(compare_all(vehicle, laws, omegas, progress))
    out.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        write_bytes_atomic(out / name, data)
    return [out / name for name in files]
