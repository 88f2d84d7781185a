//! Model files: a limb declared in TOML instead of with `limb_model!`, checked by the
//! same rules with the same messages (`model_symbolic::declaration`), each error at its
//! line and column.
//!
//! ```toml
//! name = "leg with foot"
//! gravity = 9.81              # m/s^2, or "9.81 m/s^2"
//!
//! [[segment]]
//! name = "thigh"
//! length = 0.51               # m, or "51cm"
//! mass = 11.0                 # kg, or "11 kg"
//! com = 0.2111                # m from the proximal joint
//! com_offset = 0.0            # optional: m off the axis, perpendicular, positive forward
//! inertia = 0.6314            # kg m^2 about the proximal joint; or inertia_cm about the
//!                             # centre of mass; "6314 kg cm^2" allowed
//! [segment.joint]             # optional: the elements at this segment's proximal joint
//! name = "hip"
//! torque = true
//! damping = "0.05 N m s/rad"
//! stiffness = 2.0             # N m/rad
//! rest = "5deg"               # with a stiffness
//! range = ["-90deg", "0deg"]  # optional: theta_j - theta_(j-1) from LOWER to UPPER
//! ```
//!
//! A joint table with only a `name` (and maybe a `range`) names a free hinge. A
//! top-level `step_point = "JOINT"` names the joint that ends the leg of a step.
//!
//! Every number is SI, or a string with a unit that fits its key. The grammar with
//! every key, unit and range is in `docs/conventions.md` "Model files".
//!
//! The numbers stay symbolic: the file's equations are those of the macro declaration
//! with the parameters `g`, `L{i}`, `m{i}`, `C{i}`, `D{i}` (a `com_offset`), `I{i}` (segment i from 1; `I{i}`
//! whether about the joint or the centre of mass) and `c_NAME`, `k_NAME`, `r_NAME` for
//! a joint NAME, so the paper's leg as a file derives exactly `PaperLeg`'s equations;
//! their values are in [`ModelFile::values`].
//!
//! The models that ship, from `fixtures/models/`, are embedded: [`shipped`],
//! [`ModelFile::shipped`], and [`ModelFile::load`] for a command-line argument that is
//! either a shipped name or a path.
//!
//! ```
//! use model_core::analysis::modes::normal_modes;
//! use model_core::data::model_file::ModelFile;
//! use model_core::model::runtime::RuntimeModel;
//! use model_core::Dynamics;
//!
//! let file = ModelFile::from_toml_str(
//!     r#"
//! name = "rod"
//! gravity = 9.81
//!
//! [[segment]]
//! name = "rod"
//! length = "1 m"
//! mass = "2 kg"
//! com = 0.5
//! inertia = 0.6           # kg m^2 about the pivot
//! "#,
//!     "rod.toml",
//! )?;
//! let rod = RuntimeModel::new(&file.spec, &file.values)?;
//! // A compound pendulum: omega^2 = m g C / I for small swings.
//! let modes = normal_modes(&rod.linearisation())?;
//! assert!((modes[0].omega_squared - 2.0 * 9.81 * 0.5 / 0.6).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use model_symbolic::declaration::{
    self, Declaration, Diagnostic, Element, Field, Gravity, Joint, JointRange, Name, Notation,
    Segment, Value, WalkerDeclaration,
};
use model_symbolic::ChainSpec;
use std::fmt;
use std::ops::Range;
use std::path::Path;

use super::units::{parse_quantity_any_sign, QuantityKind};

/// A model read from a file: its name, the symbolic specification and the parameters'
/// values.
#[derive(Clone, Debug)]
pub struct ModelFile {
    /// `name = "..."`.
    pub name: String,
    /// The chain, its parameters symbolic and named as the module documentation says.
    pub spec: ChainSpec,
    /// Every parameter symbol's value, SI, in first-use order (g, then segment by
    /// segment L, m, C, I and its joint's c, k, r).
    pub values: Vec<(String, f64)>,
    /// Segment names, proximal first.
    pub segment_names: Vec<String>,
    /// Declared joints' names, proximal first: the joints with elements (the order of
    /// `spec.joints`).
    pub joint_names: Vec<String>,
    /// Every segment's proximal joint's label, proximal first: the declared name, else
    /// `<segment>_joint` (`model_symbolic::declaration::default_joint_label`).
    pub joint_labels: Vec<String>,
    /// Every segment's proximal joint's declared range of theta_j - theta_{j-1} (rad),
    /// proximal first.
    pub joint_ranges: Vec<Option<(f64, f64)>>,
    /// `step_point = "JOINT"`: the joint's label, if declared.
    pub step_point: Option<String>,
}

