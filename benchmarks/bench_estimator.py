"""Cost of the estimator in the loop: the filter's steps, the real-time factor, where time goes.

Run ``python benchmarks/bench_estimator.py`` (``--runs N`` timings per figure,
``--top K`` profile entries). It prints figures and asserts nothing:

1. one filter predict and one update of each kind, µs (the functions of
   ``bench_ekf.py``, on a filter warmed up on the nominal scenario);
2. the real-time factor of the nominal scenario (60 s, Sat-STA) co-simulated
   with the navigation block (sensors + EKF at the IMU rate) and without it,
   best of ``--runs`` (target with the estimator: 200×);
3. where the time of one run with the estimator goes: wall-clock totals of the
   nav block (split into the sensor models, the EKF step and the block's own
   code), the FMU calls and the reference block, measured by timers around
   each call, the master's loop being the rest; then cProfile's top entries by
   cumulative time inside the nav block. The FMU functions are wrapped so that
   they show in the profile (cProfile does not see ctypes calls otherwise).

Figures are wall clock: on a loaded machine they scatter; the best of several
runs is the least disturbed.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_ekf  # beside this file

from cosim.navigation import NAV_OUT
from cosim.runner import EXTRA_SIGNALS, build_system, run_law
from cosim.scenario import load_scenario
from estimation.ekf import NavigationEKF
from estimation.sensors import SensorSuite

TARGET_RTF = 200.0
SCENARIO, LAW = "nominal", "sat-sta"
DOF6 = range(1, 7)
_FMU_CALLS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")
# Labels of the timed parts of the nav block.
SENSORS = "nav: sensors (SensorSuite.sample)"
STEP = "nav: EKF step (NavigationEKF.step)"
PREDICT = "nav:   of which predict (propagate)"
UPDATES = "nav:   of which updates (_gated_update)"
ESTIMATE = "nav:   of which the Estimate (estimate())"


def filter_costs(repeat: int) -> list[tuple[str, float]]:
    """µs per call of one predict and one update of each kind (bench_ekf's method)."""
    ekf, imu, t_end = bench_ekf._warm_filter()
    clock = {"t": t_end}

    def predict(_i: int) -> None:
        clock["t"] += 0.01
        ekf.propagate(clock["t"], imu)

    z, psi = float(ekf.x[0]), float(ekf.x[4])
    return [
        ("predict (F, Q, Heun, P = F P F' + Q)", bench_ekf._best_us(predict, repeat)),
        ("update depth", bench_ekf._best_us(lambda _i: ekf.update_depth(0, z), repeat)),
        ("update heading", bench_ekf._best_us(lambda _i: ekf.update_heading(0, psi), repeat)),
        ("update tilt (2-D)", bench_ekf._best_us(lambda _i: ekf.update_tilt(0, imu.accel),
                                                 repeat)),
    ]


def best_wall(fn: Callable[[], Any], runs: int) -> float:
    """Best of ``runs`` wall-clock timings of ``fn()``, s."""
    best = float("inf")
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _record() -> list[str]:
    # What run_law records with the estimator.
    main = ([f"plant.eta[{i}]" for i in DOF6] + [f"ref.eta_d[{i}]" for i in DOF6]
            + [f"ctrl.tau_eta_cmd[{i}]" for i in DOF6])
    return main + list(EXTRA_SIGNALS) + [f"nav.{n}" for n in NAV_OUT]


class _Timer:
    """Accumulates wall time per label around wrapped callables."""

    def __init__(self) -> None:
        self.total: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        clock = time.perf_counter

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self.total[label] = self.total.get(label, 0.0) + clock() - t0
                self.calls[label] = self.calls.get(label, 0) + 1

        timed.__name__ = timed.__qualname__ = label.replace(".", "_").replace(" ", "_")
        return timed


def _named(name: str, raw: Callable[..., Any]) -> Callable[..., Any]:
    """A pass-through to ``raw`` whose code is called ``name``, as cProfile reports it."""

    def call(*args: Any) -> Any:
        return raw(*args)

    call.__code__ = call.__code__.replace(co_name=name, co_qualname=name)
    call.__name__ = call.__qualname__ = name
    return call


def _instrumented(timer: _Timer | None):
    """The nominal co-simulation with its FMU calls wrapped (timed, or visible to cProfile)."""
    s = load_scenario(SCENARIO)
    sim = build_system(s, LAW, record=_record(), estimator="ekf")
    for f in sim._fmus:
        if f is None:
            continue
        fns = dict(f.fns)
        for call in _FMU_CALLS:
            raw = fns[call]
            label = f"fmu {f.name}.{call}"
            if timer is not None:
                fns[call] = timer.wrap(label, raw)
            else:
                fns[call] = _named(label.replace(" ", "_").replace(".", "_"), raw)
        f.fns = fns
    if timer is not None:
        for i, b in enumerate(sim.blocks):
            if getattr(b, "fn", None) is not None:
                sim.blocks[i].fn = timer.wrap(f"block {b.name}", b.fn)
    return s, sim


def breakdown(runs: int) -> tuple[float, dict[str, float], dict[str, int]]:
    """Wall-clock split of one run with the estimator (the best of ``runs`` totals)."""
    best: tuple[float, dict[str, float], dict[str, int]] | None = None
    originals = (SensorSuite.sample, NavigationEKF.step, NavigationEKF.propagate,
                 NavigationEKF._gated_update, NavigationEKF.estimate)
    for _ in range(runs):
        timer = _Timer()
        SensorSuite.sample = timer.wrap(SENSORS, originals[0])
        NavigationEKF.step = timer.wrap(STEP, originals[1])
        NavigationEKF.propagate = timer.wrap(PREDICT, originals[2])
        NavigationEKF._gated_update = timer.wrap(UPDATES, originals[3])
        NavigationEKF.estimate = timer.wrap(ESTIMATE, originals[4])
        try:
            s, sim = _instrumented(timer)
            t0 = time.perf_counter()
            sim.run(s.duration)
            total = time.perf_counter() - t0
        finally:
            (SensorSuite.sample, NavigationEKF.step, NavigationEKF.propagate,
             NavigationEKF._gated_update, NavigationEKF.estimate) = originals
        if best is None or total < best[0]:
            best = (total, dict(timer.total), dict(timer.calls))
    assert best is not None
    return best


def profile(top: int) -> str:
    """cProfile's top ``top`` entries by cumulative time of one run with the estimator."""
    s, sim = _instrumented(None)
    prof = cProfile.Profile()
    prof.enable()
    sim.run(s.duration)
    prof.disable()
    out = io.StringIO()
    stats = pstats.Stats(prof, stream=out)
    stats.sort_stats("cumulative").print_stats(top)
    # The callees of the nav block, and the FMU calls.
    stats.print_callees(r"navigation.py.*\(__call__\)")
    stats.sort_stats("cumulative").print_stats(r"fmu_")
    return out.getvalue()


def main(argv: list[str] | None = None) -> None:
    """Print the figures (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="timings per figure (best of)")
    parser.add_argument("--repeat", type=int, default=1000, help="calls per filter timing")
    parser.add_argument("--top", type=int, default=25, help="profile entries to print")
    parser.add_argument("--no-profile", action="store_true", help="skip the cProfile listing")
    args = parser.parse_args(argv)

    print(f"1. NavigationEKF, µs per call (best of 5 timings of {args.repeat} calls)")
    for name, us in filter_costs(args.repeat):
        print(f"   {name:<40} {us:8.1f}")

    s = load_scenario(SCENARIO)
    run_law(s, LAW, estimator="ekf")  # warm up: FMU extraction, imports, caches
    t_ekf = best_wall(lambda: run_law(s, LAW, estimator="ekf"), args.runs)
    t_truth = best_wall(lambda: run_law(s, LAW, estimator="none"), args.runs)
    rtf = s.duration / t_ekf
    print(f"\n2. Real-time factor, {SCENARIO} ({s.duration:g} s), {LAW}, run_law, "
          f"best of {args.runs}")
    print(f"   with the estimator:    {t_ekf:7.3f} s  {rtf:7.1f}x   (target {TARGET_RTF:g}x: "
          f"{'met' if rtf >= TARGET_RTF else 'NOT met'})")
    print(f"   on truth (no nav):     {t_truth:7.3f} s  {s.duration / t_truth:7.1f}x")
    n_nav = round(s.duration * 100)  # IMU rate 100 Hz
    added = t_ekf - t_truth
    print(f"   the nav block adds     {added:7.3f} s, {1e6 * added / n_nav:.0f}"
          f" µs per IMU step; {TARGET_RTF:g}x would leave it "
          f"{1e6 * max(s.duration / TARGET_RTF - t_truth, 0.0) / n_nav:.1f} µs")

    total, parts, calls = breakdown(args.runs)
    print(f"\n3. Where the time goes: one run with the estimator, timers around each call "
          f"(best of {args.runs}): {total:.3f} s")
    nav = parts.get("block nav", 0.0)
    sensors, step = parts.get(SENSORS, 0.0), parts.get(STEP, 0.0)
    fmu = sum(v for k, v in parts.items() if k.startswith("fmu "))
    ref = parts.get("block ref", 0.0)
    rows = [("nav block (Navigation.__call__)", nav, calls.get("block nav", 0))]
    for key in (SENSORS, STEP, PREDICT, UPDATES, ESTIMATE):
        rows.append((key, parts.get(key, 0.0), calls.get(key, 0)))
    rows.append(("nav: navigation.py's own code", nav - sensors - step, 0))
    rows += [(k, v, calls[k]) for k, v in sorted(parts.items()) if k.startswith("fmu ")]
    rows.append(("FMU calls, all", fmu, 0))
    rows.append(("ref block (reference + disturbance)", ref, calls.get("block ref", 0)))
    rows.append(("master loop, the rest", total - nav - fmu - ref, 0))
    for name, secs, n in rows:
        per = f"{1e6 * secs / n:8.1f} µs/call x {n}" if n else ""
        print(f"   {name:<42} {secs:7.3f} s {100 * secs / total:5.1f} %  {per}")
    print("   (the timers add ~0.3 µs per wrapped call)")

    if not args.no_profile:
        print("\n4. cProfile, one run with the estimator (FMU calls wrapped as fmu_<block>_<call>)")
        print(profile(args.top))


if __name__ == "__main__":
    main()
