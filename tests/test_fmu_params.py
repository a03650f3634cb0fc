"""The FMUs' generated start values and parameter names stay in step with satsta."""

from __future__ import annotations

from cosim import fmu_params
from cosim.fmu_params import controller_parameters, vehicle_parameters


def test_defaults_header_is_current():
    """fmu/shared/defaults.h is what `python -m cosim.fmu_params` writes today."""
    assert fmu_params.main(["--check"]) == 0, "run python -m cosim.fmu_params"


def test_parameter_names_cover_the_vehicle_and_the_gains(leonard, gains):
    v = vehicle_parameters(leonard)
    assert v["mass"] == 28.0 and v["n_thrusters"] == 6
    assert v["inertia[3,3]"] == leonard.inertia[2, 2]
    assert v["thruster[6].f_max"] == 20.0 and "thruster[7].f_max" not in v
    assert v["actuated[4]"] is True
    c = controller_parameters("asta", gains["asta"], [0, 0, 1, 0, 0, 1], 0.05)
    assert c["law"] == 2 and c["mask[3]"] is True and c["mask[1]"] is False
    assert c["mu[3]"] == gains["asta"].mu[2]
