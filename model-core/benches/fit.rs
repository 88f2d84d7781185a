//! Speed of `limb fit`'s core: one fit of step length and cadence with four unknowns
//! from one start, and with 16 starts on all cores; prints the trajectory integrations
//! per fit. (Targets: under 20 ms and under 200 ms on 2 cores.)

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::gait::fit::{fit_gait, FitBounds, FitOptions, GaitTarget};
use model_core::model::leg::PaperLeg;

fn fits(c: &mut Criterion) {
    let leg = PaperLeg::bulgarian();
    let target = GaitTarget {
        step_length_m: 0.30,
        cadence_steps_per_min: 84.0,
    };
    let start = [15f64.to_radians(), 10f64.to_radians(), 0.0, 0.0];
    let bounds = FitBounds::default();
    for starts in [1, 16] {
        let options = FitOptions {
            starts,
            ..FitOptions::default()
        };
        let o = fit_gait(&leg, &target, &start, &bounds, &options).unwrap();
        println!(
            "{starts} start(s): {:?}, {} iterations (best), {} trajectory integrations, {:.1} ms",
            o.status, o.iterations, o.integrations, o.solve_ms
        );
        c.bench_function(&format!("fit_step_length_cadence_{starts}_starts"), |b| {
            b.iter(|| fit_gait(&leg, &target, &start, &bounds, &options).unwrap())
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = fits
}
criterion_main!(benches);
