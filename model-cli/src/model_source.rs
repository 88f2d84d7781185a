//! `--model FILE|NAME`: a limb declared in a model file (or one of the shipped models by
//! name) instead of the paper's leg of a population. The file is read and checked by
//! `model_core::data::model_file`, derived at run time by model-symbolic and evaluated
//! by `model_core::model::runtime` (its straight-line programs interpreted), so every
//! command runs the same code on it as on the compiled leg, through the `Dynamics` and
//! `Driven` traits.

use crate::error::{CliError, CliResult};
use crate::joints::Joints;
use clap::Args;
use model_core::data::model_file::ModelFile;
use model_core::{ChainParameters, SegmentParameters};
use model_symbolic::pinned::Pinned;
use model_symbolic::{derive, ChainSpec, Expr, InertiaReference, Mechanics};

/// The `--model` option.
#[derive(Args, Clone, Debug, Default)]
pub struct ModelArgs {
    /// A model file (TOML, the grammar of `limb_model!`; or biorbd's `.bioMod`, chosen by
    /// the extension), or the name of a shipped model (paper-leg, leg-with-foot, arm,
    /// paper-leg-knee-damper), instead of the paper's leg of a population. The file gives
    /// the segments, so --population, --height and --data do not apply. Joints take the
    /// names the file gives them (`[segment.joint] name = "knee"`); an unnamed joint is
    /// called `<segment>_joint` (the foot's is `foot_joint`); the paper's leg has `hip`
    /// and `knee`. In a .bioMod the segments hang along gravity and turn about one axis
    /// r; forward is r x down (+y for `rotations x` with gravity along -z, -x for
    /// `rotations y`), its relative joint angles become limb's absolute ones, and its
    /// `ranges` (or `rangesQ`) become the joints' ranges, as a TOML joint's `range` does
    /// (docs/formats.md).
    #[arg(long, value_name = "FILE|NAME")]
    pub model: Option<String>,
}

/// The flags that choose the paper's leg, which a model file replaces.
pub const POPULATION_FLAGS: [&str; 7] = [
    "population",
    "data",
    "height",
    "mass",
    "sex",
    "bsp",
    "inertia",
];

/// What a model file declares: its name, chain and values, without a runtime model.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    /// `name = "..."` of the file.
    pub name: String,
    /// Where it came from (the path as given, or `shipped model NAME`), for messages.
    pub origin: String,
    /// The chain, parameters named as the macro names them (g, L1, m1, .., c_knee).
    pub spec: ChainSpec,
    /// Every parameter's value, SI, in first-use order.
    pub values: Vec<(String, f64)>,
    /// The segments' names, proximal first.
    pub segment_names: Vec<String>,
    /// The declared joints' names, proximal first: the joints with elements.
    pub joint_names: Vec<String>,
    /// Every segment's proximal joint's label, proximal first: the declared name,
    /// else `<segment>_joint`.
    pub joint_labels: Vec<String>,
    /// Every joint's declared range of theta_j - theta_{j-1} (rad), proximal first.
    pub joint_ranges: Vec<Option<(f64, f64)>>,
    /// `step_point = "JOINT"` of the file, if any.
    pub step_point: Option<String>,
}

/// A model file with the model that runs it (`M` is the runtime model; tests use a
/// compiled leg in its place).
pub struct LoadedModel<M> {
    /// What the file declares.
    pub description: ModelDescription,
    /// The model, implementing `Dynamics` and `Driven`.
    pub model: M,
}

impl ModelDescription {
    /// Number of segments N.
    pub fn dof(&self) -> usize {
        self.spec.segments.len()
    }

