"""The ``satsta`` command line.

User mistakes (a bad preset name, a bad gain, an unreadable file) print one line
``satsta: error: ...`` and exit with status 2; a failed gain check exits with 1.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from satsta.conventions import DOF_NAMES, dof_mask


class UserError(Exception):
    """A mistake in the command line or in a file the user gave: reported in one line."""


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers separated by commas, got {text!r}"
        ) from None


def _mask(text: str) -> np.ndarray:
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in DOF_NAMES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"expected DOF names from {', '.join(DOF_NAMES)}, got {text!r}"
        )
    return dof_mask(names)


def _cmd_gains_check(args: argparse.Namespace) -> int:
    from satsta.conditions import check_gains

    values = {k: getattr(args, k) for k in ("L", "k1", "k2", "k3", "delta")}
    lengths = {len(v) for v in values.values()} - {1}
    if len(lengths) > 1:
        raise UserError(
            "per-DOF values must all have the same length (or one value): "
            + ", ".join(f"--{k} has {len(v)}" for k, v in values.items())
        )
    try:
        report = check_gains(**{k: np.array(v) for k, v in values.items()},
                             include_sta=not args.sat_sta_only)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    print(report.table())
    if report.ok:
        print("all conditions hold")
        return 0
    print(f"{len(report.failures)} condition(s) fail")
    return 1


def _load_design(vehicle_name: str, design: str | None):
    from satsta.design import design_gains, load_design
    from satsta.vehicle import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    inputs = load_design(design or Path(vehicle_name).stem)
    return vehicle, inputs, design_gains(vehicle, inputs)


def _cmd_gains_design(args: argparse.Namespace) -> int:
    from dataclasses import fields

    _, _, gains = _load_design(args.vehicle, args.design)
    for law, g in gains.items():
        print(f"[{law}]")
        for f in fields(g):
            values = ", ".join(f"{v:.6g}" for v in getattr(g, f.name))
            print(f"{f.name} = [{values}]")
        print()
    return 0


def _cmd_reference(args: argparse.Namespace) -> int:
    from cosim.report import metrics_table
    from satsta.metrics import tracking_metrics
    from satsta.reference import compare_laws
    from satsta.trajectory import nominal_depth_yaw

    vehicle, _, gains = _load_design(args.vehicle, args.design)
    trajectory = nominal_depth_yaw()
    started = time.perf_counter()

    def progress(law: str) -> None:
        print(f"running {law} ({time.perf_counter() - started:.1f} s)", file=sys.stderr)

    results = compare_laws(vehicle, vehicle, gains, trajectory, args.mask, trajectory.t_final,
                           step=args.step, progress=progress)
    metrics = {law: tracking_metrics(r.t, r.eta_d, r.eta, r.tau_eta_cmd)
               for law, r in results.items()}
    table = metrics_table(metrics)
    print(f"Reference closed loop, {vehicle.name}, nominal depth + yaw trajectory, "
          f"{trajectory.t_final:g} s, RK4 step {args.step:g} s, controller period "
          f"{vehicle.control_period:g} s\n")
    print(table)
    if args.out is not None:
        from cosim.report.files import write_text_atomic

        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / "reference_metrics.md", table + "\n")
        print(f"\nwrote {args.out / 'reference_metrics.md'}")
    return 0


class _Progress:
    """A one-line progress bar on stderr for campaigns of several runs."""

    def __init__(self, total: int) -> None:
        self.total, self.done, self.started = total, 0, time.perf_counter()

    def step(self, label: str) -> None:
        self.done += 1
        width = 24
        filled = round(width * self.done / self.total)
        bar = "#" * filled + "-" * (width - filled)
        elapsed = time.perf_counter() - self.started
        end = "\n" if self.done == self.total else ""
        print(f"\r[{bar}] {self.done}/{self.total} {label:<28} {elapsed:6.1f} s", end=end,
              file=sys.stderr, flush=True)


def _scenario(name: str):
    from cosim.scenario import load_scenario

    return load_scenario(name)


def _run_many(pairs: list[tuple], progress: _Progress,
              estimator: str | None = None) -> dict[str, dict[str, object]]:
    from cosim.runner import run_law

    results: dict[str, dict[str, object]] = {}
    for scenario, law in pairs:
        results.setdefault(scenario.name, {})[law] = run_law(scenario, law, estimator=estimator)
        progress.step(f"{scenario.name} {law}")
    return results


def _print_tables(results) -> None:
    from cosim.report import table2_markdown, table3_markdown

    print("RMSE (43), ours (paper's Table 2):\n")
    print(table2_markdown(results))
    print("\nINT (44), ours (paper's Table 3):\n")
    print(table3_markdown(results))


def _cmd_run(args: argparse.Namespace) -> int:

    from cosim.report import (
        estimate_figure,
        has_estimates,
        metrics,
        metrics_table,
        png_bytes,
        scenario_figure,
        write_metrics_json,
        write_run_csv,
    )
    from cosim.report.files import write_bytes_atomic

    s = _scenario(args.scenario)
    law = args.law or s.law
    run = _run_many([(s, law)], _Progress(1), args.estimator)[s.name][law]
    print(metrics_table({law: metrics(run)}))
    out = args.out or Path("out") / s.name
    out.mkdir(parents=True, exist_ok=True)
    stem = out / f"{s.name}_{law}"
    write_run_csv(stem.with_suffix(".csv"), run)
    write_metrics_json(stem.with_suffix(".json"), run)
    written = [stem.with_suffix(".csv"), stem.with_suffix(".json")]
    if args.plot:
        figures = {stem.with_suffix(".png"): scenario_figure({law: run}, f"{s.name}: {law}")}
        if has_estimates(run):
            figures[out / f"{s.name}_{law}_estimate.png"] = estimate_figure(run)
        for path, fig in figures.items():
            write_bytes_atomic(path, png_bytes(fig))
            written.append(path)
    for p in written:
        print(f"wrote {p}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from cosim.report import write_report
    from satsta.laws import LAW_NAMES

    s = _scenario(args.scenario)
    results = _run_many([(s, law) for law in LAW_NAMES], _Progress(len(LAW_NAMES)),
                        args.estimator)
    _print_tables(results)
    out = args.out or Path("out") / s.name
    paths = write_report(out, results)
    print(f"\nwrote {len(paths)} files to {out} (see {out / 'index.md'})")
    return 0


def _write_compare_linear(out: Path) -> list[Path]:
    from cosim.report.linear_compare import write_compare_linear

    return write_compare_linear(out)


def _cmd_paper(args: argparse.Namespace) -> int:
    from cosim.report import write_report
    from cosim.scenario import scenario_names
    from satsta.laws import LAW_NAMES

    scenarios = [_scenario(n) for n in scenario_names()]
    pairs = [(s, law) for s in scenarios for law in LAW_NAMES]
    args.out.mkdir(parents=True, exist_ok=True)
    # The linear comparison (satsta compare-linear) is independent of the campaign:
    # it runs in a second process on the second core meanwhile.
    with concurrent.futures.ProcessPoolExecutor(
        max_workers=1, mp_context=multiprocessing.get_context("spawn")
    ) as pool:
        linear = pool.submit(_write_compare_linear, args.out)
        started = time.perf_counter()
        results = _run_many(pairs, _Progress(len(pairs)), args.estimator)
        elapsed = time.perf_counter() - started
        _print_tables(results)
        paths = write_report(args.out, results)
        if not linear.done():
            print("waiting for the linear comparison (satsta compare-linear)", file=sys.stderr)
        paths += linear.result()
    print(f"\n{len(pairs)} runs in {elapsed:.1f} s; wrote {len(paths)} files to {args.out} "
          f"(see {args.out / 'index.md'} and {args.out / 'compare_linear.md'})")
    return 0


def _loop_line(label: str, a) -> str:
    gm = "inf" if np.isinf(a.upper_gain_margin) else f"{20 * np.log10(a.upper_gain_margin):.2f} dB"
    lower = ("" if a.lower_gain_margin == 0.0
             else f" (lower {20 * np.log10(a.lower_gain_margin):.2f} dB)")
    return (f"  {label:<28} GM {gm}{lower}, "
            f"PM {a.phase_margin:.2f} deg, SM {a.stability_margin:.3f}, "
            f"bandwidth {a.bandwidth:.3f} rad/s, rise {a.rise_time:.3f} s, "
            f"overshoot {a.overshoot:.1f} %, settling {a.settling_time:.3f} s")


def _cmd_pid_design(args: argparse.Namespace) -> int:
    from types import SimpleNamespace

    from cosim.report import pid_figures, png_bytes
    from cosim.report.files import write_bytes_atomic
    from satsta import pid_design as pd
    from satsta.loop_analysis import law_loop

    vehicle, inputs, _ = _load_design(args.vehicle, args.design)
    channels = {"z": 2, "psi": 5}
    bandwidth = inputs.pid_bandwidth.copy()
    damping = inputs.pid_damping.copy()
    for j in channels.values():  # the options set depth and yaw; the rest as in the file
        if args.bandwidth is not None:
            bandwidth[j] = args.bandwidth
        if args.damping is not None:
            damping[j] = args.damping
    try:
        gains = pd.pid_gains_for_laws(vehicle, bandwidth, damping)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    h = vehicle.control_period
    print(f"PID of eq. (42) for {vehicle.name} by pole placement (satsta.pid_design): pair at "
          f"w_n, zeta, real pole at -2 w_n, thruster lag {vehicle.thrusters[0].time_constant:g} s"
          f" (free pole), controller period {h:g} s\n")
    written = []
    for name, j in channels.items():
        cont = law_loop(vehicle, gains, j, discrete=False)
        disc = law_loop(vehicle, gains, j)
        nodelay = law_loop(vehicle, gains, j, delay=False)
        print(f"{name}: w_n = {bandwidth[j]:g} rad/s, zeta = {damping[j]:g}")
        print(f"  Kp = {gains.kp[j]:.6g}, Ki = {gains.ki[j]:.6g}, Kd = {gains.kd[j]:.6g}")
        poles = ", ".join(f"{p:.4g}" for p in sorted(cont.poles, key=lambda p: (abs(p), p.imag)))
        print(f"  closed-loop poles (continuous): {poles}")
        print(_loop_line("continuous:", cont))
        print(_loop_line("discrete (ZOH + 1 delay):", disc))
        print(_loop_line("discrete (ZOH, no delay):", nodelay))
        try:
            filt = pd.design_pid(vehicle, j, bandwidth[j], damping[j])
            print("  with a derivative filter in the placement (design_pid):")
            print("\n".join("  " + line for line in filt.summary().splitlines()[1:]))
        except ValueError as exc:
            print(f"  with a derivative filter in the placement: infeasible ({exc})")
        print()
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            design = SimpleNamespace(continuous=cont, discrete=disc, bandwidth=bandwidth[j],
                                     period=h, dof_name=name)
            for kind, make in (("bode", pid_figures.bode_figure),
                               ("nyquist", pid_figures.nyquist_figure),
                               ("step", pid_figures.step_figure)):
                path = args.out / f"pid_{name}_{kind}.png"
                write_bytes_atomic(path, png_bytes(make(design)))
                written.append(path)
    for path in written:
        print(f"wrote {path}")
    return 0


def _cmd_compare_linear(args: argparse.Namespace) -> int:
    from cosim.linear_compare import DEFAULT_OMEGAS
    from cosim.report.linear_compare import write_compare_linear
    from satsta.laws import LAW_NAMES

    progress = _Progress(1 + 2 * len(LAW_NAMES) * len(DEFAULT_OMEGAS))
    paths = write_compare_linear(args.out, vehicle=args.vehicle, progress=progress.step)
    print((args.out / "compare_linear.md").read_text())
    for path in paths:
        print(f"wrote {path}")
    return 0


def _cmd_fmu_build(args: argparse.Namespace) -> int:
    from cosim.fmu_files import copy_fmus

    for path in copy_fmus(args.out):
        print(f"wrote {path}")
    return 0


def _read_fmu(path: Path):
    from fmpy import read_model_description

    if not path.is_file():
        raise UserError(f"{path}: no such FMU")
    try:
        return read_model_description(str(path))
    except Exception as exc:  # fmpy raises bare Exceptions for broken archives and XML
        raise UserError(f"{path}: not a readable FMU ({exc})") from None


def _cmd_fmu_info(args: argparse.Namespace) -> int:
    md = _read_fmu(args.fmu)
    print(f"{md.modelName} (FMI {md.fmiVersion}, co-simulation: {md.coSimulation is not None})")
    print(md.description or "")
    groups: dict[str, list] = {}
    for v in md.modelVariables:
        groups.setdefault(v.causality, []).append(v)
    for causality in ("input", "output", "parameter", "calculatedParameter", "local"):
        variables = groups.get(causality, [])
        if not variables:
            continue
        print(f"\n{causality}s ({len(variables)}):")
        for v in variables:
            start = "" if v.start is None else f" = {v.start}"
            unit = f" [{v.unit}]" if getattr(v, "unit", None) else ""
            print(f"  {v.name}: {v.type}{unit}{start}  {v.description or ''}")
    return 0


def _cmd_fmu_validate(args: argparse.Namespace) -> int:
    from fmpy.validation import validate_fmu

    failed = 0
    for path in args.fmus:
        if not path.is_file():
            raise UserError(f"{path}: no such FMU")
        problems = validate_fmu(str(path))
        print(f"{path}: {'ok' if not problems else f'{len(problems)} problem(s)'}")
        for p in problems:
            print(f"  {p}")
        failed += bool(problems)
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``satsta`` command."""
    parser = argparse.ArgumentParser(
        prog="satsta",
        description="Saturated super-twisting (Sat-STA) tracking control of underwater vehicles.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    ref = sub.add_parser(
        "reference",
        help="run the four laws in the pure-Python reference loop and print RMSE/INT",
        description="Run Sat-STA, STA, adaptive STA and PID against the vehicle along the "
        "nominal depth + yaw trajectory and print the paper's criteria (43)-(44).",
    )
    ref.add_argument("--vehicle", default="leonard", help="preset name or TOML path")
    ref.add_argument("--design", default=None, help="gain-design TOML (default: the vehicle's)")
    ref.add_argument("--step", type=float, default=0.005, help="RK4 step, s (default 0.005)")
    ref.add_argument("--mask", type=_mask, default=_mask("z,psi"),
                     help="controlled DOFs, e.g. z,psi (default)")
    ref.add_argument("--out", type=Path, default=None, help="directory for the table")
    ref.set_defaults(func=_cmd_reference)

    run = sub.add_parser("run", help="co-simulate one scenario with one law",
                         description="Run a scenario (a shipped name or a TOML path) with the "
                         "plant and controller FMUs; write the run's CSV and metrics.")
    run.add_argument("scenario", metavar="SCENARIO", help="shipped name or path to a .toml file")
    run.add_argument("--law", choices=("sat-sta", "sta", "asta", "pid"), default=None,
                     help="control law (default: the scenario's)")
    run.add_argument("--out", type=Path, default=None, help="output directory "
                     "(default out/SCENARIO)")
    run.add_argument("--plot", action="store_true", help="also write a figure")
    run.add_argument("--estimator", choices=("none", "ekf"), default=None,
                     help="feed the controller the EKF's estimates (default: the scenario's)")
    run.set_defaults(func=_cmd_run)

    compare = sub.add_parser("compare", help="co-simulate one scenario with all four laws",
                             description="Run all four laws on a scenario; print the tables "
                             "and write the report (tables, figure, CSVs).")
    compare.add_argument("scenario", metavar="SCENARIO")
    compare.add_argument("--out", type=Path, default=None, help="output directory")
    compare.add_argument("--estimator", choices=("none", "ekf"), default=None,
                     help="feed the controller the EKF's estimates (default: the scenario's)")
    compare.set_defaults(func=_cmd_compare)

    paper = sub.add_parser("paper", help="reproduce Tables 2 and 3 and the figures",
                           description="All shipped scenarios x four laws: Tables 2 and 3 "
                           "beside the paper's values, one figure per scenario, every run; "
                           "and the figures of compare-linear.")
    paper.add_argument("--out", type=Path, default=Path("out/paper"),
                       help="output directory (default out/paper)")
    paper.add_argument("--estimator", choices=("none", "ekf"), default=None,
                     help="feed the controller the EKF's estimates (default: the scenario's)")
    paper.set_defaults(func=_cmd_paper)

    gains = sub.add_parser("gains", help="check or design gains",
                           description="Gain conditions (29) and Levant's; the design procedure.")
    gsub = gains.add_subparsers(dest="gains_command", required=True, metavar="ACTION")
    check = gsub.add_parser(
        "check",
        help="check gains against (29) and Levant's STA conditions",
        description="Print which conditions hold, per DOF; exit 1 if any fails. Each option "
        "takes one value or one per DOF, separated by commas.",
    )
    for name, what in (("L", "bound on the perturbation derivative, eq. (8)"),
                       ("k1", "gain K1"), ("k2", "gain K2"), ("k3", "leakage K3, eq. (12)"),
                       ("delta", "saturation level, eq. (13)")):
        check.add_argument(f"--{name}", type=_floats, required=True, help=what)
    check.add_argument("--sat-sta-only", action="store_true",
                       help="check (29) only, not Levant's STA conditions")
    check.set_defaults(func=_cmd_gains_check)
    design = gsub.add_parser("design", help="print the designed gains of the four laws",
                             description="Apply the design procedure (satsta.design).")
    design.add_argument("--vehicle", default="leonard", help="preset name or TOML path")
    design.add_argument("--design", default=None, help="gain-design TOML")
    design.set_defaults(func=_cmd_gains_design)

    pid = sub.add_parser("pid", help="the linear PID design",
                         description="Pole placement of the PID on the linearised channels.")
    psub = pid.add_subparsers(dest="pid_command", required=True, metavar="ACTION")
    pdesign = psub.add_parser(
        "design", help="design the depth and yaw PID; print gains, margins, step information",
        description="Place the poles of eq. (42)'s PID on the linearised depth and yaw "
        "channels (with thruster lag) and print the gains, gain/phase/stability margins, "
        "bandwidth and step information of the continuous and the sampled loop (ZOH and one "
        "sample of computational delay); with --out, write Bode, Nyquist and step plots.")
    pdesign.add_argument("--vehicle", default="leonard", help="preset name or TOML path")
    pdesign.add_argument("--design", default=None, help="gain-design TOML (default: the "
                         "vehicle's; its pid_bandwidth and pid_damping are the defaults)")
    pdesign.add_argument("--bandwidth", type=float, default=None,
                         help="w_n of the dominant pair, rad/s (depth and yaw)")
    pdesign.add_argument("--damping", type=float, default=None,
                         help="damping ratio zeta of the pair (depth and yaw)")
    pdesign.add_argument("--out", type=Path, default=None, metavar="DIR",
                         help="directory for the PNG plots")
    pdesign.set_defaults(func=_cmd_pid_design)

    cmp_lin = sub.add_parser(
        "compare-linear", help="the linear PID design against the co-simulation",
        description="FMU-derived against analytic linearisation; depth steps, linear "
        "prediction against the co-simulated PID (small, and large with and without thrust "
        "limits); disturbance-rejection frequency responses of the four laws against the "
        "PID's predicted |G S|. Writes figures, compare_linear.md and compare_linear.json.")
    cmp_lin.add_argument("--vehicle", default="leonard", help="preset name")
    cmp_lin.add_argument("--out", type=Path, default=Path("out/compare-linear"), metavar="DIR",
                         help="output directory (default out/compare-linear)")
    cmp_lin.set_defaults(func=_cmd_compare_linear)

    fmu = sub.add_parser("fmu", help="the AUVPlant and AUVController FMUs",
                         description="Write, describe and validate the FMUs.")
    fsub = fmu.add_subparsers(dest="fmu_command", required=True, metavar="ACTION")
    build = fsub.add_parser("build", help="write AUVPlant.fmu and AUVController.fmu",
                            description="Write the FMUs that the installation built into DIR.")
    build.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory")
    build.set_defaults(func=_cmd_fmu_build)
    info = fsub.add_parser("info", help="print an FMU's interface",
                           description="Print the variables of an FMU by causality.")
    info.add_argument("fmu", type=Path, metavar="FMU")
    info.set_defaults(func=_cmd_fmu_info)
    validate = fsub.add_parser("validate", help="check FMUs with fmpy's validator",
                               description="Exit 1 if fmpy reports a problem.")
    validate.add_argument("fmus", type=Path, nargs="+", metavar="FMU")
    validate.set_defaults(func=_cmd_fmu_validate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``satsta`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from cosim.fmu_files import FmuNotFoundError
    from cosim.master import CosimError
    from cosim.scenario import ScenarioError
    from satsta.design import DesignError
    from satsta.laws import GainError
    from satsta.vehicle import VehicleError

    try:
        return args.func(args)
    except (UserError, VehicleError, GainError, DesignError, FmuNotFoundError, ScenarioError,
            OSError) as exc:
        print(f"satsta: error: {exc}", file=sys.stderr)
        return 2
    except CosimError as exc:
        print(f"satsta: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("satsta: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
