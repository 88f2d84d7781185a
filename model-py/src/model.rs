//! `limb._limb.Core`: one limb model (a shipped model, a model file, a population of
//! Table 1 or an individual from a body-segment table), built once and run by every
//! call, with the same library calls and the same models as the CLI: the compiled
//! `PaperLeg` / `DrivenLeg` for a population or an individual, the run-time model of
//! `model_core::model::runtime` for a model file. So its numbers are the CLI's to the
//! last bit.

use crate::errors::{argument, guard, model_file, released, Failure, Outcome};
use model_core::data::bsp::{individual_chain, BspTable, Individual};
use model_core::data::model_file::ModelFile;
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::model::leg::PaperLeg;
use model_core::model::runtime::RuntimeModel;
use model_core::{ChainParameters, Dynamics, SegmentParameters};
use model_symbolic::pinned::Pinned;
use model_symbolic::{Expr, InertiaReference};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// Where a model came from: what a pickle carries, and what rebuilds it.
#[derive(Clone, Debug)]
pub enum Source {
    /// A shipped model, by name.
    Shipped(String),
    /// A model file: the path as given and the file's text (a pickle carries the text,
    /// so a worker needs no copy of the file).
    File { origin: String, text: String },
    /// A population of the embedded Table 1 under an inertia convention.
    Population { name: String, inertia: String },
    /// An individual: body height (m), mass (kg), sex, table, inertia convention.
    Individual {
        height: f64,
        mass: f64,
        sex: String,
        bsp: String,
        inertia: String,
    },
}

/// The model that runs.
pub enum Built {
    /// A model file (or shipped model), derived at run time.
    File {
        file: Box<ModelFile>,
        runtime: Box<RuntimeModel>,
    },
    /// The paper's two-segment leg with the chain of a population or an individual.
    Chain {
        chain: ChainParameters,
        leg: Box<PaperLeg>,
    },
}

/// A limb model, ready to run. Immutable: threads share it.
#[pyclass(module = "limb._limb", frozen)]
pub struct Core {
    pub source: Source,
    pub built: Built,
    /// The label the CLI's JSON gives the model (`population`): the model file's name,
    /// the population's, or `individual`.
    pub label: String,
    /// The inertia convention the CLI reports (`as in the model file` for a file).
    pub inertia: String,
    /// The names a run's output carries, made once (a call's boundary cost is what
    /// `model-py/bench/speed.py` measures).
    pub run_names: RunNames,
}

/// The joints of a run's `torque` and `work` (empty without joint elements) and the
/// CLI's CSV column names.
#[derive(Default)]
pub struct RunNames {
    pub joints: Vec<String>,
    pub columns: Vec<String>,
}

/// What `limb` reports as a model file's inertia convention (the CLI's words).
pub const MODEL_FILE_INERTIA: &str = "as in the model file";

fn is_path(arg: &str) -> bool {
    arg.ends_with(".toml") || arg.contains(['/', '\\'])
}

fn convention(inertia: &str) -> Outcome<InertiaConvention> {
    inertia
        .parse::<InertiaConvention>()
        .map_err(|e| argument("inertia", format!("{e} (allowed: paper, rigid)")))
}

impl Core {
    /// Builds the model `source` names.
    pub fn build(source: Source) -> Outcome<Core> {
        match &source {
            Source::Shipped(name) => {
                let file = ModelFile::shipped(name).map_err(|e| model_file(&e, None, None))?;
                Self::from_file(source.clone(), file)
            }
            Source::File { origin, text } => {
                let file = ModelFile::from_toml_str(text, origin)
                    .map_err(|e| model_file(&e, Some(origin), Some(text)))?;
                Self::from_file(source.clone(), file)
            }
            Source::Population { name, inertia } => {
                let conv = convention(inertia)?;
                let table =
                    PopulationTable::embedded().map_err(|e| Failure::Work(e.to_string()))?;
                let population = table.get(name).map_err(|e| argument("population", e))?;
                let chain = population.chain_parameters(conv);
                Self::from_chain(source.clone(), chain, name.clone(), conv)
            }
            Source::Individual {
                height,
                mass,
                sex,
                bsp,
                inertia,
            } => {
                let conv = convention(inertia)?;
                let sex_value = sex.parse().map_err(|e| argument("sex", e))?;
                let individual =
                    Individual::new(*height, *mass, sex_value).map_err(|e| match &e {
                        model_core::data::bsp::BspError::OutOfRange { field, .. } => {
                            argument(field, &e)
                        }
                        _ => Failure::Argument(e.to_string()),
                    })?;
                let table: BspTable = bsp.parse().map_err(|e| argument("bsp", format!("{e}")))?;
                let chain = individual_chain(&individual, table, conv)
                    .map_err(|e| argument("inertia", e))?;
                Self::from_chain(source.clone(), chain, "individual".into(), conv)
            }
        }
    }

