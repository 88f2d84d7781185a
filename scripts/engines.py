"""limb against biorbd and OpenSim (issue 25); run by scripts/test-engines.

Each chain is written here as a .bioMod. biorbd reads it; limb reads it (the bioMod
reader, relative angles converted to absolute) and writes it as an .osim (`limb
convert`), which OpenSim reads. At random states:

- biorbd's massMatrix equals T^T M T of limb's M in absolute angles, T the
  lower-triangular matrix of ones (theta = T q), and ForwardDynamics equals T^-1 of
  limb's theta'' (q''_i = theta''_i - theta''_{i-1});
- OpenSim's calcM and getUDot, in mobility order, mapped to coordinate order through
  each coordinate's speed index, equal the same;

to 1e-10 of each quantity's scale. A 1 s `limb simulate` equals biorbd's forward
dynamics integrated by SciPy (DOP853, rtol = atol = 1e-12) to 1e-7 rad.

biorbd reads inertia about the centre of mass in the segment's frame, as the .bioMod
files here give it; products of inertia and the component of the centre of mass along
the rotation axis are written too, and change nothing in planar motion.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import biorbd
import numpy as np
import opensim as osim
from scipy.integrate import solve_ivp

TOL = 1e-10
SIM_TOL = 1e-7


def random_chain(rng, n, axis, products):
    """Segments of a random chain: length, mass, com (3-D, segment frame), inertia."""
    segs = []
    for _ in range(n):
        length = rng.uniform(0.2, 0.6)
        mass = rng.uniform(0.5, 10.0)
        along = rng.uniform(0.3, 0.7) * length
        forward = rng.uniform(-0.1, 0.1) * length
        out = rng.uniform(-0.05, 0.05)
        # Forward is +y for rotations about x and -x for rotations about y.
        com = [out, forward, -along] if axis == "x" else [-forward, out, -along]
        d = rng.uniform(0.01, 0.2, 3)
        p = rng.uniform(-0.004, 0.004, 3) if products else np.zeros(3)
        inertia = [[d[0], p[0], p[1]], [p[0], d[1], p[2]], [p[1], p[2], d[2]]]
        segs.append((length, mass, com, inertia))
    return segs


def biomod_text(segs, axis, gravity=9.81):
    lines = ["version 4", f"gravity 0 0 {-gravity!r}"]
    for i, (length, mass, com, inertia) in enumerate(segs):
        lines.append(f"segment s{i}")
        if i > 0:
            lines.append(f"    parent s{i - 1}")
            lines.append(f"    rt 0 0 0 xyz 0 0 {-segs[i - 1][0]!r}")
        lines.append(f"    rotations {axis}")
        lines.append(f"    mass {mass!r}")
        lines.append("    com " + " ".join(repr(float(c)) for c in com))
        lines.append("    inertia")
        for row in inertia:
            lines.append("        " + " ".join(repr(float(x)) for x in row))
        lines.append("endsegment")
    last = len(segs) - 1
    lines += [f"marker s{last}_tip", f"    parent s{last}",
              f"    position 0 0 {-segs[last][0]!r}", "endmarker", ""]
    return "\n".join(lines)


# Two models in the style of bioptim's planar examples, of this script's own numbers:
# a root frame placed by `rt`, `rangesQ` in multiples of pi, centres of mass off the
# segment axis in the plane and along the rotation axis, products of inertia, meshes
# and markers, comments.
STYLED = {
    "double_pendulum": """version 4
// A double pendulum about x, after bioptim's planar examples (numbers of limb's own).
segment Arm
    rt 0 0 0 xyz 0 0 0.2
    rotations x
    rangesQ -10*pi 10*pi
    mass 1.2
    com 0.003 0.041 -0.58
    inertia
        0.0412 0.0004 -0.0011
        0.0004 0.0390 0.0021
        -0.0011 0.0021 0.0083
    mesh 0 0 0
    mesh 0 0 -1.05
endsegment

segment Forearm
    parent Arm
    rtinmatrix 0
    rt 0 0 0 xyz 0 0 -1.05
    rotations x
    rangesQ -pi/2 3*pi/4
    mass 0.8
    com -0.002 -0.033 -0.47
    inertia
        0.0301 -0.0002 0.0006
        -0.0002 0.0289 -0.0013
        0.0006 -0.0013 0.0049
    mesh 0 0 0
    mesh 0 0 -0.93
