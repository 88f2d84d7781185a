//! Normal modes against independent truths: the defining equation K v = omega^2 M v,
//! the quadratic formula for the 2x2 characteristic polynomial, the one-segment
//! pendulum omega^2 = g m C / I, and the paper's printed Eq. 38 (Bulgarian data).

use model_core::analysis::modes::{
    normal_modes, paper_approximation, reference, residual, ModesError, PaperComparison,
};
use model_core::data::population::{InertiaConvention, PaperResults, PopulationTable};
use model_core::model::chain::{ChainParameters, SegmentParameters};
use model_core::{Linearisation, ParameterError};

fn table() -> PopulationTable {
    match PopulationTable::embedded() {
        Ok(t) => t,
        Err(e) => panic!("embedded populations: {e}"),
    }
}

fn results() -> PaperResults {
    match PaperResults::embedded() {
        Ok(r) => r,
        Err(e) => panic!("embedded paper results: {e}"),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Every population under both conventions, as (name, convention, chain).
fn all_chains() -> Vec<(String, InertiaConvention, ChainParameters)> {
    let t = table();
    let mut out = Vec::new();
    for p in &t.populations {
        for c in InertiaConvention::ALL {
            out.push((p.name.clone(), c, p.chain_parameters(c)));
        }
    }
    out
}

#[test]
fn eigen_solution_satisfies_k_v_equals_omega2_m_v() {
    for (name, conv, chain) in all_chains() {
        let lin = reference::two_segment_linearisation(&chain).expect("two segments");
        let modes = normal_modes(&lin).expect("stable leg");
        assert_eq!(modes.len(), 2);
        assert!(modes[0].omega < modes[1].omega, "{name}/{conv}: slow first");
        for mode in &modes {
            let res = residual(&lin, mode);
            assert!(res <= 1e-12, "{name}/{conv}: residual {res:e}");
            // Componentwise, relative to the size of the terms.
            for i in 0..2 {
                let kv: f64 = (0..2)
                    .map(|j| lin.stiffness[i * 2 + j] * mode.shape[j])
                    .sum();
                let mv: f64 = (0..2).map(|j| lin.mass[i * 2 + j] * mode.shape[j]).sum();
                let scale = (0..2)
                    .map(|j| {
                        (lin.stiffness[i * 2 + j] * mode.shape[j]).abs()
                            + mode.omega_squared * (lin.mass[i * 2 + j] * mode.shape[j]).abs()
                    })
                    .sum::<f64>();
                assert!(
                    (kv - mode.omega_squared * mv).abs() <= 1e-12 * scale,
                    "{name}/{conv} row {i}"
                );
            }
            assert_eq!(mode.shape[0], 1.0);
            assert_eq!(mode.reference, 0);
            assert!(
                (mode.period - 2.0 * std::f64::consts::PI / mode.omega).abs() < 1e-15 * mode.period
            );
            assert!((mode.half_period - mode.period / 2.0).abs() < 1e-15 * mode.period);
        }
        // M-orthogonality of the two modes.
        let (u, v) = (&modes[0].shape, &modes[1].shape);
        let umv: f64 = (0..2)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| u[i] * lin.mass[i * 2 + j] * v[j])
            .sum();
        let norm = |w: &Vec<f64>| -> f64 {
            (0..2)
                .flat_map(|i| (0..2).map(move |j| (i, j)))
                .map(|(i, j)| w[i] * lin.mass[i * 2 + j] * w[j])
                .sum::<f64>()
                .sqrt()
        };
        assert!(
            umv.abs() <= 1e-12 * norm(u) * norm(v),
            "{name}/{conv}: u^T M v = {umv:e}"
        );
    }
}

/// The closed form: det(K - x M) = (a d - b^2) x^2 - (k1 d + k2 a) x + k1 k2 = 0 with
/// M = [[a, b], [b, d]], K = diag(k1, k2), solved by the quadratic formula in its
/// cancellation-free form; r from either row of (K - x M) (1, r) = 0.
fn closed_form(chain: &ChainParameters) -> [(f64, f64, f64); 2] {
    let (s1, s2) = (&chain.segments[0], &chain.segments[1]);
    let g = chain.gravity;
    let a = s1.inertia + s2.mass * s1.length * s1.length;
    let b = s2.mass * s1.length * s2.com;
    let d = s2.inertia;
    let k1 = g * (s1.mass * s1.com + s2.mass * s1.length);
    let k2 = g * s2.mass * s2.com;
    let qa = a * d - b * b;
    let qb = -(k1 * d + k2 * a);
    let qc = k1 * k2;
    let disc = qb * qb - 4.0 * qa * qc;
    assert!(disc > 0.0);
    let q = -0.5 * (qb - disc.sqrt()); // qb < 0: -(qb - sqrt) adds magnitudes
    let (x_fast, x_slow) = (q / qa, qc / q);
    let row1 = |x: f64| (k1 - x * a) / (x * b);
    let row2 = |x: f64| x * b / (k2 - x * d);
    [
        (x_slow.sqrt(), row1(x_slow), row2(x_slow)),
        (x_fast.sqrt(), row1(x_fast), row2(x_fast)),
    ]
}

#[test]
fn matches_the_quadratic_formula() {
    for (name, conv, chain) in all_chains() {
        let lin = reference::two_segment_linearisation(&chain).expect("two segments");
        let modes = normal_modes(&lin).expect("stable leg");
        let truth = closed_form(&chain);
        for (mode, (omega, r1, r2)) in modes.iter().zip(truth) {
            assert!(
                rel(mode.omega, omega) < 1e-12,
                "{name}/{conv}: omega {} vs {omega}",
                mode.omega
            );
            assert!(
                rel(r1, r2) < 1e-10,
                "{name}/{conv}: the two rows disagree: {r1} vs {r2}"
            );
            let r = mode.ratio().expect("two segments");
            assert!(rel(r, r1) < 1e-10, "{name}/{conv}: r {r} vs {r1}");
        }
    }
}

#[test]
fn one_segment_pendulum() {
    // omega^2 = g m C / I, for every thigh of Table 1 and both conventions.
    let t = table();
    for p in &t.populations {
        for c in InertiaConvention::ALL {
            let s = p.segments[0].parameters(c);
            let g = p.gravity;
            let lin = Linearisation {
                dof: 1,
                mass: vec![s.inertia],
                stiffness: vec![g * s.mass * s.com],
            };
            let modes = normal_modes(&lin).expect("stable pendulum");
            assert_eq!(modes.len(), 1);
            let expected = g * s.mass * s.com / s.inertia;
            assert!(
                rel(modes[0].omega_squared, expected) < 1e-14,
                "{}/{c}",
                p.name
            );
            assert_eq!(modes[0].shape, vec![1.0]);
            assert_eq!(modes[0].ratio(), None);
        }
    }
}

#[test]
fn three_degrees_of_freedom() {
    // A symmetric positive definite M and K with known structure: K = M D in the
    // M-orthonormal basis is awkward to build; instead check the defining relations.
    let lin = Linearisation {
        dof: 3,
        mass: vec![4.0, 1.0, 0.5, 1.0, 3.0, 0.25, 0.5, 0.25, 2.0],
        stiffness: vec![10.0, -2.0, 0.0, -2.0, 6.0, -1.0, 0.0, -1.0, 3.0],
    };
    let modes = normal_modes(&lin).expect("stable");
    assert_eq!(modes.len(), 3);
    assert!(modes
        .windows(2)
        .all(|w| w[0].omega_squared <= w[1].omega_squared));
    for m in &modes {
        assert!(residual(&lin, m) <= 1e-12);
        assert_eq!(m.shape[0], 1.0);
    }
    // Sum of the generalised eigenvalues = trace(M^-1 K), computed independently by
    // Cramer's rule for M^-1.
    let m = &lin.mass;
    let det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6])
        + m[2] * (m[3] * m[7] - m[4] * m[6]);
    let cof = |i: usize, j: usize| {
        let rows: Vec<usize> = (0..3).filter(|&r| r != j).collect();
        let cols: Vec<usize> = (0..3).filter(|&c| c != i).collect();
        let sign = [1.0, -1.0][(i + j) % 2];
        sign * (m[rows[0] * 3 + cols[0]] * m[rows[1] * 3 + cols[1]]
            - m[rows[0] * 3 + cols[1]] * m[rows[1] * 3 + cols[0]])
    };
    let mut trace = 0.0;
    for i in 0..3 {
        for k in 0..3 {
            trace += cof(i, k) / det * lin.stiffness[k * 3 + i];
        }
    }
    let sum: f64 = modes.iter().map(|m| m.omega_squared).sum();
    assert!(rel(sum, trace) < 1e-12, "{sum} vs {trace}");
}

