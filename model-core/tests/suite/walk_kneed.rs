//! The kneed walkers: Hsu Chen's (2007) point-foot kneed walker (after McGeer 1990) and
//! the paper's Bulgarian leg as a walker. Physics checked against independent truths:
//! the impacts' angular momenta computed from the geometry, energy within each phase,
//! the energy lost at the two impacts against the slope's work, the stride Jacobian
//! against central differences, and Chen's published gait.

// The difference quotients index the state and the Jacobian in parallel.
#![allow(clippy::needless_range_loop)]

use model_core::walk::builtin::{kneed, paper, KNEED_PUBLISHED_SLOPE, KNEED_PUBLISHED_START};
use model_core::walk::{find_gaits, Gait, GaitSearch, KneedEquations, KneedRuntimeWalker, Walking};
use model_symbolic::calculus::evaluate;

/// The stable gait of `w`, with its stride's intermediate states.
fn stable_gait(w: &KneedRuntimeWalker) -> Gait {
    find_gaits(w, &GaitSearch::default())
        .into_iter()
        .find(|g| g.stable)
        .expect("a stable gait")
}

/// Chen's point masses (kg) and their distances (m) along the legs: hip 0.5; thigh 0.5
/// at 0.325 from the hip; shank 0.05 at 0.125 from the knee; segments 0.5 long. Returns
/// (mass, position, velocity, on the stance leg?) with the stance foot at `base`.
fn chen_points(base: [f64; 2], q: [f64; 3], w: [f64; 3]) -> Vec<(f64, [f64; 2], [f64; 2], bool)> {
    let d = |t: f64| [t.sin(), -t.cos()];
    let dd = |t: f64, r: f64| [t.cos() * r, t.sin() * r];
    let at = |p: [f64; 2], v: [f64; 2], t: f64, r: f64, k: f64| {
        let (u, du) = (d(t), dd(t, r));
        (
            [p[0] + k * u[0], p[1] + k * u[1]],
            [v[0] + k * du[0], v[1] + k * du[1]],
        )
    };
    let (hip, vhip) = at(base, [0.0; 2], q[0], w[0], -1.0);
    let (knee, vknee) = at(hip, vhip, q[1], w[1], 0.5);
    let st = at(hip, vhip, q[0], w[0], 0.325);
    let ss = at(hip, vhip, q[0], w[0], 0.625);
    let wt = at(hip, vhip, q[1], w[1], 0.325);
    let ws = at(knee, vknee, q[2], w[2], 0.125);
    vec![
        (0.05, ss.0, ss.1, true),
        (0.5, st.0, st.1, true),
        (0.5, hip, vhip, false),
        (0.5, wt.0, wt.1, false),
        (0.05, ws.0, ws.1, false),
    ]
}

fn momentum(
    points: &[(f64, [f64; 2], [f64; 2], bool)],
    o: [f64; 2],
    keep: impl Fn(usize) -> bool,
) -> f64 {
    points
        .iter()
        .enumerate()
        .filter(|(i, _)| keep(*i))
        .map(|(_, (m, r, v, _))| m * ((r[0] - o[0]) * v[1] - (r[1] - o[1]) * v[0]))
        .sum()
}