endsegment

marker Forearm_tip
    parent Forearm
    position 0 0 -0.93
endmarker
""",
    "triple_about_y": """version 4
gravity 0 0 -9.80665
/* Three links about y, after bioptim's planar examples (numbers of limb's own):
   forward is -x, so a centre of mass at negative x lies ahead of the axis. */
segment Link1
    rotations y
    ranges -2*pi 2*pi
    mass 2.1
    com -0.021 0.004 -0.19
    inertia 0.021 0.0003 0.0007 0.0003 0.018 -0.0009 0.0007 -0.0009 0.0042
endsegment
segment Link2
    parent Link1
    rt 0 0 0 xyz 0 0 -0.41
    rotations y
    ranges -pi pi
    mass 1.4
    com 0.013 -0.002 -0.16
    inertia 0.011 0 0.0004 0 0.009 0 0.0004 0 0.0021
endsegment
segment Link3
    parent Link2
    rt 0 0 0 xyz 0 0 -0.37
    rotations y
    ranges -pi/3 pi/3
    mass 0.6
    com -0.004 0.001 -0.09
    inertia 0.0032 0.0001 0 0.0001 0.0029 0 0 0 0.0008
endsegment
marker Link3_knuckle
    parent Link3
    position 0.02 0 -0.1
endmarker
marker Link3_end
    parent Link3
    position 0 0 -0.22
