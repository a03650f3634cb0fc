"""Tests for satsta.vehicle: presets, user TOML files and validation."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from satsta.vehicle import (
    PRESET_DIR,
    Thruster,
    Vehicle,
    VehicleError,
    load_vehicle,
    preset_names,
    vehicle_from_dict,
)

NAN = float("nan")


@pytest.fixture(scope="module")
def leonard() -> Vehicle:
    return load_vehicle("leonard")


@pytest.fixture(scope="module")
def bluerov() -> Vehicle:
    return load_vehicle("bluerov2_heavy")


def _preset_dict(name: str) -> dict:
    return tomllib.loads((PRESET_DIR / f"{name}.toml").read_text())


def _with_thruster(v: Vehicle, i: int, **changes: object) -> tuple[Thruster, ...]:
    """v's thrusters with thruster i rebuilt with some fields changed."""
    out = list(v.thrusters)
    t = out[i]
    fields = {
        "position": t.position,
        "direction": t.direction,
        "f_min": t.f_min,
        "f_max": t.f_max,
        "time_constant": t.time_constant,
        "name": t.name,
    }
    fields.update(changes)
    out[i] = Thruster(**fields)
    return tuple(out)


# --------------------------------------------------------------------------- #
# Loading
# --------------------------------------------------------------------------- #


def test_preset_names_lists_both() -> None:
    names = preset_names()
    assert "leonard" in names
    assert "bluerov2_heavy" in names
    assert names == sorted(names)


@pytest.mark.parametrize("name", ["leonard", "bluerov2_heavy"])
def test_preset_loads_by_name_and_by_path(name: str) -> None:
    by_name = load_vehicle(name)
    by_path = load_vehicle(PRESET_DIR / f"{name}.toml")
    by_str_path = load_vehicle(str(PRESET_DIR / f"{name}.toml"))
    assert isinstance(by_name, Vehicle)
    assert by_name.name == by_path.name == by_str_path.name == name
    for other in (by_path, by_str_path):
        assert other.mass == by_name.mass
        np.testing.assert_array_equal(other.M, by_name.M)
        np.testing.assert_array_equal(other.B, by_name.B)


MINIMAL_TOML = """
mass = 10.0
inertia = [[0.5, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.7]]
volume = 0.0105
density = 1025.0
added_mass = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
linear_damping = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]
quadratic_damping = [2.0, 2.0, 2.0, 0.2, 0.2, 0.2]

[[thruster]]
position = [0.0, 0.2, 0.0]
direction = [1.0, 0.0, 0.0]
f_min = -10.0
f_max = 15.0

[[thruster]]
position = [0.0, -0.2, 0.0]
direction = [1.0, 0.0, 0.0]
f_min = -10.0
f_max = 15.0

[[thruster]]
position = [0.0, 0.0, 0.1]
direction = [0.0, 1.0, 0.0]
f_min = -10.0
f_max = 15.0

[[thruster]]
position = [0.2, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
f_min = -10.0
f_max = 15.0
time_constant = 0.2

[[thruster]]
position = [-0.1, 0.2, 0.0]
direction = [0.0, 0.0, 1.0]
f_min = -10.0
f_max = 15.0

[[thruster]]
position = [-0.1, -0.2, 0.0]
direction = [0.0, 0.0, 1.0]
f_min = -10.0
f_max = 15.0
"""


def test_user_toml_file_loads(tmp_path: Path) -> None:
    path = tmp_path / "my_rov.toml"
    path.write_text(MINIMAL_TOML)
    v = load_vehicle(path)
    assert v.name == "my_rov"  # defaults to the file stem
    assert v.mass == 10.0
    assert v.gravity == 9.81  # default
    assert v.buoyancy == pytest.approx(0.0105 * 1025.0 * 9.81, rel=1e-15)
    np.testing.assert_array_equal(v.r_g, np.zeros(3))
    np.testing.assert_array_equal(v.r_b, np.zeros(3))
    assert v.actuated.dtype == bool and v.actuated.all()
    assert v.control_period == 0.05
    assert len(v.thrusters) == 6
    assert [t.name for t in v.thrusters] == [f"T{i}" for i in range(1, 7)]
    assert [t.time_constant for t in v.thrusters] == [0.0, 0.0, 0.0, 0.2, 0.0, 0.0]
    assert np.linalg.matrix_rank(v.B) == 6
    # Also when given as a plain string path.
    assert load_vehicle(str(path)).mass == 10.0


