"""The FMUs' generated start values and parameter names stay in step with satsta."""

from __future__ import annotations

import pytest

from cosim import fmu_params
from cosim.fmu_params import controller_parameters, header_difference, vehicle_parameters

KP_LINE = "        /* kp */ {138.02419621561842, 146.86170357111837, 232.316820170584}, \\"


def test_defaults_header_is_current():
    """fmu/shared/defaults.h is what `python -m cosim.fmu_params` writes today."""
    assert fmu_params.main(["--check"]) == 0, "run python -m cosim.fmu_params"


@pytest.mark.parametrize(
    ("current", "difference"),
    [
        # the last digits LAPACK gives on another CPU: the same header
        (KP_LINE.replace("138.02419621561842", "138.0241962156184"), None),
        (KP_LINE.replace("146.86170357111837", "146.86170357111844"), None),
        # a gain that changed
        (KP_LINE.replace("232.316820170584", "232.316820270584"),
         "line 2: 232.316820270584, expected 232.316820170584 (relative tolerance 1e-12)"),
        (KP_LINE.replace("kp", "ki"), "line 2: '/* ki */"),
        (KP_LINE.replace("{", "{1.0, "), "line 2: "),
        (KP_LINE.replace(", \\", " \\"), "line 2: "),
    ],
)
def test_the_header_check_tolerates_the_last_digits_only(current, difference):
    expected = f"#define A 1\n{KP_LINE}\n"
    found = header_difference(f"#define A 1\n{current}\n", expected)
    if difference is None:
        assert found is None
    else:
        assert found is not None and found.startswith(difference)


def test_the_header_check_sees_missing_lines_and_names():
    expected = '#define N 6\n{"T1", 1e-05}\n'
    assert header_difference(expected, expected) is None
    assert header_difference('#define N 6\n{"T2", 1e-05}\n', expected).startswith("line 2: ")
    assert header_difference("#define N 6\n", expected) is not None
    assert header_difference(expected.rstrip("\n"), expected) == "2 lines, expected 3"


def test_parameter_names_cover_the_vehicle_and_the_gains(leonard, gains):
    v = vehicle_parameters(leonard)
    assert v["mass"] == 28.0 and v["n_thrusters"] == 6
    assert v["inertia[3,3]"] == leonard.inertia[2, 2]
    assert v["thruster[6].f_max"] == 20.0 and "thruster[7].f_max" not in v
    assert v["actuated[4]"] is True
    c = controller_parameters("asta", gains["asta"], [0, 0, 1, 0, 0, 1], 0.05)
    assert c["law"] == 2 and c["mask[3]"] is True and c["mask[1]"] is False
    assert c["mu[3]"] == gains["asta"].mu[2]