/// A place in a model file: 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Location {
    pub line: usize,
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// One mistake in a model file.
#[derive(Clone, Debug, PartialEq)]
pub struct FileError {
    pub at: Location,
    pub message: String,
}

/// Why a model file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read.
    #[error("{path}: cannot read the model file: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// Neither a shipped model's name nor a path to a file.
    #[error("unknown model `{name}`: the shipped models are {}; a file is given by its path (ending in `.toml` or `.bioMod`)", shipped_names())]
    UnknownShipped { name: String },
    /// A walker file (`[walker]`) where a chain is needed.
    #[error("{origin}:{at}: this file declares a walker (`[walker]`), not a chain of segments; walkers run with `limb walk --model FILE` and print with `limb equations --model FILE`")]
    IsAWalker { origin: String, at: Location },
    /// A chain file where a walker is needed.
    #[error("{origin}: this file declares a chain of segments (`[[segment]]`), not a walker; a walker file has a `[walker]` table with `[[walker.segment]]` tables")]
    NotAWalker { origin: String },
    /// A `.bioMod` outside the subset limb reads, or wrong: the line and the reason.
    #[error(transparent)]
    BioMod(#[from] super::biomod::BioModError),
    /// A model in another format whose numbers break a model file's rules: each
    /// message, without the locations of the model file it was read as.
    #[error("{origin}: {}", errors.iter().map(|e| e.message.as_str()).collect::<Vec<_>>().join("; "))]
    Converted {
        origin: String,
        errors: Vec<FileError>,
    },
    /// The file was read, and is wrong: every error, in the order found.
    #[error("{}", render(origin, errors))]
    Invalid {
        origin: String,
        errors: Vec<FileError>,
    },
}

impl ModelFileError {
    /// The errors in the file, each with its location (empty for a read error).
    pub fn errors(&self) -> &[FileError] {
        match self {
            ModelFileError::Invalid { errors, .. } => errors,
            _ => &[],
        }
    }
}

/// `ORIGIN:LINE:COL: message`, one line each.
fn render(origin: &str, errors: &[FileError]) -> String {
    errors
        .iter()
        .map(|e| format!("{origin}:{}: {}", e.at, e.message))
        .collect::<Vec<_>>()
        .join("\n")
}

impl ModelFile {
    /// Reads and checks the model file at `path`, in the format its extension names
    /// (`.bioMod`: biorbd's, [`super::biomod`]; otherwise limb's TOML); messages name the
    /// path as given.
    pub fn from_path(path: impl AsRef<Path>) -> Result<ModelFile, ModelFileError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Read {
            path: origin.clone(),
            source,
        })?;
        if is_biomod(&origin) {
            return Self::from_biomod_str(&text, &origin);
        }
        Self::from_toml_str(&text, &origin)
    }

    /// Reads a `.bioMod` file's text ([`super::biomod::read`]) as a model.
    pub fn from_biomod_str(text: &str, origin: &str) -> Result<ModelFile, ModelFileError> {
        let numbers = super::biomod::read(text, origin)?;
        Self::from_numbers(&numbers, origin)
    }

    /// The model of a chain's numbers, checked by the rules of a model file (through
    /// [`ModelNumbers::to_toml`](super::model_numbers::ModelNumbers::to_toml)).
    pub fn from_numbers(
        numbers: &super::model_numbers::ModelNumbers,
        origin: &str,
    ) -> Result<ModelFile, ModelFileError> {
        Self::from_toml_str(&numbers.to_toml(""), origin).map_err(|e| match e {
            ModelFileError::Invalid { origin, errors } => {
                ModelFileError::Converted { origin, errors }
            }
            other => other,
        })
    }

    /// Parses and checks a model file's text; `origin` (a file name) starts each message.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ModelFile, ModelFileError> {
        let invalid = |errors: Vec<FileError>| ModelFileError::Invalid {
            origin: origin.to_string(),
            errors,
        };
        let read = read(text, origin)?;
        let decl = match read.declared {
            Declared::Chain(decl) => decl,
            Declared::Walker { at, .. } if read.errors.is_empty() => {
                return Err(ModelFileError::IsAWalker {
                    origin: origin.to_string(),
                    at,
                })
            }
            Declared::Walker { .. } => return Err(invalid(file_errors(read.errors))),
        };
        let name = read.name;
        let validated = declaration::validate(&decl);
        let mut errors = read.errors;
        match validated {
            Ok(v) if errors.is_empty() => Ok(ModelFile {
                name,
                spec: v.spec,
                values: v.values,
                segment_names: v.segment_names.into_iter().map(|n| n.text).collect(),
                joint_names: v.joint_names.into_iter().map(|n| n.text).collect(),
                step_point: v.step_point.map(|k| v.joint_labels[k].clone()),
                joint_labels: v.joint_labels,
                joint_ranges: v.joint_ranges,
            }),
            Ok(_) => Err(invalid(file_errors(errors))),
            Err(more) => {
                errors.extend(more);
                Err(invalid(file_errors(errors)))
            }
        }
    }

    /// The shipped model called `name` (see [`shipped`]).
    pub fn shipped(name: &str) -> Result<ModelFile, ModelFileError> {
        let model = shipped_model(name).ok_or_else(|| ModelFileError::UnknownShipped {
            name: name.to_string(),
        })?;
        Self::from_toml_str(model.text, model.file_name)
    }

    /// A model named on the command line: a path if [`is_path_argument`], otherwise the
    /// name of a shipped model.
    pub fn load(argument: &str) -> Result<ModelFile, ModelFileError> {
        if is_path_argument(argument) {
            Self::from_path(argument)
        } else {
            Self::shipped(argument)
        }
    }

    /// The value of parameter `symbol` (SI), if the model has it.
    pub fn value(&self, symbol: &str) -> Option<f64> {
        self.values
            .iter()
            .find(|(name, _)| name == symbol)
            .map(|(_, v)| *v)
    }
}

