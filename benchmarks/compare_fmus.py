"""Do two builds of the FMUs compute the same numbers? Bit for bit, output by output.

    python benchmarks/compare_fmus.py OLD_DIR NEW_DIR [--steps N] [--seed S]

OLD_DIR and NEW_DIR each hold an AUVPlant.fmu and an AUVController.fmu (for instance
``<venv>/lib/python3.11/site-packages/cosim/fmus`` of two installs). Both builds are driven
with identical inputs through fmpy, and every Real output is read after every step:

- closed loop: the plant and the controller of one build in a loop (the controller's
  tau_cmd drives the plant, the plant's eta and eta_dot feed the controller) tracking a
  smooth six-DOF reference, for every law and every parameter set of :data:`CASES`
  (calm water, a water current with external pushes, a payload on its rope, a wrong
  vehicle estimate with thrust lag and clipping, the eight-thruster BlueROV2 Heavy);
- random inputs: each FMU alone on seeded random inputs, large enough that the
  thrusters saturate, for every law.

At the end of each run the serialised FMU states are compared too (the whole ModelData,
not only what the outputs show). It prints the largest absolute difference of each
output over all runs (NaN on one side and not the other counts as a difference) and
exits with 1 if anything differs, 0 if everything is identical.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import math
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.fmu_params import LAW_CODES, vehicle_parameters
from satsta.vehicle import load_vehicle

NAMES = ("AUVPlant", "AUVController")
H = 0.01  # communication step, s; the controller samples every 5th step (0.05 s)

#: Parameter sets by name: (plant parameters, controller parameters, plant inputs held).
CASES: dict[str, tuple[dict, dict, dict]] = {
    "calm": ({}, {}, {}),
    "current": ({}, {}, {"current[1]": 0.25, "current[2]": -0.15, "current[3]": 0.05,
                         "w_ext[2]": 4.0, "w_ext[6]": -0.5}),
    "payload": ({"payload_mass": 2.5, "payload_volume": 8e-4, "payload_attach[1]": 0.05,
                 "payload_attach[3]": 0.12, "rope_length": 0.5, "floor_depth": 0.9}, {}, {}),
    "estimate_lag_clip": (
        {"allocation": 1, "internal_step": 0.002,
         **{f"thruster[{k}].time_constant": 0.05 * k for k in range(1, 7)},
         **{f"thruster[{k}].f_max": 25.0 for k in range(1, 7)}},
        {"mass": 33.0, "added_mass[3]": 40.0, "linear_damping[6]": 1.7,
         **{f"mask[{i}]": True for i in range(1, 7)}},
        {"current[1]": -0.1}),
}


@dataclass
class Build:
    """One extracted FMU of one build, loadable any number of times."""

    fmu: Path
    dir: Path
    md: object
    vr: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)

    @property
    def outputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables
                if v.causality == "output" and v.type == "Real"]

    @property
    def inputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables
                if v.causality == "input" and v.type == "Real"]


def open_build(directory: Path, name: str, scratch: Path) -> Build:
    fmu = directory / f"{name}.fmu"
    if not fmu.is_file():
        raise SystemExit(f"{fmu}: no such FMU")
    target = scratch / f"{hashlib.sha1(str(fmu).encode()).hexdigest()[:8]}_{name}"
    extract(str(fmu), unzipdir=str(target))
    md = read_model_description(str(fmu))
    b = Build(fmu, target, md)
    for v in md.modelVariables:
        b.vr[v.name] = v.valueReference
        b.types[v.name] = v.type
    return b


class Running:
    """One instance of a build, initialised with the given start values."""

    def __init__(self, b: Build, start: dict, label: str) -> None:
        self.b = b
        self.slave = FMU2Slave(guid=b.md.guid, unzipDirectory=str(b.dir),
                               modelIdentifier=b.md.coSimulation.modelIdentifier,
                               instanceName=label)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.set(start)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.out_vr = [b.vr[n] for n in b.outputs]

    @property
    def address(self) -> int:
        """Where this instance's fmi2DoStep is loaded: one per loaded library."""
        return ctypes.cast(self.slave.dll.fmi2DoStep, ctypes.c_void_p).value

    def set(self, values: dict) -> None:
        for name, value in values.items():
            vr = [self.b.vr[name]]
            kind = self.b.types[name]
            if kind == "Real":
                self.slave.setReal(vr, [float(value)])
            elif kind == "Integer":
                self.slave.setInteger(vr, [int(value)])
            else:
                self.slave.setBoolean(vr, [bool(value)])

    def outputs(self) -> np.ndarray:
        return np.array(self.slave.getReal(self.out_vr))

    def state_bytes(self) -> bytes:
        state = self.slave.getFMUState()
        data = bytes(self.slave.serializeFMUState(state))
        self.slave.freeFMUState(state)
        return data

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


