"""The installed FMUs in three independent importers, and rebuilt from their own sources.

Each FMU (AUVController, AUVPlant) runs

1. in fmpy: ``simulate_fmu`` with the default start values (and the controller with a depth
   set point), and the same fixed-input sequence through fmpy's low-level functions, the
   reference of the other importers;
2. in libcosim (the Open Simulation Platform's engine, through ``libcosimpy``): the same
   sequence gives the same outputs (bit for bit for the controller's sampled law, to 1e-12 for
   the plant's integrated state);
3. in tests/c/fmu_host.c, a plain C host compiled here with gcc, which dlopens the FMU's binary
   with no Python in its process: the printed outputs equal fmpy's bit for bit.

The source-code FMU rebuilt from its ``sources/`` with ``fmpy.build.build_platform_binary``
gives the same outputs as the shipped binary, in fmpy and in the C host.

The AUVPlant cases fail (they do not skip) while AUVPlant.fmu is not installed.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_helpers import (
    ALTERNATIVE_START,
    FMU_NAMES,
    REFERENCE_INPUTS,
    host_command,
    parse_host_output,
    require_fmu,
    run_sequence,
    scratch_dir,
    unpack,
)

STEPS, H = 100, 0.01  # 1 s at 10 ms
NS = 10_000_000  # the same step in libcosim's nanoseconds


@pytest.fixture(params=FMU_NAMES)
def fmu(request):
    require_fmu(request.param)
    return unpack(request.param)


def _all_finite(rows: np.ndarray) -> bool:
    return bool(np.isfinite(rows).all())


# ---- 1. fmpy -----------------------------------------------------------------------------


def test_fmpy_simulate_fmu_with_default_start_values(fmu):
    res = simulate_fmu(str(fmu.fmu), stop_time=1.0, output_interval=H, validate=True)
    names = [n for n in res.dtype.names if n != "time"]
    assert set(names) == set(fmu.outputs), "simulate_fmu records every Real output"
    assert len(res) == STEPS + 1
    np.testing.assert_allclose(res["time"], np.arange(STEPS + 1) * H, rtol=0, atol=1e-12)
    rows = np.column_stack([res[n] for n in fmu.outputs])
    assert _all_finite(rows), f"{fmu.name}: non-finite outputs with the default start values"
    # simulate_fmu's calls (setup with stop time, start values, init, steps) give what the
    # low-level sequence of the other importers gives
    np.testing.assert_array_equal(rows, run_sequence(fmu, {}, STEPS, H))


def test_fmpy_controller_follows_a_depth_set_point():
    require_fmu("AUVController")
    u = unpack("AUVController")
    base = simulate_fmu(str(u.fmu), stop_time=1.0, output_interval=H)
    res = simulate_fmu(str(u.fmu), stop_time=1.0, output_interval=H,
                       start_values={"eta_d[3]": 0.5})
    tau3 = res["tau_cmd[3]"]
    assert np.isfinite(tau3).all()
    assert tau3[-1] != 0.0, "tau_cmd[3] stays zero with eta_d[3] = 0.5"
    assert tau3[-1] != base["tau_cmd[3]"][-1], "eta_d[3] = 0.5 does not change tau_cmd[3]"
    # a positive depth error (target below the vehicle, z down) asks for more downward force
    assert tau3[-1] > base["tau_cmd[3]"][-1]
    # the yaw DOF, whose set point did not change, commands what it did before
    np.testing.assert_array_equal(res["tau_cmd[6]"], base["tau_cmd[6]"])


# ---- 2. libcosim ----------------------------------------------------------------------------


def _libcosim():
    try:
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except ImportError as exc:
        pytest.fail(f"libcosimpy is needed for the libcosim importer test (pip install "
                    f"libcosimpy; it is in the test extra): {exc}", pytrace=False)
    log_output_level(CosimLogLevel.ERROR)
    return CosimExecution, CosimLocalSlave, CosimObserver, CosimVariableType


def _run_libcosim(fmu, start_values, steps):
    """The fixed-input sequence in libcosim: outputs after each step, (steps, n) array."""
    CosimExecution, CosimLocalSlave, CosimObserver, CosimVariableType = _libcosim()
    execution = CosimExecution.from_step_size(step_size=NS)
    slave = CosimLocalSlave(fmu_path=str(fmu.fmu), instance_name=fmu.identifier)
    index = execution.add_local_slave(local_slave=slave)
    assert index >= 0, f"libcosim could not load {fmu.fmu}"
    for name, value in start_values.items():
        v = fmu.var(name)
        if v.type == "Real":
            ok = execution.real_initial_value(index, v.valueReference, float(value))
        elif v.type == "Boolean":
            ok = execution.boolean_initial_value(index, v.valueReference, bool(value))
        else:
            ok = execution.integer_initial_value(index, v.valueReference, int(value))
        assert ok, f"libcosim: setting {name} = {value} failed"
    series = CosimObserver.create_time_series()
    last = CosimObserver.create_last_value()
    execution.add_observer(observer=series)
    execution.add_observer(observer=last)
    vrs = [fmu.vr(n) for n in fmu.outputs]
    for vr in vrs:
        assert series.start_time_series(index, vr, CosimVariableType.REAL)
    assert execution.step(step_count=steps), f"libcosim: stepping {fmu.name} failed: " \
        f"{execution.status()}"
    rows = np.empty((steps, len(vrs)))
    for j, vr in enumerate(vrs):
        times, step_numbers, values = series.time_series_real_samples(
            index, vr, from_step=1, sample_count=steps)
        assert list(step_numbers) == list(range(1, steps + 1))
        assert list(times) == [k * NS for k in range(1, steps + 1)]
        rows[:, j] = values
    np.testing.assert_array_equal(last.last_real_values(index, vrs), rows[-1])
    return rows


def test_libcosim_gives_fmpys_results(fmu):
    start = REFERENCE_INPUTS[fmu.name]
    ref = run_sequence(fmu, start, STEPS, H)[1:]
    got = _run_libcosim(fmu, start, STEPS)
    assert _all_finite(ref)
    if fmu.name == "AUVController":
        # the sampled law sees the same inputs at the same samples: identical commands
        np.testing.assert_array_equal(got, ref)
    else:
        # libcosim's communication points are k * 1e7 ns converted to s, fmpy's k * 0.01
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))


# ---- 3. the plain C host ----------------------------------------------------------------------


@pytest.mark.parametrize("config", ["reference", "alternative"])
def test_c_host_gives_fmpys_results(fmu, config):
    start = dict(REFERENCE_INPUTS[fmu.name])
    if config == "alternative":
        start |= ALTERNATIVE_START[fmu.name]
    ref = run_sequence(fmu, start, STEPS, H)
    proc = subprocess.run(host_command(fmu, start, STEPS, H), capture_output=True, text=True,
                          timeout=60, check=False)
    assert proc.returncode == 0, f"fmu_host failed on {fmu.name}:\n{proc.stderr}"
    assert proc.stderr == "", f"fmu_host: the FMU logged:\n{proc.stderr}"
    t, rows = parse_host_output(proc.stdout)
    np.testing.assert_allclose(t, np.arange(STEPS + 1) * H, rtol=0, atol=1e-12)
    assert rows.shape == ref.shape
    np.testing.assert_array_equal(rows, ref)


def test_c_host_reports_a_failing_call(fmu):
    """The host's own checks work: a doStep size of 0 is an error it reports and exits 1 on."""
    proc = subprocess.run(host_command(fmu, {}, 1, 0.0), capture_output=True, text=True,
                          timeout=60, check=False)
    assert proc.returncode == 1
    assert "fmi2DoStep failed with status 3" in proc.stderr
    assert "communicationStepSize" in proc.stderr  # the FMU's own message, through the logger


