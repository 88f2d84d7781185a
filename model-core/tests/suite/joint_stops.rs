//! Joint stops on any joint (issue 22), against independent truths:
//! - a welded joint (range [b, b], `lock`) makes the chain move as the merged rigid
//!   chain of N - 1 segments, integrated here from the planar chain's closed form
//!   (nalgebra for its linear algebra), not from the model;
//! - at each plastic impact the momenta the constraints leave free (the sums of the
//!   generalised momenta over each rigid group, from the closed-form mass matrix) are
//!   conserved to 1e-12, the velocity jump leaves the locked joints still, and the
//!   energy lost is Carnot's (1/2) dw^T M dw; between impacts the closed-form energy of
//!   the samples is conserved;
//! - on the paper's leg, the knee's stop as a joint stop (`JointStop::knee`) is a second
//!   engine for the two-segment `KneePolicy::Lock` and `Stop` and agrees with them.
//!
//! Closed form (absolute angles, I_i about the proximal joint):
//! M_ij = mu_ij cos(theta_i - theta_j), mu_ii = I_i + L_i^2 sum_{k>i} m_k,
//! mu_ij = L_a (m_b C_b + L_b sum_{k>b} m_k) for a = min, b = max;
//! M theta'' = -sum_j mu_ij sin(theta_i - theta_j) w_j^2 - g G_i sin theta_i with
//! G_i = m_i C_i + L_i sum_{k>i} m_k; V = -g sum_i G_i cos theta_i.

use model_core::integrate::{integrate_sampled, Method, Options};
use model_core::model::leg::PaperLeg;
use model_core::model::runtime::RuntimeModel;
use model_core::simulate::{
    simulate, JointStop, KneePolicy, RunEnd, SimulateError, Simulation, SimulationOptions,
    StopAction,
};
use model_core::OdeSystem;
use model_symbolic::ChainSpec;
use nalgebra::{DMatrix, DVector};

/// One segment: length L (m), mass m (kg), centre of mass C (m from the proximal
/// joint, on the segment's axis), inertia about the proximal joint I (kg m^2).
#[derive(Clone, Copy, Debug)]
struct Seg {
    l: f64,
    m: f64,
    c: f64,
    i: f64,
}

/// The closed-form planar chain hanging from a fixed pivot under gravity g (m/s^2).
#[derive(Clone, Debug)]
struct ClosedForm {
    g: f64,
    segs: Vec<Seg>,
}

impl ClosedForm {
    fn n(&self) -> usize {
        self.segs.len()
    }

    fn below(&self, i: usize) -> f64 {
        self.segs[i + 1..].iter().map(|s| s.m).sum()
    }

    fn mu(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (i.min(j), i.max(j));
        let s = &self.segs;
        if i == j {
            s[i].i + s[i].l * s[i].l * self.below(i)
        } else {
            s[a].l * (s[b].m * s[b].c + s[b].l * self.below(b))
        }
    }

    fn big_g(&self, i: usize) -> f64 {
        self.segs[i].m * self.segs[i].c + self.segs[i].l * self.below(i)
    }

    fn mass(&self, q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(self.n(), self.n(), |i, j| {
            self.mu(i, j) * (q[i] - q[j]).cos()
        })
    }

    fn energy(&self, q: &[f64], w: &[f64]) -> f64 {
        let wv = DVector::from_column_slice(w);
        let k = 0.5 * wv.dot(&(self.mass(q) * &wv));
        let v: f64 = (0..self.n())
            .map(|i| -self.g * self.big_g(i) * q[i].cos())
            .sum();
        k + v
    }
}

impl OdeSystem for ClosedForm {
    fn dim(&self) -> usize {
        2 * self.n()
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.n();
        let (q, w) = (&x[..n], &x[n..]);
        let f = DVector::from_fn(n, |i, _| {
            -(0..n)
                .map(|j| self.mu(i, j) * (q[i] - q[j]).sin() * w[j] * w[j])
                .sum::<f64>()
                - self.g * self.big_g(i) * q[i].sin()
        });
        let a = self.mass(q).lu().solve(&f).expect("regular M");
        dx[..n].copy_from_slice(w);
        dx[n..].copy_from_slice(a.as_slice());
    }
}

/// Three limb-like segments (a leg with a foot, roughly).
fn three() -> ClosedForm {
    let seg = |l: f64, m: f64, at: f64, gyration: f64| {
        let c = at * l;
        Seg {
            l,
            m,
            c,
            i: m * (gyration * l).powi(2) + m * c * c,
        }
    };
    ClosedForm {
        g: 9.81,
        segs: vec![
            seg(0.45, 8.0, 0.43, 0.32),
            seg(0.42, 3.5, 0.43, 0.30),
            seg(0.20, 1.2, 0.45, 0.28),
        ],
    }
}

