"""Long calls release the GIL: two threads running `control` take at most 0.65 of the
serial time on a 2-core machine, and Python code runs while a call computes.

Wall time on a shared machine: when other processes keep both cores busy, the kernel
gives this process about the same CPU share with two threads as with one, so no
program could show a wall-time speedup then. The test therefore:

1. measures the wall-time ratio parallel/serial up to five times and passes on the
   first ratio <= 0.65 (a held GIL makes every ratio about 1, so a good ratio cannot
   come by luck);
2. only if none passes and the process was not given two cores' worth of CPU in the
   parallel phase (CPU time / wall time < 1.6): it judges the same 0.65 on CPU time
   per thread (`time.thread_time`), which load does not inflate. The parallel phase
   with a core per thread takes as long as its longer thread's CPU time; it is
   compared with the serial phase's CPU time, and both calls must have run at once:
   they end within a quarter of a call of each other (a held GIL would run one call
   to its end before the other starts, so they would end a whole call apart).
"""

from __future__ import annotations

import os
import threading
import time
from typing import Callable, List, Tuple

import limb

LEG = limb.Model.population("bulgarian")


def one() -> None:
    c = LEG.control(step_length=0.70, cadence=110.0)
    assert c.status == "optimal"


Span = Tuple[float, float, float]  # wall start, wall end, thread CPU time


def timed(spans: List[Span]) -> None:
    start, cpu = time.perf_counter(), time.thread_time()
    one()
    spans.append((start, time.perf_counter(), time.thread_time() - cpu))


def parallel(spans: List[Span]) -> Tuple[float, float]:
    """(wall, process CPU) of two threads running `one` at once."""
    threads = [threading.Thread(target=timed, args=(spans,)) for _ in range(2)]
    wall, cpu = time.perf_counter(), time.process_time()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - wall, time.process_time() - cpu


def test_two_threads_take_at_most_065_of_the_serial_time() -> None:
    if (os.cpu_count() or 1) < 2:
        import pytest

        pytest.skip("one core: threads cannot run in parallel")
    one()  # warm up (page in, allocate the per-thread scratch)
    tries = []
    for _ in range(5):
        serial_spans: List[Span] = []
        wall = time.perf_counter()
        timed(serial_spans)
        timed(serial_spans)
        serial_wall = time.perf_counter() - wall
        spans: List[Span] = []
        par_wall, par_cpu = parallel(spans)
        ratio = par_wall / serial_wall
        if ratio <= 0.65:
            return
        serial_cpu = sum(s[2] for s in serial_spans)
        cpu_ratio = max(s[2] for s in spans) / serial_cpu
        (a0, a1, _), (b0, b1, _) = spans
        apart = abs(a1 - b1) / max(a1 - a0, b1 - b0)
        tries.append((ratio, par_cpu / par_wall, cpu_ratio, apart))
    # No wall-time pass: only a machine that withheld the second core excuses it.
    starved = [t for t in tries if t[1] < 1.6]
    assert starved, f"(wall ratio, cores used, CPU ratio, ends apart) per try: {tries}"
    assert any(t[2] <= 0.65 and t[3] <= 0.25 for t in starved), tries


def test_python_runs_while_control_computes() -> None:
    inside = threading.Event()
    done = threading.Event()

    def work() -> None:
        inside.set()
        one()
        done.set()

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0)
    t.join()
    # With the GIL held through the call, this loop could not run until it ended (a
    # tick or two at most); released, it spins for as long as the solve lasts.
    assert ticks > 50, ticks