/// Whether a `--model` argument is a path rather than a shipped model's name: it ends
/// in `.toml` or `.bioMod` (any case) or contains a path separator.
pub fn is_path_argument(argument: &str) -> bool {
    argument.ends_with(".toml") || is_biomod(argument) || argument.contains(['/', '\\'])
}

/// Whether a path names a biorbd model: it ends in `.bioMod`, in any case.
pub fn is_biomod(path: &str) -> bool {
    path.len() >= 7
        && path.is_char_boundary(path.len() - 7)
        && path[path.len() - 7..].eq_ignore_ascii_case(".biomod")
}

/// What a model file declares: a chain of segments, or a walker (with the location of
/// its `[walker]` key).
pub(super) enum Declared {
    Chain(Declaration<Location>),
    Walker {
        decl: WalkerDeclaration<Location>,
        at: Location,
    },
}

/// A model file read into its declaration, before the declaration's rules.
pub(super) struct Read {
    pub declared: Declared,
    /// The model's name (the origin if missing).
    pub name: String,
    /// The errors of the file's own syntax (types, units, names, unknown keys).
    pub errors: Vec<Diagnostic<Location>>,
}

/// Parses a model file's text into its declaration; a TOML syntax error is the one
/// error returned.
pub(super) fn read(text: &str, origin: &str) -> Result<Read, ModelFileError> {
    let doc = toml_edit::ImDocument::parse(text).map_err(|e| ModelFileError::Invalid {
        origin: origin.to_string(),
        errors: vec![FileError {
            at: location(text, e.span().map_or(0, |s| s.start)),
            message: syntax_message(&e),
        }],
    })?;
    let root = Node::of_document(&doc);
    let mut reader = Reader {
        text,
        errors: Vec::new(),
    };
    let (declared, name) = reader.declaration(root.get_ref(), origin);
    Ok(Read {
        declared,
        name,
        errors: reader.errors,
    })
}

pub(super) fn file_errors(diagnostics: Vec<Diagnostic<Location>>) -> Vec<FileError> {
    diagnostics
        .into_iter()
        .map(|d| FileError {
            at: d.at,
            message: d.message,
        })
        .collect()
}

/// A model that ships with limb, from `fixtures/models/`.
#[derive(Clone, Copy, Debug)]
pub struct ShippedModel {
    /// The name `--model` accepts, e.g. `paper-leg`.
    pub name: &'static str,
    /// The file's name in `fixtures/models/`.
    pub file_name: &'static str,
    /// What the model is, in a line.
    pub summary: &'static str,
    /// The file's text.
    pub text: &'static str,
}