#[test]
fn mode_that_does_not_move_the_first_coordinate() {
    let lin = Linearisation {
        dof: 2,
        mass: vec![1.0, 0.0, 0.0, 1.0],
        stiffness: vec![4.0, 0.0, 0.0, 1.0],
    };
    let modes = normal_modes(&lin).expect("stable");
    assert!(rel(modes[0].omega, 1.0) < 1e-15);
    assert_eq!(modes[0].reference, 1);
    assert_eq!(modes[0].shape[1], 1.0);
    assert_eq!(modes[0].shape[0], 0.0);
    assert_eq!(modes[0].ratio(), None);
    assert_eq!(modes[1].reference, 0);
    assert!(rel(modes[1].omega, 2.0) < 1e-15);
}

#[test]
fn typed_errors() {
    let ok_k = vec![1.0, 0.0, 0.0, 1.0];
    let not_pd = Linearisation {
        dof: 2,
        mass: vec![1.0, 2.0, 2.0, 1.0],
        stiffness: ok_k.clone(),
    };
    assert_eq!(normal_modes(&not_pd), Err(ModesError::NotPositiveDefinite));
    let zero_mass = Linearisation {
        dof: 1,
        mass: vec![0.0],
        stiffness: vec![1.0],
    };
    assert_eq!(
        normal_modes(&zero_mass),
        Err(ModesError::NotPositiveDefinite)
    );
    let unstable = Linearisation {
        dof: 2,
        mass: vec![1.0, 0.0, 0.0, 1.0],
        stiffness: vec![1.0, 0.0, 0.0, -1.0],
    };
    assert!(
        matches!(normal_modes(&unstable), Err(ModesError::Unstable { omega_squared }) if omega_squared < 0.0)
    );
    let asym = Linearisation {
        dof: 2,
        mass: vec![1.0, 0.1, 0.2, 1.0],
        stiffness: ok_k.clone(),
    };
    assert!(matches!(
        normal_modes(&asym),
        Err(ModesError::NotSymmetric { matrix: "mass", .. })
    ));
    let short = Linearisation {
        dof: 2,
        mass: vec![1.0],
        stiffness: ok_k.clone(),
    };
    assert!(matches!(
        normal_modes(&short),
        Err(ModesError::Dimension {
            dof: 2,
            mass: 1,
            stiffness: 4
        })
    ));
    let nan = Linearisation {
        dof: 2,
        mass: vec![1.0, 0.0, 0.0, 1.0],
        stiffness: vec![1.0, f64::NAN, 0.0, 1.0],
    };
    assert!(matches!(
        normal_modes(&nan),
        Err(ModesError::NotFinite {
            matrix: "stiffness",
            row: 0,
            col: 1
        })
    ));
    let empty = Linearisation {
        dof: 0,
        mass: vec![],
        stiffness: vec![],
    };
    assert_eq!(normal_modes(&empty), Err(ModesError::Empty));
    // A neutral mode (zero stiffness) is not an error: omega = 0, infinite period.
    let neutral = Linearisation {
        dof: 1,
        mass: vec![2.0],
        stiffness: vec![0.0],
    };
    let m = normal_modes(&neutral).expect("neutral is allowed");
    assert_eq!(m[0].omega, 0.0);
    assert!(m[0].period.is_infinite());
    // Messages say what is wrong.
    let msg = normal_modes(&unstable).unwrap_err().to_string();
    assert!(msg.contains("unstable"), "{msg}");
}

