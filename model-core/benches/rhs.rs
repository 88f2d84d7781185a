//! One evaluation of the paper leg's right-hand side: the code `limb_model!` generates
//! against the same equations written by hand (paper Eq. 28-31), so that the generated
//! code can be held to within 5 % of the hand-written one.
//!
//! Run with `cargo bench -p model-core --bench rhs`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::model::leg::PaperLeg;
use model_core::{FirstOrder, OdeSystem};

#[path = "support/hand_leg.rs"]
mod hand_leg;
use hand_leg::HandLeg;

fn rhs(c: &mut Criterion) {
    let leg = PaperLeg::bulgarian();
    let hand = HandLeg::new(leg.params());
    let q = [0.4363, 0.31];
    let w = [0.1, -1.3];

    // The two must compute the same thing before their speeds are compared.
    let (g, h) = (leg.accelerations_fixed(&q, &w), hand.accelerations(&q, &w));
    for i in 0..2 {
        assert!(
            (g[i] - h[i]).abs() <= 1e-13 * (1.0 + h[i].abs()),
            "{g:?} vs {h:?}"
        );
    }

    paired_minimum(&leg, &hand, &q, &w);

    let mut group = c.benchmark_group("rhs");
    group.bench_function("generated_accelerations", |b| {
        b.iter(|| leg.accelerations_fixed(black_box(&q), black_box(&w)))
    });
    group.bench_function("hand_written_accelerations", |b| {
        b.iter(|| hand.accelerations(black_box(&q), black_box(&w)))
    });
    group.bench_function("hand_written_generated_shape", |b| {
        b.iter(|| hand.accelerations_generated_shape(black_box(&q), black_box(&w)))
    });
    // As the integrators call them: x' = f(t, x) through slices.
    let x = [q[0], q[1], w[0], w[1]];
    let mut dx = [0.0; 4];
    let generated = FirstOrder(&leg);
    group.bench_function("generated_first_order_rhs", |b| {
        b.iter(|| {
            generated.rhs(0.0, black_box(&x), &mut dx);
            black_box(dx[3])
        })
    });
    group.bench_function("hand_written_first_order_rhs", |b| {
        b.iter(|| {
            hand.rhs(0.0, black_box(&x), &mut dx);
            black_box(dx[3])
        })
    });
    group.finish();
}

/// A load-robust comparison for a shared machine: rounds of 10^5 calls of each
/// function, alternating, keeping each one's fastest round (interference only ever adds
/// time). Printed before criterion's own measurements.
fn paired_minimum(leg: &PaperLeg, hand: &HandLeg, q: &[f64; 2], w: &[f64; 2]) {
    const CALLS: u32 = 100_000;
    let time = |f: &dyn Fn() -> f64| {
        let start = std::time::Instant::now();
        let mut acc = 0.0;
        for _ in 0..CALLS {
            acc += f();
        }
        black_box(acc);
        start.elapsed().as_secs_f64() * 1e9 / CALLS as f64
    };
    let generated = || leg.accelerations_fixed(black_box(q), black_box(w))[1];
    let written = || hand.accelerations(black_box(q), black_box(w))[1];
    let styled = || hand.accelerations_generated_shape(black_box(q), black_box(w))[1];
    let mut best = [f64::INFINITY; 3];
    for _ in 0..200 {
        best[0] = best[0].min(time(&generated));
        best[1] = best[1].min(time(&written));
        best[2] = best[2].min(time(&styled));
    }
    println!(
        "paired minimum over 200 alternating rounds: generated {:.2} ns, hand-written {:.2} ns \
         (generated / hand-written = {:.3}), hand-written in the generated program's shape {:.2} ns",
        best[0],
        best[1],
        best[0] / best[1],
        best[2]
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = rhs
}
criterion_main!(benches);
