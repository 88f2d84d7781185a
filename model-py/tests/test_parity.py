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
from conftest import FIXTURES, cli, cli_text, column, same_bits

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


# Chains of other than two segments (issue 24): fit and control on the three-segment
# leg with a foot read from a model file (hip, knee, ankle; its step point the ankle)
# and on the shipped arm (shoulder, elbow, wrist; the step at the hand), with the
# options that name joints. Every number is the CLI's to the last bit; the control
# targets are ones the CLI solves to `optimal` (and one it ends `failed`), at 20
# collocation intervals so that the debug build of the CLI takes seconds.


@pytest.fixture(scope="module")
def foot_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A three-segment model file outside the shipped ones: the leg with a foot's file,
    copied."""
    p = tmp_path_factory.mktemp("models") / "my-foot.toml"
    p.write_text((FIXTURES / "models" / "leg-with-foot.toml").read_text())
    return p


def cli_cadence(nominal: float, target: Dict[str, Any]) -> float:
    """The CLI's parse of a cadence "N/min" (steps/s and back), checked to be N: the
    same float goes to Python."""
    cadence = float(target["cadence_steps_per_min"])
    assert abs(cadence - nominal) < 1e-12
    return cadence


def chain_model(which: str, foot_file: Path) -> Tuple[limb.Model, List[str]]:
    if which == "foot":
        return limb.Model.from_file(foot_file), ["--model", str(foot_file)]
    return limb.Model("arm"), ["--model", "arm"]


# (model, CLI flags, Python keywords); angles in rad and times in s, which the CLI
# parses to the same floats.
CHAIN_FITS: List[Tuple[str, List[str], Dict[str, Any]]] = [
    ("foot", ["--step-length", "0.55m", "--cadence", "76/min"], dict(step_length=0.55, cadence=76.0)),
    (
        "foot",
        ["--step-length", "0.4m", "--cadence", "70/min", "--step-point", "knee",
         "--range", "ankle=-0.3rad..0.6rad", "--free", "theta1,theta2,omega1,omega2",
         "--starts", "2"],
        dict(step_length=0.4, cadence=70.0, step_point="knee", ranges={"ankle": (-0.3, 0.6)},
             free=["theta1", "theta2", "omega1", "omega2"], starts=2),
    ),
    (
        "arm",
        ["--amplitude", "0.2rad", "--period", "1.4s", "--theta", "0.2rad,0.1rad,0.1rad",
         "--starts", "2"],
        dict(amplitude=0.2, period=1.4, theta=[0.2, 0.1, 0.1], starts=2),
    ),
    (
        "arm",
        ["--amplitude", "0.15rad", "--period", "1.2s", "--starts", "2",
         "--range", "elbow=-0.5rad..0.5rad", "--bound", "omega3=-2rad/s..2rad/s"],
        dict(amplitude=0.15, period=1.2, starts=2, ranges={"elbow": (-0.5, 0.5)},
             bounds={"omega3": (-2.0, 2.0)}),
    ),
]


@pytest.mark.parametrize("which,flags,kwargs", CHAIN_FITS, ids=["foot", "foot-knee-step", "arm", "arm-unreachable"])
def test_fit_on_a_chain(which: str, flags: List[str], kwargs: Dict[str, Any], foot_file: Path) -> None:
    model, model_flags = chain_model(which, foot_file)
    want = cli("fit", *model_flags, *flags, "--json", ok=(0, 3))
    if "cadence" in kwargs:
        kwargs = dict(kwargs, cadence=cli_cadence(kwargs["cadence"], want["target"]))
    f = model.fit(**kwargs)
    scheduling = ("solve_ms", "total_iterations", "trajectory_integrations", "starts_reached")
    same_bits(drop(f.json, "report", *scheduling), drop(want, *scheduling))
    assert f.status == want["status"] in ("reached", "unreachable")
    assert len(f.json["segments"]) == 3 == f.initial_state.theta.shape[0]
    same_bits(column(f.initial_state.theta), [s["theta_rad"] for s in want["segments"]])
    same_bits(column(f.initial_state.omega), [s["omega_rad_s"] for s in want["segments"]])


CHAIN_CONTROLS: List[Tuple[str, List[str], Dict[str, Any]]] = [
    (
        "foot",
        ["--actuate", "hip,knee", "--step-length", "0.5m", "--cadence", "90/min", "--starts", "1"],
        dict(actuate=["hip", "knee"], step_length=0.5, cadence=90.0, starts=1),
    ),
    (
        "foot",
        ["--actuate", "hip,knee", "--knee", "no-hyperextension", "--range", "ankle=-0.5rad..0.5rad",
         "--step-length", "0.5m", "--cadence", "90/min", "--starts", "2"],
        dict(actuate="hip,knee", knee="no-hyperextension", ranges={"ankle": (-0.5, 0.5)},
             step_length=0.5, cadence=90.0, starts=2),
    ),
    (
        "arm",
        ["--actuate", "shoulder", "--amplitude", "0.2rad", "--period", "1.4s", "--starts", "1"],
        dict(actuate="shoulder", amplitude=0.2, period=1.4, starts=1),
    ),
]


@pytest.mark.parametrize("which,flags,kwargs", CHAIN_CONTROLS, ids=["foot", "foot-ranges", "arm"])
def test_control_on_a_chain(which: str, flags: List[str], kwargs: Dict[str, Any], foot_file: Path) -> None:
    model, model_flags = chain_model(which, foot_file)
    want = cli("control", *model_flags, *flags, "--nodes", "20", "--json", ok=(0, 1, 3))
    assert want["status"] == "optimal", want["reason"]
    if "cadence" in kwargs:
        kwargs = dict(kwargs, cadence=cli_cadence(kwargs["cadence"], want))
    c = model.control(**kwargs, nodes=20)
    check_control(c, want)


def check_control(c: limb.Control, want: Dict[str, Any]) -> None:
    """c is the CLI's `want`: its scalars, and every sample of every segment and joint."""
    same_bits(drop(c.json, "solve_ms"), drop(want, "solve_ms", "samples"))
    assert c.status == want["status"] and c.reason == want["reason"]
    s = want["samples"]
    dof = len(want["joints"])
    assert c.theta.shape == (len(s["t_s"]), dof) == c.omega.shape
    same_bits(s["t_s"], column(c.t), "t")
    for i in range(dof):
        same_bits(s[f"theta{i + 1}_rad"], column(c.theta[:, i]), f"theta{i + 1}")
        same_bits(s[f"omega{i + 1}_rad_s"], column(c.omega[:, i]), f"omega{i + 1}")
    assert sorted(c.torque) == sorted(s["torque_nm"])
    for name, values in s["torque_nm"].items():
        same_bits(values, column(c.torque[name]), f"torque[{name}]")
    x = want["initial_state"]
    same_bits(column(c.initial_state.theta), [x[f"theta{i + 1}_rad"] for i in range(dof)])
    same_bits(column(c.initial_state.omega), [x[f"omega{i + 1}_rad_s"] for i in range(dof)])
    assert c.effort == want["effort_n2m2s"]


def test_a_failed_control_is_a_status_as_in_the_cli(foot_file: Path) -> None:
    """All three joints of the leg with a foot at 12 intervals: the SQP stops without
    converging (issue 22's open problem), and the CLI exits 1 with `failed`; Python
    returns the same status, reason and numbers, not an exception."""
    model, flags = chain_model("foot", foot_file)
    want = cli(
        "control", *flags, "--actuate", "all", "--step-length", "0.5m", "--cadence", "90/min",
        "--nodes", "12", "--starts", "1", "--json", ok=(1,),
    )
    assert want["status"] == "failed"
    c = model.control(
        actuate="all", step_length=0.5, cadence=cli_cadence(90.0, want), nodes=12, starts=1
    )
    assert c.status == "failed" and c.reason
    check_control(c, want)
