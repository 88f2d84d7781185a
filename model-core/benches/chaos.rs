//! The Lyapunov sweep of the paper's leg: 100 initial angles theta1 = theta2 from 5 to
//! 90 deg (omega1 = omega2 = 0.1 rad/s) x 1000 s each, in parallel on all cores with
//! rayon (target: under 10 s on 2 cores), and the pieces it is made of.
//!
//! Before timing, it prints the verdict on the paper's Figures 4 and 5 (Bulgarian leg,
//! paper inertia, theta1 = theta2 = 5 pi/100 and 5 pi/36 rad, omega = 0.1 rad/s,
//! lambda_max over 1000 s at DOP853 1e-10) and one wall-clock measurement of the full
//! sweep with its summary.
//!
//! Run with `cargo bench -p model-core --bench chaos`.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::analysis::chaos::{
    lyapunov_max, lyapunov_sweep, Classification, LyapunovOptions, SweepOptions,
};
use model_core::model::leg::PaperLeg;

const FIGURE4: [f64; 4] = [
    5.0 * std::f64::consts::PI / 100.0,
    5.0 * std::f64::consts::PI / 100.0,
    0.1,
    0.1,
];
const FIGURE5: [f64; 4] = [
    5.0 * std::f64::consts::PI / 36.0,
    5.0 * std::f64::consts::PI / 36.0,
    0.1,
    0.1,
];

fn full_sweep() -> SweepOptions {
    SweepOptions::over(5f64.to_radians(), 90f64.to_radians(), 100)
}

fn print_verdicts(leg: &PaperLeg) {
    let opts = LyapunovOptions::default();
    for (figure, x0) in [(4, FIGURE4), (5, FIGURE5)] {
        let r = lyapunov_max(leg, &x0, &opts).expect("lyapunov");
        println!(
            "Figure {figure}: lambda_max({} s) = {:.3e} /s, threshold {:.3e} /s -> {} \
             (lambda(t_end)/lambda(t_end/2) = {:.2}, ln growth {:.2}, energy drift {:.1e})",
            r.t_end_s,
            r.lyapunov_max_per_s,
            r.threshold_per_s,
            r.classification,
            r.convergence.half_time_ratio,
            r.convergence.log_growth,
            r.energy_drift
        );
    }
}

fn print_full_sweep(leg: &PaperLeg) {
    let sweep = full_sweep();
    let start = Instant::now();
    let r = lyapunov_sweep(leg, &sweep, |_, _| {}).expect("sweep");
    let wall = start.elapsed();
    let chaotic: Vec<f64> = r
        .sweep
        .iter()
        .filter(|row| row.classification == Classification::Chaotic)
        .map(|row| row.theta_rad.to_degrees())
        .collect();
    let regular_max = r
        .sweep
        .iter()
        .filter(|row| row.classification == Classification::Regular)
        .fold(0.0f64, |m, row| m.max(row.lyapunov_max_per_s));
    let drift = r
        .sweep
        .iter()
        .fold(0.0f64, |m, row| m.max(row.energy_drift));
    println!(
        "sweep of {} angles x {} s on {} threads ({:?}): {:.2?} wall, {} accepted steps; \
         threshold {:.3e} /s; largest regular exponent {:.3e} /s; chaotic at {:?} deg; \
         largest energy drift {:.1e}",
        r.sweep.len(),
        r.t_end_s,
        rayon::current_num_threads(),
        r.method,
        wall,
        r.stats.accepted_steps,
        r.threshold_per_s,
        regular_max,
        chaotic,
        drift
    );
}

fn chaos(c: &mut Criterion) {
    let leg = PaperLeg::bulgarian();
    print_verdicts(&leg);
    print_full_sweep(&leg);

    let mut group = c.benchmark_group("chaos");
    group.sample_size(10);
    let one = LyapunovOptions::default();
    group.bench_function("lyapunov_max figure 5, 1000 s, 1e-10", |b| {
        b.iter(|| lyapunov_max(&leg, black_box(&FIGURE5), &one).expect("lyapunov"))
    });
    let tenth = SweepOptions::over(5f64.to_radians(), 90f64.to_radians(), 10);
    group.bench_function("sweep 10 angles x 1000 s", |b| {
        b.iter(|| lyapunov_sweep(&leg, black_box(&tenth), |_, _| {}).expect("sweep"))
    });
    group.finish();
}

criterion_group!(benches, chaos);
criterion_main!(benches);
