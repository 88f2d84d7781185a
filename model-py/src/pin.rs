//! `Core.check`: whether a model file still derives the pinned equations and values
//! (`limb check --against PINNED.json`), the diff as data: each changed equation's
//! removed and added terms, each changed value old -> new, what was added or removed.

use crate::convert::to_py;
use crate::errors::{argument, released, Outcome};
use crate::model::Core;
use model_symbolic::pinned::{diff, Pinned, PinnedDiff};
use pyo3::prelude::*;
use serde_json::{json, Value};

fn diff_json(d: &PinnedDiff) -> Value {
    json!({
        "unchanged": d.is_empty(),
        "summary": if d.is_empty() { String::new() } else { d.summary() },
        "text": if d.is_empty() { String::new() } else { d.render() },
        "changes": {
            "renamed": d.renamed.as_ref().map(|(a, b)| [a, b]),
            "parameters_changed": d.parameters_changed.iter().map(|c| json!({
                "name": c.name, "old": c.old, "new": c.new, "unit": c.unit, "used_in": c.used_in,
            })).collect::<Vec<_>>(),
            "parameters_added": d.parameters_added,
            "parameters_removed": d.parameters_removed,
            "equations_changed": d.equations_changed.iter().map(|c| json!({
                "name": c.name, "group": c.group, "removed": c.removed, "added": c.added,
                "texts": c.texts.as_ref().map(|(a, b)| [a, b]),
            })).collect::<Vec<_>>(),
            "equations_added": d.equations_added,
            "equations_removed": d.equations_removed,
        },
    })
}

fn check_text(core: &Core, pinned: &str) -> Outcome<Value> {
    let pinned = Pinned::from_json(pinned).map_err(|e| argument("pin", e))?;
    let current = core.pinned()?;
    Ok(diff_json(&diff(&pinned, &current)))
}

#[pymethods]
impl Core {
    /// The diff of this model against the pinned JSON text `pinned`.
    fn check<'py>(&self, py: Python<'py>, pinned: String) -> PyResult<Bound<'py, PyAny>> {
        let value = released(py, || check_text(self, &pinned))?;
        to_py(py, &value)
    }
}