endmarker
""",
}


def run(cmd):
    done = subprocess.run(cmd, capture_output=True, text=True, encoding="utf-8")
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


def limb_dynamics(limb, model, states, workdir):
    path = os.path.join(workdir, "states.json")
    with open(path, "w") as f:
        json.dump([list(map(float, s)) for s in states], f)
    rows = json.loads(run([limb, "dynamics", "--model", model, "--states", path]))
    return [(np.array(r["mass_matrix"]), np.array(r["accelerations"])) for r in rows]


def opensim_at(model, state, q, qdot):
    """calcM and getUDot in coordinate order: each coordinate's speed index found by
    setting that speed alone to 1 and reading which entry of U it is."""
    coords = model.getCoordinateSet()
    n = coords.getSize()
    index = []
    for k in range(n):
        for j in range(n):
            coords.get(j).setSpeedValue(state, 1.0 if j == k else 0.0)
        u = state.getU()
        index.append(int(np.argmax([abs(u.get(i)) for i in range(u.size())])))
    for k in range(n):
        coords.get(k).setValue(state, float(q[k]), False)
        coords.get(k).setSpeedValue(state, float(qdot[k]))
    model.realizeAcceleration(state)
    mm = osim.Matrix()
    model.getMatterSubsystem().calcM(state, mm)
    udot = state.getUDot()
    m = np.array([[mm.get(index[i], index[j]) for j in range(n)] for i in range(n)])
    a = np.array([udot.get(index[i]) for i in range(n)])
    return m, a


def close(what, got, want, tol, failures):
    scale = max(1.0, float(np.max(np.abs(want))))
    err = float(np.max(np.abs(np.asarray(got) - np.asarray(want))))
    if not err <= tol * scale:
        failures.append(f"{what}: max difference {err:.3e} > {tol:g} x {scale:.3g}")
    return err / scale


def check_model(limb, name, text, rng, states, workdir, failures):
    biomod_path = os.path.join(workdir, f"{name}.bioMod")
    osim_path = os.path.join(workdir, f"{name}.osim")
    with open(biomod_path, "w") as f:
        f.write(text)
    run([limb, "convert", "--model", biomod_path, "--to", osim_path])
    bio = biorbd.Model(biomod_path)
    n = bio.nbQ()
    os_model = osim.Model(osim_path)
    os_state = os_model.initSystem()
    t = np.tril(np.ones((n, n)))
    qs = [rng.uniform(-1.5, 1.5, n) for _ in range(states)]
    qdots = [rng.uniform(-3.0, 3.0, n) for _ in range(states)]
    absolute = [np.concatenate([t @ q, t @ qd]) for q, qd in zip(qs, qdots)]
    limbs = limb_dynamics(limb, biomod_path, absolute, workdir)
    worst = 0.0
    for k, (q, qd, (m_abs, acc_abs)) in enumerate(zip(qs, qdots, limbs)):
        m_rel = t.T @ m_abs @ t
        acc_rel = np.linalg.solve(t, acc_abs)
        m_b = bio.massMatrix(q).to_array()
        a_b = bio.ForwardDynamics(q, qd, np.zeros(n)).to_array()
        m_o, a_o = opensim_at(os_model, os_state, q, qd)
        for what, got, want in [
            ("biorbd massMatrix", m_b, m_rel),
            ("biorbd ForwardDynamics", a_b, acc_rel),
            ("OpenSim calcM", m_o, m_rel),
            ("OpenSim getUDot", a_o, acc_rel),
        ]:
            worst = max(worst, close(f"{name} state {k} {what}", got, want, TOL, failures))
    return n, worst


def check_simulation(limb, rng, workdir, failures):
    segs = random_chain(rng, 3, "x", True)
    text = biomod_text(segs, "x")
    path = os.path.join(workdir, "sim.bioMod")
    with open(path, "w") as f:
        f.write(text)
    bio = biorbd.Model(path)
    n = bio.nbQ()
    q0 = rng.uniform(-0.6, 0.6, n)
    qd0 = rng.uniform(-1.0, 1.0, n)
    t = np.tril(np.ones((n, n)))
    th0, w0 = t @ q0, t @ qd0
    out = os.path.join(workdir, "sim.csv")
    run([limb, "simulate", "--model", path,
         "--theta", ",".join(f"{float(x)!r}rad" for x in th0),
         "--omega", ",".join(f"{float(x)!r}rad/s" for x in w0),
         "--t-end", "1s", "--sample", "10ms", "--rtol", "1e-12", "--atol", "1e-12",
         "--out", out, "--no-csv-meta"])
    data = np.genfromtxt(out, delimiter=",", names=True)
    names = data.dtype.names
    times = data[names[0]]
    theta_cols = [c for c in names if c.startswith("theta")][:n]
    limb_theta = np.column_stack([data[c] for c in theta_cols])

    def rhs(_, x):
        return np.concatenate([x[n:], bio.ForwardDynamics(x[:n], x[n:], np.zeros(n)).to_array()])

    sol = solve_ivp(rhs, (0.0, float(times[-1])), np.concatenate([q0, qd0]), method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=times)
    bio_theta = (t @ sol.y[:n]).T
    err = float(np.max(np.abs(limb_theta - bio_theta)))
    if not err <= SIM_TOL:
        failures.append(f"1 s simulation: max angle difference {err:.3e} rad > {SIM_TOL:g}")
    return err, float(times[-1]), len(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limb", required=True)
    parser.add_argument("--chains", type=int, default=20)
    parser.add_argument("--states", type=int, default=5)
    parser.add_argument("--seed", type=int, default=25)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    failures = []
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as workdir:
        worst = 0.0
        for k in range(args.chains):
            n = int(rng.integers(2, 7))
            axis = "x" if k % 2 == 0 else "y"
            products = k % 3 != 0
            text = biomod_text(random_chain(rng, n, axis, products), axis)
            _, w = check_model(args.limb, f"chain{k}", text, rng, args.states, workdir, failures)
            worst = max(worst, w)
        print(f"{args.chains} random chains of 2-6 segments, {args.states} states each: "
              f"worst relative difference {worst:.2e} (tolerance {TOL:g})")
        for name, text in STYLED.items():
            n, w = check_model(args.limb, name, text, rng, args.states, workdir, failures)
            print(f"{name} ({n} segments): worst relative difference {w:.2e}")
        err, t_end, samples = check_simulation(args.limb, rng, workdir, failures)
        print(f"limb simulate vs biorbd + SciPy DOP853 over {t_end:g} s ({samples} samples): "
              f"max angle difference {err:.2e} rad (tolerance {SIM_TOL:g})")
    print(f"biorbd {biorbd.__version__}, OpenSim {osim.__version__}; "
          f"{time.monotonic() - start:.1f} s")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures[:20]), file=sys.stderr)
        sys.exit(1)
    print("ok")


if __name__ == "__main__":
    main()
