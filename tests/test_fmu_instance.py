"""One FMU instance through fmpy's FMU2Slave: its errors, and that it is always freed."""

from __future__ import annotations

import math

import pytest

from cosim.fmu_files import fmu_path
from cosim.fmu_instance import CosimError, FmuInstance, read_fmu


@pytest.fixture(scope="module")
def plant():
    return read_fmu(fmu_path("AUVPlant"), "plant")


def _library_loaded(model) -> bool:
    with open("/proc/self/maps") as maps:
        return any(str(model.unzip_dir) in line for line in maps)


def _started(model) -> FmuInstance:
    fmu = FmuInstance(model, "plant")
    fmu.instantiate()
    fmu.enter_initialization({"mass": 30.0}, stop_time=1.0)
    fmu.exit_initialization()
    return fmu


def test_an_instance_steps_and_reads_its_outputs(plant):
    fmu = _started(plant)
    try:
        z = plant.variable("eta[3]", "plant").valueReference
        fmu.do_step(0.0, 0.01)
        assert fmu.t == 0.01
        (depth,) = fmu.get_real([z])
        assert math.isfinite(depth)
        mass = plant.variable("mass", "plant").valueReference
        assert fmu.get_real([mass]) == [30.0]
    finally:
        fmu.close()


def test_a_failing_call_names_block_call_time_and_the_fmu_log(plant):
    fmu = _started(plant)
    try:
        fmu.do_step(0.0, 0.01)
        with pytest.raises(CosimError) as info:
            fmu.get_real([999_999])
    finally:
        fmu.close()
    message = str(info.value)
    assert message.startswith("plant: fmi2GetReal failed at t = 0.01 s (status error): ")
    assert "999999" in message  # the FMU's own words


def test_a_failed_instance_that_refuses_terminate_is_freed(plant):
    fmu = _started(plant)
    with pytest.raises(CosimError):
        fmu.do_step(0.0, -1.0)  # a negative step puts the instance in the error state
    assert _library_loaded(plant)
    before = len(fmu.log)
    fmu.close()
    assert any("fmi2Terminate" in line for line in fmu.log[before:])  # it refused
    assert not _library_loaded(plant)
    fmu.close()  # a second close does nothing


def test_an_instance_never_instantiated_unloads_its_library(plant):
    fmu = FmuInstance(plant, "plant")
    assert _library_loaded(plant)
    fmu.close()
    assert not _library_loaded(plant)


def test_start_values_are_checked(plant):
    fmu = FmuInstance(plant, "plant")
    try:
        fmu.instantiate()
        with pytest.raises(KeyError, match="plant: the FMU has no variable 'nosuch'"):
            fmu.enter_initialization({"nosuch": 1.0})
        with pytest.raises(CosimError, match="plant: parameter mass = nan is not finite"):
            fmu.set_start("mass", math.nan)
    finally:
        fmu.close()


def test_a_missing_fmu_file_names_the_block(tmp_path):
    with pytest.raises(FileNotFoundError, match="ctrl: no such FMU"):
        read_fmu(tmp_path / "none.fmu", "ctrl")
