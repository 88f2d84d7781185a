"""The boundary's cost, measured in one process: each call's wall time in Python
against the wall time of the same run inside the library (`summary["rust_wall_s"]`,
an `Instant` around the simulation in Rust).

1. Overhead of one call: the paper's Figure 5 run (Bulgarian leg, paper inertia,
   theta = 5 pi/36 rad, omega = 0.1 rad/s, DOP853 at 1e-10, 20 s) with `sample=None`;
   the fastest of the rounds of the Python call and of the Rust run, and the median of
   their per-call difference (us). The criterion bench `cargo bench -p model-core
   --bench simulate` times the same run as `simulation_events_energy`.
2. A 100 001-sample trajectory (the same run sampled every 0.2 ms): the Python call's
   time over the Rust run's, arrays included.

    python model-py/bench/speed.py [ROUNDS]
"""

from __future__ import annotations

import math
import statistics
import sys
import time

import limb

rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 300
leg = limb.Model.population("bulgarian", inertia="paper")
x = dict(theta=[5 * math.pi / 36] * 2, omega=[0.1, 0.1], t_end=20.0)


def measure(sample, n):
    py, rust, diff = [], [], []
    for _ in range(n):
        start = time.perf_counter()
        tr = leg.simulate(**x, sample=sample)
        total = time.perf_counter() - start
        inside = tr.summary["rust_wall_s"]
        py.append(total)
        rust.append(inside)
        diff.append(total - inside)
    return tr, py, rust, diff


tr, py, rust, diff = measure(None, rounds)
print(
    f"Figure 5, sample=None, {rounds} rounds: Python call fastest {min(py) * 1e3:.3f} ms, "
    f"Rust run fastest {min(rust) * 1e3:.3f} ms; per-call overhead median "
    f"{statistics.median(diff) * 1e6:.1f} us, fastest {min(diff) * 1e6:.1f} us "
    f"({tr.summary['rhs_evaluations']} rhs evaluations)"
)
n = max(5, rounds // 20)
tr, py, rust, diff = measure(2e-4, n)
assert tr.t.shape == (100_001,), tr.t.shape
ratios = [p / r for p, r in zip(py, rust)]
print(
    f"100 001 samples, {n} rounds: Python call fastest {min(py) * 1e3:.2f} ms, Rust run "
    f"fastest {min(rust) * 1e3:.2f} ms; call/run ratio median {statistics.median(ratios):.3f}, "
    f"fastest-over-fastest {min(py) / min(rust):.3f}"
)
