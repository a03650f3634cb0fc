"""What the ``satsta`` commands share: one-line user errors and the options that repeat."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from satsta.conventions import DOF_NAMES, dof_mask

__all__ = ["UserError", "add_estimator_option", "dof_mask_option", "floats", "load_design"]


class UserError(Exception):
    """A mistake in the command line or in a file the user gave: reported in one line."""


def floats(text: str) -> list[float]:
    """An option's numbers, separated by commas or blanks."""
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers separated by commas, got {text!r}"
        ) from None


def dof_mask_option(text: str) -> np.ndarray:
    """The DOF mask of an option's comma-separated DOF names (``z,psi``)."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in DOF_NAMES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"expected DOF names from {', '.join(DOF_NAMES)}, got {text!r}"
        )
    return dof_mask(names)


def add_estimator_option(parser: argparse.ArgumentParser) -> None:
    """``--estimator {none,ekf}``: what the controllers are fed."""
    parser.add_argument("--estimator", choices=("none", "ekf"), default=None,
                        help="feed the controller the EKF's estimates (default: the scenario's)")


def load_design(vehicle_name: str, design: str | None) -> tuple[Any, Any, dict[str, Any]]:
    """The vehicle of ``--vehicle``, the design inputs of ``--design`` (default: the
    vehicle's) and the gains they give."""
    from satsta.design import design_gains
    from satsta.design import load_design as load_inputs
    from satsta.vehicle import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    inputs = load_inputs(design or Path(vehicle_name).stem)
    return vehicle, inputs, design_gains(vehicle, inputs)
