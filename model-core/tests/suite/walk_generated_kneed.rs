//! Hsu Chen's kneed walker declared with `limb_model!` and derived at compile time
//! (`model_core::walk::generated::KneedWalker`) against the same walker derived at run
//! time (`model_core::walk::builtin::kneed`, and the kneed walker file with other
//! parameter values): all eight functions of the stride (both phases' M, f and their
//! derivatives, the energies, the knee lock and the heel strike with their derivatives)
//! at random states to 1e-12, strides with their Jacobians, and the gait at Chen's
//! slope.

use model_core::data::walker_file::WalkerFile;
use model_core::walk::builtin::{kneed, KNEED_PUBLISHED_SLOPE};
use model_core::walk::generated::{KneedWalker, KneedWalkerParams};
use model_core::walk::{find_gaits, GaitSearch, KneedEquations, KneedRuntimeWalker, Walking};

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

fn close_all(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1.0),
            "{what}: {a:?} vs {b:?}"
        );
    }
}

/// Every function of the two walkers agrees at random states.
fn same_equations(a: &impl KneedEquations, b: &impl KneedEquations, seed: u64) {
    let (ca, cb) = (a.constants(), b.constants());
    close_all(
        &[ca.leg_length, ca.gravity, ca.slope, ca.total_mass],
        &[cb.leg_length, cb.gravity, cb.slope, cb.total_mass],
        "constants",
    );
    assert_eq!(ca.dimensionless, cb.dimensionless);
    let mut rng = Lcg(seed);
    for _ in 0..50 {
        let q = [
            rng.next(-0.8, 0.8),
            rng.next(-1.2, 1.2),
            rng.next(-1.5, 0.5),
        ];
        let w = [
            rng.next(-3.0, 3.0),
            rng.next(-5.0, 5.0),
            rng.next(-8.0, 8.0),
        ];
        let (q2, w2) = ([q[0], q[1]], [w[0], w[1]]);
        close_all(
            &a.unlocked_equations(&q, &w),
            &b.unlocked_equations(&q, &w),
            "unlocked M, f",
        );
        close_all(
            &a.unlocked_parts(&q, &w),
            &b.unlocked_parts(&q, &w),
            "unlocked parts",
        );
        close_all(
            &a.unlocked_energies(&q, &w),
            &b.unlocked_energies(&q, &w),
            "unlocked K, V",
        );
        close_all(
            &a.locked_equations(&q2, &w2),
            &b.locked_equations(&q2, &w2),
            "locked M, f",
        );
        close_all(
            &a.locked_parts(&q2, &w2),
            &b.locked_parts(&q2, &w2),
            "locked parts",
        );
        close_all(
            &a.locked_energies(&q2, &w2),
            &b.locked_energies(&q2, &w2),
            "locked K, V",
        );
        close_all(
            &a.knee_lock_system(&q),
            &b.knee_lock_system(&q),
            "knee lock system",
        );
        close_all(
            &a.heel_strike_system(&q2),
            &b.heel_strike_system(&q2),
            "heel strike system",
        );
        close_all(&a.knee_lock(&q), &b.knee_lock(&q), "knee lock");
        close_all(&a.heel_strike(&q2), &b.heel_strike(&q2), "heel strike");
    }
}

#[test]
fn the_generated_kneed_walker_has_the_run_time_equations() {
    let gamma = KNEED_PUBLISHED_SLOPE;
    let generated = KneedWalker::at_slope(gamma);
    same_equations(&generated, &kneed(gamma).unwrap(), 1);
    assert_eq!(KneedWalker::SEGMENTS, ["thigh", "shank"]);
    assert_eq!(
        KneedWalker::DIMENSIONLESS,
        generated.constants().dimensionless
    );
    assert!(!Walking::dimensionless(&generated));
    assert_eq!(Walking::name(&generated), "KneedWalker");
    // Hip, two thighs, two shanks, no feet (kg).
    assert!((generated.total_mass() - (0.5 + 2.0 * (0.5 + 0.05))).abs() < 1e-15);
}

