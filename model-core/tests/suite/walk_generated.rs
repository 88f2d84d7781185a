//! The compass gait declared with `limb_model!` and derived at compile time
//! (`model_core::walk::generated::CompassWalker`) against the same walker derived at
//! run time (`model_core::walk::builtin::compass`, and the compass walker file with
//! other parameter values): accelerations, Jacobians, energies, the strike map and its
//! derivative at random states to 1e-12, strides and the gaits at 3 deg to
//! 1e-11 (the integrator's tolerance, see the tests).

use model_core::data::walker_file::WalkerFile;
use model_core::walk::builtin::compass;
use model_core::walk::generated::{CompassWalker, CompassWalkerParams};
use model_core::walk::{find_gaits, GaitSearch, RuntimeWalker, StraightWalker, Walking};

/// A small deterministic generator of uniform numbers in [lo, hi).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0),
        "{what}: {a} vs {b}"
    );
}

/// Every function of the two walkers agrees at random states.
fn same_equations(
    a: &(impl StraightWalker + ?Sized),
    b: &(impl StraightWalker + ?Sized),
    seed: u64,
) {
    let mut rng = Lcg(seed);
    close(a.slope(), b.slope(), "slope");
    close(a.leg_length(), b.leg_length(), "L");
    close(a.total_mass(), b.total_mass(), "total mass");
    close(a.gravity(), b.gravity(), "g");
    assert_eq!(a.dimensionless(), b.dimensionless());
    let (la, lb) = (a.linearisation(), b.linearisation());
    for (x, y) in la
        .mass
        .iter()
        .chain(&la.stiffness)
        .zip(lb.mass.iter().chain(&lb.stiffness))
    {
        close(*x, *y, "linearisation");
    }
    for _ in 0..50 {
        let q = [rng.next(-0.8, 0.8), rng.next(-1.2, 1.2)];
        let w = [rng.next(-3.0, 3.0), rng.next(-5.0, 5.0)];
        let (mut xa, mut xb) = ([0.0; 16], [0.0; 16]);
        a.accelerations(&q, &w, &mut xa[..2]);
        b.accelerations(&q, &w, &mut xb[..2]);
        xa[..2]
            .iter()
            .zip(&xb[..2])
            .for_each(|(x, y)| close(*x, *y, "acceleration"));
        a.state_jacobian(&q, &w, &mut xa);
        b.state_jacobian(&q, &w, &mut xb);
        xa.iter()
            .zip(&xb)
            .for_each(|(x, y)| close(*x, *y, "state Jacobian"));
        a.mass_matrix(&q, &mut xa[..4]);
        b.mass_matrix(&q, &mut xb[..4]);
        xa[..4]
            .iter()
            .zip(&xb[..4])
            .for_each(|(x, y)| close(*x, *y, "M"));
        a.forces(&q, &w, &mut xa[..2]);
        b.forces(&q, &w, &mut xb[..2]);
        xa[..2]
            .iter()
            .zip(&xb[..2])
            .for_each(|(x, y)| close(*x, *y, "f"));
        close(a.kinetic_energy(&q, &w), b.kinetic_energy(&q, &w), "K");
        close(a.potential_energy(&q), b.potential_energy(&q), "V");
        let (ga, gb) = (a.velocity_map(&q), b.velocity_map(&q));
        ga.iter()
            .flatten()
            .zip(gb.iter().flatten())
            .for_each(|(x, y)| close(*x, *y, "G"));
        let (da, db) = (a.velocity_map_derivative(&q), b.velocity_map_derivative(&q));
        da.iter()
            .flatten()
            .flatten()
            .zip(db.iter().flatten().flatten())
            .for_each(|(x, y)| close(*x, *y, "dG/dtheta"));
        let x = [q[0], q[1], w[0], w[1]];
        let (sa, sb) = (a.strike(&x), b.strike(&x));
        sa.iter()
            .zip(&sb)
            .for_each(|(x, y)| close(*x, *y, "strike"));
    }
}

