"""Configuration of the sensors (``[sensors]``) and of the filter (``[estimator_tuning]``).

Every value is read through :class:`satsta.config.Table`, so an error names the
file (or the label of a table built in code), the full key and what was
expected, e.g. ``nominal.toml: key 'sensors.imu.rate': expected a positive
number, got 0``. Every key is optional and falls back to the default shown::

    [sensors.imu]
    rate = 100.0                      # Hz; the filter's prediction integrates every sample
    gyro_noise_density = 8.7266e-5    # rad/s/√Hz (MPU-6000 datasheet: 0.005 °/s/√Hz)
    gyro_bias = [0.0, 0.0, 0.0]       # rad/s, constant part (after calibration)
    gyro_bias_random_walk = 1.0e-5    # rad/s/√s (assumed: the datasheet gives none)
    gyro_resolution = 0.0             # rad/s per LSB, 0 = no quantisation
                                      #   (MPU-6000 datasheet, ±250 °/s range: 1.3323e-4)
    accel_noise_density = 3.9227e-3   # m/s²/√Hz (MPU-6000 datasheet: 400 µg/√Hz)
    accel_bias = [0.0, 0.0, 0.0]      # m/s² (MPU-6000 datasheet zero-g offset: ±0.49, z ±0.78)
    accel_bias_random_walk = 1.0e-4   # m/s²/√s (assumed)
    accel_resolution = 0.0            # m/s² per LSB, 0 = off
                                      #   (MPU-6000 datasheet, ±2 g range: 5.9855e-4)

    [sensors.depth]
    rate = 20.0                       # Hz, at most the IMU rate
    noise = 0.01                      # m, σ in water (assumed: pressure fluctuations
                                      #   far above the sensor's own noise)
    offset = 0.0                      # m, constant (atmospheric pressure, density)
    resolution = 0.0                  # m, 0 = off (MS5803-02BA datasheet: 2.4e-4)

    [sensors.magnetometer]
    rate = 20.0                       # Hz, at most the IMU rate
    heading_noise = 0.026180          # rad, σ (HMC5883L datasheet: 1–2° heading accuracy)
    heading_offset = 0.0              # rad, constant heading error
    hard_iron = [0.0, 0.0]            # body x, y field offset / horizontal field, |h| < 1

``[estimator_tuning]`` holds any field of :class:`EkfConfig`; the filter's
sensor model is taken from ``[sensors]`` (:meth:`EkfConfig.from_sensors`) and
the tuning table overrides it.

Examples
--------
>>> SensorConfig.from_mapping({"depth": {"noise": 0.02}}).depth.noise
0.02
>>> SensorConfig.from_mapping({"imu": {"rate": True}})
Traceback (most recent call last):
...
satsta.config.ConfigError: sensors: key 'sensors.imu.rate': expected a number, got True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from satsta.config import Table

__all__ = [
    "ACCEL_NOISE_DENSITY",
    "GYRO_NOISE_DENSITY",
    "HEADING_NOISE",
    "DepthConfig",
    "EkfConfig",
    "ImuConfig",
    "MagnetometerConfig",
    "SensorConfig",
]

#: Standard gravity, used only to convert the datasheet's µg figures.
G0 = 9.80665
#: MPU-6000 datasheet: gyro rate noise spectral density 0.005 °/s/√Hz, in rad/s/√Hz.
GYRO_NOISE_DENSITY = math.radians(0.005)
#: MPU-6000 datasheet: accelerometer noise power spectral density 400 µg/√Hz, in m/s²/√Hz.
ACCEL_NOISE_DENSITY = 400e-6 * G0
#: HMC5883L datasheet: 1–2° compass heading accuracy; 1.5° as σ.
HEADING_NOISE = math.radians(1.5)


# How each kind of figure is read: its value from a table, with its default.
Reader = Callable[[Table, str, Any], Any]


def _rate(t: Table, key: str, default: Any) -> float:
    return t.number(key, default, positive=True)


def _figure(t: Table, key: str, default: Any) -> float:
    return t.number(key, default, nonnegative=True)


def _signed(t: Table, key: str, default: Any) -> float:
    return t.number(key, default)


def _positive(t: Table, key: str, default: Any) -> float:
    # Every filter figure divides something (R, S, a rate), so zero is invalid.
    return t.number(key, default, positive=True)


def _count(t: Table, key: str, default: Any) -> int:
    return t.integer(key, default, minimum=1)


def _vector(n: int) -> Reader:
    def read(t: Table, key: str, default: Any) -> tuple[float, ...]:
        return tuple(t.vector(key, n, list(default)).tolist())

    return read


def _unchecked(cls: type, values: Mapping[str, Any]) -> Any:
    """An instance of the frozen dataclass ``cls`` holding ``values``, not yet checked.

    The cross-field checks run on it before the real construction, so that
    their errors can name the table the values came from.
    """
    obj = object.__new__(cls)
    for name, value in values.items():
        object.__setattr__(obj, name, value)
    return obj


class _Figures:
    """Base of the configuration dataclasses: fields read and checked by kind.

    A subclass lists a reader per field in ``READERS`` and its dotted prefix in
    ``WHERE``. Built directly, it checks its own fields through the same
    readers (the error's first word is then the class name), so a config is
    valid however it was made.
    """

    READERS: ClassVar[dict[str, Reader]] = {}
    WHERE: ClassVar[str] = ""

    def __post_init__(self) -> None:
        own = Table({f.name: getattr(self, f.name) for f in fields(self)},
                    type(self).__name__, self.WHERE)
        for name, value in self._read(own).items():
            object.__setattr__(self, name, value)
        self._check(own)

    @classmethod
    def _read(cls, t: Table, defaults: Any = None) -> dict[str, Any]:
        base = defaults if defaults is not None else cls
        return {name: read(t, name, getattr(base, name)) for name, read in cls.READERS.items()}

    def _check(self, t: Table) -> None:
        """Checks that involve more than one field (none by default)."""

    @classmethod
    def from_table(cls, t: Table, defaults: Any = None) -> Any:
        """The config from one table; keys it lacks take ``defaults``' values (or the class's).

        Raises
        ------
        satsta.config.ConfigError
            For an unknown key, a value of the wrong type or out of range.
        """
        values = cls._read(t, defaults)
        t.done()
        _unchecked(cls, values)._check(t)  # here the errors name the file, not the class
        return cls(**values)


@dataclass(frozen=True)
class ImuConfig(_Figures):
    """Figures of the MPU-6000-class IMU (keys and units in the module docstring).

    The per-sample white-noise σ is ND·√rate (:attr:`gyro_sigma`,
    :attr:`accel_sigma`): a datasheet density read as the continuous-time
    density of the IEEE-952 model, sampled with an equivalent noise bandwidth
    of the sample rate. With a digital low-pass below rate/2 the real σ is
    smaller, and the model conservative.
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

    READERS: ClassVar = {
        "rate": _rate, "gyro_noise_density": _figure, "gyro_bias": _vector(3),
        "gyro_bias_random_walk": _figure, "gyro_resolution": _figure,
        "accel_noise_density": _figure, "accel_bias": _vector(3),
        "accel_bias_random_walk": _figure, "accel_resolution": _figure,
    }
    WHERE: ClassVar = "sensors.imu."

    @property
    def gyro_sigma(self) -> float:
        """Per-sample white-noise σ of the gyro, ND·√rate (rad/s)."""
        return self.gyro_noise_density * math.sqrt(self.rate)

    @property
    def accel_sigma(self) -> float:
        """Per-sample white-noise σ of the accelerometer, ND·√rate (m/s²)."""
        return self.accel_noise_density * math.sqrt(self.rate)