    fn from_file(source: Source, file: ModelFile) -> Outcome<Core> {
        let origin = match &source {
            Source::File { origin, .. } => origin.clone(),
            Source::Shipped(name) => format!("shipped model {name}"),
            _ => String::new(),
        };
        let runtime = RuntimeModel::new(&file.spec, &file.values)
            .map_err(|e| Failure::Argument(format!("model `{}` ({origin}): {e}", file.name)))?;
        Ok(Core {
            source,
            label: file.name.clone(),
            inertia: MODEL_FILE_INERTIA.to_string(),
            built: Built::File {
                file: Box::new(file),
                runtime: Box::new(runtime),
            },
            run_names: RunNames::default(),
        }
        .with_run_names())
    }

    fn from_chain(
        source: Source,
        chain: ChainParameters,
        label: String,
        conv: InertiaConvention,
    ) -> Outcome<Core> {
        let leg = PaperLeg::from_chain(&chain).map_err(|e| Failure::Argument(e.to_string()))?;
        Ok(Core {
            source,
            label,
            inertia: conv.as_str().to_string(),
            built: Built::Chain {
                chain,
                leg: Box::new(leg),
            },
            run_names: RunNames::default(),
        }
        .with_run_names())
    }

    /// Where the model came from, for messages (the CLI's words).
    pub fn origin(&self) -> String {
        match &self.source {
            Source::Shipped(name) => format!("shipped model {name}"),
            Source::File { origin, .. } => origin.clone(),
            Source::Population { name, .. } => format!("population {name}"),
            Source::Individual { .. } => "individual".to_string(),
        }
    }

    /// Number of segments N.
    pub fn dof(&self) -> usize {
        match &self.built {
            Built::File { runtime, .. } => runtime.dof(),
            Built::Chain { leg, .. } => leg.dof(),
        }
    }

    /// The chain in SI, inertia about the proximal joint (Steiner for a moment given
    /// about the centre of mass: I = I_cm + m C^2).
    pub fn chain(&self) -> Outcome<ChainParameters> {
        match &self.built {
            Built::Chain { chain, .. } => Ok(chain.clone()),
            Built::File { file, .. } => {
                let value = |e: &Expr| -> Outcome<f64> {
                    if let Some(n) = e.as_num() {
                        return Ok(n.to_f64());
                    }
                    let name = e.as_sym().map(|s| s.name.to_string()).unwrap_or_default();
                    file.value(&name).ok_or_else(|| {
                        Failure::Work(format!("the parameter `{name}` has no value"))
                    })
                };
                let segments = file
                    .spec
                    .segments
                    .iter()
                    .map(|s| {
                        let (mass, com) = (value(&s.mass)?, value(&s.com)?);
                        let offset = value(&s.com_offset)?;
                        let inertia = value(&s.inertia)?;
                        Ok(SegmentParameters {
                            name: s.name.clone(),
                            length: value(&s.length)?,
                            mass,
                            com,
                            inertia: match s.inertia_reference {
                                InertiaReference::ProximalJoint => inertia,
                                // Steiner with the centre of mass at distance
                                // sqrt(C^2 + D^2) from the joint (docs/formats.md).
                                InertiaReference::CentreOfMass => {
                                    inertia + mass * (com * com + offset * offset)
                                }
                            },
                        })
                    })
                    .collect::<Outcome<Vec<_>>>()?;
                Ok(ChainParameters {
                    gravity: value(&file.spec.gravity)?,
                    segments,
                })
            }
        }
    }

    /// The pinned form of a model file's equations (`limb equations --model FILE
    /// --format json`).
    pub fn pinned(&self) -> Outcome<Pinned> {
        match &self.built {
            Built::File { file, .. } => Ok(Pinned::new(
                &file.name,
                &model_symbolic::derive(&file.spec),
                &file.values,
            )),
            Built::Chain { .. } => Err(Failure::Argument(format!(
                "pin() and check() are for a model file or shipped model; `{}` ({}) is the paper's compiled leg, whose equations `limb equations` prints",
                self.label,
                self.origin()
            ))),
        }
    }
}

