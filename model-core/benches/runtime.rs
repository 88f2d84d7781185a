//! A model derived at run time against the code `limb_model!` generates for the same
//! chain (issue 10's speed targets):
//!
//! - one right-hand-side evaluation, the runtime model's register machines against the
//!   generated code, paired (alternating rounds, the fastest of each kept, as in
//!   `rhs.rs`), for the paper's leg (explicit, N = 2) and a leg with a foot (N = 3,
//!   Cholesky); target: at most 3 times the generated code; the same for the state
//!   Jacobian (no target: what the fit's variational equations evaluate);
//! - loading and deriving the shipped 3-segment `leg-with-foot` file (read the TOML,
//!   derive, build the programs, translate); target: under 20 ms;
//! - a 20 s simulation of that leg at DOP853 rtol = atol = 1e-10 from
//!   theta = (20, 10, 0) deg at rest; target: under 10 ms.
//!
//! Run with `cargo bench -p model-core --bench runtime`.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::data::model_file::{shipped_model, ModelFile};
use model_core::integrate::Method;
use model_core::model::leg::{PaperLeg, PaperLegParams};
use model_core::model::runtime::RuntimeModel;
use model_core::simulate::{simulate, SimulationOptions};
use model_core::{limb_model, Dynamics};
use model_symbolic::ChainSpec;

limb_model! {
    /// The macro twin of the shipped `leg-with-foot` model file (`fixtures/models/`):
    /// the same declaration, parameters named as a model file names them.
    pub FootLeg {
        gravity: g;
        segment thigh { length: L1, mass: m1, com: C1, inertia: I1 }
        segment shank { length: L2, mass: m2, com: C2, inertia: I2 }
        segment foot { length: L3, mass: m3, com: C3, inertia_cm: I3 }
    }
}

fn values(pairs: &[(&str, f64)]) -> Vec<(String, f64)> {
    pairs.iter().map(|(n, v)| (n.to_string(), *v)).collect()
}

fn paper_leg() -> (PaperLeg, RuntimeModel) {
    let leg = PaperLeg::bulgarian();
    let p: &PaperLegParams = leg.params();
    let pairs = [
        ("g", p.g),
        ("L1", p.L1),
        ("m1", p.m1),
        ("C1", p.C1),
        ("I1", p.I1),
        ("L2", p.L2),
        ("m2", p.m2),
        ("C2", p.C2),
        ("I2", p.I2),
    ];
    let runtime = RuntimeModel::new(&ChainSpec::generic(2), &values(&pairs)).expect("runtime");
    (leg, runtime)
}

/// The shipped leg with a foot: read and derived at run time, and its macro twin.
fn foot_leg() -> (FootLeg, RuntimeModel) {
    let file = ModelFile::shipped("leg-with-foot").expect("the shipped file");
    let v = |name: &str| file.value(name).expect(name);
    let leg = FootLeg::new(FootLegParams {
        g: v("g"),
        L1: v("L1"),
        m1: v("m1"),
        C1: v("C1"),
        I1: v("I1"),
        L2: v("L2"),
        m2: v("m2"),
        C2: v("C2"),
        I2: v("I2"),
        L3: v("L3"),
        m3: v("m3"),
        C3: v("C3"),
        I3: v("I3"),
    });
    let runtime = RuntimeModel::new(&file.spec, &file.values).expect("runtime");
    (leg, runtime)
}

/// Rounds of 10^5 calls of each function, alternating, keeping each one's fastest
/// round (interference on a shared machine only ever adds time); ns per call.
fn paired_minimum(a: &dyn Fn() -> f64, b: &dyn Fn() -> f64) -> (f64, f64) {
    const CALLS: u32 = 100_000;
    let time = |f: &dyn Fn() -> f64| {
        let start = Instant::now();
        let mut acc = 0.0;
        for _ in 0..CALLS {
            acc += f();
        }
        black_box(acc);
        start.elapsed().as_secs_f64() * 1e9 / CALLS as f64
    };
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..200 {
        best.0 = best.0.min(time(a));
        best.1 = best.1.min(time(b));
    }
    best
}

/// What [`compare`] evaluates: the accelerations (N values) or the 2N x 2N state
/// Jacobian, which the fit's variational equations and a walker's stride Jacobian
/// evaluate at every stage.
#[derive(Clone, Copy)]
enum Evaluation {
    Accelerations,
    StateJacobian,
}

impl Evaluation {
    fn len(self, n: usize) -> usize {
        match self {
            Evaluation::Accelerations => n,
            Evaluation::StateJacobian => 4 * n * n,
        }
    }

    fn run(self, model: &dyn Dynamics, q: &[f64], w: &[f64], out: &mut [f64]) {
        match self {
            Evaluation::Accelerations => model.accelerations(q, w, out),
            Evaluation::StateJacobian => model.state_jacobian(q, w, out),
        }
    }
}

