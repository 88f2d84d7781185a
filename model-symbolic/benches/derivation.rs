//! What `limb_model!` does at compile time, timed: derivation, lowering to straight-line
//! programs, and printing the equations, for the paper's leg and a five-segment chain.

use criterion::{criterion_group, criterion_main, Criterion};
use model_symbolic::{codegen, derive, equations, ChainSpec, Expr, InertiaReference, SegmentSpec, Symbol};

fn chain(n: usize) -> ChainSpec {
    let p = |s: String| Expr::sym(Symbol::param(&s));
    ChainSpec {
        name: format!("Chain{n}"),
        gravity: p("g".into()),
        segments: (1..=n)
            .map(|i| SegmentSpec {
                name: format!("s{i}"),
                length: p(format!("L{i}")),
                mass: p(format!("m{i}")),
                com: p(format!("C{i}")),
                inertia: p(format!("I{i}")),
                inertia_reference: InertiaReference::ProximalJoint,
            })
            .collect(),
    }
}

fn expansion(c: &mut Criterion) {
    for n in [2, 3, 5] {
        let spec = chain(n);
        c.bench_function(&format!("expand_{n}_segments"), |b| {
            b.iter(|| {
                let mech = derive(&spec);
                let program = codegen::build_program(&mech);
                let eqs = equations::printed_equations(&mech);
                (program.prelude.len(), eqs.len())
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = expansion
}
criterion_main!(benches);
