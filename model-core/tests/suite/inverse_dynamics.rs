//! Inverse dynamics (issue 26) against independent truths:
//!
//! - the Newton-Euler recursion against the chain's derived Lagrangian equations
//!   (`RuntimeModel`: M(q) q'' - f(q, w) = Q, the joint torques u_j = sum_{k >= j} Q_k) at
//!   random states, with a fixed hip and with a prescribed hip acceleration a (then the
//!   chain moves as a fixed-pivot chain under the gravity g - a, whose "down" is tilted);
//! - the whole pipeline on prescribed smooth angles (sums of sines) against the closed
//!   form of the two-segment chain (paper Eq. 28-29 written out here), to the order of
//!   the central differences, the error falling by 4 when the step halves;
//! - the phases, strides and swings from events.

use model_core::analysis::inverse_dynamics::cycles::{self, Event, EventKind, Phase, Side};
use model_core::analysis::inverse_dynamics::newton_euler::{joint_moments, Instant, Link};
use model_core::analysis::inverse_dynamics::{leg_frames, Body, LegAngles};
use model_core::model::runtime::RuntimeModel;
use model_core::Dynamics;
use model_symbolic::{ChainSpec, InertiaReference};

/// A small deterministic generator (SplitMix64), so the random states are reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn random_links(rng: &mut Rng, n: usize) -> Vec<Link> {
    (0..n)
        .map(|_| {
            let length = rng.range(0.15, 0.5);
            let mass = rng.range(0.8, 10.0);
            Link {
                length_m: length,
                mass_kg: mass,
                com_m: rng.range(0.35, 0.6) * length,
                inertia_cm_kgm2: mass * (rng.range(0.2, 0.35) * length).powi(2),
            }
        })
        .collect()
}

fn runtime_model(links: &[Link], gravity: f64) -> RuntimeModel {
    let mut spec = ChainSpec::generic(links.len());
    let mut values = vec![("g".to_string(), gravity)];
    for (i, l) in links.iter().enumerate() {
        spec.segments[i].inertia_reference = InertiaReference::CentreOfMass;
        let k = i + 1;
        values.extend([
            (format!("L{k}"), l.length_m),
            (format!("m{k}"), l.mass_kg),
            (format!("C{k}"), l.com_m),
            (format!("I{k}"), l.inertia_cm_kgm2),
        ]);
    }
    RuntimeModel::new(&spec, &values).expect("a physical chain")
}

/// u_j = sum_{k >= j} Q_k with Q = M(q) q'' - f(q, w) from the derived equations.
fn lagrangian_torques(model: &RuntimeModel, q: &[f64], w: &[f64], qdd: &[f64]) -> Vec<f64> {
    let n = q.len();
    let mut mass = vec![0.0; n * n];
    let mut f = vec![0.0; n];
    model.mass_matrix(q, &mut mass);
    model.forces(q, w, &mut f);
    let gen: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| mass[i * n + j] * qdd[j]).sum::<f64>() - f[i])
        .collect();
    (0..n).map(|j| gen[j..].iter().sum()).collect()
}

fn check_states(hip_accelerating: bool) {
    let mut rng = Rng(if hip_accelerating { 7 } else { 3 });
    let g = 9.80665;
    let mut worst = 0.0f64;
    for case in 0..200 {
        let n = 2 + case % 3;
        let links = random_links(&mut rng, n);
        let q: Vec<f64> = (0..n).map(|_| rng.range(-1.5, 1.5)).collect();
        let w: Vec<f64> = (0..n).map(|_| rng.range(-8.0, 8.0)).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.range(-60.0, 60.0)).collect();
        let a = if hip_accelerating {
            [rng.range(-6.0, 6.0), rng.range(-6.0, 6.0)]
        } else {
            [0.0, 0.0]
        };
        let mut ne = vec![0.0; n];
        let at = Instant {
            hip_acceleration: a,
            angles: &q,
            rates: &w,
            accelerations: &qdd,
        };
        joint_moments(&links, g, &at, None, &mut ne);
        // Effective gravity g - a = (-a_x, -g - a_y); its downward direction makes the
        // angle beta with the vertical, positive forward; angles from it are q - beta.
        let ge = [-a[0], -g - a[1]];
        let g_mag = ge[0].hypot(ge[1]);
        let beta = ge[0].atan2(-ge[1]);
        let model = runtime_model(&links, g_mag);
        let qs: Vec<f64> = q.iter().map(|x| x - beta).collect();
        let lag = lagrangian_torques(&model, &qs, &w, &qdd);
        let scale = lag.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for j in 0..n {
            let err = (ne[j] - lag[j]).abs() / scale;
            worst = worst.max(err);
            assert!(
                err < 1e-10,
                "case {case}, joint {j}: NE {} vs Lagrangian {}",
                ne[j],
                lag[j]
            );
        }
    }
    eprintln!("worst relative difference NE vs Lagrangian: {worst:e}");
}

#[test]
fn newton_euler_equals_the_lagrangian_with_a_fixed_hip() {
    check_states(false);
}

#[test]
fn newton_euler_equals_the_lagrangian_with_an_accelerating_hip() {
    check_states(true);
}

