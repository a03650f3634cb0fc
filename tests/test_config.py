"""The one configuration reader (satsta.config) and the files that use it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from satsta.config import ConfigError, Table, read_toml
from satsta.design import DesignError, load_design
from satsta.vehicle import VehicleError, load_vehicle

PRESETS = Path(__file__).resolve().parents[1] / "satsta" / "presets"


def test_bool_is_not_a_number():
    with pytest.raises(ConfigError, match=r"^f\.toml: key 'mass': expected a number, got True$"):
        Table({"mass": True}, "f.toml").number("mass")
    with pytest.raises(ConfigError, match=r"key 'v': expected a list of 3 numbers"):
        Table({"v": [1.0, False, 2.0]}, "f.toml").vector("v", 3)


def test_nested_keys_are_named_in_full():
    t = Table({"plant": {"segment": [{"dof": "z"}, {"dof": 3}]}}, "s.toml")
    segments = t.table("plant").tables("segment")
    assert segments[0].string("dof") == "z"
    with pytest.raises(ConfigError, match=r"key 'plant\.segment\[1\]\.dof': expected a string"):
        segments[1].string("dof")


def test_unread_keys_are_errors():
    t = Table({"rate": 10.0, "rat": 5.0, "x": 1}, "f.toml")
    t.number("rate")
    with pytest.raises(ConfigError, match=r"unknown key 'rat' \(and 1 more\)"):
        t.done()


@pytest.mark.parametrize(
    ("value", "expected"),
    [(3.5, "a whole number"), (True, "a whole number"), (-1, "a non-negative whole number")],
)
def test_integer(value, expected):
    with pytest.raises(ConfigError, match=f"expected {expected}"):
        Table({"seed": value}, "f").integer("seed")
    assert Table({"seed": 7}, "f").integer("seed") == 7


def test_array_shape_and_broadcast():
    t = Table({"m": [[1, 0], [0, 1]], "g": 2.0, "bad": [[1, 0], [0]]}, "f")
    np.testing.assert_array_equal(t.array("m", (2, 2)), np.eye(2))
    np.testing.assert_array_equal(t.array("g", (6,), broadcast=True), np.full(6, 2.0))
    with pytest.raises(ConfigError, match=r"key 'bad': expected a 2x2 list of numbers"):
        t.array("bad", (2, 2))
    with pytest.raises(ConfigError, match=r"key 'g': expected a list of 6 numbers, got 2\.0"):
        t.array("g", (6,))


def test_errors_are_the_callers_kind():
    with pytest.raises(VehicleError, match="missing key 'mass'"):
        Table({}, "v.toml", error=VehicleError).number("mass", required=True)


def test_read_toml_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("mass = = 3\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        read_toml(bad)
    with pytest.raises(ConfigError, match=r"nope\.toml: no such file"):
        read_toml(tmp_path / "nope.toml")


@pytest.mark.parametrize(("value", "got"), [("true", "True"), ('"abc"', "'abc'")])
def test_vehicle_file_with_a_non_number_mass_names_the_key(tmp_path, value, got):
    text = (PRESETS / "leonard.toml").read_text()
    lines = [f"mass = {value}" if line.startswith("mass =") else line
             for line in text.splitlines()]
    path = tmp_path / "boat.toml"
    path.write_text("\n".join(lines))
    expected = rf"boat\.toml: key 'mass': expected a number, got {got}"
    with pytest.raises(VehicleError, match=expected):
        load_vehicle(path)


def test_design_file_with_a_bool_gain_names_the_key(tmp_path):
    text = (PRESETS / "gains" / "leonard.toml").read_text()
    path = tmp_path / "gains.toml"
    path.write_text(text.replace("margin = 0.1", "margin = true"))
    assert "margin = true" in path.read_text()
    with pytest.raises(DesignError, match=r"gains\.toml: key 'margin': expected a number"):
        load_design(path)


def test_design_file_unknown_key(tmp_path):
    path = tmp_path / "gains.toml"
    path.write_text((PRESETS / "gains" / "leonard.toml").read_text() + "\ngama = 1.0\n")
    with pytest.raises(DesignError, match=r"unknown key 'gama'"):
        load_design(path)