#[test]
fn chens_published_kneed_gait_is_reproduced_at_its_slope() {
    let w = kneed(KNEED_PUBLISHED_SLOPE).unwrap();
    let g = stable_gait(&w);
    let x = &g.after_strike;
    // Chen 2007 prints q = (0.1877, -0.2884, -0.2884) rad from the vertical and
    // q' = (-1.1014, -0.0399, -0.0399) rad/s; from the slope normal theta1 = 0.2381.
    // Her numbers are rounded to 1e-4 and come from her own integration; the fixed
    // point here agrees to 6e-4 rad in angle, 1 % in the stance rate and 0.02 rad/s in
    // the (small) swing rate.
    let [theta, omega1, omega2] = KNEED_PUBLISHED_START;
    assert!((x[0] - theta).abs() < 1e-3, "theta1+ {} vs {theta}", x[0]);
    assert!(
        (x[3] - omega1).abs() < 0.01 * omega1.abs(),
        "omega1+ {} vs {omega1}",
        x[3]
    );
    assert!((x[4] - omega2).abs() < 0.02, "omega2+ {} vs {omega2}", x[4]);
    // The strike's geometry: the new swing leg straight, at -theta1, one rate.
    assert_eq!(x[1], x[2]);
    assert!((x[1] + x[0]).abs() < 1e-10);
    assert_eq!(x[4], x[5]);
    assert!(g.residual < 1e-11);
    // A walking gait: half a metre a step, a bit over half a second.
    assert!(
        g.step_length > 0.4 && g.step_length < 0.55,
        "{}",
        g.step_length
    );
    assert!(
        g.step_period > 0.5 && g.step_period < 0.65,
        "{}",
        g.step_period
    );
    assert!(g.stable);
}

/// Energy: conserved within each phase, and on the periodic gait the kinetic energy
/// lost at the knee lock and the heel strike together equals the slope's work per step,
/// m_total g d sin(gamma).
fn energy_balance(w: &KneedRuntimeWalker, g: &Gait) {
    let s = w.stride(&g.after_strike, false).unwrap();
    let scale = w.total_mass() * w.gravity() * w.leg_length();
    let drift_unlocked = w.unlocked_energy(&s.before_lock) - w.unlocked_energy(&s.start);
    let drift_locked = w.locked_energy(&s.before_strike) - w.locked_energy(&s.after_lock);
    assert!(
        drift_unlocked.abs() < 1e-10 * scale,
        "unlocked drift {drift_unlocked}"
    );
    assert!(
        drift_locked.abs() < 1e-10 * scale,
        "locked drift {drift_locked}"
    );
    // The knee lock keeps the coordinates, so H jumps by the kinetic energy lost.
    let lost_lock = w.unlocked_energy(&s.before_lock) - w.locked_energy(&s.after_lock);
    // The strike moves the potential's datum to the new stance foot; the kinetic
    // energy before (locked) and after (unlocked) is measured with V at the same q.
    let b = &s.before_strike;
    let before = w.locked_energy(b) - w.locked_energy(&[b[0], b[1], 0.0, 0.0]);
    let a = &s.after_strike;
    let after = w.unlocked_energy(a) - w.unlocked_energy(&[a[0], a[1], a[2], 0.0, 0.0, 0.0]);
    let lost_strike = before - after;
    assert!(
        lost_lock > 0.0 && lost_strike > 0.0,
        "{lost_lock} {lost_strike}"
    );
    let work = w.total_mass() * w.gravity() * g.step_length * w.slope().sin();
    let lost = lost_lock + lost_strike;
    assert!(
        (lost - work).abs() < 1e-8 * work,
        "lost {lost} vs work {work}"
    );
}

#[test]
fn the_kneed_gait_conserves_energy_between_impacts_and_loses_the_slopes_work() {
    let w = kneed(KNEED_PUBLISHED_SLOPE).unwrap();
    energy_balance(&w, &stable_gait(&w));
}