def reference(t: float) -> tuple[list[float], list[float], list[float]]:
    """A smooth six-DOF reference eta_d(t) with its first two derivatives."""
    amp = (0.4, 0.3, 0.25, 0.1, 0.08, 0.9)
    w = (0.31, 0.23, 0.4, 0.5, 0.45, 0.27)
    off = (0.0, 0.0, 0.5, 0.0, 0.0, 0.3)
    d = [off[i] + amp[i] * math.sin(w[i] * t) for i in range(6)]
    dd = [amp[i] * w[i] * math.cos(w[i] * t) for i in range(6)]
    ddd = [-amp[i] * w[i] ** 2 * math.sin(w[i] * t) for i in range(6)]
    return d, dd, ddd


def vec(prefix: str, values) -> dict[str, float]:
    return {f"{prefix}[{i + 1}]": float(x) for i, x in enumerate(values)}


# A run drives one build and yields, per step, (FMU name, its outputs) pairs; at its end
# ("state", bytes) pairs of every instance.
Run = Callable[[dict[str, Build], str], Iterator[tuple[str, object]]]


def closed_loop(plant_start: dict, ctrl_start: dict, held: dict, steps: int) -> Run:
    def run(builds: dict[str, Build], label: str) -> Iterator[tuple[str, object]]:
        plant = Running(builds["AUVPlant"], {**plant_start, **held}, f"{label}_plant")
        ctrl = Running(builds["AUVController"], ctrl_start, f"{label}_ctrl")
        col = {n: i for i, n in enumerate(builds["AUVPlant"].outputs)}
        ccol = {n: i for i, n in enumerate(builds["AUVController"].outputs)}
        try:
            y = plant.outputs()
            for k in range(steps):
                t = k * H
                d, dd, ddd = reference(t)
                ctrl.set({**vec("eta", [y[col[f"eta[{i}]"]] for i in range(1, 7)]),
                          **vec("eta_dot", [y[col[f"eta_dot[{i}]"]] for i in range(1, 7)]),
                          **vec("eta_d", d), **vec("eta_d_dot", dd), **vec("eta_d_ddot", ddd)})
                ctrl.slave.doStep(t, H)
                u = ctrl.outputs()
                yield "AUVController", u
                plant.set(vec("tau_cmd", [u[ccol[f"tau_cmd[{i}]"]] for i in range(1, 7)]))
                plant.slave.doStep(t, H)
                y = plant.outputs()
                yield "AUVPlant", y
            yield "state", plant.state_bytes() + ctrl.state_bytes()
        finally:
            plant.close()
            ctrl.close()

    return run


def random_inputs(name: str, start: dict, steps: int, seed: int) -> Run:
    def run(builds: dict[str, Build], label: str) -> Iterator[tuple[str, object]]:
        b = builds[name]
        rng = np.random.default_rng(seed)
        fmu = Running(b, start, f"{label}_{name}")
        try:
            for k in range(steps):
                x = rng.normal(size=len(b.inputs))
                if name == "AUVPlant":  # forces up to saturation, a moderate current
                    scale = [250.0 if n.startswith("tau_cmd") else
                             10.0 if n.startswith("w_ext") else 0.3 for n in b.inputs]
                else:  # poses near the origin with |theta| well below pi/2
                    scale = [0.2 if n.startswith("eta[5]") else 0.8 for n in b.inputs]
                fmu.set(dict(zip(b.inputs, x * np.array(scale), strict=True)))
                fmu.slave.doStep(k * H, H)
                yield name, fmu.outputs()
            yield "state", fmu.state_bytes()
        finally:
            fmu.close()

    return run


