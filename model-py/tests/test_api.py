"""The API against independent truths: the energy of a passive run is conserved, the
modes satisfy K v = omega^2 M v's own identities (period = 2 pi/omega, shape
normalised), a segment's plain data is the model file's, arrays have the documented
shapes and dtypes, and the DataFrame has the CLI's columns."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import limb


def test_plain_data_of_the_paper_leg(paper_leg: limb.Model) -> None:
    assert paper_leg.name == "paper leg"
    names = [s.name for s in paper_leg.segments]
    assert names == ["thigh", "shank"]
    thigh = paper_leg.segments[0]
    # I about the joint >= m C^2 (parallel axes), C inside the segment.
    assert 0 < thigh.com < thigh.length and thigh.inertia >= thigh.mass * thigh.com**2
    assert paper_leg.joints == []
    damped = limb.Model("paper-leg-knee-damper")
    assert [j.name for j in damped.joints] == ["knee"]
    assert damped.joints[0].damping is not None and damped.joints[0].damping > 0


def test_an_offset_centre_of_mass_moves_the_inertia_by_steiner(tmp_path: Path) -> None:
    # I about the joint = I_cm + m (C^2 + D^2), the centre of mass at C along the axis
    # and D off it (docs/formats.md), by hand from the file's numbers.
    p = tmp_path / "offset.toml"
    p.write_text(
        'name = "offset pendulum"\ngravity = 9.81\n\n[[segment]]\nname = "rod"\n'
        "length = 0.5\nmass = 2.0\ncom = 0.2\ncom_offset = 0.05\ninertia_cm = 0.03\n"
    )
    (rod,) = limb.Model.from_file(str(p)).segments
    assert rod.inertia == pytest.approx(0.03 + 2.0 * (0.2**2 + 0.05**2), rel=1e-15)


def test_modes(paper_leg: limb.Model) -> None:
    m = paper_leg.modes()
    assert m.omega.shape == (2,) and m.shape.shape == (2, 2)
    assert m.omega[0] < m.omega[1]
    np.testing.assert_allclose(m.period, 2 * math.pi / m.omega, rtol=1e-15)
    np.testing.assert_array_equal(m.shape[:, 0], [1.0, 1.0])
    # The slow mode moves both segments the same way, the fast one against.
    assert m.shape[0, 1] > 0 > m.shape[1, 1]


def test_a_passive_run_conserves_energy(paper_leg: limb.Model) -> None:
    tr = paper_leg.simulate(theta=[0.4363, 0.4363], omega=[0.1, 0.1], t_end=20.0, sample=0.01)
    assert tr.t.shape == (2001,) and tr.theta.shape == (2001, 2) and tr.omega.shape == (2001, 2)
    assert tr.theta.dtype == np.float64 and tr.theta.flags.c_contiguous
    drift = np.max(np.abs(tr.energy - tr.energy[0])) / abs(tr.energy[0])
    assert drift < 1e-8, drift
    assert tr.theta[0].tolist() == [0.4363, 0.4363]
    # The final state of the run is the last sample at t_end.
    assert tr.t[-1] == 20.0
    np.testing.assert_array_equal(tr.final_state.theta, tr.theta[-1])


def test_a_run_without_samples(paper_leg: limb.Model) -> None:
    tr = paper_leg.simulate(t_end=2.0, sample=None)
    assert tr.t.shape == (0,) and tr.theta.shape == (0, 2)
    full = paper_leg.simulate(t_end=2.0, sample=0.5)
    np.testing.assert_array_equal(tr.final_state.theta, full.theta[-1])


def test_fixed_step_methods_converge_at_their_order(paper_leg: limb.Model) -> None:
    ref = paper_leg.simulate(t_end=1.0, sample=None, rtol=1e-13, atol=1e-13).final_state.theta
    errs = [
        np.max(np.abs(paper_leg.simulate(t_end=1.0, sample=None, method="rk4", step=h)
                      .final_state.theta - ref))
        for h in (0.01, 0.005)
    ]
    order = math.log2(errs[0] / errs[1])
    assert 3.7 < order < 4.3, (errs, order)


def test_to_pandas_has_the_cli_columns(paper_leg: limb.Model) -> None:
    pd = pytest.importorskip("pandas")
    df = paper_leg.simulate(t_end=1.0).to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["t_s", "theta1_rad", "theta2_rad", "omega1_rad_s", "omega2_rad_s", "energy_j"]
    damped = limb.Model("paper-leg-knee-damper").simulate(t_end=1.0)
    assert damped.torque is not None and damped.work is not None
    # One torque and one work column per joint, named as the CLI names them.
    assert damped.joints == ["joint1", "knee"]
    assert list(damped.to_pandas().columns)[-4:] == [
        "joint1_torque_nm", "knee_torque_nm", "joint1_work_j", "knee_work_j"
    ]
    # A damper only takes energy out; the hip without elements does no work.
    assert damped.work[-1, 1] < 0 and np.all(damped.work[:, 0] == 0.0)
    # The energy balance H - H0 = W of the joints.
    np.testing.assert_allclose(damped.energy - damped.energy[0], damped.work.sum(axis=1), atol=1e-8)


def test_fit_reaches_its_own_gait(paper_leg: limb.Model) -> None:
    # A gait the leg makes from a known state is reachable, and the fit finds a state
    # making it (the residuals within tol).
    g = paper_leg.gait(theta=[0.25, 0.15], omega=[0.0, 0.0], t_end=10.0, swings=4)
    f = paper_leg.fit(step_length=g.step_length, cadence=g.cadence)
    assert f.status == "reached"
    assert abs(f.gait.step_length - g.step_length) <= 1e-5 * g.step_length
    assert abs(f.gait.cadence - g.cadence) <= 1e-5 * g.cadence


def test_control_is_a_periodic_stride() -> None:
    leg = limb.Model.population("bulgarian")
    c = leg.control(step_length=0.70, cadence=110.0, actuate=["hip"], knee="free")
    assert c.status == "optimal" and c.effort > 0
    # One stride at 110 steps/min: period 2 steps = 120/110 s.
    assert abs(c.period - 120.0 / 110.0) < 1e-12
    assert c.t[0] == 0.0 and abs(c.t[-1] - c.period) < 1e-12
    # Unactuated knee: no torque there.
    assert np.all(c.torque["knee"] == 0.0)
    # Effort is the integral of tau^2 (Simpson's rule on the collocation points, exact
    # for the collocation's quadratic torques up to the rule's error).
    tau = c.torque["hip"]
    h = c.t[2] - c.t[0]
    simpson = h / 6 * np.sum(tau[0:-1:2] ** 2 + 4 * tau[1::2] ** 2 + tau[2::2] ** 2)
    assert abs(simpson - c.effort) < 1e-2 * c.effort


def test_fit_on_three_segments_makes_its_gait() -> None:
    """The leg with a foot: the fitted state, run again through `gait` over the same 4
    swings, makes the target within the fit's tolerance; the leg of a step ends at the
    model's step point, the ankle, so L_leg = L1 + L2 = 0.51 + 0.372 m (the file's
    lengths)."""
    foot = limb.Model("leg-with-foot")
    f = foot.fit(step_length=0.55, cadence=76.0, theta=[0.3142, 0.2443, 0.2094],
                 omega=[0.2, 0.1, 0.1], starts=1)
    assert f.status == "reached"
    assert f.initial_state.theta.shape == (3,) == f.initial_state.omega.shape
    g = foot.gait(theta=f.initial_state.theta, omega=f.initial_state.omega, swings=4)
    assert abs(g.step_length - 0.55) <= 1e-6 * 0.55
    assert abs(g.cadence - 76.0) <= 1e-6 * 76.0
    assert f.json["leg_length_m"] == 0.51 + 0.372 and f.json["step_point"] == "ankle"
    assert [s["joint"] for s in f.json["segments"]] == ["hip", "knee", "ankle"]
    # The amplitude-and-period target is the paper's step L_leg sin(2A) and the
    # cadence 2 x 60 s / T.
    a = foot.fit(amplitude=0.25, period=1.5, starts=1)
    assert a.json["target"]["step_length_m"] == (0.51 + 0.372) * math.sin(0.5)
    assert a.json["target"]["cadence_steps_per_min"] == 120.0 / 1.5


def test_control_on_three_segments_is_a_periodic_stride() -> None:
    """The leg with a foot, hip and knee driven: one stride of 2 steps, closed on
    itself, the ankle without torque, and the amplitude the paper's step through the
    ankle, asin(S / (L1 + L2)) / 2."""
    foot = limb.Model("leg-with-foot")
    c = foot.control(step_length=0.5, cadence=90.0, actuate=["hip", "knee"], nodes=20, starts=1)
    assert c.status == "optimal" and c.effort > 0
    assert abs(c.period - 120.0 / 90.0) < 1e-12
    assert c.theta.shape[1] == 3 and c.omega.shape[1] == 3
    np.testing.assert_allclose(c.theta[-1], c.theta[0], atol=1e-8)
    np.testing.assert_allclose(c.omega[-1], c.omega[0], atol=1e-8)
    assert sorted(c.torque) == ["ankle", "hip", "knee"] and np.all(c.torque["ankle"] == 0.0)
    assert abs(c.json["amplitude_rad"] - math.asin(0.5 / (0.51 + 0.372)) / 2) < 1e-12
    assert [j["actuated"] for j in c.json["joints"]] == [True, True, False]
    # The arm by its own joint names, to an amplitude and period.
    arm = limb.Model("arm")
    c = arm.control(amplitude=0.2, period=1.4, actuate="shoulder", nodes=20, starts=1)
    assert c.status == "optimal" and c.json["actuate"] == "shoulder"
    assert abs(c.period - 1.4) < 1e-12 and abs(np.max(c.theta[:, 0]) - 0.2) < 1e-9
    assert np.all(c.torque["elbow"] == 0.0) and np.all(c.torque["wrist"] == 0.0)


def test_walkers() -> None:
    """Garcia, Chatterjee, Ruina and Coleman, "The simplest walking model: stability,
    complexity, and scaling" (J. Biomech. Eng. 120, 1998): at slope 0.009 the stable
    long-period gait starts from theta = 0.200310900, theta' = -0.199832473, with
    eigenvalues -0.190 +- 0.558i; the short-period gait is unstable."""
    gaits = limb.walk("simplest", slope=0.009)
    assert [g.kind for g in gaits] == ["long", "short"]
    long, short = gaits
    assert long.eigenvalues.dtype == np.complex128
    assert abs(long.state_after_strike["theta1"] - 0.200310900) < 1e-8
    assert abs(long.state_after_strike["omega1"] - (-0.199832473)) < 1e-8
    big = sorted(long.eigenvalues, key=abs)[-1]
    assert abs(abs(big.real) - 0.190) < 1e-3 and abs(abs(big.imag) - 0.558) < 1e-3
    assert long.stable and not short.stable
    s = limb.walk_sweep("compass", slope=(0.07, 0.08), steps=3, strides=20)
    assert s.slope.tolist()[0] == 0.07 and len(s.period) == 3