@dataclass(frozen=True)
class DepthConfig(_Figures):
    """Figures of the MS5803-02BA-class pressure depth sensor: rate (Hz), noise σ,
    offset and resolution (m; resolution 0 for none)."""

    rate: float = 20.0
    noise: float = 0.01
    offset: float = 0.0
    resolution: float = 0.0

    READERS: ClassVar = {"rate": _rate, "noise": _figure, "offset": _signed,
                         "resolution": _figure}
    WHERE: ClassVar = "sensors.depth."


@dataclass(frozen=True)
class MagnetometerConfig(_Figures):
    """Figures of the HMC5883L-class magnetometer, modelled as a heading sensor.

    ``hard_iron`` is the body-fixed field offset along body x and y as a
    fraction of the horizontal field; its norm must stay below 1, or the
    heading is not defined for every orientation.
    """

    rate: float = 20.0
    heading_noise: float = HEADING_NOISE
    heading_offset: float = 0.0
    hard_iron: tuple[float, float] = (0.0, 0.0)

    READERS: ClassVar = {"rate": _rate, "heading_noise": _figure, "heading_offset": _signed,
                         "hard_iron": _vector(2)}
    WHERE: ClassVar = "sensors.magnetometer."

    def _check(self, t: Table) -> None:
        if math.hypot(*self.hard_iron) >= 1.0:
            raise t.fail("hard_iron", "a norm below 1 (a fraction of the horizontal field)",
                         list(self.hard_iron))