def runs(steps: int, seed: int) -> Iterator[tuple[str, Run]]:
    bluerov = vehicle_parameters(load_vehicle("bluerov2_heavy"))
    cases = {**CASES, "bluerov2_heavy": (bluerov, bluerov, {"current[2]": 0.1})}
    for case, (plant_start, ctrl_start, held) in cases.items():
        for law, code in LAW_CODES.items():
            yield (f"closed {case} {law}",
                   closed_loop(plant_start, {**ctrl_start, "law": code}, held, steps))
    for law, code in LAW_CODES.items():
        yield (f"random AUVController {law}",
               random_inputs("AUVController", {"law": code,
                                               **{f"mask[{i}]": True for i in range(1, 7)}},
                             steps, seed + code))
    yield "random AUVPlant scale", random_inputs("AUVPlant", {}, steps, seed)
    yield "random AUVPlant clip", random_inputs("AUVPlant", {"allocation": 1}, steps, seed + 1)


def differ(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| elementwise, with inf where exactly one side is NaN or the bits differ."""
    d = np.abs(a - b)
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    d[nan_a & nan_b] = 0.0
    d[nan_a ^ nan_b] = math.inf
    same_bits = a.view(np.uint64) == b.view(np.uint64)
    d[~same_bits & (d == 0.0) & ~(nan_a & nan_b)] = math.inf  # +0.0 against -0.0
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--steps", type=int, default=400, help="steps per run (default 400)")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args(argv)

    scratch = Path(tempfile.mkdtemp(prefix="compare_fmus_"))
    try:
        old = {n: open_build(args.old, n, scratch) for n in NAMES}
        new = {n: open_build(args.new, n, scratch) for n in NAMES}
        for n in NAMES:
            if old[n].outputs != new[n].outputs or old[n].inputs != new[n].inputs:
                print(f"{n}: the two builds have different inputs or outputs")
                return 1
        worst = {n: np.zeros(len(old[n].outputs)) for n in NAMES}
        values = dict.fromkeys(NAMES, 0)
        state_diffs: list[str] = []
        n_runs = 0
        for label, run in runs(args.steps, args.seed):
            n_runs += 1
            for (na, a), (nb, b) in zip(run(old, "old"), run(new, "new"), strict=True):
                assert na == nb
                if na == "state":
                    if a != b:
                        state_diffs.append(label)
                    continue
                worst[na] = np.maximum(worst[na], differ(a, b))
                values[na] += a.size
        # The two builds must really be two libraries, not one loaded twice.
        probe = [Running(b[n], {}, f"probe_{i}") for i, b in enumerate((old, new)) for n in NAMES]
        if len({p.address for p in probe}) != len(probe):
            print("the old and the new build resolved to the same loaded library")
            return 1
        for p in probe:
            p.close()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    print(f"{args.old}  vs  {args.new}: {n_runs} runs of {args.steps} steps of {H} s")
    failed = bool(state_diffs)
    for n in NAMES:
        d = worst[n]
        print(f"\n{n}: {len(d)} outputs, {values[n]} values compared, "
              f"largest |difference| {d.max():.3g}")
        groups: dict[str, list[float]] = {}
        for name, x in zip(old[n].outputs, d, strict=True):
            groups.setdefault(name.split("[")[0], []).append(float(x))
        for base, xs in groups.items():
            label = base if len(xs) == 1 else f"{base}[1..{len(xs)}]"
            print(f"  {label:22s} " + " ".join(f"{x:.3g}" for x in xs))
        failed |= bool(np.any(d != 0.0))
    print(f"\nserialised FMU states: {n_runs - len(state_diffs)} of {n_runs} runs identical"
          + (f"; differ in {', '.join(state_diffs)}" if state_diffs else ""))
    print("IDENTICAL" if not failed else "DIFFERENT")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
