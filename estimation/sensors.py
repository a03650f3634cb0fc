"""Models of Leonard's navigation sensors (NOTES.md §4) and the ideal signals they read.

Three sensors, each with its own sample rate and its own random stream:

* **IMU** (MPU-6000 class): 3-axis gyro and 3-axis accelerometer. Each axis reads
  ideal + bias + white noise, optionally quantised. The bias is a constant part
  plus a random walk.
* **Depth** (MS5803-02BA class): pressure depth ``z + offset + noise``, optionally
  quantised to the sensor's resolution (0.24 mm of water).
* **Magnetometer** (HMC5883L class): modelled at the level of its output, a
  tilt-compensated heading. Hard iron is a body-fixed field offset, given as a
  fraction of the horizontal field, which turns into the heading-dependent
  "one-cycle" error of a real compass; plus a constant heading offset
  (misalignment, declination left over) and white noise.

Conventions (ARCHITECTURE.md): SI units, angles in radians, NED earth frame with z
down, body frame x forward, y starboard, z down. Both the IMU and the pressure port
are taken to sit at the body origin (no lever arm).

**Specific force.** The accelerometer measures f_b = Rᵀ (a_earth − g e_z), the
non-gravitational acceleration in body axes. At rest and level it reads
``[0, 0, −g]``: the reaction to gravity points up, which is −z in a z-down frame,
exactly as a real accelerometer at rest reads "+1 g upwards". In free fall it reads
zero.

**White noise from a noise density.** A datasheet density ND (unit/√Hz) is taken
as the continuous-time density of the IEEE-952 / Kalibr model: the random walk of
the integrated signal (angle or velocity random walk) is ND per √s. A sampled
white sequence with that random walk has σ = ND·√f_s, i.e. an equivalent noise
bandwidth of f_s (the ±f_s/2 band, two-sided). This is what the navigation
filter's Q assumes. If instead the device's digital low-pass filter limits the
one-sided bandwidth to B < f_s/2, the true per-sample σ is ND·√B, smaller; the
model is then conservative.

**Bias random walk.** b_{k+1} = b_k + σ_bw √Δt w_k, with Δt = 1/rate and w_k
standard normal, so Var(b_k − b_0) = σ_bw² k Δt grows linearly in time. σ_bw is in
unit/√s (rad/s/√s for the gyro, m/s²/√s for the accelerometer). The MPU-6000
datasheet gives no bias-instability figure; the defaults are assumed values
typical of consumer MEMS.

**Configuration** is a mapping shaped like a scenario's ``[sensors]`` TOML table;
every key is optional and falls back to the default shown::

    [sensors.imu]
    rate = 100.0                      # Hz; drives the filter's prediction
    gyro_noise_density = 8.7266e-5    # rad/s/√Hz (MPU-6000: 0.005 °/s/√Hz)
    gyro_bias = [0.0, 0.0, 0.0]       # rad/s, constant part (after calibration)
    gyro_bias_random_walk = 1.0e-5    # rad/s/√s (assumed)
    gyro_resolution = 0.0             # rad/s per LSB, 0 = no quantisation
                                      #   (±250 °/s range: 1.3323e-4)
    accel_noise_density = 3.9227e-3   # m/s²/√Hz (MPU-6000: 400 µg/√Hz)
    accel_bias = [0.0, 0.0, 0.0]      # m/s² (datasheet zero-g offset ±0.49, ±0.78 z)
    accel_bias_random_walk = 1.0e-4   # m/s²/√s (assumed)
    accel_resolution = 0.0            # m/s² per LSB, 0 = off (±2 g range: 5.9855e-4)

    [sensors.depth]
    rate = 20.0                       # Hz, at most the IMU rate
    noise = 0.01                      # m, σ in water (NOTES: 0.005–0.02)
    offset = 0.0                      # m, constant (atmospheric pressure, density)
    resolution = 0.0                  # m, 0 = off (MS5803-02BA: 2.4e-4)

    [sensors.magnetometer]
    rate = 20.0                       # Hz, at most the IMU rate
    heading_noise = 0.026180          # rad, σ (HMC5883L: 1–2°; default 1.5°)
    heading_offset = 0.0              # rad, constant heading error
    hard_iron = [0.0, 0.0]            # body x, y field offset / horizontal field, |h| < 1

An unknown key, a negative noise figure, a non-positive rate or a depth or
magnetometer rate above the IMU rate raises :class:`ValueError` naming the key,
e.g. ``sensors.depth.rate: 200.0 Hz exceeds sensors.imu.rate (100.0 Hz) ...``.

**Random streams.** Each sensor channel (``imu.gyro``, ``imu.accel``, ``depth``,
``magnetometer``) draws from its own :class:`numpy.random.Generator`, seeded by a
child of the user's seed whose spawn key is derived from the channel's *name*
(not from an order or a count). The same seed gives bit-identical measurements,
and changing one sensor's figures or rate leaves every other sensor's noise
sequence unchanged. Each channel draws the same number of normals per sample
whatever its figures, so a noise figure scales the sequence instead of shifting it.
A channel draws its normals a chunk at a time (one ``standard_normal`` call per
256 samples) and serves them in stream order, so sample-by-sample and block
sampling, in any mix, give the same measurements bit for bit.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from satsta.conventions import wrap_angle
from satsta.kinematics import rotation
from satsta.vehicle import Vehicle

__all__ = [
    "DepthConfig",
    "DepthSensor",
    "IdealSignals",
    "Imu",
    "ImuConfig",
    "ImuSample",
    "ImuSeries",
    "Magnetometer",
    "MagnetometerConfig",
    "MeasurementSeries",
    "Measurements",
    "SensorConfig",
    "SensorSuite",
    "channel_seed",
    "ideal_signals",
]

#: Standard gravity, used only to convert the datasheet's µg figures.
G0 = 9.80665
#: MPU-6000 gyro noise density, 0.005 °/s/√Hz, in rad/s/√Hz.
GYRO_NOISE_DENSITY = math.radians(0.005)
#: MPU-6000 accelerometer noise density, 400 µg/√Hz, in m/s²/√Hz.
ACCEL_NOISE_DENSITY = 400e-6 * G0
#: Default heading σ of the HMC5883L class, 1.5° (NOTES.md: 1–2°).
HEADING_NOISE = math.radians(1.5)

# A sample is due once t·rate reaches its index to within this many samples; it
# absorbs the rounding of t = k·h for master steps h that divide the period.
_SCHEDULE_EPS = 1e-6


# --------------------------------------------------------------------------- config


def _is_number(value: Any) -> bool:
    # bool is an int subclass, and `rate = true` is a typo, not 1 Hz.
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _scalar(where: str, value: Any, *, positive: bool = False, signed: bool = False) -> float:
    if not _is_number(value) or not math.isfinite(float(value)):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    x = float(value)
    if positive and not x > 0.0:
        raise ValueError(f"{where}: must be positive, got {x}")
    if not positive and not signed and x < 0.0:
        raise ValueError(f"{where}: must be non-negative, got {x}")
    return x


def _vector(where: str, value: Any, n: int) -> tuple[float, ...]:
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{where}: expected a list of {n} numbers, got {value!r}") from None
    if len(items) != n or not all(_is_number(v) and math.isfinite(float(v)) for v in items):
        raise ValueError(f"{where}: expected a list of {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in items)


# Which fields are signed vectors/scalars; the rest are non-negative figures or rates.
_SIGNED = {"offset", "heading_offset"}
_VECTORS = {"gyro_bias": 3, "accel_bias": 3, "hard_iron": 2}


def _check_fields(obj: Any, where: str) -> None:
    """Validate and normalise the fields of a sensor config dataclass in place."""
    for f in fields(obj):
        if f.name == "where":  # the table's label, not a figure
            continue
        key = f"{where}.{f.name}"
        value = getattr(obj, f.name)
        if f.name in _VECTORS:
            norm: Any = _vector(key, value, _VECTORS[f.name])
        elif f.name == "rate":
            norm = _scalar(key, value, positive=True)
        else:
            norm = _scalar(key, value, signed=f.name in _SIGNED)
        object.__setattr__(obj, f.name, norm)


def config_from_mapping(cls: type, data: Any, where: str) -> Any:
    """The config dataclass ``cls`` from a TOML-like table; errors name ``where.key``."""
    if data is None:
        return cls(where=where)
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a table, got {type(data).__name__}")
    known = {f.name for f in fields(cls)} - {"where"}
    for key in data:
        if key not in known:
            raise ValueError(f"{where}.{key}: unknown key; expected one of {sorted(known)}")
    return cls(**dict(data), where=where)


@dataclass(frozen=True)
class ImuConfig:
    """Figures of the MPU-6000-class IMU; see the module docstring for keys and units.

    Parameters
    ----------
    rate : float
        Sample rate, Hz. The IMU drives the filter's prediction.
    gyro_noise_density, accel_noise_density : float
        White-noise densities, rad/s/√Hz and m/s²/√Hz; per-sample σ = ND·√rate.
    gyro_bias, accel_bias : sequence of 3 float
        Constant bias part, rad/s and m/s², body axes.
    gyro_bias_random_walk, accel_bias_random_walk : float
        Bias random-walk densities, rad/s/√s and m/s²/√s.
    gyro_resolution, accel_resolution : float
        Quantisation step (one LSB), 0 for none.
    where : str
        Name of the table, used in error messages (not a figure).
    """

    rate: float = 100.0
    gyro_noise_density: float = GYRO_NOISE_DENSITY
    gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gyro_bias_random_walk: float = 1.0e-5
    gyro_resolution: float = 0.0
    accel_noise_density: float = ACCEL_NOISE_DENSITY
    accel_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_bias_random_walk: float = 1.0e-4
    accel_resolution: float = 0.0
    where: str = field(default="sensors.imu", compare=False, repr=False)

    def __post_init__(self) -> None:
        _check_fields(self, self.where)

    @property
    def gyro_sigma(self) -> float:
        """Per-sample white-noise σ of the gyro, ND·√rate (rad/s)."""
        return self.gyro_noise_density * math.sqrt(self.rate)

    @property
    def accel_sigma(self) -> float:
        """Per-sample white-noise σ of the accelerometer, ND·√rate (m/s²)."""
        return self.accel_noise_density * math.sqrt(self.rate)


@dataclass(frozen=True)
class DepthConfig:
    """Figures of the MS5803-02BA-class pressure depth sensor.

    Parameters
    ----------
    rate : float
        Sample rate, Hz (at most the IMU rate).
    noise : float
        White-noise σ, m.
    offset : float
        Constant offset, m (signed).
    resolution : float
        Quantisation step, m; 0 for none (datasheet: 2.4e-4 m).
    where : str
        Name of the table, used in error messages.
    """

    rate: float = 20.0
    noise: float = 0.01
    offset: float = 0.0
    resolution: float = 0.0
    where: str = field(default="sensors.depth", compare=False, repr=False)

    def __post_init__(self) -> None:
        _check_fields(self, self.where)


@dataclass(frozen=True)
class MagnetometerConfig:
    """Figures of the HMC5883L-class magnetometer, modelled as a heading sensor.

    Parameters
    ----------
    rate : float
        Sample rate, Hz (at most the IMU rate).
    heading_noise : float
        White-noise σ of the heading, rad.
    heading_offset : float
        Constant heading error, rad (signed).
    hard_iron : sequence of 2 float
        Body-fixed field offset along body x and y, as a fraction of the
        horizontal field strength; must have norm < 1 (else the heading is not
        defined for every orientation).
    where : str
        Name of the table, used in error messages.
    """

    rate: float = 20.0
    heading_noise: float = HEADING_NOISE
    heading_offset: float = 0.0
    hard_iron: tuple[float, float] = (0.0, 0.0)
    where: str = field(default="sensors.magnetometer", compare=False, repr=False)

    def __post_init__(self) -> None:
        _check_fields(self, self.where)
        if math.hypot(*self.hard_iron) >= 1.0:
            raise ValueError(
                f"{self.where}.hard_iron: norm must be below 1 (a fraction of the "
                f"horizontal field), got {list(self.hard_iron)}"
            )


@dataclass(frozen=True)
class SensorConfig:
    """The whole ``[sensors]`` table: IMU, depth sensor and magnetometer.

    Parameters
    ----------
    imu, depth, magnetometer : ImuConfig, DepthConfig, MagnetometerConfig
        The three sensors' figures.

    Raises
    ------
    ValueError
        If the depth or magnetometer rate exceeds the IMU rate: the filter
        predicts at the IMU rate, so a faster aiding sensor would have samples
        with no prediction step to attach to.
    """

    imu: ImuConfig = field(default_factory=ImuConfig)
    depth: DepthConfig = field(default_factory=DepthConfig)
    magnetometer: MagnetometerConfig = field(default_factory=MagnetometerConfig)

    def __post_init__(self) -> None:
        for name in ("depth", "magnetometer"):
            sub = getattr(self, name)
            if sub.rate > self.imu.rate:
                raise ValueError(
                    f"{sub.where}.rate: {sub.rate} Hz exceeds {self.imu.where}.rate "
                    f"({self.imu.rate} Hz), which drives the prediction"
                )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, where: str = "sensors") -> SensorConfig:
        """Build and validate a config from a ``[sensors]``-shaped mapping.

        Parameters
        ----------
        data : mapping or None
            ``{"imu": {...}, "depth": {...}, "magnetometer": {...}}``; any table or
            key may be left out (defaults apply). None gives all defaults.
        where : str
            Prefix of the keys in error messages.

        Returns
        -------
        SensorConfig

        Raises
        ------
        ValueError
            Unknown table or key, a value of the wrong type, a negative figure,
            a non-positive rate, or an aiding rate above the IMU rate; the
            message starts with the full key, e.g. ``sensors.imu.rate: ...``.
        """
        data = {} if data is None else data
        if not isinstance(data, Mapping):
            raise ValueError(f"{where}: expected a table, got {type(data).__name__}")
        tables = {"imu": ImuConfig, "depth": DepthConfig, "magnetometer": MagnetometerConfig}
        for key in data:
            if key not in tables:
                raise ValueError(f"{where}.{key}: unknown key; expected one of {sorted(tables)}")
        return cls(
            **{
                name: config_from_mapping(kind, data.get(name), f"{where}.{name}")
                for name, kind in tables.items()
            }
        )


# ------------------------------------------------------------------------ seeding


def channel_seed(seed: int | np.random.SeedSequence, name: str) -> np.random.SeedSequence:
    """The named child of ``seed`` that seeds one sensor channel.

    Parameters
    ----------
    seed : int or numpy.random.SeedSequence
        The user's seed (for example a scenario's or a Monte Carlo run's).
    name : str
        Channel name, e.g. ``"imu.gyro"``.

    Returns
    -------
    numpy.random.SeedSequence
        A child whose spawn key is the parent's extended by ``crc32(name)``: it
        depends only on the seed and the name, not on which other channels exist
        or in what order they were created.
    """
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return np.random.SeedSequence(
        root.entropy,
        spawn_key=(*root.spawn_key, zlib.crc32(name.encode())),
        pool_size=root.pool_size,
    )


def _rng(seed: int | np.random.SeedSequence, name: str) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(channel_seed(seed, name)))


class _Normals:
    """A channel's scaled standard normals σ w, drawn from its own Generator a chunk at a time.

    ``Generator.standard_normal`` fills its output one normal after the other from
    the stream (row-major for a 2-D shape), so the k-th normal served here is the
    stream's k-th normal however the draws are chunked, and σ w is the same IEEE
    product whether numpy or Python forms it: :meth:`next` and :meth:`take` are
    bit-identical to drawing ``width`` normals per sample with one call each and
    scaling them. Drawing ahead costs one ``standard_normal`` call (~1 µs) per
    chunk instead of one per sample.

    Parameters
    ----------
    rng : numpy.random.Generator
        The channel's stream; nothing else may draw from it.
    scale : float or sequence of float
        σ of each of the ``width`` normals of a sample (one float: width 1,
        served as floats; a sequence: served as lists of floats).
    chunk : int
        Samples drawn at a time (the first draw happens at the first sample).
    """

    def __init__(self, rng: np.random.Generator, scale: Any, chunk: int = 256) -> None:
        self._rng = rng
        self._scale = np.asarray(scale, dtype=float)
        self._tail: tuple[int, ...] = self._scale.shape
        self._chunk = chunk
        self._rows: Any = iter(())  # the drawn samples not yet served

    def next(self) -> Any:
        """The next sample: a float (width 1) or a list of ``width`` floats."""
        try:
            return next(self._rows)
        except StopIteration:
            self._rows = iter(self.take(self._chunk).tolist())
            return next(self._rows)

    def take(self, n: int) -> NDArray[np.float64]:
        """The next ``n`` samples as an array, (n,) or (n, width)."""
        held = list(self._rows)
        self._rows = iter(held[n:])
        if len(held) >= n:
            return np.array(held[:n], dtype=float).reshape((n, *self._tail))
        fresh = self._rng.standard_normal((n - len(held), *self._tail)) * self._scale
        if not held:
            return fresh
        return np.concatenate((np.array(held, dtype=float).reshape((-1, *self._tail)), fresh))


def _quantise(x: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    # Round to the nearest LSB, as the ADC's transfer function does.
    return np.round(x / step) * step if step > 0.0 else x


def _quantise_scalar(x: float, step: float) -> float:
    """:func:`_quantise` of one float, bit-identical (half to even, signed zeros kept)."""
    if not step > 0.0:
        return x
    r = x / step
    if not math.isfinite(r):
        return r * step
    q = float(round(r))  # round() is half-to-even, as np.round
    if q == 0.0:
        q = math.copysign(0.0, r)  # np.round(-0.3) is -0.0
    return q * step


# ------------------------------------------------------------------------ signals


class IdealSignals(NamedTuple):
    """What the plant outputs for the sensors: the noise-free quantities they measure.

    Attributes
    ----------
    depth : float
        Depth of the pressure port, z (m, positive down).
    specific_force : ndarray, shape (3,)
        f_b = Rᵀ (a_earth − g e_z), body axes, m/s²; ``[0, 0, −g]`` at rest level.
    angular_rate : ndarray, shape (3,)
        ω = ν[3:] = [p, q, r], body axes, rad/s.
    heading : float
        Yaw ψ, rad.
    """

    depth: float
    specific_force: NDArray[np.float64]
    angular_rate: NDArray[np.float64]
    heading: float


def ideal_signals(
    vehicle: Vehicle, eta: ArrayLike, nu: ArrayLike, nu_dot: ArrayLike
) -> IdealSignals:
    """The ideal sensor signals of a vehicle in state (η, ν) accelerating at ν̇.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies the gravitational acceleration ``vehicle.gravity``.
    eta : array_like, shape (6,)
        η = [x, y, z, φ, θ, ψ].
    nu : array_like, shape (6,)
        ν = [u, v, w, p, q, r].
    nu_dot : array_like, shape (6,)
        ν̇ (only the linear part is used).

    Returns
    -------
    IdealSignals

    Notes
    -----
    With the earth-frame velocity R ν₁, a_earth = d/dt (R ν₁) = R (ν̇₁ + ω × ν₁),
    so the specific force at the body origin is

        f_b = Rᵀ (a_earth − g e_z) = ν̇₁ + ω × ν₁ − g Rᵀ e_z.

    The ω × ν₁ term is the transport acceleration: a vehicle turning at constant
    surge speed has ν̇₁ = 0 yet accelerates centripetally.
    """
    eta = np.asarray(eta, dtype=float)
    nu = np.asarray(nu, dtype=float)
    nu_dot = np.asarray(nu_dot, dtype=float)
    r = rotation(eta[3], eta[4], eta[5])
    omega = nu[3:].copy()
    # r[2] is e_zᵀ R, i.e. (Rᵀ e_z)ᵀ: the earth's down axis in body coordinates.
    f_b = nu_dot[:3] + np.cross(omega, nu[:3]) - vehicle.gravity * r[2]
    return IdealSignals(float(eta[2]), f_b, omega, float(eta[5]))


# ---------------------------------------------------------------------- the sensors


class ImuSample(NamedTuple):
    """One IMU sample: accelerometer (specific force, m/s²) and gyro (rad/s), body axes."""

    accel: NDArray[np.float64]
    gyro: NDArray[np.float64]


@dataclass(frozen=True)
class ImuSeries:
    """A block of IMU samples and the true biases that corrupted them.

    Attributes
    ----------
    accel, gyro : ndarray, shape (n, 3)
        Measurements.
    accel_bias, gyro_bias : ndarray, shape (n, 3)
        True bias of each sample (constant part plus random walk), for
        evaluating a filter against truth.
    """

    accel: NDArray[np.float64]
    gyro: NDArray[np.float64]
    accel_bias: NDArray[np.float64]
    gyro_bias: NDArray[np.float64]


class _BiasedChannel:
    """One 3-axis inertial channel: ideal + bias (constant + random walk) + white noise."""

    def __init__(
        self,
        rng: np.random.Generator,
        sigma: float,
        bias: tuple[float, ...],
        walk: float,
        rate: float,
        resolution: float,
    ) -> None:
        # Per sample: 3 white-noise terms σ w, then 3 bias steps σ_bw √Δt w.
        walk_step = walk / math.sqrt(rate)
        self._noise = _Normals(rng, (sigma,) * 3 + (walk_step,) * 3)
        self._resolution = resolution
        # The bias of the *next* sample, as floats (the per-sample path works on floats).
        self._bias = [float(b) for b in bias]

    @property
    def bias(self) -> NDArray[np.float64]:
        """The bias of the next sample (a copy)."""
        return np.array(self._bias)

    @bias.setter
    def bias(self, value: ArrayLike) -> None:
        self._bias = [float(b) for b in np.asarray(value, dtype=float).reshape(3)]

    def measure_one(self, ideal: Any) -> tuple[list[float], list[float]]:
        """One sample from the three ideal values, on floats.

        Bit-identical to :meth:`measure` with n = 1: the same six normals (the next
        row of the stream, see :class:`_Normals`), and the same IEEE operations in
        the same order (ideal + bias + σ w; bias + σ_bw √Δt w).
        """
        n0, n1, n2, n3, n4, n5 = self._noise.next()
        b0, b1, b2 = bias = self._bias
        i0, i1, i2 = ideal
        out = [i0 + b0 + n0, i1 + b1 + n1, i2 + b2 + n2]
        self._bias = [b0 + n3, b1 + n4, b2 + n5]
        res = self._resolution
        if res > 0.0:
            out = [_quantise_scalar(v, res) for v in out]
        return out, bias

    def measure(
        self, ideal: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = ideal.shape[0]
        # n rows of 6 scaled normals: columns 0-2 white noise σ w, 3-5 bias
        # increments; the stream's next 6 n normals, as n calls of measure_one
        # consume them.
        w = self._noise.take(n)
        steps = np.empty((n + 1, 3))
        steps[0] = self._bias
        steps[1:] = w[:, 3:]
        # Sequential cumsum: the same additions, in the same order, as a loop of
        # b += step, so block and sample-by-sample use are bit-identical.
        path = np.cumsum(steps, axis=0)
        bias = path[:n]
        self._bias = path[n].tolist()
        out = _quantise(ideal + bias + w[:, :3], self._resolution)
        return out, bias


class Imu:
    """MPU-6000-class IMU: gyro and accelerometer, each on its own random stream.

    Parameters
    ----------
    config : ImuConfig
        Figures.
    seed : int or numpy.random.SeedSequence
        Root seed; the channels use :func:`channel_seed` children ``"imu.gyro"``
        and ``"imu.accel"``.

    Notes
    -----
    Samples are assumed 1/rate apart: the bias random walk advances by one
    period per sample.
    """

    def __init__(self, config: ImuConfig, seed: int | np.random.SeedSequence) -> None:
        self.config = config
        c = config
        self._gyro = _BiasedChannel(
            _rng(seed, "imu.gyro"),
            c.gyro_sigma,
            c.gyro_bias,
            c.gyro_bias_random_walk,
            c.rate,
            c.gyro_resolution,
        )
        self._accel = _BiasedChannel(
            _rng(seed, "imu.accel"),
            c.accel_sigma,
            c.accel_bias,
            c.accel_bias_random_walk,
            c.rate,
            c.accel_resolution,
        )
        # The true biases of the last sample, as floats (arrays on access).
        self._last_ba: Any = self._accel._bias
        self._last_bg: Any = self._gyro._bias

    @property
    def last_accel_bias(self) -> NDArray[np.float64]:
        """True accelerometer bias of the last sample, m/s² (before any: the initial one)."""
        return np.array(self._last_ba, dtype=float)

    @property
    def last_gyro_bias(self) -> NDArray[np.float64]:
        """True gyro bias of the last sample, rad/s (before any: the initial one)."""
        return np.array(self._last_bg, dtype=float)

    def measure_values(self, specific_force: Any, angular_rate: Any) -> tuple[list, list]:
        """:meth:`measure` on three-element sequences of floats, returning lists.

        The cheapest form (the navigation block's): bit-identical to :meth:`measure`.
        """
        accel, self._last_ba = self._accel.measure_one(specific_force)
        gyro, self._last_bg = self._gyro.measure_one(angular_rate)
        return accel, gyro

    def measure_one(self, specific_force: Any, angular_rate: Any) -> ImuSample:
        """:meth:`measure` on three-element sequences, bit-identical and cheaper."""
        accel, gyro = self.measure_values(specific_force, angular_rate)
        return ImuSample(np.array(accel), np.array(gyro))

    def measure(self, specific_force: ArrayLike, angular_rate: ArrayLike) -> ImuSample:
        """One IMU sample from the ideal specific force and angular rate.

        Parameters
        ----------
        specific_force : array_like, shape (3,)
            f_b, m/s².
        angular_rate : array_like, shape (3,)
            ω, rad/s.

        Returns
        -------
        ImuSample
            The true biases of this sample are left in :attr:`last_accel_bias`
            and :attr:`last_gyro_bias`.
        """
        f = np.asarray(specific_force, dtype=float).reshape(-1)
        w = np.asarray(angular_rate, dtype=float).reshape(-1)
        if f.shape != (3,) or w.shape != (3,):
            raise ValueError(f"specific_force {f.shape} and angular_rate {w.shape}: expected (3,)")
        return self.measure_one(f.tolist(), w.tolist())

    def measure_series(self, specific_force: ArrayLike, angular_rate: ArrayLike) -> ImuSeries:
        """A block of consecutive samples; bit-identical to calling :meth:`measure` n times.

        Parameters
        ----------
        specific_force, angular_rate : array_like, shape (n, 3)
            Ideal signals at consecutive sample times.

        Returns
        -------
        ImuSeries
        """
        f = np.asarray(specific_force, dtype=float).reshape(-1, 3)
        w = np.asarray(angular_rate, dtype=float).reshape(-1, 3)
        if f.shape != w.shape:
            raise ValueError(f"specific_force {f.shape} and angular_rate {w.shape} differ")
        accel, ba = self._accel.measure(f)
        gyro, bg = self._gyro.measure(w)
        if len(f):
            self._last_ba, self._last_bg = ba[-1].copy(), bg[-1].copy()
        return ImuSeries(accel, gyro, ba, bg)


class DepthSensor:
    """MS5803-02BA-class pressure depth sensor: z + offset + white noise, quantised.

    Parameters
    ----------
    config : DepthConfig
        Figures.
    seed : int or numpy.random.SeedSequence
        Root seed; the sensor uses the :func:`channel_seed` child ``"depth"``.
    """

    def __init__(self, config: DepthConfig, seed: int | np.random.SeedSequence) -> None:
        self.config = config
        self._noise = _Normals(_rng(seed, "depth"), config.noise)

    def measure(self, depth: float) -> float:
        """One depth sample.

        Parameters
        ----------
        depth : float
            Ideal depth of the pressure port, m.

        Returns
        -------
        float
            ``depth + offset + noise``, quantised if ``resolution > 0``, m.
        """
        c = self.config
        # Bit-identical to measure_series on one value: the stream's next normal,
        # and (z + offset) + σ w in the same order.
        v = float(depth) + c.offset + self._noise.next()
        return _quantise_scalar(v, c.resolution) if c.resolution > 0.0 else v

    def measure_series(self, depth: ArrayLike) -> NDArray[np.float64]:
        """Consecutive samples, bit-identical to repeated :meth:`measure` calls.

        Parameters
        ----------
        depth : array_like, shape (n,)
            Ideal depths, m.

        Returns
        -------
        ndarray, shape (n,)
        """
        z = np.asarray(depth, dtype=float).reshape(-1)
        c = self.config
        return _quantise(
            z + c.offset + self._noise.take(z.shape[0]), c.resolution
        )


class Magnetometer:
    """HMC5883L-class magnetometer, modelled at its tilt-compensated heading output.

    Parameters
    ----------
    config : MagnetometerConfig
        Figures.
    seed : int or numpy.random.SeedSequence
        Root seed; the sensor uses the :func:`channel_seed` child ``"magnetometer"``.

    Notes
    -----
    In the levelled frame the horizontal field of strength H reads
    H [cos ψ, −sin ψ] along body x, y; a body-fixed hard-iron offset H [h_x, h_y]
    adds to it, so the heading computed from the field is

        ψ_m = atan2(sin ψ − h_y, cos ψ + h_x) + offset + noise,

    an error that varies once per turn with ψ, as on a real compass.
    """

    def __init__(self, config: MagnetometerConfig, seed: int | np.random.SeedSequence) -> None:
        self.config = config
        self._noise = _Normals(_rng(seed, "magnetometer"), config.heading_noise)

    def measure(self, heading: float) -> float:
        """One heading sample.

        Parameters
        ----------
        heading : float
            Ideal yaw ψ, rad (any branch).

        Returns
        -------
        float
            Measured heading in (−π, π], rad.
        """
        c = self.config
        hx, hy = c.hard_iron
        noise = self._noise.next()  # σ_ψ w
        # numpy's ufuncs on a float, not math's: the same sin/cos/arctan2 as the
        # series, which may differ from libm's in the last bit.
        psi = float(heading)
        raw = float(np.arctan2(np.sin(psi) - hy, np.cos(psi) + hx)) + c.heading_offset + noise
        return raw if -math.pi < raw <= math.pi else float(wrap_angle(raw))

    def measure_series(self, heading: ArrayLike) -> NDArray[np.float64]:
        """Consecutive samples, bit-identical to repeated :meth:`measure` calls.

        Parameters
        ----------
        heading : array_like, shape (n,)
            Ideal yaw, rad.

        Returns
        -------
        ndarray, shape (n,)
            Headings in (−π, π], rad.
        """
        psi = np.asarray(heading, dtype=float).reshape(-1)
        c = self.config
        hx, hy = c.hard_iron
        noise = self._noise.take(psi.shape[0])
        raw = np.arctan2(np.sin(psi) - hy, np.cos(psi) + hx) + c.heading_offset + noise
        return np.asarray(wrap_angle(raw), dtype=float).reshape(-1)


# --------------------------------------------------------------------------- the suite


class Measurements(NamedTuple):
    """The samples of one instant; None for a sensor that had no sample due.

    Pass straight to :meth:`estimation.ekf.NavigationEKF.step` as
    ``step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)``.
    """

    t: float
    imu: ImuSample | None
    depth: float | None
    mag: float | None


@dataclass(frozen=True)
class MeasurementSeries:
    """Measurements at the IMU sample times of an offline run.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times, s.
    imu : ImuSeries
        IMU samples (one per time) and the true biases.
    depth, mag : ndarray, shape (n,)
        Depth (m) and heading (rad) samples, NaN where none was due.
    """

    t: NDArray[np.float64]
    imu: ImuSeries
    depth: NDArray[np.float64]
    mag: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def at(self, i: int) -> Measurements:
        """The samples of one row, ready for the filter's ``step``.

        Parameters
        ----------
        i : int
            Row index.

        Returns
        -------
        Measurements
            NaN depth or heading becomes None (no sample at that step).
        """
        d = self.depth[i]
        m = self.mag[i]
        return Measurements(
            float(self.t[i]),
            ImuSample(self.imu.accel[i], self.imu.gyro[i]),
            None if math.isnan(d) else float(d),
            None if math.isnan(m) else float(m),
        )


def _sample_index(t: NDArray[np.float64] | float, rate: float) -> NDArray[np.int64]:
    return np.floor(np.asarray(t, dtype=float) * rate + _SCHEDULE_EPS).astype(np.int64)


class SensorSuite:
    """The three sensors on one seed, each sampled on its own schedule.

    Sensor ``s`` samples at t = k / rate_s, k = 0, 1, ... Called at instants that
    do not fall on its grid, a sensor samples at the first call at or after a
    due time, and a missed sample time is skipped, not caught up (so a coarse
    caller sees at most one sample per call).

    Parameters
    ----------
    config : SensorConfig
        Figures of the three sensors.
    seed : int or numpy.random.SeedSequence
        Root seed; see :func:`channel_seed`.
    """

    def __init__(self, config: SensorConfig, seed: int | np.random.SeedSequence) -> None:
        self.config = config
        self.imu = Imu(config.imu, seed)
        self.depth = DepthSensor(config.depth, seed)
        self.magnetometer = Magnetometer(config.magnetometer, seed)
        # Index of the last sample taken per sensor; −1 means none yet.
        self._last = {"imu": -1, "depth": -1, "magnetometer": -1}
        self._rates = (config.imu.rate, config.depth.rate, config.magnetometer.rate)

    def _due(self, name: str, t: float, rate: float) -> bool:
        # math.floor of the same float64 product and sum as _sample_index.
        k = math.floor(t * rate + _SCHEDULE_EPS)
        if k > self._last[name]:
            self._last[name] = k
            return True
        return False

    def sample(self, t: float, signals: IdealSignals) -> Measurements:
        """Take the samples due at time ``t`` from the ideal signals at ``t``.

        Parameters
        ----------
        t : float
            Time, s (non-decreasing from call to call, t ≥ 0).
        signals : IdealSignals
            The plant's ideal sensor signals at ``t``.

        Returns
        -------
        Measurements
        """
        t = float(t)
        f, w = signals.specific_force, signals.angular_rate
        accel, gyro, depth, mag = self.sample_values(
            t,
            signals.depth,
            f.tolist() if isinstance(f, np.ndarray) else f,
            w.tolist() if isinstance(w, np.ndarray) else w,
            signals.heading,
        )
        imu = None if accel is None else ImuSample(np.array(accel), np.array(gyro))
        return Measurements(t, imu, depth, mag)

    def sample_values(
        self, t: float, depth: float, specific_force: Any, angular_rate: Any, heading: float
    ) -> tuple[list[float] | None, list[float] | None, float | None, float | None]:
        """:meth:`sample` on floats, without building sample objects (the loop's form).

        Parameters
        ----------
        t : float
            Time, s (non-decreasing from call to call, t ≥ 0).
        depth, heading : float
            Ideal depth (m) and yaw (rad).
        specific_force, angular_rate : sequence of 3 float
            Ideal f_b (m/s²) and ω (rad/s).

        Returns
        -------
        (accel, gyro, depth, mag)
            Lists of 3 floats (or None when no IMU sample is due) and floats (or
            None); the same samples, bit for bit, as :meth:`sample` at ``t``.
        """
        last = self._last
        rates = self._rates
        # The schedule inline (see _due): this runs at the IMU rate in the loop.
        k = math.floor(t * rates[0] + _SCHEDULE_EPS)
        if k > last["imu"]:
            last["imu"] = k
            accel, gyro = self.imu.measure_values(specific_force, angular_rate)
        else:
            accel = gyro = None
        k = math.floor(t * rates[1] + _SCHEDULE_EPS)
        if k > last["depth"]:
            last["depth"] = k
            z = self.depth.measure(depth)
        else:
            z = None
        k = math.floor(t * rates[2] + _SCHEDULE_EPS)
        if k > last["magnetometer"]:
            last["magnetometer"] = k
            mag = self.magnetometer.measure(heading)
        else:
            mag = None
        return accel, gyro, z, mag

    def sample_series(
        self,
        t: ArrayLike,
        depth: ArrayLike,
        specific_force: ArrayLike,
        angular_rate: ArrayLike,
        heading: ArrayLike,
    ) -> MeasurementSeries:
        """Vectorised :meth:`sample` over the IMU sample times ``t``.

        Bit-identical to calling :meth:`sample` at each ``t`` in turn (same
        schedule, same streams), and it continues the suite's state.

        Parameters
        ----------
        t : array_like, shape (n,)
            Increasing times on the IMU grid, s (every row must have an IMU sample due).
        depth, heading : array_like, shape (n,)
            Ideal depth (m) and yaw (rad).
        specific_force, angular_rate : array_like, shape (n, 3)
            Ideal f_b (m/s²) and ω (rad/s).

        Returns
        -------
        MeasurementSeries
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        c = self.config
        masks = {}
        for name, rate in (
            ("imu", c.imu.rate),
            ("depth", c.depth.rate),
            ("magnetometer", c.magnetometer.rate),
        ):
            k = _sample_index(t, rate)
            # Sample i is due when its index passes the largest index already seen.
            prev = np.maximum(
                np.concatenate(([self._last[name]], np.maximum.accumulate(k)[:-1])),
                self._last[name],
            )
            masks[name] = k > prev
            if len(k):
                self._last[name] = max(self._last[name], int(k.max()))
        if not masks["imu"].all():
            bad = int(np.flatnonzero(~masks["imu"])[0])
            raise ValueError(f"t[{bad}] = {t[bad]!r} s is not an IMU sample time")
        imu = self.imu.measure_series(specific_force, angular_rate)
        z_out = np.full(t.shape, np.nan)
        m_out = np.full(t.shape, np.nan)
        dm, mm = masks["depth"], masks["magnetometer"]
        z_out[dm] = self.depth.measure_series(np.asarray(depth, float).reshape(-1)[dm])
        m_out[mm] = self.magnetometer.measure_series(np.asarray(heading, float).reshape(-1)[mm])
        return MeasurementSeries(t, imu, z_out, m_out)