const SHIPPED: [ShippedModel; 4] = [
    ShippedModel {
        name: "paper-leg",
        file_name: "paper-leg.toml",
        summary: "the paper's swing leg: the Bulgarian thigh and shank of Table 1, paper inertia convention",
        text: include_str!("../../fixtures/models/paper-leg.toml"),
    },
    ShippedModel {
        name: "leg-with-foot",
        file_name: "leg-with-foot.toml",
        summary: "the paper's leg with a foot as a third link (de Leva 1996, scaled to the Bulgarian subject)",
        text: include_str!("../../fixtures/models/leg-with-foot.toml"),
    },
    ShippedModel {
        name: "arm",
        file_name: "arm.toml",
        summary: "upper arm, forearm and hand of de Leva's (1996) male reference subject",
        text: include_str!("../../fixtures/models/arm.toml"),
    },
    ShippedModel {
        name: "paper-leg-knee-damper",
        file_name: "paper-leg-knee-damper.toml",
        summary: "the paper's leg with a viscous damper at the knee",
        text: include_str!("../../fixtures/models/paper-leg-knee-damper.toml"),
    },
];

/// The models that ship: the paper's leg, the leg with a foot, the arm, the leg with a
/// knee damper.
pub fn shipped() -> &'static [ShippedModel] {
    &SHIPPED
}

/// The shipped model called `name`, if any.
pub fn shipped_model(name: &str) -> Option<&'static ShippedModel> {
    SHIPPED.iter().find(|m| m.name == name)
}