    /// The value (SI) of a declared quantity: its parameter's value or its number.
    pub fn value_of(&self, e: &Expr) -> CliResult<f64> {
        if let Some(n) = e.as_num() {
            return Ok(n.to_f64());
        }
        let name = e.as_sym().map(|s| s.name.to_string()).unwrap_or_default();
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                CliError::input(format!(
                    "{}: the parameter `{name}` has no value",
                    self.origin
                ))
            })
    }

    /// The chain in SI with each segment's inertia about its proximal joint (Steiner
    /// for a moment given about the centre of mass: I = I_cm + m C^2), as the paper's
    /// approximation of the modes (Eq. 36-37) takes it.
    pub fn chain_parameters(&self) -> CliResult<ChainParameters> {
        let segments = self
            .spec
            .segments
            .iter()
            .map(|s| {
                let (mass, com) = (self.value_of(&s.mass)?, self.value_of(&s.com)?);
                let offset = self.value_of(&s.com_offset)?;
                let inertia = self.value_of(&s.inertia)?;
                Ok(SegmentParameters {
                    name: s.name.clone(),
                    length: self.value_of(&s.length)?,
                    mass,
                    com,
                    inertia: match s.inertia_reference {
                        InertiaReference::ProximalJoint => inertia,
                        InertiaReference::CentreOfMass => {
                            inertia + mass * (com * com + offset * offset)
                        }
                    },
                })
            })
            .collect::<CliResult<Vec<_>>>()?;
        Ok(ChainParameters {
            gravity: self.value_of(&self.spec.gravity)?,
            segments,
        })
    }

    /// The joints in the model's words (labels, ranges, step point).
    pub fn joints(&self) -> Joints {
        Joints {
            labels: self.joint_labels.clone(),
            ranges: self.joint_ranges.clone(),
            step_point: self.step_point.clone(),
        }
    }

    /// The mechanics derived from the chain.
    pub fn mechanics(&self) -> Mechanics {
        derive(&self.spec)
    }

    /// The pinned form of the derived equations with the values.
    pub fn pinned(&self) -> Pinned {
        Pinned::new(&self.name, &self.mechanics(), &self.values)
    }

    /// The segments in words: `3 segments (thigh, shank, foot)`, and the joints with
    /// elements if any: `, joint elements at knee`.
    pub fn segments_text(&self) -> String {
        let n = self.dof();
        let joints = if self.joint_names.is_empty() {
            String::new()
        } else {
            format!(", joint elements at {}", self.joint_names.join(", "))
        };
        format!(
            "{n} segment{} ({}){joints}",
            if n == 1 { "" } else { "s" },
            self.segment_names.join(", ")
        )
    }
}

/// Reads and checks the model file (or shipped model) `arg`: its declaration only. A
/// path is an argument ending in `.toml` or holding a path separator, anything else the
/// name of a shipped model. Every mistake of the file is bad input (exit 2), listed as
/// `FILE:LINE:COL: message`.
pub fn load_description(arg: &str) -> CliResult<ModelDescription> {
    // A rerun (`--from-meta`) rebuilds the model from the text its meta recorded, read
    // in the format the path's extension names, as `ModelFile::from_path` reads it.
    let file = match crate::meta::recorded_file(arg) {
        Some(text) if model_core::data::model_file::is_biomod(arg) => {
            ModelFile::from_biomod_str(&text, arg)
        }
        Some(text) => ModelFile::from_toml_str(&text, arg),
        None => ModelFile::load(arg),
    }
    .map_err(|e| CliError::input(e.to_string()))?;
    let is_path = model_core::data::model_file::is_path_argument(arg);
    Ok(ModelDescription {
        origin: if is_path {
            arg.to_string()
        } else {
            format!("shipped model {arg}")
        },
        name: file.name,
        spec: file.spec,
        values: file.values,
        segment_names: file.segment_names,
        joint_names: file.joint_names,
        joint_labels: file.joint_labels,
        joint_ranges: file.joint_ranges,
        step_point: file.step_point,
    })
}

/// The model that runs a model file: derived at run time by model-symbolic and
/// evaluated by its register machines, no compiler involved.
pub use model_core::model::runtime::RuntimeModel;

/// Reads the model file (or shipped model) `arg` and builds the model that runs it.
pub fn load(arg: &str) -> CliResult<LoadedModel<RuntimeModel>> {
    let description = load_description(arg)?;
    let model = RuntimeModel::new(&description.spec, &description.values).map_err(|e| {
        CliError::input(format!(
            "model `{}` ({}): {e}",
            description.name, description.origin
        ))
    })?;
    Ok(LoadedModel { description, model })
}

/// Refuses the options that choose the paper's leg (a population, an individual, a
/// population file, an inertia convention) alongside `--model`, which gives the
/// segments itself.
pub fn refuse_population_flags() -> CliResult {
    match POPULATION_FLAGS
        .into_iter()
        .find(|f| crate::given::was_given(f))
    {
        Some(flag) => Err(CliError::input(format!(
            "--model gives the segments; --{flag} does not apply"
        ))),
        None => Ok(()),
    }
}

/// What reports give as the inertia convention of a model file's run: the file states
/// its moments itself.
pub const MODEL_FILE_INERTIA: &str = "as in the model file";
