//! The compass gait (Goswami, Thuilot & Espiau 1998: m = 5 kg at a = b = 0.5 m, m_H =
//! 10 kg, l = 1 m, g = 9.81): a stable period-one gait at 3 deg, the stride map's
//! Jacobian against central differences, energy, and a slope too steep to walk.

// The difference quotients index the state and the Jacobian in parallel.
#![allow(clippy::needless_range_loop)]

use model_core::walk::builtin::compass;
use model_core::walk::{find_gaits, stride, GaitSearch, StraightWalker};
use model_core::Dynamics;

#[test]
fn compass_gait_at_3_deg_is_stable_and_balances_its_energy() {
    let gamma = 3f64.to_radians();
    let w = compass(gamma).unwrap();
    let gaits = find_gaits(&w, &GaitSearch::default());
    let g = gaits
        .iter()
        .find(|g| g.stable)
        .expect("a stable gait at 3 deg");
    let (x0, xm, xp) = (&g.after_strike, &g.stride.before, &g.stride.after);
    let drift = w.energy(&xm[..2], &xm[2..]) - w.energy(&x0[..2], &x0[2..]);
    assert!(
        drift.abs() < 1e-10 * w.energy(&x0[..2], &x0[2..]).abs().max(1.0),
        "{drift}"
    );
    let loss = w.kinetic_energy(&xm[..2], &xm[2..]) - w.kinetic_energy(&xp[..2], &xp[2..]);
    let work = w.total_mass() * w.gravity() * g.step_length * gamma.sin();
    assert!((loss - work).abs() < 1e-8 * work, "loss {loss} work {work}");
}

#[test]
fn compass_stride_jacobian_matches_central_differences() {
    let gamma = 3f64.to_radians();
    let w = compass(gamma).unwrap();
    // Near the stable gait (theta1+ = 0.2710, omega+ = (-1.0924, -0.3774) rad/s).
    let x0 = [0.271, -0.271, -1.09, -0.38];
    let exact = stride(&w, &x0).unwrap().jacobian;
    // The entries reach 120: central differences with Richardson extrapolation (h, h/2),
    // whose truncation error is O(h^4).
    let central = |j: usize, h: f64| {
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (p, m) = (
            stride(&w, &xp).unwrap().after,
            stride(&w, &xm).unwrap().after,
        );
        [0, 1, 2, 3].map(|i| (p[i] - m[i]) / (2.0 * h))
    };
    let h = 1e-5;
    for j in 0..4 {
        let (coarse, fine) = (central(j, h), central(j, h / 2.0));
        for i in 0..4 {
            let fd = (4.0 * fine[i] - coarse[i]) / 3.0;
            let tol = 1e-6 * exact[i][j].abs().max(1.0);
            assert!(
                (fd - exact[i][j]).abs() < tol,
                "d{i}/d{j}: fd {fd} exact {}",
                exact[i][j]
            );
        }
    }
}

#[test]
fn nothing_walks_down_a_cliff() {
    let w = compass(1.2).unwrap();
    assert!(find_gaits(&w, &GaitSearch::default()).is_empty());
}
