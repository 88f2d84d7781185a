//! Whole runs: the paper's Figure 5 case (Bulgarian leg, paper inertia, theta1 = theta2
//! = 5 pi/36 rad, omega1 = omega2 = 0.1 rad/s, 20 s) with DOP853 at rtol = atol = 1e-10,
//! as a bare integration and as a full simulation (events, energy, samples); and the
//! throughput of many independent trajectories on all cores with rayon.
//!
//! Run with `cargo bench -p model-core --bench simulate`. The number of right-hand-side
//! evaluations of each case is printed before it is timed.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use model_core::integrate::{integrate, Method, Options};
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate, KneePolicy, SimulationOptions};
use model_core::FirstOrder;
use rayon::prelude::*;

const FIGURE5: [f64; 4] = [
    5.0 * std::f64::consts::PI / 36.0,
    5.0 * std::f64::consts::PI / 36.0,
    0.1,
    0.1,
];
const T_END: f64 = 20.0;
const METHOD: Method = Method::Dop853 {
    rtol: 1e-10,
    atol: 1e-10,
};

fn figure5(c: &mut Criterion) {
    let leg = PaperLeg::bulgarian();
    let system = FirstOrder(&leg);
    let bare = integrate(
        &system,
        METHOD,
        0.0,
        &FIGURE5,
        T_END,
        &Options::default(),
        (),
    )
    .expect("integration");
    let opts = SimulationOptions::default().with_method(METHOD);
    let full = simulate(&leg, &FIGURE5, T_END, &opts).expect("simulation");
    let sampled =
        simulate(&leg, &FIGURE5, T_END, &opts.clone().sample_every(0.01)).expect("simulation");
    let locked = simulate(
        &leg,
        &FIGURE5,
        T_END,
        &opts.clone().with_knee(KneePolicy::Lock),
    )
    .expect("simulation");
    println!(
        "Figure 5, DOP853 rtol = atol = 1e-10, 20 s: bare integration {} rhs evaluations, {} accepted + {} rejected steps; \
         simulation (events, energy) {} rhs evaluations; with samples every 10 ms {}; knee lock {} ({} phases)",
        bare.stats.rhs_evaluations,
        bare.stats.accepted_steps,
        bare.stats.rejected_steps,
        full.stats.rhs_evaluations,
        sampled.stats.rhs_evaluations,
        locked.stats.rhs_evaluations,
        locked.phases,
    );

    // The three cases in turn, round after round, so that a burst of outside load hits
    // all of them alike; the fastest round of each.
    let cases: [&dyn Fn() -> usize; 3] = [
        &|| {
            integrate(
                &system,
                METHOD,
                0.0,
                black_box(&FIGURE5),
                T_END,
                &Options::default(),
                (),
            )
            .map_or(0, |o| o.stats.rhs_evaluations as usize)
        },
        &|| simulate(&leg, black_box(&FIGURE5), T_END, &opts).map_or(0, |r| r.turning_points.len()),
        &|| {
            simulate(
                &leg,
                black_box(&FIGURE5),
                T_END,
                &opts.clone().with_knee(KneePolicy::Lock),
            )
            .map_or(0, |r| r.locks.len())
        },
    ];
    let mut best = [f64::INFINITY; 3];
    for _ in 0..300 {
        for (case, best) in cases.iter().zip(best.iter_mut()) {
            let start = Instant::now();
            black_box(case());
            *best = best.min(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    println!(
        "fastest of 300 interleaved rounds: bare integration {:.3} ms, simulation {:.3} ms \
         ({:.3} x bare), knee lock {:.3} ms",
        best[0],
        best[1],
        best[1] / best[0],
        best[2],
    );

    let mut group = c.benchmark_group("figure5_dop853_1e-10_20s");
    // The first two are the interleaved cases above (each run checked there).
    group.bench_function("bare_integration", |b| b.iter(cases[0]));
    group.bench_function("simulation_events_energy", |b| b.iter(cases[1]));
    let sampled_opts = opts.clone().sample_every(0.01);
    group.bench_function("simulation_sampled_10ms", |b| {
        b.iter(|| {
            simulate(&leg, black_box(&FIGURE5), T_END, &sampled_opts)
                .expect("simulation")
                .turning_points
                .len()
        })
    });
    group.bench_function("simulation_knee_lock", |b| b.iter(cases[2]));
    group.finish();
}

/// `n` initial states from 5 to 30 deg with the shank 0.8 times the thigh and small
/// velocities: a sweep such as a fit's multiple starts would run.
fn sweep(n: usize) -> Vec<[f64; 4]> {
    (0..n)
        .map(|i| {
            let th = (5.0 + 25.0 * i as f64 / (n - 1) as f64).to_radians();
            [th, 0.8 * th, 0.1, 0.1]
        })
        .collect()
}

fn throughput(c: &mut Criterion) {
    let leg = PaperLeg::bulgarian();
    let opts = SimulationOptions::default().with_method(METHOD);
    let starts = sweep(64);
    println!(
        "throughput: {} trajectories of 20 s each, DOP853 1e-10, on {} rayon threads",
        starts.len(),
        rayon::current_num_threads()
    );
    let batch = |parallel: bool| {
        (0..5)
            .map(|_| {
                let start = Instant::now();
                let run = |x0: &[f64; 4]| {
                    simulate(&leg, x0, T_END, &opts).map_or(0, |r| r.stats.rhs_evaluations)
                };
                let total: u64 = if parallel {
                    starts.par_iter().map(run).sum()
                } else {
                    starts.iter().map(run).sum()
                };
                black_box(total);
                start.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (one, all) = (batch(false), batch(true));
    println!(
        "fastest of 5 batches: one core {:.0} trajectories/s, all cores {:.0} trajectories/s \
         (speed-up {:.2} on {} threads)",
        starts.len() as f64 / one,
        starts.len() as f64 / all,
        one / all,
        rayon::current_num_threads()
    );
    let mut group = c.benchmark_group("trajectories_20s");
    group.throughput(Throughput::Elements(starts.len() as u64));
    group.sample_size(10);
    group.bench_function("one_core", |b| {
        b.iter(|| {
            starts
                .iter()
                .map(|x0| {
                    simulate(&leg, x0, T_END, &opts)
                        .expect("simulation")
                        .stats
                        .rhs_evaluations
                })
                .sum::<u64>()
        })
    });
    group.bench_function("all_cores_rayon", |b| {
        b.iter(|| {
            starts
                .par_iter()
                .map(|x0| {
                    simulate(&leg, x0, T_END, &opts)
                        .expect("simulation")
                        .stats
                        .rhs_evaluations
                })
                .sum::<u64>()
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(4));
    targets = figure5, throughput
}
criterion_main!(benches);
