//! Speed of `limb control`'s core: the minimum-effort swing of 0.70 m at 110 steps/min,
//! hip only, at the default discretisation, on the generated `DrivenLeg` of the
//! Bulgarian population; prints the SQP's iterations and the effort. (Target: under
//! 300 ms on 2 cores.)

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::control::{
    solve_swing, AmplitudeDefinition, ControlOptions, ControlStatus, ControlTarget,
};
use model_core::model::leg::DrivenLeg;

fn swing(c: &mut Criterion) {
    let leg = DrivenLeg::bulgarian();
    let target = ControlTarget {
        step_length_m: 0.70,
        cadence_steps_per_min: 110.0,
        definition: AmplitudeDefinition::Paper,
    };
    let options = ControlOptions::default();
    let s = solve_swing(&leg, &target, &options).unwrap();
    assert_eq!(s.status, ControlStatus::Optimal);
    println!(
        "hip only, {} intervals: J = {:.4} N^2 m^2 s, {} SQP iterations ({} Clarabel), SQP {:.1} ms, defect {:.2e} rad",
        s.nodes, s.effort_n2m2s, s.iterations, s.qp_iterations, s.solve_ms, s.defect_rad
    );
    c.bench_function("control_0.70m_110_per_min_hip", |b| {
        b.iter(|| solve_swing(&leg, &target, &options).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = swing
}
criterion_main!(benches);
