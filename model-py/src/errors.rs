//! How failures cross into Python: every error is an instance of a class of
//! `limb._errors` (all derived from `limb.LimbError`), and no Rust panic unwinds into the
//! interpreter (`guard`, `released`).
//!
//! Classes by kind: bad input is `limb.InvalidArgument` (a `ValueError` too), naming the
//! argument and its range; a model file's mistake is `limb.ModelFileError` with its
//! path, line, column and key; a numerical failure is `limb.LimbError` itself.

use model_core::data::model_file::ModelFileError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// An error on the Rust side, classed as the Python exception it becomes. Built without
/// the GIL (inside `released`), raised with it.
#[derive(Debug)]
pub enum Failure {
    /// A bad argument: `InvalidArgument(ValueError)`.
    Argument(String),
    /// A model file that cannot be used: `ModelFileError`.
    ModelFile(Box<FileFailure>),
    /// The work failed (a solver, an integration): `LimbError`.
    Work(String),
    /// A Rust panic caught at the boundary: `LimbError`.
    Panic(String),
}

/// What `limb.ModelFileError` carries.
#[derive(Debug)]
pub struct FileFailure {
    /// The message the CLI prints (every mistake, `FILE:LINE:COL: message`).
    pub message: String,
    /// The file as given (None for a shipped model's name that is unknown).
    pub path: Option<String>,
    /// 1-based line of the first mistake.
    pub line: Option<usize>,
    /// 1-based column (characters) of the first mistake.
    pub column: Option<usize>,
    /// The TOML key on that line, when the line is `key = value`.
    pub key: Option<String>,
    /// Every mistake as (line, column, message).
    pub errors: Vec<(usize, usize, String)>,
}

/// The result of work done on the Rust side.
pub type Outcome<T> = Result<T, Failure>;

/// `Failure::Argument` naming `argument`.
pub fn argument(argument: &str, message: impl std::fmt::Display) -> Failure {
    Failure::Argument(format!("{argument}: {message}"))
}

/// The key a `key = value` line of `text` starts with (line 1-based).
fn key_on_line(text: Option<&str>, line: usize) -> Option<String> {
    let l = text?.lines().nth(line.checked_sub(1)?)?;
    let (key, _) = l.split_once('=')?;
    let key = key.trim();
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    bare.then(|| key.to_string())
}

/// A model file's error as `ModelFileError`; `text` is the file's text, for the key.
pub fn model_file(e: &ModelFileError, path: Option<&str>, text: Option<&str>) -> Failure {
    let errors: Vec<(usize, usize, String)> = e
        .errors()
        .iter()
        .map(|f| (f.at.line, f.at.column, f.message.clone()))
        .collect();
    let (line, column, key) = match (e, errors.first()) {
        (_, Some((l, c, _))) => (Some(*l), Some(*c), key_on_line(text, *l)),
        (ModelFileError::IsAWalker { at, .. }, None) => (Some(at.line), Some(at.column), None),
        _ => (None, None, None),
    };
    let path = match e {
        ModelFileError::Read { path, .. } => Some(path.clone()),
        ModelFileError::UnknownShipped { .. } => None,
        _ => path.map(str::to_string),
    };
    Failure::ModelFile(Box::new(FileFailure {
        message: e.to_string(),
        path,
        line,
        column,
        key,
        errors,
    }))
}

/// The class `name` of `limb._errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    Ok(py
        .import("limb._errors")?
        .getattr(name)?
        .cast_into::<PyType>()?)
}

impl Failure {
    /// The Python exception.
    pub fn into_pyerr(self, py: Python<'_>) -> PyErr {
        let raised = match self {
            Failure::Argument(m) => class(py, "InvalidArgument").map(|c| PyErr::from_type(c, m)),
            Failure::Work(m) => class(py, "LimbError").map(|c| PyErr::from_type(c, m)),
            Failure::Panic(m) => class(py, "LimbError").map(|c| {
                PyErr::from_type(c, format!("internal error (a Rust panic, caught): {m}"))
            }),
            Failure::ModelFile(f) => class(py, "ModelFileError").and_then(|c| {
                let value = c.call1((f.message, f.path, f.line, f.column, f.key, f.errors))?;
                Ok(PyErr::from_value(value))
            }),
        };
        raised.unwrap_or_else(|e| e)
    }
}

/// The text of a caught panic's payload.
fn panic_text(payload: Box<dyn std::any::Any + Send>) -> String {
    match payload.downcast::<String>() {
        Ok(s) => *s,
        Err(p) => p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .unwrap_or_else(|| "a panic without a message".to_string()),
    }
}

/// Runs `f` with a panic caught and turned into `Failure::Panic`.
pub fn no_panic<T>(f: impl FnOnce() -> Outcome<T>) -> Outcome<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| Err(Failure::Panic(panic_text(p))))
}

/// Runs `f` with the GIL released (other Python threads run meanwhile) and any panic
/// caught, then raises its failure as the Python exception.
pub fn released<T: Send>(py: Python<'_>, f: impl FnOnce() -> Outcome<T> + Send) -> PyResult<T> {
    py.detach(|| no_panic(f)).map_err(|e| e.into_pyerr(py))
}

/// Runs `f` holding the GIL (short work, or work that builds Python objects) with any
/// panic caught.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Outcome<T>) -> PyResult<T> {
    no_panic(f).map_err(|e| e.into_pyerr(py))
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Argument(m) | Failure::Work(m) | Failure::Panic(m) => f.write_str(m),
            Failure::ModelFile(file) => f.write_str(&file.message),
        }
    }
}