fn shipped_names() -> String {
    SHIPPED
        .iter()
        .map(|m| format!("`{}`", m.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The parser's message on one line (it may run over several), never empty.
fn syntax_message(e: &toml_edit::TomlError) -> String {
    let message = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    if message.is_empty() {
        "not valid TOML here (https://toml.io)".to_string()
    } else {
        message
    }
}

/// 1-based line and column of byte `offset` in `text` (clamped to the text).
fn location(text: &str, offset: usize) -> Location {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    Location {
        line,
        column: before[line_start..].chars().count() + 1,
    }
}

/// A TOML value with the byte range of every key and value inside it, tables in
/// document order. Where the document records no range (the parts of a dotted key),
/// a part takes its parent's.
#[derive(Debug)]
enum Node {
    String(String),
    Integer(i64),
    Float(f64),
    Boolean(bool),
    Datetime,
    Array(Vec<Located<Node>>),
    Table(Vec<(Located<String>, Located<Node>)>),
}

/// A value and the byte range it was read from.
#[derive(Debug)]
struct Located<T> {
    value: T,
    span: Range<usize>,
}

impl<T> Located<T> {
    fn get_ref(&self) -> &T {
        &self.value
    }
    fn span(&self) -> Range<usize> {
        self.span.clone()
    }
}

impl Node {
    /// The tree of a parsed document.
    fn of_document(doc: &toml_edit::ImDocument<&str>) -> Located<Node> {
        Node::table(doc.as_table(), 0..0)
    }

    fn table(table: &dyn toml_edit::TableLike, span: Range<usize>) -> Located<Node> {
        let entries = table
            .iter()
            .filter_map(|(key, item)| {
                let key_span = table
                    .get_key_value(key)
                    .and_then(|(k, _)| k.span())
                    .unwrap_or_else(|| span.clone());
                let value = Node::item(item, key_span.clone())?;
                Some((
                    Located {
                        value: key.to_string(),
                        span: key_span,
                    },
                    value,
                ))
            })
            .collect();
        Located {
            value: Node::Table(entries),
            span,
        }
    }

    fn item(item: &toml_edit::Item, parent: Range<usize>) -> Option<Located<Node>> {
        let span = item.span().unwrap_or(parent);
        Some(match item {
            toml_edit::Item::None => return None,
            toml_edit::Item::Value(v) => Node::value(v, span),
            toml_edit::Item::Table(t) => Node::table(t, span),
            toml_edit::Item::ArrayOfTables(tables) => Located {
                value: Node::Array(
                    tables
                        .iter()
                        .map(|t| Node::table(t, t.span().unwrap_or_else(|| span.clone())))
                        .collect(),
                ),
                span,
            },
        })
    }

    fn value(value: &toml_edit::Value, parent: Range<usize>) -> Located<Node> {
        use toml_edit::Value as V;
        let span = value.span().unwrap_or(parent);
        let node = match value {
            V::String(s) => Node::String(s.value().clone()),
            V::Integer(i) => Node::Integer(*i.value()),
            V::Float(x) => Node::Float(*x.value()),
            V::Boolean(b) => Node::Boolean(*b.value()),
            V::Datetime(_) => Node::Datetime,
            V::Array(items) => {
                Node::Array(items.iter().map(|v| Node::value(v, span.clone())).collect())
            }
            V::InlineTable(t) => return Node::table(t, span),
        };
        Located { value: node, span }
    }

    /// What kind of value this is, for messages: "a boolean", "a table".
    fn kind(&self) -> &'static str {
        match self {
            Node::String(_) => "a string",
            Node::Integer(_) => "an integer",
            Node::Float(_) => "a float",
            Node::Boolean(_) => "a boolean",
            Node::Datetime => "a date or time",
            Node::Array(_) => "an array",
            Node::Table(_) => "a table",
        }
    }
}

type Entries = [(Located<String>, Located<Node>)];

/// The quantity each numeric key holds, and its parameter's stem (`L` for `L1`).
const SEGMENT_QUANTITIES: [(&str, QuantityKind, &str); 6] = [
    ("length", QuantityKind::Length, "L"),
    ("mass", QuantityKind::Mass, "m"),
    ("com", QuantityKind::Length, "C"),
    ("com_offset", QuantityKind::Length, "D"),
    ("inertia", QuantityKind::MomentOfInertia, "I"),
    ("inertia_cm", QuantityKind::MomentOfInertia, "I"),
];

/// The quantity each joint element holds, and its parameter's prefix (`c_` for `c_knee`).
const JOINT_QUANTITIES: [(&str, QuantityKind, &str); 3] = [
    ("damping", QuantityKind::RotationalDamping, "c_"),
    ("stiffness", QuantityKind::RotationalStiffness, "k_"),
    ("rest", QuantityKind::Angle, "r_"),
];

/// The quantity each walker key holds, and its parameter.
const WALKER_QUANTITIES: [(&str, QuantityKind, &str); 2] = [
    ("hip_mass", QuantityKind::Mass, "m_hip"),
    ("foot_mass", QuantityKind::Mass, "m_foot"),
];

/// What a `[walker]` table holds besides the model's name and gravity.
struct WalkerParts {
    fields: Vec<Field<Location>>,
    dimensionless: Vec<Location>,
    segments: Vec<Segment<Location>>,
}

/// Reads a parsed file into a declaration, collecting the errors of the file's own
/// syntax (types, units, names, unknown top-level keys); the declaration's rules are
/// checked after, by `model_symbolic::declaration::validate`.
struct Reader<'t> {
    text: &'t str,
    errors: Vec<Diagnostic<Location>>,
}

impl Reader<'_> {
    fn at(&self, span: Range<usize>) -> Location {
        location(self.text, span.start)
    }

    fn error(&mut self, at: Location, message: impl Into<String>) {
        self.errors.push(Diagnostic {
            at,
            message: message.into(),
        });
    }

    /// The declaration of the whole file, and the model's name (`origin` if missing).
    fn declaration(&mut self, root: &Node, origin: &str) -> (Declared, String) {
        let start = Location { line: 1, column: 1 };
        let mut name = None;
        let mut name_given = false;
        let mut gravity = Vec::new();
        let mut segments = Vec::new();
        let mut segment_at = None;
        let mut walker: Option<(Location, WalkerParts)> = None;
        let mut step_point = None;
        let Node::Table(entries) = root else {
            self.error(start, "a model file is a TOML table");
            return (
                Declared::Chain(empty_declaration(origin, start)),
                origin.to_string(),
            );
        };
        for (key, value) in entries {
            let key_at = self.at(key.span());
            match key.get_ref().as_str() {
                "name" => {
                    name_given = true;
                    name = self.model_name(value);
                }
                "gravity" => gravity.push(Gravity {
                    keyword: key_at,
                    value: self.quantity(
                        value,
                        "`gravity`",
                        QuantityKind::Acceleration,
                        "g".to_string(),
                    ),
                }),
                "segment" => match value.get_ref() {
                    Node::Array(items) => {
                        segment_at = Some(key_at);
                        for item in items {
                            let n = segments.len() + 1;
                            if let Some(seg) = self.segment(n, item) {
                                segments.push(seg);
                            }
                        }
                    }
                    _ => self.error(key_at, "`segment` is an array of tables: write each segment as a `[[segment]]` table"),
                },
                "walker" => walker = Some((key_at, self.walker(value))),
                "step_point" => {
                    let at = self.at(value.span());
                    match value.get_ref() {
                        Node::String(s) => step_point = Some(Name::new(s.clone(), at)),
                        other => self.error(at, format!("`step_point` names the joint whose distance from the pivot is the leg length, a string such as `step_point = \"ankle\"`, got {}", other.kind())),
                    }
                }
                "joint" => self.error(key_at, "a joint is declared inside the segment it drives, at the segment's proximal joint: a `[segment.joint]` table after that segment's `[[segment]]`, with `name` and its elements `torque = true`, `damping`, `stiffness`, `rest`"),
                other => self.error(key_at, format!("unknown key `{other}` at the top of the model file; allowed keys: name, gravity, step_point and `[[segment]]` tables (a chain) or a `[walker]` table (a walker)")),
            }
        }
        let name = name.unwrap_or_else(|| {
            if !name_given {
                self.error(
                    start,
                    "the model file has no `name`: add `name = \"...\"` at the top",
                );
            }
            Name::new(origin, start)
        });
        let model_name = name.text.clone();
        if let Some((at, parts)) = walker {
            if let Some(segment_at) = segment_at {
                self.error(segment_at, "a model file declares one model: a chain (`[[segment]]` tables) or a walker (a `[walker]` table with `[[walker.segment]]` tables), not both");
            }
            let decl = WalkerDeclaration {
                notation: Notation::File,
                name,
                keyword: at,
                gravity,
                fields: parts.fields,
                dimensionless: parts.dimensionless,
                segments: parts.segments,
            };
            return (Declared::Walker { decl, at }, model_name);
        }
        (
            Declared::Chain(Declaration {
                notation: Notation::File,
                name,
                gravity,
                segments,
                step_point,
            }),
            model_name,
        )
    }

    /// The `[walker]` table: the point masses, the `dimensionless` flag and the
    /// `[[walker.segment]]` tables (read as a chain's segments, named L1, m1, ..); any
    /// other key is left to the declaration's rules to refuse.
    fn walker(&mut self, value: &Located<Node>) -> WalkerParts {
        let mut parts = WalkerParts {
            fields: Vec::new(),
            dimensionless: Vec::new(),
            segments: Vec::new(),
        };
        let Node::Table(entries) = value.get_ref() else {
            self.error(
                self.at(value.span()),
                format!(
                    "`walker` is a table (`[walker]`) with `hip_mass`, `foot_mass` and `[[walker.segment]]` tables, got {}",
                    value.get_ref().kind()
                ),
            );
            return parts;
        };
        for (key, value) in entries {
            let key_name = Name::new(key.get_ref().clone(), self.at(key.span()));
            match key.get_ref().as_str() {
                "segment" => match value.get_ref() {
                    Node::Array(items) => {
                        for item in items {
                            let n = parts.segments.len() + 1;
                            if let Some(seg) = self.segment(n, item) {
                                parts.segments.push(seg);
                            }
                        }
                    }
                    _ => self.error(key_name.at, "`walker.segment` is an array of tables: write each segment of the leg as a `[[walker.segment]]` table, from the hip down"),
                },
                "dimensionless" => match value.get_ref() {
                    Node::Boolean(true) => parts.dimensionless.push(key_name.at),
                    Node::Boolean(false) => {}
                    other => self.error(
                        self.at(value.span()),
                        format!("`dimensionless` of the walker is `true` (times in sqrt(L/g), lengths in L) or `false`, got {}", other.kind()),
                    ),
                },
                k => {
                    let value = match WALKER_QUANTITIES.iter().find(|(q, _, _)| *q == k) {
                        Some((_, kind, parameter)) => self.quantity(
                            value,
                            &format!("`{k}` of the walker"),
                            *kind,
                            parameter.to_string(),
                        ),
                        None => Value::Invalid(key_name.at),
                    };
                    parts.fields.push(Field {
                        key: key_name,
                        value,
                    });
                }
            }
        }
        parts
    }

    /// `name = "..."`: the model's name, any non-empty string.
    fn model_name(&mut self, value: &Located<Node>) -> Option<Name<Location>> {
        let at = self.at(value.span());
        let got = match value.get_ref() {
            Node::String(s) if !s.trim().is_empty() => return Some(Name::new(s.clone(), at)),
            Node::String(_) => "an empty string",
            other => other.kind(),
        };
        self.error(
            at,
            format!("`name` is the model's name, a non-empty string such as `name = \"leg with foot\"`, got {got}"),
        );
        None
    }

    /// A name of a segment or joint: a string that is an identifier, since it names
    /// the joint's parameters (`c_knee`) and the declaration of `--format rust`.
    fn element_name(
        &mut self,
        entries: &Entries,
        table_at: Location,
        what: &str,
        placeholder: String,
        example: &str,
        why: &str,
    ) -> Name<Location> {
        let Some((_, value)) = entries.iter().find(|(k, _)| k.get_ref() == "name") else {
            self.error(
                table_at,
                format!("{what} has no `name`: add `name = \"{example}\"`"),
            );
            return Name::new(placeholder, table_at);
        };
        let at = self.at(value.span());
        match value.get_ref() {
            Node::String(s) => {
                if !is_identifier(s) {
                    self.error(at, format!("the name `{s}` of {what} must be letters, digits and `_`, starting with a letter or `_`, and not a Rust keyword ({why})"));
                }
                Name::new(s.clone(), at)
            }
            other => {
                self.error(
                    at,
                    format!(
                        "the `name` of {what} must be a string such as `name = \"{example}\"`, got {}",
                        other.kind()
                    ),
                );
                Name::new(placeholder, at)
            }
        }
    }

    /// Segment `n` (1-based) of the `[[segment]]` array.
    fn segment(&mut self, n: usize, item: &Located<Node>) -> Option<Segment<Location>> {
        let table_at = self.at(item.span());
        let Node::Table(entries) = item.get_ref() else {
            self.error(
                table_at,
                format!(
                    "segment {n} must be a table (`[[segment]]`), got {}",
                    item.get_ref().kind()
                ),
            );
            return None;
        };
        let name = self.element_name(
            entries,
            table_at,
            &format!("segment {n}"),
            format!("segment{n}"),
            "thigh",
            "it names the segment in the equations and in the equivalent `limb_model!` declaration",
        );
        let mut fields = Vec::new();
        let mut joints = Vec::new();
        for (key, value) in entries {
            let key_name = Name::new(key.get_ref().clone(), self.at(key.span()));
            match key.get_ref().as_str() {
                "name" => {}
                "joint" => match value.get_ref() {
                    Node::Array(items) => {
                        for item in items {
                            joints.extend(self.joint(item, &name));
                        }
                    }
                    _ => joints.extend(self.joint(value, &name)),
                },
                k => {
                    let value = match SEGMENT_QUANTITIES.iter().find(|(q, _, _)| *q == k) {
                        Some((_, kind, stem)) => self.quantity(
                            value,
                            &format!("`{k}` of segment `{}`", name.text),
                            *kind,
                            format!("{stem}{n}"),
                        ),
                        // Unknown: the declaration's rules report it.
                        None => Value::Invalid(key_name.at),
                    };
                    fields.push(Field {
                        key: key_name,
                        value,
                    });
                }
            }
        }
        Some(Segment {
            name,
            fields,
            joints,
        })
    }

    /// A `[segment.joint]` table of the segment `segment`.
    fn joint(&mut self, item: &Located<Node>, segment: &Name<Location>) -> Option<Joint<Location>> {
        let table_at = self.at(item.span());
        let Node::Table(entries) = item.get_ref() else {
            self.error(
                table_at,
                format!(
                    "the joint of segment `{}` must be a table (`[segment.joint]`), got {}",
                    segment.text,
                    item.get_ref().kind()
                ),
            );
            return None;
        };
        let what = format!("the joint of segment `{}`", segment.text);
        let name = self.element_name(
            entries,
            table_at,
            &what,
            format!("{}_joint", segment.text),
            "knee",
            "it names the joint's parameters, `c_NAME`, `k_NAME` and `r_NAME`, and its input `u_NAME`",
        );
        let mut elements = Vec::new();
        let mut range = Vec::new();
        for (key, value) in entries {
            let key_name = Name::new(key.get_ref().clone(), self.at(key.span()));
            let k = key.get_ref().as_str();
            let context = format!("`{k}` of joint `{}`", name.text);
            if k == "name" {
                continue;
            }
            if k == "range" {
                range.push(self.joint_range(value, key_name.at, &name.text));
                continue;
            }
            if k == "torque" {
                match value.get_ref() {
                    Node::Boolean(true) => elements.push(Element {
                        key: key_name,
                        value: None,
                    }),
                    Node::Boolean(false) => {}
                    other => self.error(
                        self.at(value.span()),
                        format!("{context} is `true` (a torque input, N m, given at run time) or `false`, got {}", other.kind()),
                    ),
                }
                continue;
            }
            let value = match JOINT_QUANTITIES.iter().find(|(q, _, _)| *q == k) {
                Some((_, kind, prefix)) => {
                    self.quantity(value, &context, *kind, format!("{prefix}{}", name.text))
                }
                None => Value::Invalid(key_name.at),
            };
            elements.push(Element {
                key: key_name,
                value: Some(value),
            });
        }
        Some(Joint {
            keyword: table_at,
            name,
            elements,
            range,
        })
    }

    /// `range = [LOWER, UPPER]` of joint `joint`: two angles, each a number (rad) or a
    /// string with an angle unit, negative allowed; the declaration's rules check
    /// their order.
    fn joint_range(
        &mut self,
        value: &Located<Node>,
        key: Location,
        joint: &str,
    ) -> JointRange<Location> {
        let at = self.at(value.span());
        let form = "`range = [\"-90deg\", \"0deg\"]`, the lower and upper bound of the relative angle theta_j - theta_(j-1) (a number in rad or a string with an angle unit)";
        let Node::Array(items) = value.get_ref() else {
            self.error(
                at,
                format!(
                    "`range` of joint `{joint}` is an array of two angles, {form}; got {}",
                    value.get_ref().kind()
                ),
            );
            return JointRange {
                key,
                lower: Value::Invalid(at),
                upper: Value::Invalid(at),
            };
        };
        if items.len() != 2 {
            self.error(
                at,
                format!(
                    "`range` of joint `{joint}` has {} values; it has two, {form}",
                    items.len()
                ),
            );
            return JointRange {
                key,
                lower: Value::Invalid(at),
                upper: Value::Invalid(at),
            };
        }
        let mut bound = |item: &Located<Node>, what: &str| {
            let context = format!("the {what} bound in `range` of joint `{joint}`");
            match self.quantity(item, &context, QuantityKind::Angle, String::new()) {
                // A bound is a number, not a parameter of the equations.
                Value::NamedNumber { value, at, .. } => Value::Number(value, at),
                other => other,
            }
        };
        let lower = bound(&items[0], "lower");
        let upper = bound(&items[1], "upper");
        JointRange { key, lower, upper }
    }

    /// A number (SI) or a string with a unit of `kind`, as the parameter `parameter`.
    fn quantity(
        &mut self,
        value: &Located<Node>,
        context: &str,
        kind: QuantityKind,
        parameter: String,
    ) -> Value<Location> {
        let at = self.at(value.span());
        let number = match value.get_ref() {
            Node::Integer(i) => Ok(*i as f64),
            Node::Float(x) => Ok(*x),
            Node::String(s) => {
                parse_quantity_any_sign(s, kind).map_err(|e| format!("{context}: {e}"))
            }
            other => Err(format!(
                "{context} must be a number in {} or a string with a unit ({}), got {}",
                kind.si_unit(),
                units_list(kind),
                other.kind()
            )),
        };
        match number {
            Ok(x) => Value::NamedNumber {
                name: parameter,
                value: x,
                at,
            },
            Err(message) => {
                self.error(at, message);
                Value::Invalid(at)
            }
        }
    }
}

