//! Speed of the asymmetry analysis of the treadmill C3D trial: reading the file and the
//! three phase measures over its 10 strides (target: under 100 ms).

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::analysis::asymmetry::{analyse, AsymmetryOptions, MeasuredGait};
use model_core::data::c3d::C3d;

fn c3d(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/treadmill_walking.c3d"
    );
    let bytes = std::fs::read(path).expect("the fixture");
    c.bench_function("asymmetry_of_treadmill_c3d", |b| {
        b.iter(|| {
            let file = C3d::from_bytes(&bytes).unwrap();
            analyse(
                &MeasuredGait::from_c3d(&file).unwrap(),
                &AsymmetryOptions::default(),
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, c3d);
criterion_main!(benches);