# ---- the source-code FMU --------------------------------------------------------------------


def test_source_files_are_the_c_files_of_sources(fmu):
    """<SourceFiles> names every C file shipped in sources/ and nothing else: an importer
    compiles the list, so a file missing from it is an unresolved symbol at load time."""
    listed = fmu.md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    shipped = sorted(p.relative_to(fmu.dir / "sources").as_posix()
                     for p in (fmu.dir / "sources").rglob("*.c"))
    assert sorted(listed) == shipped
    assert len(listed) == len(set(listed))


@pytest.fixture
def rebuilt(fmu, monkeypatch):
    """The FMU's sources/ built by fmpy into a copy of the extracted FMU (absolute path)."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed to rebuild the source-code FMU", pytrace=False)
    target = scratch_dir(f"rebuild_{fmu.name}_").resolve() / fmu.name
    shutil.copytree(fmu.dir, target)
    library = target / "binaries" / "linux64" / f"{fmu.identifier}.so"
    library.unlink()
    monkeypatch.setenv("CMAKE_BUILD_PARALLEL_LEVEL", "2")
    # fmpy's CMake project does not link libm: without it the library loads in Python (which
    # has libm) but not in a plain C host (undefined symbol sincos)
    (target.parent / "build").mkdir()
    build_platform_binary(target, build_dir=target.parent / "build",
                          cmake_options={"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm"})
    assert library.is_file(), f"build_platform_binary did not produce {library}"
    return library


def test_source_fmu_rebuilds_with_identical_results(fmu, rebuilt):
    start = REFERENCE_INPUTS[fmu.name]
    shipped = run_sequence(fmu, start, STEPS, H)
    again = run_sequence(fmu, start, STEPS, H, library=rebuilt)
    np.testing.assert_array_equal(again, shipped)
    proc = subprocess.run(host_command(fmu, start, STEPS, H, library=rebuilt),
                          capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, f"fmu_host failed on the rebuilt {fmu.name}:\n{proc.stderr}"
    np.testing.assert_array_equal(parse_host_output(proc.stdout)[1], shipped)
