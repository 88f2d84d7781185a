"""Every error path of the issue's item 3: a malformed file with its line, column and
key; a negative mass; an unknown keyword and an unknown value; a wrong array shape;
NaN; a forced Rust panic. Each is a limb.LimbError subclass (bad input also a
ValueError), with the argument named."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

import limb
from limb import _limb


def test_the_hierarchy() -> None:
    assert issubclass(limb.InvalidArgument, limb.LimbError)
    assert issubclass(limb.InvalidArgument, ValueError)
    assert issubclass(limb.ModelFileError, limb.LimbError)


def test_a_malformed_file_names_its_line_column_and_key(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(
        'name = "bad"\ngravity = 9.81\n\n[[segment]]\nname = "thigh"\nlength = "0.4 m"\n'
        'mass = "-7 kg"\ncom = 0.2\ninertia = 0.3\n'
    )
    with pytest.raises(limb.ModelFileError) as e:
        limb.Model.from_file(p)
    err = e.value
    assert err.path == str(p)
    assert err.line == 7, err
    assert err.column is not None and err.column >= 1
    assert err.key == "mass"
    # The CLI's message: FILE:LINE:COL: message.
    assert str(err).startswith(f"{p}:7:"), str(err)
    assert err.errors[0][0] == 7


def test_a_toml_syntax_error_has_a_location(tmp_path: Path) -> None:
    p = tmp_path / "syntax.toml"
    p.write_text('name = "x"\ngravity = = 9.81\n')
    with pytest.raises(limb.ModelFileError) as e:
        limb.Model(str(p))
    assert e.value.line == 2 and e.value.path == str(p)


def test_a_missing_file_and_an_unknown_name() -> None:
    with pytest.raises(limb.ModelFileError) as e:
        limb.Model.from_file("/nonexistent/leg.toml")
    assert e.value.path == "/nonexistent/leg.toml" and e.value.line is None
    with pytest.raises(limb.ModelFileError, match="unknown model `no-such-model`"):
        limb.Model("no-such-model")


def test_a_negative_mass_names_the_argument_and_its_range() -> None:
    with pytest.raises(ValueError, match=r"^mass: .*between .* kg and .* kg"):
        limb.Model.individual(height=1.8, mass=-78.0, sex="male")
    with pytest.raises(limb.InvalidArgument, match="^height: "):
        limb.Model.individual(height=float("nan"), mass=78.0, sex="male")


def test_an_unknown_keyword_and_an_unknown_value(paper_leg: limb.Model) -> None:
    # A misspelt keyword is Python's TypeError, before any work.
    with pytest.raises(TypeError, match="t_ned"):
        paper_leg.simulate(t_ned=1.0)  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="^method: unknown value 'rk45'; allowed: rk4"):
        paper_leg.simulate(method="rk45")
    with pytest.raises(limb.InvalidArgument, match="^actuate: "):
        paper_leg.control(step_length=0.7, cadence=110.0, actuate=["ankle"])
    with pytest.raises(limb.InvalidArgument, match="^inertia: "):
        limb.Model.population("bulgarian", inertia="wobbly")


def test_a_wrong_array_shape(paper_leg: limb.Model) -> None:
    with pytest.raises(ValueError, match=r"^theta: 3 values given, the model has 2 segments"):
        paper_leg.simulate(theta=[0.1, 0.2, 0.3], t_end=1.0)
    with pytest.raises(ValueError, match=r"^omega: expected a 1-D sequence .* shape \(2, 2\)"):
        paper_leg.simulate(omega=np.zeros((2, 2)), t_end=1.0)


def test_nan_is_refused_with_the_argument(paper_leg: limb.Model) -> None:
    with pytest.raises(ValueError, match="^theta: value 2 is NaN, not a finite number"):
        paper_leg.simulate(theta=[0.1, math.nan], t_end=1.0)
    with pytest.raises(ValueError, match="^t_end: must be positive"):
        paper_leg.simulate(t_end=math.nan)
    with pytest.raises(ValueError, match="^cadence"):
        paper_leg.control(step_length=0.7, cadence=math.nan)
    with pytest.raises(ValueError, match="^sample: must be positive"):
        paper_leg.simulate(sample=0.0)


def test_unreachable_and_infeasible_are_statuses(paper_leg: limb.Model) -> None:
    f = paper_leg.fit(step_length=1.5, cadence=200.0, starts=1)
    assert f.status == "unreachable"
    leg = limb.Model.population("bulgarian")
    with pytest.raises(ValueError, match="^step_length: .*longer than the leg allows"):
        leg.control(step_length=5.0, cadence=110.0)


def test_a_rust_panic_becomes_limb_error() -> None:
    if not _limb.TEST_HOOKS:
        if os.environ.get("LIMB_REQUIRE_TEST_HOOKS"):
            pytest.fail("the module was built without the test-hooks feature")
        pytest.skip("built without the test-hooks feature (scripts/test-python builds it)")
    for released in (True, False):
        with pytest.raises(limb.LimbError, match="a Rust panic, caught.*forced by the test hook"):
            _limb._test_panic(released)  # type: ignore[attr-defined]
    # The interpreter and the module still work after it.
    assert limb.Model("paper-leg").modes().omega.shape == (2,)


def test_chains_name_the_argument_and_the_allowed_values() -> None:
    """On three segments, each option that names a joint or an unknown lists what the
    model has; targets given twice or half are refused; all before any solve."""
    foot = limb.Model("leg-with-foot")
    arm = limb.Model("arm")
    cases = [
        (lambda: foot.control(step_length=0.5, cadence=90.0, actuate=["hip", "toe"]),
         r"^actuate: `toe` is not a joint of this model; allowed: hip, knee, ankle, or \"all\""),
        (lambda: foot.control(step_length=0.5, cadence=90.0, actuate=["hip", "hip"]),
         r"^actuate: `hip` is given twice"),
        (lambda: foot.control(step_length=0.5, cadence=90.0, actuate=[]),
         r"^actuate: no joint given; .*hip, knee, ankle"),
        (lambda: arm.control(step_length=0.3, cadence=90.0, actuate="shoulder", knee="free"),
         r"^knee: applies to a joint named `knee`; this model's joints are shoulder, elbow, wrist"),
        (lambda: foot.control(step_length=0.5, cadence=90.0, ranges={"toe": (0.0, 1.0)}),
         r"^ranges: `toe` is not a joint of this model; its joints are hip, knee, ankle"),
        (lambda: foot.control(step_length=0.5, cadence=90.0, ranges={"ankle": (1.0, 0.0)}),
         r"^ranges: ankle: \(1, 0\) is empty, inverted or not finite"),
        (lambda: foot.control(step_length=0.5, cadence=90.0, step_point="hip"),
         r"^step_point: `hip` is the first joint.*allowed: knee, ankle"),
        (lambda: foot.control(step_length=0.5, cadence=90.0, starts=11),
         r"^starts: 11 is out of range: it must be a whole number in \[1, 10\]"),
        (lambda: foot.control(amplitude=0.2, cadence=90.0),
         r"^period: amplitude and period go together"),
        (lambda: foot.control(amplitude=0.2, period=1.2, step_length=0.5),
         r"^step_length: cannot be given with amplitude and period"),
        (lambda: foot.control(amplitude=2.0, period=1.2),
         r"^amplitude: 2 rad is out of range: it must be above 0 and below pi/2"),
        (lambda: foot.control(cadence=90.0), r"^step_length: control needs a target"),
        (lambda: foot.fit(step_length=0.5), r"^cadence: fit needs a target"),
        (lambda: foot.fit(amplitude=0.9, period=1.2),
         r"^amplitude: 0.9 rad: fit reaches the amplitude through the paper's step"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, step_point="toe"),
         r"^step_point: `toe` is not a joint of this model; its joints are hip, knee, ankle"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, bounds={"theta4": (0.0, 1.0)}),
         r"^bounds: unknown name `theta4`; allowed: theta1, theta2, theta3, omega1, omega2, omega3, knee"),
        (lambda: arm.fit(step_length=0.3, cadence=80.0, bounds={"knee": (0.0, 1.0)}),
         r"^bounds: knee: this model has no joint named `knee` \(its joints are shoulder, elbow, wrist\)"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, free=["omega4"]),
         r"^free: unknown name `omega4`; allowed: theta1, theta2, theta3, omega1, omega2, omega3"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, ranges={"hip": (0.0, 1.0)}),
         r"^ranges: hip: the first joint's angle is theta1 itself"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, knee="stop"),
         r"^knee: \"stop\": a knee stop or lock in fit needs a chain of two segments"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, theta=[0.1, 0.2]),
         r"^theta: 2 values given, the model has 3 segments"),
        (lambda: foot.fit(step_length=0.5, cadence=80.0, ranges={"knee": 0.5}),  # type: ignore[dict-item]
         r"^ranges\['knee'\]: expected a pair \(low, high\)"),
    ]
    for call, message in cases:
        with pytest.raises(limb.InvalidArgument, match=message):
            call()


def test_a_chain_of_seven_segments_is_refused(tmp_path: Path) -> None:
    segment = '[[segment]]\nname = "s{k}"\nlength = "0.2 m"\nmass = "1 kg"\ncom = 0.1\ninertia = 0.01\n\n'
    p = tmp_path / "seven.toml"
    p.write_text('name = "seven"\ngravity = 9.81\n\n' + "".join(segment.format(k=k) for k in range(7)))
    seven = limb.Model.from_file(p)
    assert len(seven.segments) == 7
    with pytest.raises(limb.InvalidArgument, match=r"^fit takes a chain of 1 to 6 segments; model `seven` .* has 7"):
        seven.fit(step_length=0.3, cadence=80.0)
    with pytest.raises(limb.InvalidArgument, match=r"^control takes a chain of 1 to 6 segments"):
        seven.control(step_length=0.3, cadence=80.0)
