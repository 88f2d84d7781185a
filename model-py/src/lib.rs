//! `limb._limb`: the compiled half of the `limb` Python package (PyO3, rust-numpy). The
//! Python half (`python/limb/`) gives the documented API and the result classes; this
//! module does the work with the library calls the CLI makes, so the numbers are the
//! CLI's. Every call catches panics (`errors`), and long ones release the GIL.

// PyO3's `multiple-pymethods` registers methods through `inventory`, whose macro tests
// `target_os = "qnx"`, a name this toolchain's cfg check does not know.
#![allow(unexpected_cfgs)]

mod chain;
mod control;
mod convert;
mod errors;
mod fit;
mod model;
mod pin;
mod run;
mod walk;

use pyo3::prelude::*;

/// Panics inside the boundary, with the GIL released (`released`) or held (`guard`),
/// so that the tests can see a panic become `limb.LimbError`. Only with the
/// `test-hooks` feature, which scripts/test-python builds.
#[cfg(feature = "test-hooks")]
#[pyfunction]
fn _test_panic(py: Python<'_>, released: bool) -> PyResult<()> {
    let boom = || -> errors::Outcome<()> { panic!("a panic forced by the test hook") };
    if released {
        errors::released(py, boom)
    } else {
        errors::guard(py, boom)
    }
}

/// The compiled module.
#[pymodule]
fn _limb(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Core>()?;
    m.add_function(wrap_pyfunction!(walk::walk, m)?)?;
    m.add_function(wrap_pyfunction!(walk::walk_sweep, m)?)?;
    m.add("TEST_HOOKS", cfg!(feature = "test-hooks"))?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(_test_panic, m)?)?;
    Ok(())
}
