"""``satsta reference``: the four laws in the pure-Python reference loop, with RMSE and INT."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from cosim.cli.arguments import dof_mask_option, load_design

__all__ = ["add_parsers"]


def _cmd_reference(args: argparse.Namespace) -> int:
    from cosim.report import metrics_table, write_text_atomic
    from satsta.metrics import tracking_metrics
    from satsta.reference import compare_laws
    from satsta.trajectory import nominal_depth_yaw

    vehicle, _, gains = load_design(args.vehicle, args.design)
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
        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / "reference_metrics.md", table + "\n")
        print(f"\nwrote {args.out / 'reference_metrics.md'}")
    return 0


def add_parsers(sub: Any) -> None:
    """Add ``reference`` to the subcommands ``sub``."""
    ref = sub.add_parser(
        "reference",
        help="run the four laws in the pure-Python reference loop and print RMSE/INT",
        description="Run Sat-STA, STA, adaptive STA and PID against the vehicle along the "
        "nominal depth + yaw trajectory and print the paper's criteria (43)-(44).",
    )
    ref.add_argument("--vehicle", default="leonard", help="preset name or TOML path")
    ref.add_argument("--design", default=None, help="gain-design TOML (default: the vehicle's)")
    ref.add_argument("--step", type=float, default=0.005, help="RK4 step, s (default 0.005)")
    ref.add_argument("--mask", type=dof_mask_option, default=dof_mask_option("z,psi"),
                     help="controlled DOFs, e.g. z,psi (default)")
    ref.add_argument("--out", type=Path, default=None, help="directory for the table")
    ref.set_defaults(func=_cmd_reference)
