//! What `limb_model!` does at compile time, timed: derivation, lowering to straight-line
//! programs, and printing the equations, for the paper's leg and a five-segment chain.

use criterion::{criterion_group, criterion_main, Criterion};
use model_symbolic::{compile, derive, equations, ChainSpec};

fn expansion(c: &mut Criterion) {
    for n in [2, 3, 5] {
        let spec = ChainSpec::generic(n);
        c.bench_function(&format!("expand_{n}_segments"), |b| {
            b.iter(|| {
                let mech = derive(&spec);
                let program = compile::build_programs(&mech);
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