#[pymethods]
impl Core {
    /// A shipped model by name, or a model file by path (ending in `.toml` or holding a
    /// path separator), as `--model` takes it.
    #[staticmethod]
    fn load(py: Python<'_>, model: &str) -> PyResult<Core> {
        let source = if is_path(model) {
            let text = std::fs::read_to_string(model).map_err(|e| {
                Failure::ModelFile(Box::new(crate::errors::FileFailure {
                    message: format!("{model}: cannot read the model file: {e}"),
                    path: Some(model.to_string()),
                    line: None,
                    column: None,
                    key: None,
                    errors: Vec::new(),
                }))
                .into_pyerr(py)
            })?;
            Source::File {
                origin: model.to_string(),
                text,
            }
        } else {
            Source::Shipped(model.to_string())
        };
        released(py, || Core::build(source))
    }

    /// A model file's text, `origin` naming it in messages (what a pickle rebuilds).
    #[staticmethod]
    fn from_text(py: Python<'_>, text: String, origin: String) -> PyResult<Core> {
        released(py, || Core::build(Source::File { origin, text }))
    }

    /// The paper's leg of a population of Table 1.
    #[staticmethod]
    fn population(py: Python<'_>, name: String, inertia: String) -> PyResult<Core> {
        guard(py, || Core::build(Source::Population { name, inertia }))
    }

    /// The paper's leg of an individual: height (m), mass (kg), sex, body-segment table.
    #[staticmethod]
    fn individual(
        py: Python<'_>,
        height: f64,
        mass: f64,
        sex: String,
        bsp: String,
        inertia: String,
    ) -> PyResult<Core> {
        guard(py, || {
            Core::build(Source::Individual {
                height,
                mass,
                sex,
                bsp,
                inertia,
            })
        })
    }

    /// What rebuilds this model: `("shipped", name)`, `("file", origin, text)`,
    /// `("population", name, inertia)` or `("individual", height, mass, sex, bsp,
    /// inertia)`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        match &self.source {
            Source::Shipped(name) => ("shipped", name).into_pyobject(py),
            Source::File { origin, text } => ("file", origin, text).into_pyobject(py),
            Source::Population { name, inertia } => ("population", name, inertia).into_pyobject(py),
            Source::Individual {
                height,
                mass,
                sex,
                bsp,
                inertia,
            } => ("individual", *height, *mass, sex, bsp, inertia).into_pyobject(py),
        }
    }

    /// The model as plain data: name, label, inertia, gravity (m/s^2), segments (name,
    /// length m, mass kg, com m from the proximal joint, inertia kg m^2 about it) and
    /// joints (name, torque input, damping N m s/rad, stiffness N m/rad, rest rad).
    fn describe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let chain = guard(py, || self.chain())?;
        let d = PyDict::new(py);
        d.set_item("label", &self.label)?;
        d.set_item("origin", self.origin())?;
        d.set_item("inertia", &self.inertia)?;
        d.set_item("gravity", chain.gravity)?;
        let segments = PyList::empty(py);
        for s in &chain.segments {
            let seg = PyDict::new(py);
            seg.set_item("name", &s.name)?;
            seg.set_item("length", s.length)?;
            seg.set_item("mass", s.mass)?;
            seg.set_item("com", s.com)?;
            seg.set_item("inertia", s.inertia)?;
            segments.append(seg)?;
        }
        d.set_item("segments", segments)?;
        let joints = PyList::empty(py);
        if let Built::File { file, .. } = &self.built {
            let value = |e: &Option<Expr>| -> Option<f64> {
                let e = e.as_ref()?;
                e.as_num().map(|n| n.to_f64()).or_else(|| {
                    let name = e.as_sym()?.name.to_string();
                    file.value(&name)
                })
            };
            for j in &file.spec.joints {
                let joint = PyDict::new(py);
                joint.set_item("name", &j.name)?;
                joint.set_item("torque", j.torque)?;
                joint.set_item("damping", value(&j.damping))?;
                joint.set_item("stiffness", value(&j.stiffness))?;
                joint.set_item("rest", value(&j.rest))?;
                joints.append(joint)?;
            }
        }
        d.set_item("joints", joints)?;
        Ok(d)
    }

    /// The pinned JSON text of `limb equations --model FILE --format json`.
    fn pin(&self, py: Python<'_>) -> PyResult<String> {
        released(py, || Ok(self.pinned()?.to_json()))
    }
}
