"""The AUVController FMU against satsta.laws on recorded input sequences, all four laws."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.fmu_files import fmu_path
from cosim.fmu_params import controller_parameters, vehicle_parameters
from cosim.master import Connection, Cosimulation, FmuBlock, PythonBlock
from satsta.laws import LAW_NAMES, Controller
from satsta.reference import simulate_reference
from satsta.trajectory import Segment, Trajectory

H = 0.05
INPUTS = [f"{p}[{i}]" for p in ("eta", "eta_dot", "eta_d", "eta_d_dot", "eta_d_ddot")
          for i in range(1, 7)]
MASKS = {"depth-yaw": np.array([0, 0, 1, 0, 0, 1], bool), "all": np.ones(6, bool)}


@pytest.fixture(scope="module")
def recording(leonard, gains):
    """Inputs of 40 s of closed loop with every DOF moving (the PID drives it)."""
    traj = Trajectory(np.zeros(6), [
        Segment("x", 1.0, 8.0, 1.0), Segment("y", 2.0, 8.0, -0.5), Segment("z", 0.5, 6.0, 0.8),
        Segment("phi", 3.0, 5.0, 0.1), Segment("theta", 4.0, 5.0, -0.1),
        Segment("psi", 1.0, 10.0, 3.5),  # past π: the wrapped yaw error is exercised
    ])
    c = Controller("pid", gains["pid"], leonard, MASKS["all"], H)
    run = simulate_reference(leonard, c, traj, 40.0, step=0.005, record_period=H)
    eta_d, eta_d_dot, eta_d_ddot = traj.evaluate(run.t)
    return np.hstack([run.eta, run.eta_dot, eta_d, eta_d_dot, eta_d_ddot])


@pytest.mark.parametrize("mask", sorted(MASKS))
@pytest.mark.parametrize("law", LAW_NAMES)
def test_tau_cmd_equals_the_python_law_sample_by_sample(leonard, gains, recording, law, mask):
    rows = recording
    python = Controller(law, gains[law], leonard, MASKS[mask], H)
    expected = np.array([python.sample(r[:6], r[6:12], r[12:18], r[18:24], r[24:30])
                         for r in rows])

    def feed(t, _inputs, out):
        out[:] = rows[min(round(t / H), len(rows) - 1)]

    params = vehicle_parameters(leonard) | controller_parameters(law, gains[law], MASKS[mask], H)
    sim = Cosimulation(
        [PythonBlock("rec", H, INPUTS, feed),
         FmuBlock("ctrl", fmu_path("AUVController"), H, params, held_outputs=True)],
        [Connection(f"rec.{n}", f"ctrl.{n}") for n in INPUTS],
        record=[f"ctrl.tau_cmd[{i}]" for i in range(1, 7)],
    )
    got = sim.run(H * (len(rows) - 1)).values
    scale = np.abs(expected).max()
    assert scale > 1.0  # the law really worked
    np.testing.assert_allclose(got[:-1], expected[:-1], rtol=0, atol=1e-12 * scale)