_SENSORS = {"imu": ImuConfig, "depth": DepthConfig, "magnetometer": MagnetometerConfig}


@dataclass(frozen=True)
class SensorConfig:
    """The whole ``[sensors]`` table: IMU, depth sensor and magnetometer.

    The depth and magnetometer rates may not exceed the IMU rate: the filter's
    epochs are IMU samples, so a faster aiding sensor would have samples with
    no prediction to attach to.
    """

    imu: ImuConfig = field(default_factory=ImuConfig)
    depth: DepthConfig = field(default_factory=DepthConfig)
    magnetometer: MagnetometerConfig = field(default_factory=MagnetometerConfig)

    def __post_init__(self) -> None:
        self._check_rates(Table({}, type(self).__name__, "sensors."))

    def _check_rates(self, t: Table) -> None:
        for name in ("depth", "magnetometer"):
            rate = getattr(self, name).rate
            if rate > self.imu.rate:
                raise t.problem(f"{name}.rate", f"{rate:g} Hz exceeds sensors.imu.rate "
                                f"({self.imu.rate:g} Hz), which drives the prediction")

    @classmethod
    def from_table(cls, t: Table | None) -> SensorConfig:
        """The config from a ``[sensors]`` table (None: all defaults).

        Raises
        ------
        satsta.config.ConfigError
            Unknown table or key, a value of the wrong type, a negative figure,
            a non-positive rate, or an aiding rate above the IMU rate.
        """
        if t is None:
            return cls()
        parts = {name: kind.from_table(t.table_or_empty(name)) for name, kind in _SENSORS.items()}
        t.done()
        _unchecked(cls, parts)._check_rates(t)
        return cls(**parts)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, source: str = "sensors") -> SensorConfig:
        """:meth:`from_table` on a ``[sensors]``-shaped mapping; errors start with ``source``."""
        return cls.from_table(None if data is None else Table(data, source, "sensors."))


