"""The boundary's cost against the library's own time, in the same calls (so the load
of the machine scales both): `summary["rust_wall_s"]` is the wall time of the run in
Rust, the rest of the call's time is the boundary (arguments, GIL, arrays, result).
Fastest of several rounds, which a loaded machine only lengthens."""

from __future__ import annotations

import math
import time

import limb

LEG = limb.Model.population("bulgarian", inertia="paper")
FIGURE5 = dict(theta=[5 * math.pi / 36] * 2, omega=[0.1, 0.1], t_end=20.0)


def call(sample):  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    tr = LEG.simulate(**FIGURE5, sample=sample)
    return time.perf_counter() - start, tr


def test_one_call_costs_at_most_20_us_over_the_rust_run() -> None:
    # 300 rounds, and more for up to 3 s while none has met the bound: a shared machine
    # has slow spells of a second or so, in which the Rust run and the boundary both
    # take up to twice their time; the fastest round outside them is the boundary's cost.
    overheads: list[float] = []
    deadline = time.perf_counter() + 3.0
    while len(overheads) < 300 or (min(overheads) > 20e-6 and time.perf_counter() < deadline):
        total, tr = call(None)
        overheads.append(total - tr.summary["rust_wall_s"])
    assert min(overheads) <= 20e-6, f"fastest overhead {min(overheads) * 1e6:.1f} us"


def test_a_100001_sample_trajectory_reaches_numpy_within_13x_the_run() -> None:
    ratios = []
    for _ in range(5):
        total, tr = call(2e-4)
        assert tr.t.shape == (100_001,) and tr.theta.shape == (100_001, 2)
        ratios.append(total / tr.summary["rust_wall_s"])
    assert min(ratios) <= 1.3, ratios