#[test]
fn approximation_needs_two_valid_segments() {
    let t = table();
    let mut chain = t
        .get("bulgarian")
        .expect("known")
        .chain_parameters(InertiaConvention::Paper);
    chain.segments.truncate(1);
    assert_eq!(
        paper_approximation(&chain),
        Err(ModesError::Parameter(ParameterError::SegmentCount {
            expected: 2,
            found: 1
        }))
    );
    let mut chain = t
        .get("bulgarian")
        .expect("known")
        .chain_parameters(InertiaConvention::Paper);
    chain.segments[1].mass = -1.0;
    let err = paper_approximation(&chain).unwrap_err().to_string();
    assert!(err.contains("shank.mass"), "{err}");
    assert!(reference::two_segment_linearisation(&chain).is_err());
    let chain = ChainParameters {
        gravity: 9.8,
        segments: vec![
            SegmentParameters {
                name: "a".into(),
                length: 1.0,
                mass: 1.0,
                com: 2.0,
                inertia: 1.0,
            },
            SegmentParameters {
                name: "b".into(),
                length: 1.0,
                mass: 1.0,
                com: 0.5,
                inertia: 1.0,
            },
        ],
    };
    assert!(paper_approximation(&chain)
        .unwrap_err()
        .to_string()
        .contains("a.com"));
}

