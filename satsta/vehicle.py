"""Vehicle parameters: the data of Fossen's 6-DOF model, eqs. (1)-(2), and their presets.

A vehicle is plain data. It is validated once, on construction, so that the model
functions (``satsta.dynamics``) and the thruster functions (``satsta.thrusters``)
can assume it is physically meaningful. Presets are TOML files in
``satsta/presets``; a user adds a vehicle by writing such a file and passing its
path wherever a preset name is accepted.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

PRESET_DIR = Path(__file__).parent / "presets"
DOF_NAMES = ("x", "y", "z", "phi", "theta", "psi")

_UNIT_TOLERANCE = 1e-9


class VehicleError(ValueError):
    """A vehicle parameter is missing, malformed or physically impossible."""


@dataclass(frozen=True, eq=False)
class Thruster:
    """One thruster: where it sits, which way it pushes, its limits and lag.

    Parameters
    ----------
    position : array_like, shape (3,)
        Point of application in the body frame, m.
    direction : array_like, shape (3,)
        Unit vector of positive thrust in the body frame.
    f_min, f_max : float
        Force limits, N (``f_min < f_max``).
    time_constant : float
        First-order lag from commanded to produced force, s (0 means no lag).
    name : str
        Label for reports.
    """

    position: np.ndarray
    direction: np.ndarray
    f_min: float
    f_max: float
    time_constant: float = 0.0
    name: str = ""


@dataclass(frozen=True, eq=False)
class Vehicle:
    """Parameters of Fossen's 6-DOF model, eq. (1), in SI units.

    Parameters
    ----------
    name : str
        Preset name or label.
    mass : float
        Rigid-body mass m, kg.
    inertia : ndarray, shape (3, 3)
        Inertia tensor about the centre of gravity, body axes, kg m².
    r_g, r_b : ndarray, shape (3,)
        Centres of gravity and buoyancy w.r.t. the body origin, m.
    gravity : float
        Gravitational acceleration, m/s².
    buoyancy : float
        Buoyancy force B, N. The weight is W = m g.
    added_mass : ndarray, shape (6,)
        Magnitudes of the diagonal added mass, M_A = diag(added_mass).
    linear_damping, quadratic_damping : ndarray, shape (6,)
        D(ν) = diag(linear_damping) + diag(quadratic_damping) |ν|.
    thrusters : tuple of Thruster
        The thruster set.
    actuated : ndarray of bool, shape (6,)
        DOFs the thruster set must be able to actuate.
    control_period : float
        The vehicle's usual controller sample period, s (metadata).
    """

    name: str
    mass: float
    inertia: np.ndarray
    r_g: np.ndarray
    r_b: np.ndarray
    gravity: float
    buoyancy: float
    added_mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    thrusters: tuple[Thruster, ...]
    actuated: np.ndarray = field(default_factory=lambda: np.ones(6, dtype=bool))
    control_period: float = 0.05
    description: str = ""

    def __post_init__(self) -> None:
        _validate(self)
        from satsta.dynamics import mass_matrix, rigid_body_mass  # local: avoids an import cycle

        # M and M⁻¹ are constant; cached because every model evaluation needs them.
        object.__setattr__(self, "_M_RB", rigid_body_mass(self))
        m = mass_matrix(self)
        object.__setattr__(self, "_M", m)
        object.__setattr__(self, "_M_inv", np.linalg.inv(m))
        from satsta.thrusters import configuration_matrix

        b = configuration_matrix(self)
        object.__setattr__(self, "_B", b)
        object.__setattr__(self, "_B_pinv", np.linalg.pinv(b))

    @property
    def M(self) -> np.ndarray:
        """M = M_RB + M_A of eq. (1)."""
        return self._M

    @property
    def M_RB(self) -> np.ndarray:
        """The rigid-body part M_RB of M."""
        return self._M_RB

    @property
    def M_inv(self) -> np.ndarray:
        """M⁻¹."""
        return self._M_inv

    @property
    def B(self) -> np.ndarray:
        """The 6×n thruster configuration matrix, τ = B f."""
        return self._B

    @property
    def B_pinv(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverse of :attr:`B`."""
        return self._B_pinv

    @property
    def weight(self) -> float:
        """Weight W = m g, N."""
        return self.mass * self.gravity

    @property
    def net_buoyancy(self) -> float:
        """B − W, N (positive: the vehicle floats up)."""
        return self.buoyancy - self.weight

    def replace(self, **changes: Any) -> Vehicle:
        """A copy with some fields changed (validated again).

        Array fields may be given as lists; they are converted like in
        :func:`vehicle_from_dict`.
        """
        return dataclasses.replace(self, **_coerce_fields(changes))