fn units_list(kind: QuantityKind) -> String {
    kind.accepted_units()
        .iter()
        .map(|u| format!("`{u}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn empty_declaration(origin: &str, at: Location) -> Declaration<Location> {
    Declaration {
        notation: Notation::File,
        name: Name::new(origin, at),
        gravity: Vec::new(),
        segments: Vec::new(),
        step_point: None,
    }
}

/// Whether `s` can name a segment or joint in a `limb_model!` declaration: an ASCII
/// identifier that is not a Rust keyword (nor a lone `_`).
pub fn is_identifier(s: &str) -> bool {
    const KEYWORDS: [&str; 51] = [
        "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
        "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move",
        "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait",
        "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do",
        "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
    ];
    let mut chars = s.chars();
    let starts_well = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    starts_well
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s != "_"
        && !KEYWORDS.contains(&s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_count_lines_and_characters_from_one() {
        let text = "ab\nc°d\n";
        assert_eq!(location(text, 0), Location { line: 1, column: 1 });
        assert_eq!(location(text, 3), Location { line: 2, column: 1 });
        // After the two-byte `°`: the third character of the line.
        assert_eq!(location(text, 6), Location { line: 2, column: 3 });
        assert_eq!(location(text, 100), Location { line: 3, column: 1 });
    }

    #[test]
    fn identifiers_are_what_the_macro_accepts_as_names() {
        assert!(is_identifier("thigh"));
        assert!(is_identifier("upper_arm2"));
        assert!(!is_identifier("upper arm"));
        assert!(!is_identifier("2nd"));
        assert!(!is_identifier("type"));
        assert!(!is_identifier(""));
        assert!(!is_identifier("_"));
    }
}