def test_user_toml_invalid_syntax_raises(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("mass = = 3\n")
    with pytest.raises(VehicleError, match="TOML"):
        load_vehicle(path)


def test_missing_file_raises(tmp_path: Path) -> None:
    with pytest.raises(VehicleError, match="no such vehicle file"):
        load_vehicle(tmp_path / "absent.toml")


def test_unknown_preset_lists_known_names() -> None:
    with pytest.raises(VehicleError) as info:
        load_vehicle("no_such_vehicle")
    msg = str(info.value)
    assert "no_such_vehicle" in msg
    for name in preset_names():
        assert name in msg


# --------------------------------------------------------------------------- #
# Preset facts
# --------------------------------------------------------------------------- #


def test_leonard_matches_paper_table_1(leonard: Vehicle) -> None:
    assert leonard.mass == 28.0
    assert leonard.net_buoyancy == pytest.approx(9.0, abs=1e-9)  # B - W = +9 N
    assert leonard.buoyancy - leonard.mass * leonard.gravity == pytest.approx(9.0, abs=1e-9)
    assert len(leonard.thrusters) == 6
    for t in leonard.thrusters:
        assert abs(t.f_max) == 20.0
        assert abs(t.f_min) == 20.0
    assert leonard.control_period == 0.05
    assert leonard.actuated.all()
    assert np.linalg.matrix_rank(leonard.B) == 6


def test_bluerov2_heavy_matches_notes(bluerov: Vehicle) -> None:
    v = bluerov
    assert v.mass == 13.5
    assert v.gravity == 9.82
    assert v.buoyancy == pytest.approx(0.0134 * 1000.0 * 9.82, rel=1e-14)
    assert v.weight == pytest.approx(13.5 * 9.82, rel=1e-14)
    assert v.weight == pytest.approx(132.6, abs=0.05)
    assert v.buoyancy == pytest.approx(131.6, abs=0.05)
    np.testing.assert_array_equal(v.r_g, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(v.r_b, [0.0, 0.0, -0.01])
    np.testing.assert_array_equal(v.inertia, np.diag([0.26, 0.23, 0.37]))
    np.testing.assert_array_equal(v.added_mass, [6.36, 7.12, 18.68, 0.189, 0.135, 0.222])
    np.testing.assert_array_equal(v.linear_damping, [13.7, 0.0, 33.0, 0.0, 0.8, 0.0])
    np.testing.assert_array_equal(v.quadratic_damping, [141.0, 217.0, 190.0, 1.19, 0.47, 1.5])
    assert len(v.thrusters) == 8
    assert all(t.f_min == -30.0 and t.f_max == 30.0 for t in v.thrusters)
    assert np.linalg.matrix_rank(v.B) == 6


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_bluerov2_heavy_thruster_geometry_matches_notes(bluerov: Vehicle) -> None:
    h = np.array([0.156, 0.111, 0.085])
    vert = np.array([0.12, 0.218, 0.0])
    dh = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
    pi = math.pi
    expected = [
        (_rz(a) @ h, _rz(b) @ dh)
        for a, b in zip((0, 5.05, 1.91, pi), (0, pi / 2, 3 * pi / 2, pi), strict=True)
    ]
    expected += [(_rz(a) @ vert, np.array([0.0, 0.0, -1.0])) for a in (0, 4.15, 1.01, pi)]
    for t, (pos, d) in zip(bluerov.thrusters, expected, strict=True):
        np.testing.assert_allclose(t.position, pos, atol=1e-11)
        np.testing.assert_allclose(t.direction, d, atol=1e-15)


# --------------------------------------------------------------------------- #
# Validation
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("mass", [0.0, -1.0])
def test_non_positive_mass_raises(leonard: Vehicle, mass: float) -> None:
    with pytest.raises(VehicleError, match="mass"):
        leonard.replace(mass=mass)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mass", NAN),
        ("inertia", [[1.0, 0.0, 0.0], [0.0, NAN, 0.0], [0.0, 0.0, 1.0]]),
        ("r_g", [0.0, NAN, 0.0]),
        ("r_b", [0.0, 0.0, NAN]),
        ("gravity", NAN),
        ("buoyancy", NAN),
        ("added_mass", [1.0, 1.0, NAN, 1.0, 1.0, 1.0]),
        ("linear_damping", [NAN, 1.0, 1.0, 1.0, 1.0, 1.0]),
        ("quadratic_damping", [1.0, 1.0, 1.0, 1.0, 1.0, NAN]),
        ("control_period", NAN),
    ],
)
def test_nan_raises_naming_field(leonard: Vehicle, field: str, value: object) -> None:
    with pytest.raises(VehicleError, match=rf"{field}.*finite"):
        leonard.replace(**{field: value})


