//! The shipped walker files (`fixtures/models/simplest-walker.toml`,
//! `compass-walker.toml`), derived at run time with their parameters symbolic and
//! their values substituted, walk exactly as the shipped walkers whose numbers are
//! folded in before the derivation (`model_core::walk::builtin`): the same strides and
//! the same gaits on Garcia's slope 0.009 and Goswami's 3 deg to 1e-11. Rounding
//! differences between the two derivations move the integrator's adaptive step
//! sequence, so a stride agrees to the integrator's tolerance (DOP853 at 1e-12;
//! measured up to 2e-12), and the stride map jumps by about as much near a fixed point
//! where the step sequence changes: the compass file's gait lies 2e-12 from the
//! builtin's, each with residual |P(z) - z| of 1e-16.

use model_core::data::walker_file::WalkerFile;
use model_core::walk::builtin::{compass, simplest_with_foot_ratio, SIMPLEST_FOOT_MASS_RATIO};
use model_core::walk::{find_gaits, GaitSearch, RuntimeWalker, Walking};

fn from_file(name: &str, slope: f64) -> RuntimeWalker {
    let file = WalkerFile::shipped(name).expect("shipped").expect("valid");
    let w = RuntimeWalker::new(&file.spec, &file.values_at_slope(slope)).expect("derives");
    if file.dimensionless {
        w.into_dimensionless()
    } else {
        w
    }
}

fn same_gaits(a: &dyn Walking, b: &dyn Walking) {
    for z in a.starts() {
        let (sa, sb) = (a.step(&z, false), b.step(&z, false));
        // Both derivations stride from the same starts, or both fail to.
        assert_eq!(sa.is_ok(), sb.is_ok(), "{z:?}: {sa:?} vs {sb:?}");
        if let (Ok(sa), Ok(sb)) = (sa, sb) {
            for (x, y) in sa.z.iter().zip(&sb.z) {
                assert!((x - y).abs() < 1e-11, "stride {:?} vs {:?}", sa.z, sb.z);
            }
        }
    }
    let (ga, gb) = (
        find_gaits(a, &GaitSearch::default()),
        find_gaits(b, &GaitSearch::default()),
    );
    assert!(!ga.is_empty());
    assert_eq!(ga.len(), gb.len());
    for (x, y) in ga.iter().zip(&gb) {
        for (p, q) in x.after_strike.iter().zip(&y.after_strike) {
            assert!(
                (p - q).abs() < 1e-11,
                "{:?} vs {:?}",
                x.after_strike,
                y.after_strike
            );
        }
        let rel = |p: f64, q: f64| (p - q).abs() / p.abs().max(1.0);
        assert!(rel(x.step_period, y.step_period) < 1e-11);
        assert!(rel(x.step_length, y.step_length) < 1e-11);
        assert_eq!(x.stable, y.stable);
    }
    assert_eq!(a.dimensionless(), b.dimensionless());
    assert_eq!(a.gravity(), b.gravity());
    assert_eq!(a.leg_length(), b.leg_length());
}

#[test]
fn the_simplest_walker_file_walks_as_the_shipped_simplest_walker() {
    let builtin = simplest_with_foot_ratio(0.009, SIMPLEST_FOOT_MASS_RATIO).unwrap();
    same_gaits(&builtin, &from_file("simplest", 0.009));
}

#[test]
fn the_compass_walker_file_walks_as_the_shipped_compass_walker() {
    let gamma = 3f64.to_radians();
    same_gaits(&compass(gamma).unwrap(), &from_file("compass", gamma));
}
