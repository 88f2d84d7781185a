//! Every mistake in a `limb_model!` declaration is a compile error at the offending
//! token, saying what is allowed (the expected messages are in `tests/ui/*.stderr`).

use std::path::PathBuf;

#[test]
fn declaration_errors() {
    let cases = || {
        let t = trybuild::TestCases::new();
        t.compile_fail("ui/*.rs");
        // The cases run when `t` is dropped, here.
    };
    if std::panic::catch_unwind(cases).is_ok() {
        return;
    }
    // Seen on the 2-core machine (2026-12-24), in 3 of 5 fresh clones: the first
    // `rustc -` probe of trybuild's own cargo read stray compiler output as its source
    // and failed, and cargo cached that failure in the copy's target directory, so
    // every later run failed the same way. The copy is rebuilt from nothing and the
    // cases run once more; a real mismatch fails again, with trybuild's report.
    let copy = trybuild_target();
    eprintln!(
        "compile_fail: retrying once from an empty {}",
        copy.display()
    );
    let _ = std::fs::remove_dir_all(&copy);
    cases();
}

/// Where trybuild builds its copy: `target/tests/trybuild` of the workspace (or of
/// `CARGO_TARGET_DIR`).
fn trybuild_target() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("tests").join("trybuild")
}