/// The model derived from the generic chain with the closed form's parameters.
fn model_of(cf: &ClosedForm) -> RuntimeModel {
    let spec = ChainSpec::generic(cf.n());
    let mut values = vec![("g".to_string(), cf.g)];
    for (k, s) in cf.segs.iter().enumerate() {
        let k = k + 1;
        values.extend([
            (format!("L{k}"), s.l),
            (format!("m{k}"), s.m),
            (format!("C{k}"), s.c),
            (format!("I{k}"), s.i),
        ]);
    }
    RuntimeModel::new(&spec, &values).expect("a physical chain")
}

fn tight() -> Method {
    Method::Dop853 {
        rtol: 1e-12,
        atol: 1e-12,
    }
}

/// Two segments a, b welded straight (b continues a's axis): one on-axis segment of
/// length L_a + L_b (parallel-axis theorem for b's inertia about a's joint).
fn merge_straight(a: Seg, b: Seg) -> Seg {
    let m = a.m + b.m;
    let b_cm = b.i - b.m * b.c * b.c;
    let at = a.l + b.c;
    Seg {
        l: a.l + b.l,
        m,
        c: (a.m * a.c + b.m * at) / m,
        i: a.i + b_cm + b.m * at * at,
    }
}

/// The samples (t, q, w) of a run as rows of the full state.
fn rows(run: &Simulation) -> Vec<(f64, Vec<f64>)> {
    let s = run.samples.as_ref().expect("sampled");
    (0..s.t.len())
        .map(|k| {
            let x = s
                .theta
                .iter()
                .chain(&s.omega)
                .map(|c| c[k])
                .collect::<Vec<_>>();
            (s.t[k], x)
        })
        .collect()
}

