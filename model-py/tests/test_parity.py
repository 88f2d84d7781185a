"""Parity with the CLI: for a shipped model, a model file and an individual, every call
gives the numbers of the CLI's JSON to the last bit (the CLI is the second engine; the
same library calls, parsed from text with units there, from floats here). Keys are
compared on the ones the Python side exposes, so keys the CLI adds later do not break
this; timings (`solve_ms`) are not compared."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, List, Tuple

import pytest

import limb
from conftest import cli, cli_text, column, same_bits

THETA = [0.4363, 0.4363]
OMEGA = [0.1, 0.1]
STATE_FLAGS = ["--theta", "0.4363rad,0.4363rad", "--omega", "0.1rad/s,0.1rad/s"]


def models(leg_file: Path) -> List[Tuple[str, limb.Model, List[str]]]:
    """(label, Python model, the CLI flags choosing the same model)."""
    return [
        ("shipped", limb.Model("paper-leg"), ["--model", "paper-leg"]),
        ("file", limb.Model.from_file(leg_file), ["--model", str(leg_file)]),
        (
            "individual",
            limb.Model.individual(height=1.80, mass=78.0, sex="male", bsp="de-leva"),
            ["--height", "1.8m", "--mass", "78kg", "--sex", "male", "--bsp", "de-leva"],
        ),
    ]


@pytest.fixture(scope="module", params=["shipped", "file", "individual"])
def case(request: pytest.FixtureRequest, leg_file: Path) -> Tuple[limb.Model, List[str]]:
    for label, model, flags in models(leg_file):
        if label == request.param:
            return model, flags
    raise AssertionError(request.param)


def drop(d: Dict[str, Any], *keys: str) -> Dict[str, Any]:
    return {k: v for k, v in d.items() if k not in keys}


def test_simulate(case: Tuple[limb.Model, List[str]]) -> None:
    model, flags = case
    want = cli("simulate", *flags, *STATE_FLAGS, "--t-end", "2s", "--sample", "0.01s", "--format", "json")
    tr = model.simulate(theta=THETA, omega=OMEGA, t_end=2.0, sample=0.01)
    same_bits(want["t"], column(tr.t), "t")
    for i in range(tr.theta.shape[1]):
        same_bits(want[f"theta{i + 1}"], column(tr.theta[:, i]), f"theta{i + 1}")
        same_bits(want[f"omega{i + 1}"], column(tr.omega[:, i]), f"omega{i + 1}")
    same_bits(want["energy"], column(tr.energy), "energy")


def test_gait(case: Tuple[limb.Model, List[str]]) -> None:
    model, flags = case
    want = cli("gait", *flags, *STATE_FLAGS, "--t-end", "20s", "--json")
    g = model.gait(theta=THETA, omega=OMEGA, t_end=20.0)
    same_bits(g.json, want)
    assert g.cadence == want["cadence_steps_per_min"]


def test_modes(case: Tuple[limb.Model, List[str]]) -> None:
    model, flags = case
    want = cli("modes", *flags, "--json")["populations"][0]["modes"]
    m = model.modes()
    same_bits([x["omega_rad_s"] for x in want], column(m.omega), "omega")
    same_bits([x["period_s"] for x in want], column(m.period), "period")
    for k, x in enumerate(want):
        if x.get("shape") is not None:
            same_bits(x["shape"], column(m.shape[k]), f"shape[{k}]")
        if x.get("amplitude_ratio") is not None:
            same_bits(x["amplitude_ratio"], float(m.shape[k][1]), f"ratio[{k}]")


def test_fit(case: Tuple[limb.Model, List[str]]) -> None:
    model, flags = case
    want = cli("fit", *flags, "--step-length", "0.30m", "--cadence", "84/min", "--json", ok=(0, 3))
    # The same target as floats: the CLI's parse of "84/min" (checked to be 84).
    cadence = want["target"]["cadence_steps_per_min"]
    assert abs(cadence - 84.0) < 1e-12
    f = model.fit(step_length=0.30, cadence=cadence)
    # The starts run in parallel and a start gives up once an earlier one has reached
    # the target, so the work counters vary from run to run (of the CLI as well); the
    # result does not.
    scheduling = ("solve_ms", "total_iterations", "trajectory_integrations", "starts_reached")
    same_bits(drop(f.json, "report", *scheduling), drop(want, *scheduling))
    assert f.status == want["status"] in ("reached", "unreachable")
    assert f.initial_state.theta[0] == want["initial_state"]["theta1_rad"]


def test_control(case: Tuple[limb.Model, List[str]]) -> None:
    model, flags = case
    want = cli(
        "control", *flags, "--step-length", "0.70m", "--cadence", "110/min", "--json", ok=(0, 1, 3)
    )
    cadence = want["cadence_steps_per_min"]
    assert abs(cadence - 110.0) < 1e-12
    c = model.control(step_length=0.70, cadence=cadence, actuate=["hip"], knee="free")
    same_bits(drop(c.json, "solve_ms"), drop(want, "solve_ms", "samples"))
    s = want["samples"]
    same_bits(s["t_s"], column(c.t), "t")
    same_bits(s["theta1_rad"], column(c.theta[:, 0]), "theta1")
    same_bits(s["omega2_rad_s"], column(c.omega[:, 1]), "omega2")
    same_bits(s["hip_nm"], column(c.torque["hip"]), "hip")
    same_bits(s["knee_nm"], column(c.torque["knee"]), "knee")
    assert c.status == want["status"]
    assert c.effort == want["effort_n2m2s"]


def test_pin_and_check(tmp_path: Path, leg_file: Path) -> None:
    for model, flags in [(limb.Model("paper-leg"), ["--model", "paper-leg"]),
                         (limb.Model.from_file(leg_file), ["--model", str(leg_file)])]:
        r = cli_text("equations", *flags, "--format", "json")
        assert r.returncode == 0, r.stderr
        pin = model.pin()
        assert pin == json.loads(r.stdout)
        assert model.check(pin).unchanged
        # A changed value: the diff as data, and the CLI's readable diff as text.
        changed = json.loads(r.stdout)
        changed["parameters"][1]["value"] *= 1.5
        name = changed["parameters"][1]["name"]
        path = tmp_path / "pinned.json"
        path.write_text(json.dumps(changed))
        d = model.check(changed)
        assert not d.unchanged
        assert [c["name"] for c in d.changes["parameters_changed"]] == [name]
        cli_run = cli_text("check", *flags, "--against", str(path))
        assert cli_run.returncode == 1
        assert d.summary in cli_run.stdout and d.text in cli_run.stdout


def test_walk() -> None:
    want = cli("walk", "--model", "simplest", "--slope", "0.009rad", "--json")
    gaits = limb.walk("simplest", slope=0.009)
    assert len(gaits) == len(want["gaits"]) > 0
    for g, w in zip(gaits, want["gaits"]):
        same_bits(g.json, w)
        same_bits([e["re"] for e in w["eigenvalues"]], column(g.eigenvalues.real))
        assert g.step_period == w["step_period"] and g.stable == w["stable"]


def test_walk_sweep() -> None:
    want = cli(
        "walk", "--model", "compass", "--sweep", "slope=0.07rad..0.08rad", "--steps", "5",
        "--strides", "40", "--json", ok=(0, 3),
    )
    s = limb.walk_sweep("compass", slope=(0.07, 0.08), steps=5, strides=40)
    same_bits(s.json, want)
    same_bits([p["slope_rad"] for p in want["slopes"]], column(s.slope))