/// `what` of `generated` and `runtime` at one state, checked equal, then timed paired;
/// prints and returns runtime / generated.
fn compare(
    label: &str,
    what: Evaluation,
    generated: &dyn Dynamics,
    runtime: &dyn Dynamics,
    q: &[f64],
    w: &[f64],
) -> f64 {
    let len = what.len(q.len());
    let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
    what.run(generated, q, w, &mut a);
    what.run(runtime, q, w, &mut b);
    for i in 0..len {
        assert!(
            (a[i] - b[i]).abs() <= 1e-14 * a[i].abs().max(1.0),
            "{a:?} vs {b:?}"
        );
    }
    let g = std::cell::RefCell::new(vec![0.0; len]);
    let r = std::cell::RefCell::new(vec![0.0; len]);
    let (tg, tr) = paired_minimum(
        &|| {
            let mut out = g.borrow_mut();
            what.run(generated, black_box(q), black_box(w), &mut out);
            out[len - 1]
        },
        &|| {
            let mut out = r.borrow_mut();
            what.run(runtime, black_box(q), black_box(w), &mut out);
            out[len - 1]
        },
    );
    let target = match what {
        Evaluation::Accelerations => " (target <= 3)",
        Evaluation::StateJacobian => "",
    };
    println!(
        "{label}: paired minimum over 200 alternating rounds: generated {tg:.2} ns, runtime {tr:.2} ns, \
         runtime / generated = {:.3}{target}",
        tr / tg
    );
    tr / tg
}

fn runtime(c: &mut Criterion) {
    let (paper, paper_runtime) = paper_leg();
    let (foot, foot_runtime) = foot_leg();
    let q2 = [0.4363, 0.31];
    let w2 = [0.1, -1.3];
    let q3 = [0.4363, 0.31, -0.2];
    let w3 = [0.1, -1.3, 0.7];
    for (what, name) in [
        (Evaluation::Accelerations, "accelerations"),
        (Evaluation::StateJacobian, "state Jacobian"),
    ] {
        compare(
            &format!("paper leg (N = 2, explicit), {name}"),
            what,
            &paper,
            &paper_runtime,
            &q2,
            &w2,
        );
        compare(
            &format!("leg with a foot (N = 3, Cholesky), {name}"),
            what,
            &foot,
            &foot_runtime,
            &q3,
            &w3,
        );
    }

    // Load and derive: read the shipped file's TOML, derive, build the programs,
    // translate them; the fastest of 20.
    let text = shipped_model("leg-with-foot").expect("shipped").text;
    let load = || {
        let file = ModelFile::from_toml_str(text, "leg-with-foot.toml").expect("a model file");
        RuntimeModel::new(&file.spec, &file.values).expect("runtime")
    };
    let build = (0..20)
        .map(|_| {
            let start = Instant::now();
            black_box(load());
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min);
    println!(
        "loading and deriving the 3-segment leg-with-foot file: {build:.2} ms (fastest of 20; target < 20 ms)"
    );

    // A 20 s run at 1e-10: the fastest of 20.
    let method = Method::Dop853 {
        rtol: 1e-10,
        atol: 1e-10,
    };
    let options = SimulationOptions::default().with_method(method);
    let x0 = [20f64.to_radians(), 10f64.to_radians(), 0.0, 0.0, 0.0, 0.0];
    let run = simulate(&foot_runtime, &x0, 20.0, &options).expect("simulation");
    let generated_run = simulate(&foot, &x0, 20.0, &options).expect("simulation");
    let sim = (0..20)
        .map(|_| {
            let start = Instant::now();
            black_box(simulate(&foot_runtime, &x0, 20.0, &options).expect("simulation"));
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min);
    let sim_generated = (0..20)
        .map(|_| {
            let start = Instant::now();
            black_box(simulate(&foot, &x0, 20.0, &options).expect("simulation"));
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min);
    println!(
        "20 s of the 3-segment leg, DOP853 rtol = atol = 1e-10: runtime {sim:.2} ms, generated {sim_generated:.2} ms \
         (fastest of 20; target < 10 ms); {} rhs evaluations (generated: {}), energy drift {:.1e}",
        run.stats.rhs_evaluations, generated_run.stats.rhs_evaluations, run.energy.max_drift
    );

    let mut group = c.benchmark_group("runtime");
    let mut acc = [0.0; 3];
    group.bench_function("paper_leg_generated", |b| {
        b.iter(|| paper.accelerations(black_box(&q2), black_box(&w2), &mut acc[..2]))
    });
    group.bench_function("paper_leg_runtime", |b| {
        b.iter(|| paper_runtime.accelerations(black_box(&q2), black_box(&w2), &mut acc[..2]))
    });
    group.bench_function("foot_leg_generated", |b| {
        b.iter(|| foot.accelerations(black_box(&q3), black_box(&w3), &mut acc))
    });
    group.bench_function("foot_leg_runtime", |b| {
        b.iter(|| foot_runtime.accelerations(black_box(&q3), black_box(&w3), &mut acc))
    });
    group.bench_function("load_and_derive_foot_leg", |b| b.iter(load));
    group.sample_size(20);
    group.bench_function("simulate_foot_leg_20s_runtime", |b| {
        b.iter(|| simulate(&foot_runtime, black_box(&x0), 20.0, &options).expect("simulation"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = runtime
}
criterion_main!(benches);