@dataclass(frozen=True)
class EkfConfig(_Figures):
    """The filter's model of its sensors and its tuning.

    Build it with :meth:`from_sensors` to take the noise figures from the
    sensors being simulated (the filter then "knows" its sensors).

    Parameters
    ----------
    gravity : float
        g, m/s² (use the vehicle's).
    imu_rate : float
        Nominal IMU rate, Hz; sets the tilt and the epoch decimation.
    gyro_noise_density, accel_noise_density : float
        White-noise densities, rad/s/√Hz and m/s²/√Hz (see :class:`ImuConfig`).
    gyro_bias_random_walk, accel_bias_random_walk : float
        Bias random-walk densities, rad/s/√s and m/s²/√s.
    depth_noise : float
        σ of a depth sample, m.
    heading_noise : float
        σ of a heading sample, rad.
    tilt_rate : float
        Rate of the accelerometer tilt update, Hz (≤ ``imu_rate``; rounded to
        an integer divisor of the IMU rate, :attr:`tilt_decimation`).
    filter_rate : float
        The least rate of the filter's epochs, Hz (≤ ``imu_rate``; rounded to
        an integer divisor of it, :attr:`filter_decimation`). Any aiding
        sample makes an epoch too; between epochs the estimate holds, so a
        consumer sampled faster than this sees an estimate up to one epoch
        old. The default, 20 Hz, puts the epochs of the default sensors on
        their aiding instants and on the grid of a 20 Hz controller.
    tilt_accel_gate : float
        Largest |‖f − b̂_a‖ − g| (m/s²) at which the tilt update is used.
    gate_probability : float
        Innovation gate: a sample whose NIS exceeds the chi-square quantile of
        this probability (for the update's dimension) is rejected. 1 disables.
    reset_after : int
        Consecutive gate rejections of the depth or the heading sensor after
        which that channel is taken as diverged and re-initialised from the
        current sample (:meth:`estimation.ekf.NavigationEKF.reset_channel`);
        otherwise a filter outside its own covariance would reject every later
        sample. Tilt is exempt: a run of rejected tilt samples means the
        vehicle accelerates, and then not trusting the tilt is right.
    initial_depth_std, initial_heading_std : float
        Prior σ of z (m) and ψ (rad) when the first step has no depth or
        heading sample.
    initial_heave_rate_std : float
        Prior σ of ż, m/s (ż starts at 0).
    initial_accel_bias_std, initial_gyro_bias_std : float
        Prior σ of each bias component (biases start at 0). Accelerometer:
        0.2 m/s², the MPU-6000 datasheet's zero-g offset (±50 mg x, y; ±80 mg z)
        read as about 3σ. Gyro: 0.02 rad/s (≈ 1 °/s), what is left of the
        datasheet's ±20 °/s zero-rate offset after an at-rest calibration
        (assumed).
    """

    gravity: float = 9.81
    imu_rate: float = 100.0
    gyro_noise_density: float = GYRO_NOISE_DENSITY
    accel_noise_density: float = ACCEL_NOISE_DENSITY
    gyro_bias_random_walk: float = 1.0e-5
    accel_bias_random_walk: float = 1.0e-4
    depth_noise: float = 0.01
    heading_noise: float = HEADING_NOISE
    tilt_rate: float = 20.0
    filter_rate: float = 20.0
    tilt_accel_gate: float = 0.5
    gate_probability: float = 0.999
    reset_after: int = 20
    initial_depth_std: float = 10.0
    initial_heading_std: float = math.pi
    initial_heave_rate_std: float = 0.1
    initial_accel_bias_std: float = 0.2
    initial_gyro_bias_std: float = 0.02

    READERS: ClassVar = {
        "gravity": _positive, "imu_rate": _positive, "gyro_noise_density": _positive,
        "accel_noise_density": _positive, "gyro_bias_random_walk": _positive,
        "accel_bias_random_walk": _positive, "depth_noise": _positive,
        "heading_noise": _positive, "tilt_rate": _positive, "filter_rate": _positive,
        "tilt_accel_gate": _positive,
        "gate_probability": _positive, "reset_after": _count,
        "initial_depth_std": _positive, "initial_heading_std": _positive,
        "initial_heave_rate_std": _positive, "initial_accel_bias_std": _positive,
        "initial_gyro_bias_std": _positive,
    }
    WHERE: ClassVar = "estimator_tuning."

    def _check(self, t: Table) -> None:
        for name in ("tilt_rate", "filter_rate"):
            rate = getattr(self, name)
            if rate > self.imu_rate:
                raise t.problem(name, f"{rate:g} Hz exceeds the IMU rate ({self.imu_rate:g} Hz)")
        if self.gate_probability > 1.0:
            raise t.fail("gate_probability", "a probability in (0, 1]", self.gate_probability)

    @property
    def tilt_decimation(self) -> int:
        """IMU samples per tilt update: ``imu_rate / tilt_rate`` rounded, at least 1."""
        return max(1, round(self.imu_rate / self.tilt_rate))

    @property
    def filter_decimation(self) -> int:
        """IMU samples per epoch at the most: ``imu_rate / filter_rate`` rounded, at least 1."""
        return max(1, round(self.imu_rate / self.filter_rate))

    @classmethod
    def from_sensors(cls, sensors: SensorConfig, gravity: float = 9.81,
                     tuning: Table | Mapping[str, Any] | None = None,
                     **overrides: Any) -> EkfConfig:
        """The filter's config for the simulated ``sensors``, ``overrides`` and ``tuning`` over it.

        Parameters
        ----------
        sensors : SensorConfig
            Source of the noise densities, bias random walks, σs and the IMU rate.
        gravity : float
            g, m/s².
        tuning : Table or mapping, optional
            An ``[estimator_tuning]`` table: any field, tuning or sensor figure.
        **overrides
            Any field, given in code (the tuning table still has the last word).

        Raises
        ------
        satsta.config.ConfigError
            For an unknown or invalid tuning key, or a figure the filter divides
            by that is zero in ``sensors`` (a noise-free depth sensor, say):
            give it a positive value in ``tuning``.
        """
        imu = sensors.imu
        base = {
            "gravity": gravity, "imu_rate": imu.rate,
            "gyro_noise_density": imu.gyro_noise_density,
            "accel_noise_density": imu.accel_noise_density,
            "gyro_bias_random_walk": imu.gyro_bias_random_walk,
            "accel_bias_random_walk": imu.accel_bias_random_walk,
            "depth_noise": sensors.depth.noise,
            "heading_noise": sensors.magnetometer.heading_noise,
            "tilt_rate": min(cls.tilt_rate, imu.rate),
            "filter_rate": min(cls.filter_rate, imu.rate),
        }
        unknown = sorted(set(overrides) - set(cls.READERS))
        if unknown:
            raise TypeError(f"EkfConfig.from_sensors: unknown field {unknown[0]!r}")
        base.update(overrides)
        defaults = _unchecked(cls, {f.name: base.get(f.name, f.default) for f in fields(cls)})
        if tuning is None or isinstance(tuning, Mapping):
            tuning = Table(tuning or {}, "estimator_tuning", cls.WHERE)
        return cls.from_table(tuning, defaults)