#[test]
fn the_generated_kneed_walker_takes_its_parameters_as_the_run_time_walker_does() {
    // Other numbers, with inertias and feet, through the walker file's run-time path
    // against the generated struct.
    let params = KneedWalkerParams {
        g: 9.7,
        m_hip: 3.0,
        m_foot: 0.2,
        L_t: 0.45,
        m_t: 2.0,
        C_t: 0.2,
        I_t: 0.03,
        L_s: 0.5,
        m_s: 1.2,
        C_s: 0.22,
        I_s: 0.02,
    };
    let source = format!(
        "name = \"other\"\ngravity = {}\n[walker]\nhip_mass = {}\nfoot_mass = {}\n\
         [[walker.segment]]\nname = \"thigh\"\nlength = {}\nmass = {}\ncom = {}\ninertia_cm = {}\n\
         [[walker.segment]]\nname = \"shank\"\nlength = {}\nmass = {}\ncom = {}\ninertia_cm = {}\n",
        params.g,
        params.m_hip,
        params.m_foot,
        params.L_t,
        params.m_t,
        params.C_t,
        params.I_t,
        params.L_s,
        params.m_s,
        params.C_s,
        params.I_s
    );
    let file = WalkerFile::from_toml_str(&source, "other.toml").unwrap();
    let slope = 0.03;
    let mut values: Vec<(&str, f64)> = file.values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    values.push((model_symbolic::declaration::SLOPE_PARAMETER, slope));
    let runtime = KneedRuntimeWalker::new(&file.spec, &values).unwrap();
    same_equations(&KneedWalker::new(slope, params), &runtime, 2);
    assert_ne!(params, KneedWalkerParams::default());
}

/// A stride with its Jacobian from the same start: the two walkers integrate the same
/// equations up to rounding, so the states agree to the integrator's tolerance.
#[test]
fn the_generated_kneed_walker_strides_as_the_run_time_one() {
    let gamma = KNEED_PUBLISHED_SLOPE;
    let (a, b) = (KneedWalker::at_slope(gamma), kneed(gamma).unwrap());
    for z in [
        [0.2381, -1.10, -0.04],
        [0.25, -1.15, -0.1],
        [0.22, -1.0, -0.3],
    ] {
        let (sa, sb) = (
            Walking::step(&a, &z, true).unwrap(),
            Walking::step(&b, &z, true).unwrap(),
        );
        for (x, y) in sa.z.iter().zip(&sb.z) {
            assert!((x - y).abs() < 1e-11, "{:?} vs {:?}", sa.z, sb.z);
        }
        assert!((sa.time - sb.time).abs() < 1e-11);
        let (ja, jb) = (sa.jacobian.unwrap(), sb.jacobian.unwrap());
        assert!((&ja - &jb).amax() < 1e-8 * ja.amax(), "{ja} vs {jb}");
    }
}

/// Chen's gait found from the generated walker's own default starts: the stable
/// fixed point, its period and eigenvalues as the run-time walker's.
#[test]
fn the_generated_kneed_walker_walks_chens_gait() {
    let gamma = KNEED_PUBLISHED_SLOPE;
    let search = GaitSearch::default();
    let stable = |gaits: Vec<model_core::walk::Gait>| {
        gaits.into_iter().find(|g| g.stable).expect("a stable gait")
    };
    let a = stable(find_gaits(&KneedWalker::at_slope(gamma), &search));
    let b = stable(find_gaits(&kneed(gamma).unwrap(), &search));
    for (x, y) in a.after_strike.iter().zip(&b.after_strike) {
        assert!(
            (x - y).abs() < 1e-10,
            "{:?} vs {:?}",
            a.after_strike,
            b.after_strike
        );
    }
    assert!((a.step_period - b.step_period).abs() < 1e-10);
    for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues) {
        assert!((x.0 - y.0).abs() < 1e-8 && (x.1 - y.1).abs() < 1e-8);
    }
}