@pytest.mark.parametrize(
    ("attr", "value"),
    [
        ("position", np.array([0.1, NAN, 0.0])),
        ("direction", np.array([NAN, 0.0, 0.0])),
        ("f_min", NAN),
        ("f_max", NAN),
        ("time_constant", NAN),
    ],
)
def test_nan_in_thruster_raises_naming_field(leonard: Vehicle, attr: str, value: object) -> None:
    thrusters = _with_thruster(leonard, 3, **{attr: value})
    with pytest.raises(VehicleError, match=rf"thruster\[3\].*{attr}"):
        leonard.replace(thrusters=thrusters)


def test_nan_from_dict_names_thruster_position() -> None:
    data = _preset_dict("leonard")
    data["thruster"][1]["position"] = [0.0, NAN, 0.0]
    with pytest.raises(VehicleError, match=r"thruster\[1\].*position"):
        vehicle_from_dict(data)


def test_wrong_shape_raises(leonard: Vehicle) -> None:
    with pytest.raises(VehicleError, match=r"added_mass.*shape"):
        leonard.replace(added_mass=[1.0, 2.0, 3.0])


def test_asymmetric_inertia_raises(leonard: Vehicle) -> None:
    bad = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    with pytest.raises(VehicleError, match=r"inertia.*symmetric"):
        leonard.replace(inertia=bad)


@pytest.mark.parametrize(
    "bad",
    [
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
        [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]],  # symmetric, eigenvalue -1
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],  # singular
    ],
)
def test_inertia_not_positive_definite_raises(leonard: Vehicle, bad: list) -> None:
    with pytest.raises(VehicleError, match=r"inertia.*positive definite"):
        leonard.replace(inertia=bad)


def test_added_mass_making_m_indefinite_raises(leonard: Vehicle) -> None:
    # Surge: m + X_udot = 28 - 30 < 0.
    bad = leonard.added_mass.copy()
    bad[0] = -30.0
    with pytest.raises(VehicleError, match=r"added_mass.*positive definite"):
        leonard.replace(added_mass=bad)
    # A rotational one: I_xx + K_pdot < 0.
    bad = leonard.added_mass.copy()
    bad[3] = -2.0
    with pytest.raises(VehicleError, match="added_mass"):
        leonard.replace(added_mass=bad)


def test_small_negative_added_mass_is_accepted(leonard: Vehicle) -> None:
    # The rule is "M positive definite", not "added mass non-negative".
    ok = leonard.added_mass.copy()
    ok[0] = -1.0
    v = leonard.replace(added_mass=ok)
    assert np.linalg.eigvalsh(v.M).min() > 0.0


def test_negative_damping_raises(leonard: Vehicle) -> None:
    bad = leonard.linear_damping.copy()
    bad[2] = -1.0
    with pytest.raises(VehicleError, match="linear_damping"):
        leonard.replace(linear_damping=bad)