/// The closed-form trajectory of `cf` from `x0`, sampled every `dt` to `t_end`.
fn closed_form_samples(cf: &ClosedForm, x0: &[f64], t_end: f64, dt: f64) -> Vec<Vec<f64>> {
    let tr = integrate_sampled(cf, tight(), 0.0, x0, t_end, dt, &Options::default())
        .expect("the closed form integrates");
    tr.samples.iter().map(|(_, x)| x.to_vec()).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn weld(joint: usize, at: f64) -> JointStop {
    JointStop {
        joint,
        lower_rad: at,
        upper_rad: at,
        action: StopAction::Lock,
    }
}

#[test]
fn a_joint_welded_straight_moves_as_the_merged_chain_of_n_minus_1_segments() {
    let cf = three();
    let model = model_of(&cf);
    let (t_end, dt) = (4.0, 0.05);
    // Joint 2 (ankle) welded straight: thigh + (shank and foot as one segment).
    let x0 = [0.5, 0.2, 0.2, 0.0, 1.5, 1.5];
    let opts = SimulationOptions::default()
        .with_method(tight())
        .with_stop(weld(2, 0.0))
        .sample_every(dt);
    let run = simulate(&model, &x0, t_end, &opts).unwrap();
    assert_eq!(run.joint_locks.len(), 1, "{:?}", run.joint_locks);
    assert_eq!(run.joint_locks[0].t_s, 0.0);
    assert!(run.joint_unlocks.is_empty());
    let merged = ClosedForm {
        g: cf.g,
        segs: vec![cf.segs[0], merge_straight(cf.segs[1], cf.segs[2])],
    };
    let want = closed_form_samples(&merged, &[0.5, 0.2, 0.0, 1.5], t_end, dt);
    let got = rows(&run);
    assert_eq!(got.len(), want.len());
    let mut worst: f64 = 0.0;
    for ((t, x), w) in got.iter().zip(&want) {
        let reduced = [x[0], x[1], x[3], x[4]];
        worst = worst.max(max_abs_diff(&reduced, w));
        // The welded segments stay one body.
        assert!(
            (x[2] - x[1]).abs() < 1e-12 && (x[5] - x[4]).abs() < 1e-12,
            "t = {t}"
        );
    }
    eprintln!("ankle welded straight: max |x - x_merged| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");

    // Joint 1 (knee) welded straight: (thigh and shank as one segment) + foot.
    let x0 = [0.4, 0.4, -0.3, 1.0, 1.0, -2.0];
    let opts = SimulationOptions::default()
        .with_method(tight())
        .with_stop(weld(1, 0.0))
        .sample_every(dt);
    let run = simulate(&model, &x0, t_end, &opts).unwrap();
    let merged = ClosedForm {
        g: cf.g,
        segs: vec![merge_straight(cf.segs[0], cf.segs[1]), cf.segs[2]],
    };
    let want = closed_form_samples(&merged, &[0.4, -0.3, 1.0, -2.0], t_end, dt);
    let worst = rows(&run)
        .iter()
        .zip(&want)
        .map(|((_, x), w)| max_abs_diff(&[x[0], x[2], x[3], x[5]], w))
        .fold(0.0, f64::max);
    eprintln!("knee welded straight: max |x - x_merged| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn a_welded_hip_leaves_the_two_segment_chain_on_a_fixed_pivot() {
    // theta1 held at 0.3 rad: shank and foot swing from the fixed knee, the closed form
    // of two segments (gravity does not see where the pivot is).
    let cf = three();
    let model = model_of(&cf);
    let (t_end, dt) = (3.0, 0.05);
    let x0 = [0.3, 0.6, -0.2, 0.0, 0.5, 1.0];
    let opts = SimulationOptions::default()
        .with_method(tight())
        .with_stop(weld(0, 0.3))
        .sample_every(dt);
    let run = simulate(&model, &x0, t_end, &opts).unwrap();
    let lower = ClosedForm {
        g: cf.g,
        segs: cf.segs[1..].to_vec(),
    };
    let want = closed_form_samples(&lower, &[0.6, -0.2, 0.5, 1.0], t_end, dt);
    let mut worst: f64 = 0.0;
    for ((_, x), w) in rows(&run).iter().zip(&want) {
        assert!((x[0] - 0.3).abs() < 1e-12 && x[3] == 0.0);
        worst = worst.max(max_abs_diff(&[x[1], x[2], x[4], x[5]], w));
    }
    eprintln!("hip welded: max |x - x_closed form| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn a_joint_welded_bent_at_the_end_of_the_chain_is_one_body_with_its_centre_off_axis() {
    // The foot welded at beta = -1.2 rad to the shank: the last body's centre of mass
    // lies at distance d and angle delta off the shank's axis, so in the coordinate
    // psi = theta2 + delta the body is an on-axis last segment with C = d.
    let cf = three();
    let model = model_of(&cf);
    let beta: f64 = -1.25;
    let (shank, foot) = (cf.segs[1], cf.segs[2]);
    let m = shank.m + foot.m;
    // Centre of mass in the shank's frame (along its axis, across it).
    let along = (shank.m * shank.c + foot.m * (shank.l + foot.c * beta.cos())) / m;
    let across = foot.m * foot.c * beta.sin() / m;
    let (d, delta) = (along.hypot(across), across.atan2(along));
    let foot_cm = foot.i - foot.m * foot.c * foot.c;
    let foot_at_sq = (shank.l + foot.c * beta.cos()).powi(2) + (foot.c * beta.sin()).powi(2);
    let body = Seg {
        l: 1.0, // the last segment's length does not enter the closed form
        m,
        c: d,
        i: shank.i + foot_cm + foot.m * foot_at_sq,
    };
    let merged = ClosedForm {
        g: cf.g,
        segs: vec![cf.segs[0], body],
    };
    let (t_end, dt) = (3.0, 0.05);
    let x0 = [0.2, 0.5, 0.5 + beta, -1.0, 0.5, 0.5];
    let opts = SimulationOptions::default()
        .with_method(tight())
        .with_stop(weld(2, beta))
        .sample_every(dt);
    let run = simulate(&model, &x0, t_end, &opts).unwrap();
    let want = closed_form_samples(&merged, &[0.2, 0.5 + delta, -1.0, 0.5], t_end, dt);
    let worst = rows(&run)
        .iter()
        .zip(&want)
        .map(|((_, x), w)| max_abs_diff(&[x[0], x[1] + delta, x[3], x[4]], w))
        .fold(0.0, f64::max);
    eprintln!("foot welded at {beta} rad: max |x - x_merged| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

/// The sums of (M w) over each rigid group of the closed form `cf` at q, with the
/// joints `locked` held.
fn group_momenta(cf: &ClosedForm, q: &[f64], w: &[f64], locked: &[usize]) -> Vec<f64> {
    let mw = cf.mass(q) * DVector::from_column_slice(w);
    let mut out: Vec<f64> = Vec::new();
    for i in 0..cf.n() {
        if locked.contains(&i) {
            if i > 0 {
                *out.last_mut().unwrap() += mw[i];
            } // a locked hip: segment 1 is fixed and its momentum is not free
        } else {
            out.push(mw[i]);
        }
    }
    out
}

#[test]
fn locks_conserve_the_free_momenta_and_energy_between_impacts() {
    let cf = three();
    let model = model_of(&cf);
    // Knee (joint 1) and ankle (joint 2) stops: no hyperextension, and the ankle
    // within [-40 deg, 30 deg]; a swing that reaches them.
    let stops = [
        JointStop::knee(StopAction::Lock),
        JointStop {
            joint: 2,
            lower_rad: -40f64.to_radians(),
            upper_rad: 30f64.to_radians(),
            action: StopAction::Lock,
        },
    ];
    let x0 = [0.6, 0.3, 0.1, 0.0, 2.0, -3.0];
    let mut opts = SimulationOptions::default()
        .with_method(tight())
        .sample_every(0.002);
    opts.stops = stops.to_vec();
    let run = simulate(&model, &x0, 8.0, &opts).unwrap();
    let impacts = &run.joint_locks;
    eprintln!(
        "knee and ankle locks: {} locks ({} knee, {} ankle), {} unlocks ({} at the impact), {:.4} J lost, drift {:.2e}",
        impacts.len(),
        impacts.iter().filter(|l| l.joint == 1).count(),
        impacts.iter().filter(|l| l.joint == 2).count(),
        run.joint_unlocks.len(),
        run.joint_unlocks.iter().filter(|u| u.immediate).count(),
        run.energy.lost_at_impacts_j,
        run.energy.max_drift,
    );
    assert!(impacts.iter().any(|l| l.joint == 1) && impacts.iter().any(|l| l.joint == 2));
    assert!(
        impacts.iter().any(|l| l.locked_after.len() == 2),
        "both at once"
    );
    let scale = run.energy.scale_j;
    for lock in impacts {
        let im = &lock.impact;
        let n = 3;
        let q = &im.theta_after_rad;
        // At contact the joint is at its bound, to the event's location error.
        let phi = |q: &[f64], j: usize| q[j] - q[j - 1];
        assert!((phi(&im.theta_before_rad, lock.joint) - lock.bound_rad).abs() < 1e-10);
        assert!((phi(q, lock.joint) - lock.bound_rad).abs() < 1e-14);
        // The locked joints do not move after the impact.
        for &j in &lock.locked_after {
            assert!(phi(&im.omega_after_rad_s, j).abs() < 1e-15, "{lock:?}");
        }
        // The free momenta, from the closed form at q+, before and after.
        let before = group_momenta(&cf, q, &im.omega_before_rad_s, &lock.locked_after);
        let after = group_momenta(&cf, q, &im.omega_after_rad_s, &lock.locked_after);
        let size = before.iter().map(|p| p.abs()).fold(1e-3, f64::max);
        for (b, a) in before.iter().zip(&after) {
            assert!((a - b).abs() <= 1e-12 * size, "{before:?} -> {after:?}");
        }
        // Carnot: the energy lost is (1/2) dw^T M dw.
        let dw: Vec<f64> = (0..n)
            .map(|i| im.omega_before_rad_s[i] - im.omega_after_rad_s[i])
            .collect();
        let dwv = DVector::from_column_slice(&dw);
        let carnot = 0.5 * dwv.dot(&(cf.mass(q) * &dwv));
        assert!(
            (im.energy_lost_j() - carnot).abs() <= 1e-9 * scale,
            "{lock:?}"
        );
    }
    // Energy between impacts: the closed form's H of the samples against H just after
    // the last impact before them.
    let mut worst: f64 = 0.0;
    let mut events: Vec<(f64, f64)> = impacts
        .iter()
        .map(|l| (l.t_s, l.impact.energy_after_j))
        .collect();
    events.insert(0, (0.0, cf.energy(&x0[..3], &x0[3..])));
    for (t, x) in rows(&run) {
        let reference = events.iter().rev().find(|e| e.0 <= t).unwrap().1;
        worst = worst.max((cf.energy(&x[..3], &x[3..]) - reference).abs() / scale);
    }
    eprintln!("closed-form energy between impacts: max |H - H_ref| / scale = {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
    assert!(run.energy.max_drift < 1e-8);
    // The energy only falls through impacts.
    assert!(impacts
        .iter()
        .all(|l| l.impact.energy_lost_j() >= -1e-12 * scale));
}

#[test]
fn the_knee_as_a_joint_stop_agrees_with_the_two_segment_knee_policy() {
    let leg = PaperLeg::bulgarian();
    // The paper's Figure 4 state: straight and about to hyperextend; and a flexed one.
    for x0 in [
        [
            0.05 * std::f64::consts::PI,
            0.05 * std::f64::consts::PI,
            0.1,
            0.1,
        ],
        [0.4, 0.1, -0.5, 2.0],
    ] {
        let base = SimulationOptions::default().with_method(tight());
        let old = simulate(&leg, &x0, 10.0, &base.clone().with_knee(KneePolicy::Lock)).unwrap();
        let new = simulate(
            &leg,
            &x0,
            10.0,
            &base.clone().with_stop(JointStop::knee(StopAction::Lock)),
        )
        .unwrap();
        eprintln!(
            "knee lock from {x0:?}: {} locks, {} unlocks; as a joint stop {} and {}",
            old.locks.len(),
            old.unlocks.len(),
            new.joint_locks.len(),
            new.joint_unlocks.len()
        );
        assert!(old.locks.len() >= 2);
        assert_eq!(old.locks.len(), new.joint_locks.len());
        assert_eq!(old.unlocks.len(), new.joint_unlocks.len());
        for (a, b) in old.locks.iter().zip(&new.joint_locks) {
            assert!((a.t_s - b.t_s).abs() < 1e-8, "{} {}", a.t_s, b.t_s);
            assert!((a.energy_lost_j - b.impact.energy_lost_j()).abs() < 1e-8);
            assert!(
                (a.impact.angular_momentum_before - b.impact.free_momenta_before[0]).abs() < 1e-7
            );
        }
        for (a, b) in old.unlocks.iter().zip(&new.joint_unlocks) {
            assert!((a.t_s - b.t_s).abs() < 1e-8, "{} {}", a.t_s, b.t_s);
            assert_eq!(a.immediate, b.immediate);
            assert!((a.knee_moment_n_m - b.holding_moment_n_m).abs() < 1e-6);
        }
        assert!(max_abs_diff(&old.final_state, &new.final_state) < 1e-7);
        assert_eq!(old.turning_points.len(), new.turning_points.len());
        assert!((old.energy.lost_at_impacts_j - new.energy.lost_at_impacts_j).abs() < 1e-8);
        assert_eq!(new.hyperextended_time_s, 0.0);

        let old = simulate(&leg, &x0, 10.0, &base.clone().with_knee(KneePolicy::Stop)).unwrap();
        let new = simulate(
            &leg,
            &x0,
            10.0,
            &base.clone().with_stop(JointStop::knee(StopAction::Stop)),
        )
        .unwrap();
        let (
            RunEnd::KneeStop { t_s: a },
            RunEnd::JointStop {
                t_s: b,
                joint,
                upper,
            },
        ) = (old.end, new.end)
        else {
            panic!("{:?} {:?}", old.end, new.end)
        };
        assert!((a - b).abs() < 1e-9 && joint == 1 && upper, "{a} {b}");
    }
}

#[test]
fn bad_stops_are_refused_with_typed_errors() {
    let cf = three();
    let model = model_of(&cf);
    let x0 = [0.3, 0.1, 0.1, 0.0, 0.0, 0.0];
    let run = |stop: JointStop| {
        simulate(
            &model,
            &x0,
            1.0,
            &SimulationOptions::default().with_stop(stop),
        )
    };
    let knee = JointStop::knee(StopAction::Lock);
    let e = run(JointStop { joint: 3, ..knee }).unwrap_err();
    assert!(
        matches!(e, SimulateError::InvalidStop { joint: 3, .. }),
        "{e}"
    );
    let e = run(JointStop {
        lower_rad: 0.1,
        upper_rad: -0.1,
        ..knee
    })
    .unwrap_err();
    assert!(
        matches!(e, SimulateError::InvalidStop { .. }) && e.is_input_error(),
        "{e}"
    );
    // The knee starts flexed by 0.2 rad: outside [0.25, 1].
    let e = run(JointStop {
        lower_rad: -1.0,
        upper_rad: -0.25,
        ..knee
    })
    .unwrap_err();
    assert!(
        matches!(e, SimulateError::OutsideRange { joint: 1, .. }),
        "{e}"
    );
    let two = SimulationOptions::default()
        .with_stop(knee)
        .with_stop(JointStop {
            upper_rad: 1.0,
            ..knee
        });
    assert!(simulate(&model, &x0, 1.0, &two).is_err());
    let both = SimulationOptions::default()
        .with_knee(KneePolicy::Stop)
        .with_stop(JointStop::knee(StopAction::Stop));
    let e = simulate(&model, &x0, 1.0, &both).unwrap_err();
    assert!(e.to_string().contains("replace knee policy"), "{e}");
}
