//! Speed of `limb fit`'s core: one fit of step length and cadence with four unknowns
//! from one start, and with 16 starts on all cores; prints the trajectory integrations
//! per fit. (Targets: under 20 ms and under 200 ms on 2 cores.) And one fit of the
//! shipped leg with a foot, six unknowns from one start, to the gait of a known state
//! (issue 22: under 20 ms whole process).

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::data::model_file::ModelFile;
use model_core::gait::fit::{
    fit_chain, fit_gait, ChainFitBounds, ChainFitOptions, FitBounds, FitOptions, GaitTarget,
};
use model_core::gait::sensitivity::{
    chain_gait_sensitivities, GaitDefinitions, SensitivitySettings,
};
use model_core::model::leg::PaperLeg;
use model_core::model::runtime::RuntimeModel;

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

fn chain_fit(c: &mut Criterion) {
    let file = ModelFile::shipped("leg-with-foot").unwrap();
    let leg = RuntimeModel::new(&file.spec, &file.values).unwrap();
    let deg = |d: f64| d.to_radians();
    let truth = [deg(20.0), deg(15.0), deg(10.0), 0.3, 0.1, 0.0];
    let options = ChainFitOptions {
        starts: 1,
        leg_segments: Some(2),
        ..ChainFitOptions::for_chain(3)
    };
    let made = chain_gait_sensitivities(
        &leg,
        &truth,
        options.swings,
        &GaitDefinitions::default(),
        Some(2),
        &SensitivitySettings::default(),
    )
    .unwrap();
    let target = GaitTarget {
        step_length_m: made.step_length_m.value,
        cadence_steps_per_min: 60.0 * made.cadence_steps_per_s.value,
    };
    let start = [deg(18.0), deg(14.0), deg(12.0), 0.2, 0.1, 0.1];
    let bounds = ChainFitBounds::table2(3, Some(1));
    let o = fit_chain(&leg, &target, &start, &bounds, &options).unwrap();
    println!(
        "leg with foot, 1 start: {:?}, {} iterations, {} trajectory integrations, {:.1} ms",
        o.status, o.iterations, o.integrations, o.solve_ms
    );
    c.bench_function("fit_leg_with_foot_1_start", |b| {
        b.iter(|| fit_chain(&leg, &target, &start, &bounds, &options).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = fits, chain_fit
}
criterion_main!(benches);