#[test]
fn the_generated_compass_walker_has_the_run_time_equations() {
    let gamma = 3f64.to_radians();
    same_equations(&CompassWalker::at_slope(gamma), &compass(gamma).unwrap(), 1);
}

#[test]
fn the_generated_walker_takes_its_parameters_as_the_run_time_walker_does() {
    // A heavier leg with inertia, feet, another hip mass and slope: every parameter of
    // the generated struct against the same values substituted at run time.
    let params = CompassWalkerParams {
        g: 9.7,
        m_hip: 7.5,
        m_foot: 0.4,
        L1: 0.9,
        m1: 3.2,
        C1: 0.35,
        I1: 0.08,
    };
    let file = WalkerFile::shipped("compass").unwrap().unwrap();
    let values: Vec<(&str, f64)> = vec![
        ("g", params.g),
        ("m_hip", params.m_hip),
        ("m_foot", params.m_foot),
        ("L1", params.L1),
        ("m1", params.m1),
        ("C1", params.C1),
        ("I1", params.I1),
        ("gamma", 0.05),
    ];
    let runtime = RuntimeWalker::new(&file.spec, &values).unwrap();
    same_equations(&CompassWalker::new(0.05, params), &runtime, 2);
    assert_eq!(
        CompassWalkerParams::default(),
        CompassWalkerParams {
            g: 9.81,
            m_hip: 10.0,
            m_foot: 0.0,
            L1: 1.0,
            m1: 5.0,
            C1: 0.5,
            I1: 0.0
        }
    );
}

/// One stride from the same states, to the integrator's tolerance (DOP853 at 1e-12):
/// the two derivations round differently, which moves the adaptive step sequence
/// (measured near the gait: 6e-16; from farther starts the run-time walkers differ by
/// up to 2e-12, `walk_files.rs`).
#[test]
fn the_generated_compass_walker_strides_as_the_run_time_one() {
    let gamma = 3f64.to_radians();
    let (a, b) = (CompassWalker::at_slope(gamma), compass(gamma).unwrap());
    for z in [[0.271, -1.09, -0.38], [0.25, -1.0, -0.5], [0.3, -1.2, -0.2]] {
        let (sa, sb) = (
            Walking::step(&a, &z, true).unwrap(),
            Walking::step(&b, &z, true).unwrap(),
        );
        for (x, y) in sa.z.iter().zip(&sb.z) {
            assert!((x - y).abs() < 1e-11, "{:?} vs {:?}", sa.z, sb.z);
        }
        assert!((sa.time - sb.time).abs() < 1e-11);
        let (ja, jb) = (sa.jacobian.unwrap(), sb.jacobian.unwrap());
        assert!((&ja - &jb).amax() < 1e-8 * ja.amax());
    }
}

/// The gait by Newton with the default search, to its tolerance 1e-11: the stride map
/// jumps by about 2e-12 near the fixed point where the integrator's step sequence
/// changes (each walker has a point with residual 1e-16 on either side), so the gait
/// is defined to about 2e-12, not better; measured here: 1e-15 (stable) and 1.6e-12
/// (unstable).
#[test]
fn the_generated_compass_walker_walks_the_run_time_gait_at_3_deg() {
    let gamma = 3f64.to_radians();
    let search = GaitSearch::default();
    let generated = find_gaits(&CompassWalker::at_slope(gamma), &search);
    let runtime = find_gaits(&compass(gamma).unwrap(), &search);
    assert!(generated.iter().any(|g| g.stable));
    assert_eq!(generated.len(), runtime.len());
    for (a, b) in generated.iter().zip(&runtime) {
        for (x, y) in a.after_strike.iter().zip(&b.after_strike) {
            assert!(
                (x - y).abs() < 1e-11,
                "{:?} vs {:?}",
                a.after_strike,
                b.after_strike
            );
        }
        assert!((a.step_period - b.step_period).abs() < 1e-11);
        for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues) {
            assert!((x.0 - y.0).abs() < 1e-9 && (x.1 - y.1).abs() < 1e-9);
        }
    }
}