/// theta(t) = sum of sines, with its exact rates and accelerations.
fn sines(t: f64, terms: &[(f64, f64, f64)], offset: f64) -> (f64, f64, f64) {
    let mut x = (offset, 0.0, 0.0);
    for &(amp, freq, phase) in terms {
        let w = 2.0 * std::f64::consts::PI * freq;
        x.0 += amp * (w * t + phase).sin();
        x.1 += amp * w * (w * t + phase).cos();
        x.2 -= amp * w * w * (w * t + phase).sin();
    }
    x
}

const THIGH: [(f64, f64, f64); 2] = [(0.35, 0.9, 0.2), (0.05, 2.7, 1.1)];
const SHANK: [(f64, f64, f64); 2] = [(0.55, 0.9, -0.6), (0.08, 1.8, 0.4)];

/// Max |moment - closed form| over the samples at `rate` Hz (N m), hip and knee.
fn closed_form_error(rate: f64) -> f64 {
    let links = [
        Link {
            length_m: 0.42,
            mass_kg: 7.5,
            com_m: 0.18,
            inertia_cm_kgm2: 0.12,
        },
        Link {
            length_m: 0.43,
            mass_kg: 3.4,
            com_m: 0.19,
            inertia_cm_kgm2: 0.05,
        },
    ];
    let g = 9.80665;
    let n = (rate * 1.0) as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
    let th1: Vec<(f64, f64, f64)> = t.iter().map(|&x| sines(x, &THIGH, 0.1)).collect();
    let th2: Vec<(f64, f64, f64)> = t.iter().map(|&x| sines(x, &SHANK, -0.2)).collect();
    let leg = LegAngles {
        side: Side::Right,
        angles: vec![
            th1.iter().map(|x| x.0).collect(),
            th2.iter().map(|x| x.0).collect(),
        ],
        hip: None,
        lengths_m: vec![0.42, 0.43],
    };
    let body = Body {
        mass_kg: 70.0,
        gravity: g,
        links: links.to_vec(),
    };
    let phases = vec![Phase::Swing; n];
    let frames = leg_frames(&leg, &t, rate, &body, &phases, &vec![None; n]);
    // Closed form (paper Eq. 28-29 with I about the joints).
    let (l1, m1, c1) = (links[0].length_m, links[0].mass_kg, links[0].com_m);
    let (m2, c2) = (links[1].mass_kg, links[1].com_m);
    let i1 = links[0].inertia_cm_kgm2 + m1 * c1 * c1;
    let i2 = links[1].inertia_cm_kgm2 + m2 * c2 * c2;
    let mut worst = 0.0f64;
    for k in 0..n {
        let ((q1, w1, a1), (q2, w2, a2)) = (th1[k], th2[k]);
        let d = q1 - q2;
        let q_1 = (i1 + m2 * l1 * l1) * a1
            + m2 * l1 * c2 * d.cos() * a2
            + m2 * l1 * c2 * d.sin() * w2 * w2
            + (m1 * c1 + m2 * l1) * g * q1.sin();
        let q_2 = m2 * l1 * c2 * d.cos() * a1 + i2 * a2 - m2 * l1 * c2 * d.sin() * w1 * w1
            + m2 * c2 * g * q2.sin();
        let hip = q_1 + q_2; // hip flexor = u_hip
        let knee = -q_2; // knee flexor = -u_knee
        let e_hip = (frames.hip_moment_nm[k].unwrap() - hip).abs();
        let e_knee = (frames.knee_moment_nm[k].unwrap() - knee).abs();
        worst = worst.max(e_hip).max(e_knee);
        // Angles as named: hip = theta1, knee = theta1 - theta2.
        assert!((frames.hip_angle_rad[k] - q1).abs() < 1e-15);
        assert!((frames.knee_angle_rad[k] - d).abs() < 1e-15);
    }
    worst
}

#[test]
fn angles_give_the_closed_form_moments_to_second_order() {
    let e1 = closed_form_error(1000.0);
    let e2 = closed_form_error(2000.0);
    let e4 = closed_form_error(4000.0);
    eprintln!("max error at 1, 2, 4 kHz: {e1:e}, {e2:e}, {e4:e} N m");
    // moments of tens of N m: the error is 1e-4 of them at 1 kHz
    assert!(e1 < 1e-2, "{e1}");
    for (a, b) in [(e1, e2), (e2, e4)] {
        let ratio = a / b;
        assert!(
            (3.6..4.4).contains(&ratio),
            "halving the step divided the error by {ratio}"
        );
    }
}

fn ev(t_s: f64, side: Side, kind: EventKind) -> Event {
    Event { t_s, side, kind }
}

#[test]
fn phases_strides_and_swings_follow_the_events() {
    use EventKind::*;
    let e = [
        ev(0.5, Side::Right, FootStrike),
        ev(1.1, Side::Right, FootOff),
        ev(1.5, Side::Right, FootStrike),
        ev(2.1, Side::Right, FootOff),
        ev(2.5, Side::Right, FootStrike),
    ];
    let t: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
    let p = cycles::phases(&e, &t);
    assert_eq!(p[0], Phase::Swing); // before the first foot strike
    assert_eq!(p[5], Phase::Stance);
    assert_eq!(p[11], Phase::Swing);
    assert_eq!(p[15], Phase::Stance);
    let s = cycles::strides(&e);
    assert_eq!(s.len(), 2);
    assert!((s[0].toe_off_percent() - 60.0).abs() < 1e-9);
    assert_eq!(cycles::swings(&e).len(), 2);
}
