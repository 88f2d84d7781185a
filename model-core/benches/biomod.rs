//! Reading and deriving a 6-segment `.bioMod` (issue 25's speed target: under 20 ms):
//! the file's text read as a chain (`data::biomod::read`), checked as a model file
//! (`ModelFile::from_biomod_str`, through the TOML text of its numbers) and derived
//! into the runtime model (`RuntimeModel::new`: derive, build the programs, translate
//! them), the work `--model FILE.bioMod` does before a command runs.
//!
//! The chain is this bench's own: six segments about x, centres of mass off the axis,
//! products of inertia, `rangesQ` in multiples of pi, meshes and a tip marker, in the
//! style of bioptim's planar examples.
//!
//! Run with `cargo bench -p model-core --bench biomod`. The lines printed first are the
//! fastest of 20 loads, in this thread's CPU time (which other processes on a shared
//! machine do not inflate) and in wall time, by stage; criterion's groups follow.
//! Nothing here asserts on time.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use model_core::data::biomod;
use model_core::data::model_file::ModelFile;
use model_core::model::runtime::RuntimeModel;
use model_symbolic::compile::build_programs;
use model_symbolic::derive;

/// A 6-segment chain about x as a `.bioMod` (version 4), hanging along -z.
fn six_segment_biomod() -> String {
    let mut s =
        String::from("version 4\ngravity 0 0 -9.81\n// six links, numbers of this bench's own\n");
    let lengths = [0.45, 0.41, 0.36, 0.30, 0.24, 0.18];
    for (i, length) in lengths.iter().enumerate() {
        let k = i as f64;
        let mass = 6.0 - 0.8 * k;
        let _ = writeln!(s, "segment link{i}");
        if i > 0 {
            let _ = writeln!(s, "    parent link{}", i - 1);
            let _ = writeln!(s, "    rtinmatrix 0");
            let _ = writeln!(s, "    rt 0 0 0 xyz 0 0 {:?}", -lengths[i - 1]);
        }
        let _ = writeln!(s, "    rotations x");
        let _ = writeln!(s, "    rangesQ -{}*pi/4 {}*pi/4", 1 + i % 3, 2 + i % 2);
        let _ = writeln!(s, "    mass {mass:?}");
        let _ = writeln!(
            s,
            "    com {:?} {:?} {:?}",
            0.002 * k,
            0.01 - 0.004 * k,
            -0.43 * length
        );
        let (d, p) = (0.02 * mass * length, 0.0003 * (k + 1.0));
        let _ = writeln!(s, "    inertia");
        let _ = writeln!(s, "        {d:?} {p:?} 0");
        let _ = writeln!(s, "        {p:?} {:?} {:?}", 0.9 * d, -p);
        let _ = writeln!(s, "        0 {:?} {:?}", -p, 0.2 * d);
        let _ = writeln!(s, "    mesh 0 0 0\n    mesh 0 0 {:?}", -length);
        let _ = writeln!(s, "endsegment\n");
    }
    let _ = writeln!(
        s,
        "marker link5_tip\n    parent link5\n    position 0 0 {:?}\nendmarker",
        -lengths[5]
    );
    s
}

/// This thread's CPU time (ms): time it ran, whatever else the machine runs.
fn thread_cpu_ms() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as f64 * 1e3 + t.tv_nsec as f64 * 1e-6
}

fn biomod_bench(c: &mut Criterion) {
    let text = six_segment_biomod();
    let load = || {
        let file = ModelFile::from_biomod_str(&text, "six.bioMod").expect("a bioMod model");
        RuntimeModel::new(&file.spec, &file.values).expect("runtime")
    };
    assert_eq!(load().segment_names().len(), 6);
    // The fastest of 20 calls of `f` on `clock` (ms): wall or this thread's CPU time.
    let fastest_on = |clock: &dyn Fn() -> f64, f: &dyn Fn()| {
        (0..20)
            .map(|_| {
                let start = clock();
                f();
                clock() - start
            })
            .fold(f64::INFINITY, f64::min)
    };
    let wall_start = Instant::now();
    let wall_ms = || wall_start.elapsed().as_secs_f64() * 1e3;
    let fastest = |f: &dyn Fn()| fastest_on(&wall_ms, f);
    let fastest_cpu = |f: &dyn Fn()| fastest_on(&thread_cpu_ms, f);
    let read = fastest(&|| {
        black_box(biomod::read(black_box(&text), "six.bioMod").expect("reads"));
    });
    let checked = fastest(&|| {
        black_box(ModelFile::from_biomod_str(black_box(&text), "six.bioMod").expect("a model"));
    });
    let whole = fastest(&|| {
        black_box(load());
    });
    // Where the time goes: the symbolic derivation, and its straight-line programs.
    let file = ModelFile::from_biomod_str(&text, "six.bioMod").expect("a model");
    let derived = fastest(&|| {
        black_box(derive(black_box(&file.spec)));
    });
    let mechanics = derive(&file.spec);
    let programs = fastest(&|| {
        black_box(build_programs(black_box(&mechanics)));
    });
    let whole_cpu = fastest_cpu(&|| {
        black_box(load());
    });
    println!(
        "6-segment .bioMod, read and derived: {whole_cpu:.2} ms of this thread's CPU time \
         (fastest of 20; what a machine shared with other processes does not inflate)"
    );
    println!(
        "6-segment .bioMod: read {read:.3} ms, read + checked as a model file {checked:.3} ms, \
         read + derived into the runtime model {whole:.2} ms (fastest of 20; target < 20 ms); \
         of which the derivation alone {derived:.2} ms, its programs {programs:.2} ms"
    );

    let mut group = c.benchmark_group("biomod");
    group.bench_function("read_6_segments", |b| {
        b.iter(|| biomod::read(black_box(&text), "six.bioMod").expect("reads"))
    });
    group.sample_size(20);
    group.bench_function("read_and_derive_6_segments", |b| b.iter(load));
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = biomod_bench
}
criterion_main!(benches);