#[test]
fn the_knee_lock_and_heel_strike_conserve_angular_momentum_on_the_gait() {
    let w = kneed(KNEED_PUBLISHED_SLOPE).unwrap();
    let g = stable_gait(&w);
    let s = w.stride(&g.after_strike, false).unwrap();
    // Knee lock: the swing leg about the hip and the machine about the stance foot.
    let (xb, xa) = (&s.before_lock, &s.after_lock);
    assert!(xb[5] > xb[4], "the knee is extending when it locks");
    let before = chen_points([0.0; 2], [xb[0], xb[1], xb[2]], [xb[3], xb[4], xb[5]]);
    let after = chen_points([0.0; 2], [xa[0], xa[1], xa[1]], [xa[2], xa[3], xa[3]]);
    let hip = before[2].1;
    for (name, o, keep) in [
        (
            "swing leg about the hip",
            hip,
            &(|i: usize| i >= 3) as &dyn Fn(usize) -> bool,
        ),
        ("machine about the stance foot", [0.0; 2], &|_| true),
    ] {
        let (lb, la) = (momentum(&before, o, keep), momentum(&after, o, keep));
        assert!(
            (lb - la).abs() < 1e-12 * lb.abs().max(1.0),
            "{name}: {lb} vs {la}"
        );
    }
    // Heel strike: the machine about the new contact point.
    let (b, a) = (&s.before_strike, &s.after_strike);
    let contact = [b[1].sin() - b[0].sin(), b[0].cos() - b[1].cos()];
    let before = chen_points([0.0; 2], [b[0], b[1], b[1]], [b[2], b[3], b[3]]);
    let after = chen_points(contact, [a[0], a[1], a[2]], [a[3], a[4], a[5]]);
    let (lb, la) = (
        momentum(&before, contact, |_| true),
        momentum(&after, contact, |_| true),
    );
    assert!(
        (lb - la).abs() < 1e-12 * lb.abs().max(1.0),
        "about the contact: {lb} vs {la}"
    );
    // The compiled knee-lock map is the derived one: each entry against the tree walk
    // of its expression at the pre-lock state.
    let k = w.knee_lock_map(&xb[..3]);
    let sym = w.symbolic();
    let coordinates = &sym.unlocked.coordinates;
    for i in 0..2 {
        for j in 0..3 {
            let e = evaluate(&sym.knee_lock.velocity_map[i][j], &|s| {
                coordinates.iter().position(|c| c == s).map(|c| xb[c])
            })
            .expect("the map depends on q- only");
            assert!(
                (k[i][j] - e).abs() < 1e-13 * e.abs().max(1.0),
                "K{i}{j}: {} vs {e}",
                k[i][j]
            );
        }
    }
}

#[test]
fn the_kneed_stride_jacobian_matches_central_differences() {
    let w = kneed(KNEED_PUBLISHED_SLOPE).unwrap();
    // Near the gait, off it, so the map is not at its fixed point.
    let z0 = [0.24, -1.10, -0.05];
    let exact = w.step(&z0, true).unwrap().jacobian.unwrap();
    let central = |j: usize, h: f64| {
        let (mut zp, mut zm) = (z0, z0);
        zp[j] += h;
        zm[j] -= h;
        let (p, m) = (w.step(&zp, false).unwrap().z, w.step(&zm, false).unwrap().z);
        [0, 1, 2].map(|i| (p[i] - m[i]) / (2.0 * h))
    };
    let h = 1e-5;
    for j in 0..3 {
        let (coarse, fine) = (central(j, h), central(j, h / 2.0));
        for i in 0..3 {
            // Richardson: O(h^4).
            let fd = (4.0 * fine[i] - coarse[i]) / 3.0;
            let tol = 1e-6 * exact[(i, j)].abs().max(1.0);
            assert!(
                (fd - exact[(i, j)]).abs() < tol,
                "d{i}/d{j}: fd {fd} exact {}",
                exact[(i, j)]
            );
        }
    }
}

#[test]
fn the_paper_leg_walks_stably_with_its_knee_locking_before_each_strike() {
    let w = paper(0.05).unwrap();
    let g = stable_gait(&w);
    assert!(g.residual < 1e-11);
    let s = w.stride(&g.after_strike, false).unwrap();
    // The knee flexes, then locks (extending), before the heel strike.
    assert!(s.lock_time > 0.0 && s.lock_time < s.time);
    assert!(s.before_lock[5] > s.before_lock[4]);
    // Chen's gait locks its knee before mid-stance (the swing foot is then still behind
    // the hip, so it cannot have struck), and the next stride starts where this one did
    // (periodic).
    assert!(s.locked_before_mid_stance);
    for (a, b) in s.after_strike.iter().zip(&g.after_strike) {
        assert!((a - b).abs() < 1e-10);
    }
    energy_balance(&w, &g);
}

#[test]
fn nothing_with_knees_walks_down_a_cliff() {
    assert!(find_gaits(&kneed(0.5).unwrap(), &GaitSearch::default()).is_empty());
}