#[test]
fn paper_approximation_reproduces_the_bulgarian_eq38() {
    let t = table();
    let r = results();
    let bg = t.get("bulgarian").expect("known");
    let printed = r.eq38("bulgarian").expect("printed");
    let approx =
        paper_approximation(&bg.chain_parameters(InertiaConvention::Paper)).expect("valid");
    println!(
        "bulgarian, paper convention: Eq. 36-37 omega = {:.4} rad/s (printed {}), r = {:.4} (printed {})",
        approx.omega, printed.omega.value, approx.r, printed.r.value
    );
    assert!(
        rel(approx.omega, printed.omega.si) < 1e-3,
        "omega {}",
        approx.omega
    );
    assert!(rel(approx.r, printed.r.si) < 1e-3, "r {}", approx.r);
    // The two printed forms of Eq. 37 agree.
    let chain = bg.chain_parameters(InertiaConvention::Paper);
    let (s1, s2) = (&chain.segments[0], &chain.segments[1]);
    let second_form = approx.omega * approx.omega / chain.gravity
        * (s2.com * s1.length * s2.mass + s2.inertia)
        / (s2.com * s2.mass);
    assert!(rel(second_form, approx.r) < 1e-14);
    // Section 6: T = 2 pi/omega ~ 1.33 s and T1/2 = 0.67 s, printed to two decimals.
    assert!(
        (approx.period - r.small_angle.period.si).abs() < 0.005,
        "T = {}",
        approx.period
    );
    assert!(
        (approx.half_period - r.small_angle.half_period.si).abs() < 0.005,
        "T1/2 = {}",
        approx.half_period
    );
}

#[test]
fn comparison_with_the_printed_values() {
    let t = table();
    let r = results();
    println!("population   conv   exact slow w, r      exact fast w, r       Eq.36-37 w, r      printed w, r    approx-printed    exact-printed");
    let mut approx_vs_printed = Vec::new();
    for p in &t.populations {
        for conv in InertiaConvention::ALL {
            let chain = p.chain_parameters(conv);
            let lin = reference::two_segment_linearisation(&chain).expect("two segments");
            let c = PaperComparison::for_population(p, conv, &lin, &r).expect("comparison");
            let printed = c.printed.expect("Eq. 38 printed for all four");
            let d = c.approximation_vs_printed.expect("printed");
            let e = c.exact_vs_printed.expect("printed");
            println!(
                "{:<12} {:<6} {:.4} {:+.4}     {:.4} {:+.4}      {:.4} {:.4}      {:.3} {:.3}    {:+.2}% {:+.2}%    {:+.2}% {:+.2}%",
                p.name,
                conv,
                c.slow.omega,
                c.slow.ratio().unwrap_or(f64::NAN),
                c.fast.omega,
                c.fast.ratio().unwrap_or(f64::NAN),
                c.approximation.omega,
                c.approximation.r,
                printed.omega,
                printed.r,
                100.0 * d.omega,
                100.0 * d.r,
                100.0 * e.omega,
                100.0 * e.r
            );
            // Consistency of the struct with its parts.
            let direct = paper_approximation(&chain).expect("valid");
            assert_eq!(c.approximation, direct);
            assert!(
                (c.approximation_vs_exact.omega - (direct.omega - c.slow.omega) / c.slow.omega)
                    .abs()
                    < 1e-15
            );
            // The slow mode swings both segments the same way, the fast one opposite.
            assert!(c.slow.ratio().expect("2 dof") > 0.0);
            assert!(c.fast.ratio().expect("2 dof") < 0.0);
            if conv == InertiaConvention::Paper {
                approx_vs_printed.push((p.name.clone(), d));
            }
        }
    }
    // docs/paper-notes.md item 2: only the Bulgarian Eq. 38 follows from Table 1 (to 0.1 %),
    // and the German values differ most.
    let worst = |n: &str| {
        approx_vs_printed
            .iter()
            .find(|(m, _)| m == n)
            .map(|(_, d)| d.omega.abs().max(d.r.abs()))
            .expect("present")
    };
    assert!(worst("bulgarian") < 1e-3);
    for other in ["russian", "us-american"] {
        assert!(worst("german") > worst(other), "german differs most");
    }
}

#[test]
fn comparison_requires_two_degrees_of_freedom() {
    let t = table();
    let p = t.get("bulgarian").expect("known");
    let chain = p.chain_parameters(InertiaConvention::Paper);
    let lin = Linearisation {
        dof: 1,
        mass: vec![1.0],
        stiffness: vec![1.0],
    };
    assert!(matches!(
        PaperComparison::new("bulgarian", InertiaConvention::Paper, &chain, &lin, None),
        Err(ModesError::Parameter(ParameterError::SegmentCount {
            expected: 2,
            found: 1
        }))
    ));
    let lin = reference::two_segment_linearisation(&chain).expect("two segments");
    let c =
        PaperComparison::new("custom", InertiaConvention::Paper, &chain, &lin, None).expect("ok");
    assert!(
        c.printed.is_none() && c.approximation_vs_printed.is_none() && c.exact_vs_printed.is_none()
    );
}