@pytest.mark.parametrize("d", [[1.0, 0.1, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
def test_non_unit_direction_raises(leonard: Vehicle, d: list) -> None:
    thrusters = _with_thruster(leonard, 2, direction=np.array(d))
    with pytest.raises(VehicleError, match=r"thruster\[2\] \(T3\)\.direction.*unit"):
        leonard.replace(thrusters=thrusters)


@pytest.mark.parametrize(("f_min", "f_max"), [(20.0, 20.0), (25.0, 20.0)])
def test_f_min_not_below_f_max_raises(leonard: Vehicle, f_min: float, f_max: float) -> None:
    thrusters = _with_thruster(leonard, 0, f_min=f_min, f_max=f_max)
    with pytest.raises(VehicleError, match=r"thruster\[0\].*f_min"):
        leonard.replace(thrusters=thrusters)


def test_negative_time_constant_raises(leonard: Vehicle) -> None:
    thrusters = _with_thruster(leonard, 0, time_constant=-0.1)
    with pytest.raises(VehicleError, match=r"thruster\[0\].*time_constant"):
        leonard.replace(thrusters=thrusters)


def test_all_parallel_thrusters_rank_deficient_raises(leonard: Vehicle) -> None:
    positions = ([0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.2, 0.0, 0.1], [-0.2, 0.0, -0.1],
                 [0.1, 0.3, 0.2], [0.3, -0.2, 0.0])  # fmt: skip
    thrusters = tuple(
        Thruster(np.array(p), np.array([1.0, 0.0, 0.0]), -20.0, 20.0) for p in positions
    )
    with pytest.raises(VehicleError, match=r"thruster.*rank-deficient"):
        leonard.replace(thrusters=thrusters)


def test_no_thrusters_raises(leonard: Vehicle) -> None:
    with pytest.raises(VehicleError, match="thruster"):
        leonard.replace(thrusters=())


def test_rank_is_checked_only_for_actuated_dofs(leonard: Vehicle) -> None:
    # Drop the lateral thruster T3: sway is no longer actuated.
    thrusters = tuple(t for t in leonard.thrusters if t.name != "T3")
    with pytest.raises(VehicleError, match="rank-deficient"):
        leonard.replace(thrusters=thrusters)
    actuated = [True, False, True, True, True, True]
    v = leonard.replace(thrusters=thrusters, actuated=actuated)
    assert v.actuated.tolist() == actuated
    assert np.linalg.matrix_rank(v.B) == 5


def test_replace_validates_and_copies(leonard: Vehicle) -> None:
    v = leonard.replace(mass=30.0, r_g=[0.0, 0.0, 0.01])
    assert v.mass == 30.0
    assert isinstance(v.r_g, np.ndarray)
    assert v.M[0, 0] == pytest.approx(30.0 + leonard.added_mass[0])
    assert leonard.mass == 28.0  # original untouched


# --------------------------------------------------------------------------- #
# vehicle_from_dict: keys
# --------------------------------------------------------------------------- #


def test_vehicle_from_dict_roundtrip_matches_preset(leonard: Vehicle) -> None:
    v = vehicle_from_dict(_preset_dict("leonard"))
    np.testing.assert_array_equal(v.M, leonard.M)
    np.testing.assert_array_equal(v.B, leonard.B)


def test_unknown_key_raises() -> None:
    data = _preset_dict("leonard")
    data["masss"] = 28.0
    with pytest.raises(VehicleError, match=r"unknown key.*masss"):
        vehicle_from_dict(data, where="myfile")


def test_unknown_thruster_key_raises() -> None:
    data = _preset_dict("leonard")
    data["thruster"][4]["thrust"] = 3.0
    with pytest.raises(VehicleError, match=r"unknown key 'thruster\[4\]\.thrust'"):
        vehicle_from_dict(data)


@pytest.mark.parametrize(
    "key", ["mass", "inertia", "added_mass", "linear_damping", "quadratic_damping", "thruster"]
)
def test_missing_key_raises(key: str) -> None:
    data = _preset_dict("leonard")
    del data[key]
    with pytest.raises(VehicleError, match=f"missing key '{key}'"):
        vehicle_from_dict(data)


def test_missing_buoyancy_raises() -> None:
    data = _preset_dict("leonard")
    del data["buoyancy"]
    with pytest.raises(VehicleError, match="missing key 'buoyancy'"):
        vehicle_from_dict(data)


def test_buoyancy_and_volume_both_given_raises() -> None:
    data = _preset_dict("leonard")
    data["volume"] = 0.03
    with pytest.raises(VehicleError, match="buoyancy"):
        vehicle_from_dict(data)


@pytest.mark.parametrize("key", ["position", "direction", "f_min", "f_max"])
def test_missing_thruster_key_raises(key: str) -> None:
    data = _preset_dict("leonard")
    del data["thruster"][2][key]
    with pytest.raises(VehicleError, match=rf"missing key 'thruster\[2\]\.{key}'"):
        vehicle_from_dict(data)


def test_dict_validation_errors_name_where_and_field() -> None:
    data = _preset_dict("leonard")
    data["mass"] = -5.0
    with pytest.raises(VehicleError, match=r"^myfile: mass"):
        vehicle_from_dict(data, where="myfile")


def test_invalid_file_content_names_path(tmp_path: Path) -> None:
    data = MINIMAL_TOML.replace("mass = 10.0", "mass = -10.0")
    path = tmp_path / "neg.toml"
    path.write_text(data)
    with pytest.raises(VehicleError, match=r"neg.toml.*mass"):
        load_vehicle(path)
