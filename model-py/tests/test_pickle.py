"""Models pickle: a round trip gives an equal model with the same pin, and a model
built in a worker process gives the same numbers as one built here."""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import List

import numpy as np

import limb


def all_kinds(leg_file: Path) -> List[limb.Model]:
    return [
        limb.Model("paper-leg"),
        limb.Model.from_file(leg_file),
        limb.Model.population("german", inertia="rigid"),
        limb.Model.individual(height=1.65, mass=60.0, sex="female"),
    ]


def test_a_round_trip_is_an_equal_model(leg_file: Path) -> None:
    for m in all_kinds(leg_file):
        back = pickle.loads(pickle.dumps(m))
        assert back == m and hash(back) == hash(m)
        assert back.segments == m.segments and back.joints == m.joints
    shipped, from_file = all_kinds(leg_file)[:2]
    assert pickle.loads(pickle.dumps(shipped)).pin() == shipped.pin()
    assert pickle.loads(pickle.dumps(from_file)).pin() == from_file.pin()


def test_a_file_model_travels_as_its_text(tmp_path: Path, leg_file: Path) -> None:
    p = tmp_path / "gone.toml"
    p.write_text(leg_file.read_text())
    m = limb.Model.from_file(p)
    blob = pickle.dumps(m)
    p.unlink()  # the worker has no copy of the file
    assert pickle.loads(blob).pin() == m.pin()


def final_theta(m: limb.Model) -> List[float]:
    out: List[float] = m.simulate(t_end=3.0, sample=None).final_state.theta.tolist()
    return out


def build_and_run(kind: str) -> List[float]:
    m = {
        "shipped": lambda: limb.Model("paper-leg"),
        "individual": lambda: limb.Model.individual(height=1.65, mass=60.0, sex="female"),
    }[kind]()
    return final_theta(m)


def test_process_pool_gives_the_same_results(leg_file: Path) -> None:
    models = all_kinds(leg_file)
    with ProcessPoolExecutor(max_workers=2) as pool:
        # Models shipped to the workers by pickle...
        remote = list(pool.map(final_theta, models))
        # ...and built there.
        built = list(pool.map(build_and_run, ["shipped", "individual"]))
    local = [final_theta(m) for m in models]
    assert remote == local
    assert built == [local[0], local[3]]
    assert np.all(np.isfinite(local))
