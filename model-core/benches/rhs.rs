//! One evaluation of the paper leg's right-hand side: the code `limb_model!` generates
//! against the same equations written by hand (paper Eq. 28-31), so that the generated
//! code can be held to within 5 % of the hand-written one.
//!
//! Run with `cargo bench -p model-core --bench rhs`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::model::leg::{PaperLeg, PaperLegParams};
use model_core::{FirstOrder, OdeSystem};

/// The paper's leg written by hand from the Euler-Lagrange equations (Eq. 28-29, solved
/// for the accelerations as in Eq. 30-31):
///
/// ```text
/// a   = I1 + m2 L1^2,   b = m2 L1 C2,   d = I2,
/// k1  = g (m1 C1 + m2 L1),   k2 = g m2 C2,
/// c, s = cos, sin (theta1 - theta2),
/// f1  = -b s w2^2 - k1 sin theta1,
/// f2  =  b s w1^2 - k2 sin theta2,
/// det = a d - b^2 c^2,
/// theta1'' = (d f1 - b c f2) / det,   theta2'' = (a f2 - b c f1) / det.
/// ```
///
/// Three transcendental evaluations per call (sin theta1, sin theta2 and one sin_cos of
/// the difference), the constants folded once at construction, like the generated
/// model's prelude.
struct HandLeg {
    a: f64,
    b: f64,
    d: f64,
    k1: f64,
    k2: f64,
}

impl HandLeg {
    fn new(p: &PaperLegParams) -> Self {
        HandLeg {
            a: p.I1 + p.m2 * p.L1 * p.L1,
            b: p.m2 * p.L1 * p.C2,
            d: p.I2,
            k1: p.g * (p.m1 * p.C1 + p.m2 * p.L1),
            k2: p.g * p.m2 * p.C2,
        }
    }

    #[inline]
    fn accelerations(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
        let (s, c) = (q[0] - q[1]).sin_cos();
        let bs = self.b * s;
        let bc = self.b * c;
        let f1 = -bs * w[1] * w[1] - self.k1 * q[0].sin();
        let f2 = bs * w[0] * w[0] - self.k2 * q[1].sin();
        let inv = 1.0 / (self.a * self.d - bc * bc);
        [(self.d * f1 - bc * f2) * inv, (self.a * f2 - bc * f1) * inv]
    }

    /// The same formulas in the shape of the generated straight-line program (printed
    /// with `model_symbolic::compile::build_programs`): sin and cos of theta1 - theta2 as
    /// two calls, the explicit accelerations expanded into 5 and 7 terms each divided by
    /// the determinant (12 divisions), and like terms left apart (a coefficient such as
    /// d k1 appears as two prelude constants, split here 1:3 so that the compiler cannot
    /// merge them). A diagnostic: if it runs as fast as the generated code, the gap to
    /// the hand-written code comes from the program's shape, not from how it is compiled.
    #[inline]
    fn accelerations_generated_shape(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
        let (a, b, d, k1, k2) = (self.a, self.b, self.d, self.k1, self.k2);
        let dq = q[0] - q[1];
        let c = dq.cos();
        let det = a * d - b * b * (c * c);
        let s1 = q[0].sin();
        let t9 = (0.25 * d * k1 * s1) / det;
        let t11 = (0.75 * d * k1 * s1) / det;
        let s2 = q[1].sin();
        let t15 = (b * k2 * c * s2) / det;
        let s = dq.sin();
        let w2 = w[1] * w[1];
        let t21 = (d * b * s * w2) / det;
        let w1 = w[0] * w[0];
        let bcs = b * b * c * s;
        let t27 = (bcs * w1) / det;
        let acc1 = -t9 - t11 + t15 - t21 - t27;
        let t34 = (0.25 * a * k2 * s2) / det;
        let t36 = (0.75 * a * k2 * s2) / det;
        let t39 = (0.25 * b * k1 * c * s1) / det;
        let t42 = (0.75 * b * k1 * c * s1) / det;
        let t45 = (0.25 * a * b * s * w1) / det;
        let t48 = (0.75 * a * b * s * w1) / det;
        let t50 = (bcs * w2) / det;
        let acc2 = -t34 - t36 + t39 + t42 + t45 + t48 + t50;
        [acc1, acc2]
    }
}

impl OdeSystem for HandLeg {
    fn dim(&self) -> usize {
        4
    }
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let acc = self.accelerations(&[x[0], x[1]], &[x[2], x[3]]);
        dx[0] = x[2];
        dx[1] = x[3];
        dx[2] = acc[0];
        dx[3] = acc[1];
    }
}

fn leg() -> PaperLeg {
    let chain = PopulationTable::embedded_chain("bulgarian", InertiaConvention::Paper)
        .expect("Table 1 has the Bulgarian population");
    PaperLeg::from_chain(&chain).expect("leg")
}

fn rhs(c: &mut Criterion) {
    let leg = leg();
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