def _coerce_fields(values: dict[str, Any]) -> dict[str, Any]:
    out = dict(values)
    for key in ("inertia", "r_g", "r_b", "added_mass", "linear_damping", "quadratic_damping"):
        if key in out:
            out[key] = np.array(out[key], dtype=float)
    if "actuated" in out:
        out["actuated"] = np.array(out["actuated"], dtype=bool)
    for key in ("mass", "gravity", "buoyancy", "control_period"):
        if key in out:
            out[key] = float(out[key])
    return out


def _finite(where: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise VehicleError(f"{where}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise VehicleError(f"{where}: must be finite, got {arr.tolist()}")
    return arr


def _validate(v: Vehicle) -> None:
    mass = float(_finite("mass", v.mass, ()))
    if mass <= 0.0:
        raise VehicleError(f"mass: must be positive, got {mass}")
    inertia = _finite("inertia", v.inertia, (3, 3))
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        raise VehicleError("inertia: must be symmetric")
    if np.linalg.eigvalsh(inertia).min() <= 0.0:
        raise VehicleError("inertia: must be positive definite")
    _finite("r_g", v.r_g, (3,))
    _finite("r_b", v.r_b, (3,))
    for key in ("gravity", "buoyancy"):
        if float(_finite(key, getattr(v, key), ())) < 0.0:
            raise VehicleError(f"{key}: must be non-negative, got {getattr(v, key)}")
    for key in ("added_mass", "linear_damping", "quadratic_damping"):
        arr = _finite(key, getattr(v, key), (6,))
        if key != "added_mass" and np.any(arr < 0.0):
            raise VehicleError(f"{key}: must be non-negative (dissipative), got {arr.tolist()}")
    # Negative added mass is physical for no hull we model, but the check that
    # matters is that M = M_RB + M_A is positive definite.
    from satsta.dynamics import mass_matrix  # local: dynamics imports this module

    m_total = mass_matrix(v)
    if np.linalg.eigvalsh(0.5 * (m_total + m_total.T)).min() <= 0.0:
        raise VehicleError("added_mass: M = M_RB + M_A is not positive definite")
    period = float(_finite("control_period", v.control_period, ()))
    if period <= 0.0:
        raise VehicleError(f"control_period: must be positive, got {period}")
    actuated = np.asarray(v.actuated)
    if actuated.shape != (6,) or actuated.dtype != bool:
        raise VehicleError("actuated: expected 6 booleans")
    if len(v.thrusters) == 0:
        raise VehicleError("thruster: at least one thruster is needed")
    for i, t in enumerate(v.thrusters):
        where = f"thruster[{i}]" + (f" ({t.name})" if t.name else "")
        _finite(f"{where}.position", t.position, (3,))
        d = _finite(f"{where}.direction", t.direction, (3,))
        if abs(np.linalg.norm(d) - 1.0) > _UNIT_TOLERANCE:
            raise VehicleError(
                f"{where}.direction: must be a unit vector, |d| = {np.linalg.norm(d)}"
            )
        f_min = float(_finite(f"{where}.f_min", t.f_min, ()))
        f_max = float(_finite(f"{where}.f_max", t.f_max, ()))
        if not f_min < f_max:
            raise VehicleError(f"{where}: f_min must be below f_max, got {f_min} >= {f_max}")
        if float(_finite(f"{where}.time_constant", t.time_constant, ())) < 0.0:
            raise VehicleError(f"{where}.time_constant: must be non-negative")
    from satsta.thrusters import configuration_matrix  # local: thrusters imports this module

    b = configuration_matrix(v)[actuated]
    if np.linalg.matrix_rank(b) < int(actuated.sum()):
        missing = [DOF_NAMES[i] for i in np.flatnonzero(actuated)]
        raise VehicleError(
            f"thruster: the configuration matrix is rank-deficient for the actuated DOFs {missing}"
        )


_VEHICLE_KEYS = {
    "name",
    "description",
    "source",
    "mass",
    "inertia",
    "r_g",
    "r_b",
    "gravity",
    "buoyancy",
    "volume",
    "density",
    "added_mass",
    "linear_damping",
    "quadratic_damping",
    "actuated",
    "control_period",
    "thruster",
}
_THRUSTER_KEYS = {"name", "position", "direction", "f_min", "f_max", "time_constant"}


def vehicle_from_dict(data: dict[str, Any], where: str = "vehicle") -> Vehicle:
    """Build a validated :class:`Vehicle` from a TOML-like mapping.

    ``buoyancy`` (N) may be replaced by ``volume`` (m³) and ``density`` (kg/m³).

    Raises
    ------
    VehicleError
        For an unknown or missing key, or an invalid value; the message names
        ``where`` and the key.
    """
    unknown = set(data) - _VEHICLE_KEYS
    if unknown:
        raise VehicleError(f"{where}: unknown key(s) {sorted(unknown)}")
    required = ("mass", "inertia", "added_mass", "linear_damping", "quadratic_damping", "thruster")
    for key in required:
        if key not in data:
            raise VehicleError(f"{where}: missing key '{key}'")
    gravity = float(data.get("gravity", 9.81))
    if "buoyancy" in data:
        if "volume" in data or "density" in data:
            raise VehicleError(f"{where}: give either 'buoyancy' or 'volume' and 'density'")
        buoyancy = data["buoyancy"]
    elif "volume" in data:
        buoyancy = float(data["volume"]) * float(data.get("density", 1000.0)) * gravity
    else:
        raise VehicleError(f"{where}: missing key 'buoyancy' (or 'volume' and 'density')")
    thrusters = []
    for i, t in enumerate(data["thruster"]):
        unknown = set(t) - _THRUSTER_KEYS
        if unknown:
            raise VehicleError(f"{where}: thruster[{i}]: unknown key(s) {sorted(unknown)}")
        try:
            thrusters.append(
                Thruster(
                    position=np.array(t["position"], dtype=float),
                    direction=np.array(t["direction"], dtype=float),
                    f_min=float(t["f_min"]),
                    f_max=float(t["f_max"]),
                    time_constant=float(t.get("time_constant", 0.0)),
                    name=str(t.get("name", f"T{i + 1}")),
                )
            )
        except KeyError as exc:
            raise VehicleError(f"{where}: thruster[{i}]: missing key {exc}") from None
    fields = {
        "name": str(data.get("name", where)),
        "description": str(data.get("description", "")),
        "mass": data["mass"],
        "inertia": data["inertia"],
        "r_g": data.get("r_g", [0.0, 0.0, 0.0]),
        "r_b": data.get("r_b", [0.0, 0.0, 0.0]),
        "gravity": gravity,
        "buoyancy": buoyancy,
        "added_mass": data["added_mass"],
        "linear_damping": data["linear_damping"],
        "quadratic_damping": data["quadratic_damping"],
        "actuated": data.get("actuated", [True] * 6),
        "control_period": data.get("control_period", 0.05),
    }
    try:
        return Vehicle(thrusters=tuple(thrusters), **_coerce_fields(fields))
    except VehicleError as exc:
        raise VehicleError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise VehicleError(f"{where}: {exc}") from None


def preset_names() -> list[str]:
    """Names of the presets shipped with the package."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a vehicle preset by name (``"leonard"``) or from a TOML file path.

    Raises
    ------
    VehicleError
        If no such preset or file exists, or its content is invalid.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        path = PRESET_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise VehicleError(
                f"unknown vehicle preset '{name_or_path}' (known: {', '.join(preset_names())})"
            )
    if not path.is_file():
        raise VehicleError(f"{path}: no such vehicle file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise VehicleError(f"{path}: not valid TOML: {exc}") from None
    data.setdefault("name", path.stem)
    return vehicle_from_dict(data, where=str(path))
