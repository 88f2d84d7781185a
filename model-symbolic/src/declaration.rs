//! A limb declaration independent of how it was written, and its validation: the one set
//! of rules and messages behind both front ends, the `limb_model!` macro (locations are
//! token spans) and the model file (locations are lines and columns).
//!
//! A front end reads its syntax into a [`Declaration`] whose every name and value
//! carries a location `S` of the front end's choosing; [`validate`] checks the meaning
//! and returns the [`ChainSpec`] with the parameters and their [`Role`]s, or every
//! mistake as a [`Diagnostic`] (a location and a message saying what is allowed), in
//! the order of the checks. Only the few hints that quote syntax differ between the
//! front ends ([`Notation`]); the rules and the rest of each message are the same.
//!
//! A walker ([`WalkerDeclaration`], checked by [`validate_walker`] into a
//! [`WalkerSpec`]) is declared with the same segments and the same messages: gravity,
//! the point masses at the hip and the feet, and one leg's segments from the hip down
//! (both legs are the same). Its slope is the run-time parameter [`SLOPE_PARAMETER`].

use crate::walker::{LegSpec, WalkerSpec};
use crate::{ChainSpec, Expr, InertiaReference, JointSpec, SegmentSpec, Symbol};
use std::collections::HashMap;

/// The keys a segment accepts. `com_offset` (m, perpendicular to the segment axis in
/// the plane, positive forward) is optional: zero when left out.
pub const SEGMENT_KEYS: [&str; 6] = [
    "length",
    "mass",
    "com",
    "inertia",
    "inertia_cm",
    "com_offset",
];

/// The elements a joint accepts.
pub const JOINT_ELEMENTS: [&str; 4] = ["torque", "damping", "stiffness", "rest"];

/// The keys of a walker besides gravity, its segments and the `dimensionless` flag: the
/// point masses (kg) at the hip and at each foot, zero when left out.
pub const WALKER_KEYS: [&str; 2] = ["hip_mass", "foot_mass"];

/// The slope gamma (rad) of a walker: a parameter of its equations, given at run time
/// (`limb walk --slope`), never in the declaration.
pub const SLOPE_PARAMETER: &str = "gamma";

/// The most segments a walker's leg has: a thigh and a shank.
pub const WALKER_MAX_SEGMENTS: usize = 2;

/// How the declaration was written, for the hints that quote syntax.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notation {
    /// `limb_model! { Name { gravity: g; segment thigh { length: .. } } }`.
    Macro,
    /// A TOML model file: `gravity = 9.81`, `[[segment]]`, `[segment.joint]`.
    File,
}

/// A name as written (a model, segment, joint, key or parameter), with its location.
#[derive(Clone, Debug, PartialEq)]
pub struct Name<S> {
    pub text: String,
    pub at: S,
}

impl<S> Name<S> {
    pub fn new(text: impl Into<String>, at: S) -> Self {
        Name {
            text: text.into(),
            at,
        }
    }
}

/// A quantity's value as declared.
#[derive(Clone, Debug, PartialEq)]
pub enum Value<S> {
    /// A named parameter whose value is given at run time (the macro's `l1`).
    Parameter(Name<S>),
    /// A number in SI units, folded into the equations as it is (the macro's `0.51`).
    Number(f64, S),
    /// A number in SI units that the equations keep as the named parameter, its value
    /// reported in [`Validated::values`] (a model file's numbers, named `L1`, `m1`, ..).
    /// Checked like a [`Value::Number`].
    NamedNumber { name: String, value: f64, at: S },
    /// A value the front end could not read and has already reported; it passes every
    /// check here, so that it adds no follow-on error.
    Invalid(S),
}

impl<S> Value<S> {
    /// The number, if the value is one, with its location.
    fn number(&self) -> Option<(f64, &S)> {
        match self {
            Value::Number(x, at) | Value::NamedNumber { value: x, at, .. } => Some((*x, at)),
            _ => None,
        }
    }
}

/// `gravity: value`, with the location of the `gravity` keyword.
#[derive(Clone, Debug)]
pub struct Gravity<S> {
    pub keyword: S,
    pub value: Value<S>,
}

/// `key: value` in a segment.
#[derive(Clone, Debug)]
pub struct Field<S> {
    pub key: Name<S>,
    pub value: Value<S>,
}

/// One element of a joint: `torque` (a flag, no value) or `key: value`.
#[derive(Clone, Debug)]
pub struct Element<S> {
    pub key: Name<S>,
    pub value: Option<Value<S>>,
}

/// The elements at a segment's proximal joint, with the location of the `joint` keyword.
/// A joint with a name and no element is a named free hinge.
#[derive(Clone, Debug)]
pub struct Joint<S> {
    pub keyword: S,
    pub name: Name<S>,
    pub elements: Vec<Element<S>>,
    /// `range = [LOWER, UPPER]`, each time it is given (one is allowed).
    pub range: Vec<JointRange<S>>,
}

/// The allowed range of a joint's relative angle theta_j - theta_{j-1} (rad), as
/// declared: `range = ["-90deg", "0deg"]` in a model file. It constrains the motion a
/// command plans or allows (`limb control`, `limb fit`, joint stops); it adds nothing to
/// the equations of motion.
#[derive(Clone, Debug)]
pub struct JointRange<S> {
    /// Where `range` was written.
    pub key: S,
    /// The lower bound (rad).
    pub lower: Value<S>,
    /// The upper bound (rad).
    pub upper: Value<S>,
}

/// A segment: its name, its fields in order, and the joints declared in it (one is
/// allowed).
#[derive(Clone, Debug)]
pub struct Segment<S> {
    pub name: Name<S>,
    pub fields: Vec<Field<S>>,
    pub joints: Vec<Joint<S>>,
}

/// A whole declaration as written: gravity possibly repeated, segments proximal first.
#[derive(Clone, Debug)]
pub struct Declaration<S> {
    pub notation: Notation,
    pub name: Name<S>,
    pub gravity: Vec<Gravity<S>>,
    pub segments: Vec<Segment<S>>,
    /// `step_point = "JOINT"`: the joint whose distance from the pivot along the
    /// straight chain is the leg length of a step (a model file's top-level key).
    pub step_point: Option<Name<S>>,
}

/// One mistake: where, and what is wrong and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic<S> {
    pub at: S,
    pub message: String,
}

/// Which quantity a parameter symbol fills.
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    Gravity,
    Length(usize),
    Mass(usize),
    Com(usize),
    /// Offset of segment i's centre of mass from its axis (m, positive forward).
    ComOffset(usize),
    /// Inertia about the proximal joint of segment i.
    InertiaJoint(usize),
    /// Inertia about the centre of mass of segment i.
    InertiaCm(usize),
    /// Damping of declared joint k (N m s/rad).
    Damping(usize),
    /// Stiffness of declared joint k (N m/rad).
    Stiffness(usize),
    /// Rest angle of declared joint k (rad).
    Rest(usize),
    /// A walker's point mass at the hip (kg).
    HipMass,
    /// A walker's point mass at each foot (kg).
    FootMass,
}

/// A validated declaration.
#[derive(Clone, Debug)]
pub struct Validated<S> {
    pub spec: ChainSpec,
    /// Parameter names in first-use order, each at its first use, with its roles.
    pub params: Vec<(Name<S>, Vec<Role>)>,
    /// The values of the [`Value::NamedNumber`] parameters (SI), in first-use order.
    pub values: Vec<(String, f64)>,
    pub segment_names: Vec<Name<S>>,
    /// The declared joints' names, proximal first (the order of `spec.joints`): the
    /// joints with elements.
    pub joint_names: Vec<Name<S>>,
    /// Every segment's proximal joint's label, proximal first: its declared name, else
    /// [`default_joint_label`] of the segment. Named free hinges are here, not in
    /// `spec.joints`.
    pub joint_labels: Vec<String>,
    /// Every segment's proximal joint's declared range of theta_j - theta_{j-1} (rad),
    /// lower < upper, proximal first; `None` where none is declared.
    pub joint_ranges: Vec<Option<(f64, f64)>>,
    /// The segment (0-based, at least 1) at whose proximal joint the step point lies,
    /// if `step_point` was declared.
    pub step_point: Option<usize>,
}

/// The label of the proximal joint of segment `segment` when the declaration names
/// none: `<segment>_joint` (`foot_joint` for a segment `foot`).
pub fn default_joint_label(segment: &str) -> String {
    format!("{segment}_joint")
}

/// Whether a parameter name would clash with a generated symbol: theta1.., omega1..,
/// p1.. (coordinates, velocities, momenta), Delta0, or `self`.
pub fn reserved(name: &str) -> bool {
    let stem_digits = |stem: &str| {
        name.strip_prefix(stem)
            .is_some_and(|rest| !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()))
    };
    stem_digits("theta")
        || stem_digits("omega")
        || stem_digits("p")
        || name == "Delta0"
        || name == "self"
}

/// Checks the declaration and builds the specification: the gravity, that there are
/// segments, then each segment in order with its joint. Every error is collected, in
/// the order of the checks, and returned together.
pub fn validate<S: Clone>(decl: &Declaration<S>) -> Result<Validated<S>, Vec<Diagnostic<S>>> {
    let mut checker = Checker {
        notation: decl.notation,
        walker: false,
        errors: Vec::new(),
        params: Vec::new(),
        values: Vec::new(),
        joint_count: 0,
    };
    let gravity = checker.gravity(&decl.name, &decl.gravity);
    checker.has_segments(decl);
    let mut segment_names: Vec<Name<S>> = Vec::new();
    let mut segments = Vec::new();
    let mut joint_names: Vec<Name<S>> = Vec::new();
    let mut joints = Vec::new();
    let mut labelled: Vec<Name<S>> = Vec::new();
    let mut joint_ranges = Vec::new();
    for (i, seg) in decl.segments.iter().enumerate() {
        checker.unique_segment_name(seg, &segment_names);
        segment_names.push(seg.name.clone());
        segments.push(checker.segment(i, seg));
        joint_ranges.push(seg.joints.first().and_then(|j| checker.joint_range(j)));
        if let Some(joint) = checker.joint(i, seg, &labelled) {
            joint_names.push(seg.joints[0].name.clone());
            joints.push(joint);
        }
        if let Some(declared) = seg.joints.first() {
            labelled.push(declared.name.clone());
        }
    }
    let joint_labels: Vec<String> = decl
        .segments
        .iter()
        .map(|seg| match seg.joints.first() {
            Some(j) => j.name.text.clone(),
            None => default_joint_label(&seg.name.text),
        })
        .collect();
    checker.labels_unique(decl, &joint_labels);
    let step_point = decl
        .step_point
        .as_ref()
        .and_then(|name| checker.step_point(decl, name, &joint_labels));
    if !checker.errors.is_empty() {
        return Err(checker.errors);
    }
    Ok(Validated {
        spec: ChainSpec {
            name: decl.name.text.clone(),
            gravity,
            segments,
            joints,
        },
        params: checker.params,
        values: checker.values,
        segment_names,
        joint_names,
        joint_labels,
        joint_ranges,
        step_point,
    })
}

/// A walker as written: gravity possibly repeated, the point masses and any other
/// `key: value` (refused), the `dimensionless` flags, and one leg's segments from the
/// hip down.
#[derive(Clone, Debug)]
pub struct WalkerDeclaration<S> {
    pub notation: Notation,
    pub name: Name<S>,
    /// Where the declaration says it is a walker: the macro's `walker` keyword, the
    /// file's `[walker]` table.
    pub keyword: S,
    pub gravity: Vec<Gravity<S>>,
    /// `hip_mass`, `foot_mass` (see [`WALKER_KEYS`]) and whatever else was written as
    /// `key: value`, in order.
    pub fields: Vec<Field<S>>,
    /// Where `dimensionless` was given (times in sqrt(L/g), lengths in L), each time.
    pub dimensionless: Vec<S>,
    /// One leg's segments, from the hip down.
    pub segments: Vec<Segment<S>>,
}

/// A validated walker.
#[derive(Clone, Debug)]
pub struct ValidatedWalker<S> {
    /// The walker, its slope the parameter [`SLOPE_PARAMETER`].
    pub spec: WalkerSpec,
    /// Parameter names in first-use order (the slope not among them), each at its first
    /// use, with its roles.
    pub params: Vec<(Name<S>, Vec<Role>)>,
    /// The values of the [`Value::NamedNumber`] parameters (SI), in first-use order.
    pub values: Vec<(String, f64)>,
    /// One leg's segment names, from the hip down.
    pub segment_names: Vec<Name<S>>,
    /// True when times are in units of sqrt(L/g) and lengths of L.
    pub dimensionless: bool,
}

/// Names a walker's parameters may not take besides [`reserved`]: the slope and the
/// stance foot's full coordinates x, y and rates v_x, v_y of the heel strike.
pub fn reserved_in_walker(name: &str) -> bool {
    matches!(name, SLOPE_PARAMETER | "x" | "y" | "v_x" | "v_y")
}

/// Checks a walker declaration and builds its specification: the gravity, the point
/// masses, the `dimensionless` flag, that the leg has one or two segments, then each
/// segment as a chain's (a massless segment allowed, no joint elements), and that the
/// swing leg has some mass to move. Every error is collected, in the order of the
/// checks, and returned together.
pub fn validate_walker<S: Clone>(
    decl: &WalkerDeclaration<S>,
) -> Result<ValidatedWalker<S>, Vec<Diagnostic<S>>> {
    let mut checker = Checker {
        notation: decl.notation,
        walker: true,
        errors: Vec::new(),
        params: Vec::new(),
        values: Vec::new(),
        joint_count: 0,
    };
    let gravity = checker.gravity(&decl.name, &decl.gravity);
    let masses = checker.walker_fields(decl);
    for more in decl.dimensionless.iter().skip(1) {
        checker.push(more, "`dimensionless` is given more than once");
    }
    checker.walker_segment_count(decl);
    let mut segment_names: Vec<Name<S>> = Vec::new();
    let mut segments = Vec::new();
    for (i, seg) in decl.segments.iter().enumerate() {
        checker.unique_segment_name(seg, &segment_names);
        segment_names.push(seg.name.clone());
        segments.push(checker.segment(i, seg));
        if let Some(joint) = seg.joints.first() {
            let hint = match checker.notation {
                Notation::Macro => "remove the `joint` block",
                Notation::File => "remove the `[walker.segment.joint]` table",
            };
            checker.push(&joint.keyword, format!("segment `{}` of walker `{}` has a joint with elements: a walker's joints are passive (the hip free, the knee free until it locks); {hint}", seg.name.text, decl.name.text));
        }
    }
    checker.swing_leg_has_mass(decl, &masses);
    if !checker.errors.is_empty() {
        return Err(checker.errors);
    }
    let [hip_mass, foot_mass] = masses.map(|(e, _)| e);
    Ok(ValidatedWalker {
        spec: WalkerSpec {
            name: decl.name.text.clone(),
            gravity,
            slope: Expr::sym(Symbol::param(SLOPE_PARAMETER)),
            hip_mass,
            leg: LegSpec {
                segments,
                foot_mass,
            },
        },
        params: checker.params,
        values: checker.values,
        segment_names,
        dimensionless: !decl.dimensionless.is_empty(),
    })
}

/// A segment's fields by key (`inertia` and `inertia_cm` apart), each key at most once.
type Fields<'d, S> = HashMap<&'static str, &'d Value<S>>;

/// A joint's elements by key, each at most once.
type Elements<'d, S> = HashMap<&'static str, (&'d Name<S>, Option<&'d Value<S>>)>;

/// The state of a check: the errors so far and the parameters met so far.
struct Checker<S> {
    notation: Notation,
    /// Checking a walker: segments may be massless, and the slope's name is reserved.
    walker: bool,
    errors: Vec<Diagnostic<S>>,
    params: Vec<(Name<S>, Vec<Role>)>,
    values: Vec<(String, f64)>,
    /// Joints with elements met so far (the k of [`Role::Damping`]).
    joint_count: usize,
}

impl<S: Clone> Checker<S> {
    fn push(&mut self, at: &S, message: impl Into<String>) {
        self.errors.push(Diagnostic {
            at: at.clone(),
            message: message.into(),
        });
    }

    /// Records a use of the parameter `name` filling `role` and returns its symbol; a
    /// reserved name is refused.
    fn parameter(&mut self, name: &str, at: &S, role: Role) -> Expr {
        if reserved(name) {
            self.push(at, format!("`{name}` is reserved for the generated coordinates, velocities, momenta and Delta0; choose another parameter name"));
        } else if self.walker && reserved_in_walker(name) {
            let what = if name == SLOPE_PARAMETER {
                "the slope (rad), given at run time (`limb walk --slope`)"
            } else {
                "the stance foot's full coordinates and their rates in the heel strike"
            };
            self.push(
                at,
                format!(
                    "`{name}` is reserved in a walker for {what}; choose another parameter name"
                ),
            );
        }
        match self.params.iter_mut().find(|(p, _)| p.text == name) {
            Some((_, roles)) => roles.push(role),
            None => self.params.push((Name::new(name, at.clone()), vec![role])),
        }
        Expr::sym(Symbol::param(name))
    }

    /// A value as an expression: a number as it is, a parameter (or named number) as
    /// its symbol filling `role`, recorded in first-use order.
    fn value(&mut self, v: &Value<S>, role: Role) -> Expr {
        match v {
            Value::Number(x, _) => Expr::float(*x),
            Value::Invalid(_) => Expr::one(),
            Value::Parameter(name) => self.parameter(&name.text, &name.at, role),
            Value::NamedNumber { name, value, at } => {
                match self.values.iter().find(|(n, _)| n == name) {
                    None => self.values.push((name.clone(), *value)),
                    Some((_, first)) if first != value => {
                        let first = *first;
                        self.push(
                            at,
                            format!("parameter `{name}` is given two values, {first} and {value}; a parameter has one value"),
                        );
                    }
                    Some(_) => {}
                }
                self.parameter(name, at, role)
            }
        }
    }

    /// g: given exactly once, positive if a number (m/s^2).
    fn gravity(&mut self, model: &Name<S>, gravity: &[Gravity<S>]) -> Expr {
        match gravity {
            [] => {
                let add = match self.notation {
                    Notation::Macro => {
                        "add `gravity: g;` (a parameter) or `gravity: 9.81;` (m/s^2)"
                    }
                    Notation::File => "add `gravity = 9.81` (m/s^2) or `gravity = \"9.81 m/s^2\"`",
                };
                self.push(
                    &model.at,
                    format!("model `{}` has no gravity: {add}", model.text),
                );
                Expr::zero()
            }
            [first, rest @ ..] => {
                for more in rest {
                    self.push(&more.keyword, "`gravity` is given more than once");
                }
                if let Some((x, at)) = first.value.number() {
                    if !(x > 0.0 && x.is_finite()) {
                        self.push(at, format!("gravity must be positive (m/s^2), got {x}"));
                    }
                }
                self.value(&first.value, Role::Gravity)
            }
        }
    }

    fn has_segments(&mut self, decl: &Declaration<S>) {
        if decl.segments.is_empty() {
            let add = match self.notation {
                Notation::Macro => "add at least one `segment NAME { length: .., mass: .., com: .., inertia: .. }`",
                Notation::File => "add at least one `[[segment]]` table with `name`, `length`, `mass`, `com` and `inertia` (or `inertia_cm`)",
            };
            self.push(
                &decl.name.at,
                format!("model `{}` has no segments: {add}", decl.name.text),
            );
        }
    }

    /// The point masses of a walker (hip, foot), each known, given at most once and
    /// zero or positive if a number; zero when left out. Each comes with whether it may
    /// be positive (not a numeric zero), for [`Self::swing_leg_has_mass`].
    fn walker_fields(&mut self, decl: &WalkerDeclaration<S>) -> [(Expr, bool); 2] {
        let mut given: HashMap<&'static str, &Value<S>> = HashMap::new();
        for field in &decl.fields {
            let key = field.key.text.as_str();
            let Some(&known) = WALKER_KEYS.iter().find(|k| **k == key) else {
                let allowed = match self.notation {
                    Notation::Macro => "`gravity: ..;`, `hip_mass: ..;` (kg), `foot_mass: ..;` (kg), `dimensionless;` and `segment NAME { .. }` (one or two, from the hip down)",
                    Notation::File => "`hip_mass` (kg), `foot_mass` (kg), `dimensionless` and `[[walker.segment]]` tables (one or two, from the hip down); `name` and `gravity` go at the top of the file",
                };
                self.push(
                    &field.key.at,
                    format!(
                        "unknown key `{key}` in walker `{}`; allowed: {allowed}",
                        decl.name.text
                    ),
                );
                continue;
            };
            if given.contains_key(known) {
                self.push(
                    &field.key.at,
                    format!("`{key}` is given twice in walker `{}`", decl.name.text),
                );
                continue;
            }
            if let Some((x, at)) = field.value.number() {
                if !(x >= 0.0 && x.is_finite()) {
                    let what = if known == "hip_mass" { "hip" } else { "foot" };
                    self.push(
                        at,
                        format!(
                            "the {what} mass (kg) of walker `{}` must be zero or positive, got {x}",
                            decl.name.text
                        ),
                    );
                }
            }
            given.insert(known, &field.value);
        }
        [("hip_mass", Role::HipMass), ("foot_mass", Role::FootMass)].map(|(k, role)| {
            match given.get(k) {
                Some(v) => {
                    let may_be_positive = !matches!(v.number(), Some((x, _)) if x == 0.0);
                    (self.value(v, role), may_be_positive)
                }
                None => (Expr::zero(), false),
            }
        })
    }

    /// A walker's leg has one segment (straight) or two (thigh and shank); with none
    /// there is no foot to stand on.
    fn walker_segment_count(&mut self, decl: &WalkerDeclaration<S>) {
        if decl.segments.is_empty() {
            let add = match self.notation {
                Notation::Macro => "add `segment leg { length: .., mass: .., com: .., inertia_cm: .. }` (a straight leg, from the hip to the foot)",
                Notation::File => "add a `[[walker.segment]]` table with `name`, `length`, `mass`, `com` and `inertia_cm` (or `inertia`): a straight leg, from the hip to the foot",
            };
            self.push(
                &decl.keyword,
                format!(
                    "walker `{}` has no contact point: its leg has no segments; {add}",
                    decl.name.text
                ),
            );
        }
        for extra in decl.segments.iter().skip(WALKER_MAX_SEGMENTS) {
            self.push(
                &extra.name.at,
                format!("walker `{}` has {} segments per leg; a walker's leg has one segment (a straight leg) or two (thigh and shank, the knee locking when it straightens), from the hip down", decl.name.text, decl.segments.len()),
            );
        }
    }

    /// Some mass must move with the swing leg, or its equation 0 = 0 leaves its motion
    /// undetermined (M singular): refused when the foot mass and every segment's mass
    /// and moment of inertia are numeric zeros.
    fn swing_leg_has_mass(&mut self, decl: &WalkerDeclaration<S>, masses: &[(Expr, bool); 2]) {
        let foot = masses[1].1;
        let segment_has_mass = decl.segments.iter().any(|seg| {
            seg.fields.iter().any(|f| {
                matches!(f.key.text.as_str(), "mass" | "inertia" | "inertia_cm")
                    && !matches!(f.value.number(), Some((x, _)) if x == 0.0)
            })
        });
        if !decl.segments.is_empty() && !foot && !segment_has_mass {
            let add = match self.notation {
                Notation::Macro => "`foot_mass: ..;`",
                Notation::File => "`foot_mass`",
            };
            self.push(
                &decl.keyword,
                format!("walker `{}` has massless legs and feet, so the swing leg's motion is undetermined: give {add} or a segment's `mass` above zero", decl.name.text),
            );
        }
    }

    /// A segment's name differs from the names of the segments before it.
    fn unique_segment_name(&mut self, seg: &Segment<S>, earlier: &[Name<S>]) {
        if let Some(first) = earlier.iter().find(|n| n.text == seg.name.text) {
            self.push(
                &seg.name.at,
                format!(
                    "segment name `{}` is used twice; segment names must be unique",
                    seg.name.text
                ),
            );
            self.push(&first.at, "first used here");
        }
    }

    /// Segment `i`: its keys, that none is missing, the ranges of its numbers, then its
    /// specification.
    fn segment(&mut self, i: usize, seg: &Segment<S>) -> SegmentSpec {
        let fields = self.segment_fields(seg);
        self.required_fields(seg, &fields);
        self.positive_length_and_mass(seg, &fields);
        self.inertia_in_range(seg, &fields);
        self.com_within_segment(seg, &fields);
        self.com_offset_in_range(seg, &fields);
        self.segment_spec(i, seg, &fields)
    }

    /// The fields of a segment by key; unknown keys and keys given twice are refused
    /// (`inertia` and `inertia_cm` are one field given two ways).
    fn segment_fields<'d>(&mut self, seg: &'d Segment<S>) -> Fields<'d, S> {
        let mut seen: HashMap<&'static str, &str> = HashMap::new();
        let mut fields: Fields<'d, S> = HashMap::new();
        for field in &seg.fields {
            let key = field.key.text.as_str();
            let Some(&known) = SEGMENT_KEYS.iter().find(|k| **k == key) else {
                let allowed = match (self.notation, self.walker) {
                    (Notation::Macro, true) => "length, mass, com, inertia (about the proximal joint) or inertia_cm (about the centre of mass)",
                    (Notation::File, true) => "name, length, mass, com, inertia (about the proximal joint) or inertia_cm (about the centre of mass), and a `[segment.joint]` table",
                    (Notation::Macro, false) => "length, mass, com, com_offset (m off the axis, positive forward; optional), inertia (about the proximal joint) or inertia_cm (about the centre of mass)",
                    (Notation::File, false) => "name, length, mass, com, com_offset (m off the axis, positive forward; optional), inertia (about the proximal joint) or inertia_cm (about the centre of mass), and a `[segment.joint]` table",
                };
                self.push(
                    &field.key.at,
                    format!(
                        "unknown key `{key}` in segment `{}`; allowed keys: {allowed}",
                        seg.name.text
                    ),
                );
                continue;
            };
            let slot = if known == "inertia_cm" {
                "inertia"
            } else {
                known
            };
            if let Some(prev) = seen.get(slot) {
                let what = if *prev == key {
                    format!("`{key}` is given twice")
                } else {
                    format!("`{key}` conflicts with `{prev}`: give the moment of inertia once, about the proximal joint (`inertia`) or about the centre of mass (`inertia_cm`)")
                };
                self.push(
                    &field.key.at,
                    format!("{what} in segment `{}`", seg.name.text),
                );
                continue;
            }
            seen.insert(slot, known);
            fields.insert(known, &field.value);
        }
        fields
    }

    /// length, mass, com and one of inertia and inertia_cm are given.
    fn required_fields(&mut self, seg: &Segment<S>, fields: &Fields<S>) {
        for required in ["length", "mass", "com"] {
            if !fields.contains_key(required) {
                self.push(
                    &seg.name.at,
                    format!("segment `{}` is missing `{required}`", seg.name.text),
                );
            }
        }
        if !fields.contains_key("inertia") && !fields.contains_key("inertia_cm") {
            self.push(
                &seg.name.at,
                format!("segment `{}` is missing `inertia` (about the proximal joint) or `inertia_cm` (about the centre of mass)", seg.name.text),
            );
        }
    }

    /// A numeric length (m) or mass (kg) is positive and finite.
    fn positive_length_and_mass(&mut self, seg: &Segment<S>, fields: &Fields<S>) {
        for (k, what) in [("length", "length (m)"), ("mass", "mass (kg)")] {
            if let Some((x, at)) = number(fields, k) {
                // A walker's leg may be massless (Garcia et al. 1998), never negative.
                let massless_allowed = self.walker && k == "mass";
                let ok = if massless_allowed { x >= 0.0 } else { x > 0.0 };
                if !(ok && x.is_finite()) {
                    let range = if massless_allowed {
                        "zero or positive"
                    } else {
                        "positive"
                    };
                    self.push(
                        at,
                        format!(
                            "the {what} of segment `{}` must be {range}, got {x}",
                            seg.name.text
                        ),
                    );
                }
            }
        }
    }

    /// A numeric moment of inertia (kg m^2) is finite, positive about the proximal joint
    /// and non-negative about the centre of mass (a point mass has none).
    fn inertia_in_range(&mut self, seg: &Segment<S>, fields: &Fields<S>) {
        for k in ["inertia", "inertia_cm"] {
            if let Some((x, at)) = number(fields, k) {
                // A walker's massless leg has no inertia about the hip either.
                let about_joint = k == "inertia" && !self.walker;
                let ok = if about_joint { x > 0.0 } else { x >= 0.0 };
                if !ok || !x.is_finite() {
                    self.push(
                        at,
                        format!(
                            "the moment of inertia (kg m^2) of segment `{}` must be {}, got {x}",
                            seg.name.text,
                            if about_joint {
                                "positive"
                            } else {
                                "non-negative"
                            }
                        ),
                    );
                }
            }
        }
        // About the hip a walker's leg has at least the inertia of its mass at its centre
        // (the parallel-axis theorem, I = I_cm + m C^2 with I_cm >= 0): `inertia = 0`
        // for a point mass would make the central inertia negative and the mass matrix
        // indefinite.
        if self.walker {
            if let (Some((i, at)), Some((m, _)), Some((c, _))) = (
                number(fields, "inertia"),
                number(fields, "mass"),
                number(fields, "com"),
            ) {
                let least = m * c * c;
                if i.is_finite() && i < least * (1.0 - 1e-12) {
                    self.push(
                        at,
                        format!(
                            "the moment of inertia (kg m^2) of segment `{}` about its proximal end must be at least mass x com^2 = {least}, got {i}; for a point mass give `inertia_cm = 0`",
                            seg.name.text
                        ),
                    );
                }
            }
        }
    }

    /// A numeric com (m, from the proximal joint) lies on the segment: at least 0 and,
    /// if the length is a number too, at most the length.
    fn com_within_segment(&mut self, seg: &Segment<S>, fields: &Fields<S>) {
        if let Some((c, at)) = number(fields, "com") {
            // A length that is itself out of range (already reported) bounds nothing.
            let length = number(fields, "length")
                .map(|(l, _)| l)
                .filter(|l| *l > 0.0 && l.is_finite());
            let outside = c < 0.0 || !c.is_finite() || length.is_some_and(|l| c > l);
            if outside {
                let range = match length {
                    Some(l) => format!("between 0 and the segment's length {l} m"),
                    None => "at least 0 m (and at most the segment's length)".to_string(),
                };
                self.push(at, format!("the centre of mass of segment `{}` lies outside the segment: `com` is measured from the proximal joint and must be {range}, got {c}", seg.name.text));
            }
        }
    }

    /// A numeric `com_offset` is finite; a walker's segments take none, since the
    /// walkers' derivations put each centre of mass on its leg's axis.
    fn com_offset_in_range(&mut self, seg: &Segment<S>, fields: &Fields<S>) {
        if let Some((d, at)) = number(fields, "com_offset") {
            if !d.is_finite() {
                self.push(at, format!("the centre-of-mass offset `com_offset` (m) of segment `{}` must be finite, got {d}", seg.name.text));
            }
        }
        if self.walker {
            if let Some(field) = seg.fields.iter().find(|f| f.key.text == "com_offset") {
                self.push(&field.key.at, format!("segment `{}` of a walker has a `com_offset`: a walker's centres of mass lie on its legs' axes; remove it", seg.name.text));
            }
        }
    }

    /// The specification of segment `i`, its parameters recorded in the order length,
    /// mass, com, com_offset (if given), inertia; a missing field (already an error)
    /// stands in as 1.
    fn segment_spec(&mut self, i: usize, seg: &Segment<S>, fields: &Fields<S>) -> SegmentSpec {
        let mut expr = |k: &str, role: Role| -> Expr {
            match fields.get(k) {
                Some(v) => self.value(v, role),
                None => Expr::one(),
            }
        };
        let length = expr("length", Role::Length(i));
        let mass = expr("mass", Role::Mass(i));
        let com = expr("com", Role::Com(i));
        let com_offset = match fields.get("com_offset") {
            Some(_) => expr("com_offset", Role::ComOffset(i)),
            None => Expr::zero(),
        };
        let (inertia, inertia_reference) = if fields.contains_key("inertia_cm") {
            (
                expr("inertia_cm", Role::InertiaCm(i)),
                InertiaReference::CentreOfMass,
            )
        } else {
            (
                expr("inertia", Role::InertiaJoint(i)),
                InertiaReference::ProximalJoint,
            )
        };
        SegmentSpec {
            name: seg.name.text.clone(),
            length,
            mass,
            com,
            com_offset,
            inertia,
            inertia_reference,
        }
    }

    /// The joint declared in segment `i`, if any: at most one per segment, a name not
    /// used before, known elements each given once, `torque` without a value and the
    /// others with one, `rest` only with `stiffness`, numeric damping and stiffness not
    /// negative and a numeric rest angle finite.
    fn joint(&mut self, i: usize, seg: &Segment<S>, earlier: &[Name<S>]) -> Option<JointSpec> {
        let (decl, extra) = seg.joints.split_first()?;
        let one_block = match self.notation {
            Notation::Macro => "one `joint` block",
            Notation::File => "one `[segment.joint]` table",
        };
        for more in extra {
            self.push(
                &more.keyword,
                format!("segment `{}` has more than one joint: a segment has one proximal joint, so put all its elements in {one_block}", seg.name.text),
            );
        }
        let name = &decl.name.text;
        if let Some(first) = earlier.iter().find(|n| n.text == *name) {
            self.push(
                &decl.name.at,
                format!("joint name `{name}` is used twice; joint names must be unique"),
            );
            self.push(&first.at, "first used here");
        }
        let elements = self.joint_elements(decl);
        if let (Some((rest, _)), None) = (elements.get("rest"), elements.get("stiffness")) {
            let add = match self.notation {
                Notation::Macro => "`stiffness: k`",
                Notation::File => "`stiffness = k`",
            };
            self.push(
                &rest.at,
                format!("`rest` without `stiffness` in joint `{name}`: the rest angle belongs to the spring; add {add} (N m/rad)"),
            );
        }
        for (key, what) in [
            ("damping", "damping (N m s/rad)"),
            ("stiffness", "stiffness (N m/rad)"),
        ] {
            if let Some((x, at)) = elements
                .get(key)
                .and_then(|(_, v)| v.and_then(Value::number))
            {
                if !(x >= 0.0 && x.is_finite()) {
                    self.push(
                        at,
                        format!("the {what} of joint `{name}` must be zero or positive, got {x}"),
                    );
                }
            }
        }
        if let Some((x, at)) = elements
            .get("rest")
            .and_then(|(_, v)| v.and_then(Value::number))
        {
            if !x.is_finite() {
                self.push(
                    at,
                    format!("the rest angle (rad) of joint `{name}` must be finite, got {x}"),
                );
            }
        }
        if elements.is_empty() {
            // A named free hinge: a label (and maybe a range), nothing in the equations.
            return None;
        }
        let k = self.joint_count;
        self.joint_count += 1;
        let mut value = |key: &str, role: Role| -> Option<Expr> {
            match elements.get(key) {
                Some((_, Some(v))) => Some(self.value(v, role)),
                _ => None,
            }
        };
        let damping = value("damping", Role::Damping(k));
        let stiffness = value("stiffness", Role::Stiffness(k));
        let rest = value("rest", Role::Rest(k));
        Some(JointSpec {
            name: name.clone(),
            segment: i,
            torque: elements.contains_key("torque"),
            damping,
            stiffness,
            rest,
        })
    }

    /// The declared range of a joint (rad), if given once with finite bounds, lower
    /// below upper; `None` (after an error) otherwise.
    fn joint_range(&mut self, decl: &Joint<S>) -> Option<(f64, f64)> {
        let (range, extra) = decl.range.split_first()?;
        let name = &decl.name.text;
        for more in extra {
            self.push(&more.key, format!("`range` is given twice in joint `{name}`"));
        }
        let (lower, upper) = (range.lower.number(), range.upper.number());
        let form = match self.notation {
            Notation::Macro => "`range: [LOWER, UPPER]`",
            Notation::File => "`range = [\"-90deg\", \"0deg\"]`",
        };
        let mut ok = true;
        for (bound, what) in [(lower, "lower"), (upper, "upper")] {
            if let Some((x, at)) = bound {
                if !x.is_finite() {
                    self.push(at, format!("the {what} bound of the range of joint `{name}` must be finite (rad), got {x}; write {form}, the relative angle theta_j - theta_(j-1) from LOWER to UPPER"));
                    ok = false;
                }
            }
        }
        let ((lo, _), (hi, hi_at)) = (lower?, upper?);
        if ok && lo >= hi {
            self.push(hi_at, format!("the range of joint `{name}` is empty or inverted: the lower bound {lo} rad must be below the upper bound {hi} rad; write {form}, LOWER first"));
            ok = false;
        }
        ok.then_some((lo, hi))
    }

    /// No declared joint name is another segment's default label, so that every label
    /// names one joint.
    fn labels_unique(&mut self, decl: &Declaration<S>, labels: &[String]) {
        for (i, seg) in decl.segments.iter().enumerate() {
            let Some(joint) = seg.joints.first() else {
                continue;
            };
            let clash = labels.iter().enumerate().find(|(k, l)| {
                *k != i && **l == joint.name.text && decl.segments[*k].joints.is_empty()
            });
            if let Some((k, _)) = clash {
                let other = &decl.segments[k].name.text;
                self.push(&joint.name.at, format!("joint name `{}` is the default name of the unnamed joint of segment `{other}`; name that joint, or choose another name", joint.name.text));
            }
        }
    }

    /// The segment whose proximal joint `step_point` names: a joint of the chain other
    /// than the first (the pivot, where the leg starts).
    fn step_point(
        &mut self,
        decl: &Declaration<S>,
        name: &Name<S>,
        labels: &[String],
    ) -> Option<usize> {
        let found = labels.iter().position(|l| *l == name.text);
        match found {
            Some(k) if k >= 1 => Some(k),
            _ => {
                let allowed = labels.iter().skip(1).map(|l| format!("`{l}`")).collect::<Vec<_>>();
                let why = if found == Some(0) {
                    format!("`{}` is the chain's first joint, where the leg starts", name.text)
                } else {
                    format!("`{}` is not a joint of model `{}`", name.text, decl.name.text)
                };
                let allowed = if allowed.is_empty() {
                    "this chain has one segment, so it has no joint below its first; leave `step_point` out (the step point is then the chain's distal end)".to_string()
                } else {
                    format!("allowed: {} (or leave `step_point` out for the chain's distal end)", allowed.join(", "))
                };
                self.push(&name.at, format!("`step_point`: {why}; {allowed}"));
                None
            }
        }
    }

    /// The elements of a joint by key; unknown keys, keys given twice, a value for
    /// `torque` and a missing value elsewhere are refused.
    fn joint_elements<'d>(&mut self, decl: &'d Joint<S>) -> Elements<'d, S> {
        let mut elements: Elements<'d, S> = HashMap::new();
        let name = &decl.name.text;
        for element in &decl.elements {
            let key = element.key.text.as_str();
            let at = &element.key.at;
            let Some(&known) = JOINT_ELEMENTS.iter().find(|k| **k == key) else {
                let allowed = match self.notation {
                    Notation::Macro => "`torque` (an input, given at run time), `damping: c` (N m s/rad), `stiffness: k` (N m/rad), `rest: r` (rad, with a stiffness)",
                    Notation::File => "`name`, `torque = true` (an input, given at run time), `damping = c` (N m s/rad), `stiffness = k` (N m/rad), `rest = r` (rad, with a stiffness), `range = [\"-90deg\", \"0deg\"]` (the relative angle's bounds)",
                };
                self.push(
                    at,
                    format!("unknown element `{key}` in joint `{name}`; allowed: {allowed}"),
                );
                continue;
            };
            if elements.contains_key(known) {
                self.push(at, format!("`{key}` is given twice in joint `{name}`"));
                continue;
            }
            match (known, &element.value) {
                ("torque", Some(_)) => self.push(
                    at,
                    format!("`torque` takes no value in joint `{name}`: it declares a torque input (N m), given at run time"),
                ),
                ("torque", None) => {}
                (_, None) => {
                    let example = match (known, self.notation) {
                        ("damping", Notation::Macro) => "`damping: c_knee` (N m s/rad)",
                        ("stiffness", Notation::Macro) => "`stiffness: k_knee` (N m/rad)",
                        (_, Notation::Macro) => "`rest: r_knee` (rad)",
                        ("damping", Notation::File) => "`damping = 0.05` (N m s/rad)",
                        ("stiffness", Notation::File) => "`stiffness = 2.0` (N m/rad)",
                        (_, Notation::File) => "`rest = \"5deg\"` (rad)",
                    };
                    self.push(
                        at,
                        format!("`{key}` in joint `{name}` needs a value, e.g. {example}"),
                    )
                }
                _ => {}
            }
            elements.insert(known, (&element.key, element.value.as_ref()));
        }
        elements
    }
}

/// The number given for `key`, with its location, if it is a number.
fn number<'d, S>(fields: &Fields<'d, S>, key: &str) -> Option<(f64, &'d S)> {
    fields.get(key).and_then(|v| v.number())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Locations are plain numbers here: the order in which the test wrote them.
    type At = u32;

    fn num(x: f64, at: At) -> Value<At> {
        Value::Number(x, at)
    }

    fn field(key: &str, value: Value<At>) -> Field<At> {
        Field {
            key: Name::new(key, 0),
            value,
        }
    }

    fn segment(name: &str, at: At, fields: Vec<Field<At>>) -> Segment<At> {
        Segment {
            name: Name::new(name, at),
            fields,
            joints: Vec::new(),
        }
    }

    fn rod(name: &str, at: At) -> Segment<At> {
        segment(
            name,
            at,
            vec![
                field("length", num(0.5, 1)),
                field("mass", num(2.0, 2)),
                field("com", num(0.25, 3)),
                field("inertia", num(0.2, 4)),
            ],
        )
    }

    fn decl(segments: Vec<Segment<At>>) -> Declaration<At> {
        Declaration {
            notation: Notation::File,
            name: Name::new("m", 100),
            gravity: vec![Gravity {
                keyword: 101,
                value: num(9.81, 102),
            }],
            segments,
            step_point: None,
        }
    }

    fn errors(d: &Declaration<At>) -> Vec<(At, String)> {
        match validate(d) {
            Ok(_) => Vec::new(),
            Err(es) => es.into_iter().map(|e| (e.at, e.message)).collect(),
        }
    }

    #[test]
    fn named_numbers_become_parameters_with_values_in_first_use_order() {
        let mut d = decl(vec![rod("a", 10)]);
        d.gravity[0].value = Value::NamedNumber {
            name: "g".into(),
            value: 9.81,
            at: 102,
        };
        d.segments[0].fields[1].value = Value::NamedNumber {
            name: "m1".into(),
            value: 2.0,
            at: 2,
        };
        let v = validate(&d).expect("valid");
        assert_eq!(v.values, [("g".to_string(), 9.81), ("m1".to_string(), 2.0)]);
        let names: Vec<&str> = v.params.iter().map(|(n, _)| n.text.as_str()).collect();
        assert_eq!(names, ["g", "m1"]);
        assert_eq!(v.params[1].1, [Role::Mass(0)]);
    }

    #[test]
    fn a_named_number_is_range_checked_like_a_number() {
        let mut d = decl(vec![rod("a", 10)]);
        d.segments[0].fields[1].value = Value::NamedNumber {
            name: "m1".into(),
            value: -2.0,
            at: 2,
        };
        assert_eq!(
            errors(&d),
            [(
                2,
                "the mass (kg) of segment `a` must be positive, got -2".to_string()
            )]
        );
    }

    #[test]
    fn an_invalid_value_adds_no_follow_on_error() {
        let mut d = decl(vec![rod("a", 10)]);
        d.segments[0].fields[0].value = Value::Invalid(1);
        assert_eq!(errors(&d), []);
    }

    #[test]
    fn a_length_out_of_range_bounds_no_centre_of_mass() {
        let mut d = decl(vec![rod("a", 10)]);
        d.segments[0].fields[0].value = num(-0.5, 1);
        assert_eq!(
            errors(&d),
            [(
                1,
                "the length (m) of segment `a` must be positive, got -0.5".to_string()
            )]
        );
        d.segments[0].fields[2].value = num(-0.1, 3);
        assert_eq!(errors(&d)[1], (3, "the centre of mass of segment `a` lies outside the segment: `com` is measured from the proximal joint and must be at least 0 m (and at most the segment's length), got -0.1".to_string()));
    }

    #[test]
    fn duplicated_names_point_at_both_uses() {
        let d = decl(vec![rod("a", 10), rod("a", 20)]);
        assert_eq!(
            errors(&d),
            [
                (
                    20,
                    "segment name `a` is used twice; segment names must be unique".to_string()
                ),
                (10, "first used here".to_string())
            ]
        );
    }

    #[test]
    fn a_rest_angle_must_be_finite() {
        let mut d = decl(vec![rod("a", 10)]);
        d.segments[0].joints.push(Joint {
            keyword: 30,
            name: Name::new("hip", 31),
            elements: vec![
                Element {
                    key: Name::new("stiffness", 32),
                    value: Some(num(1.0, 33)),
                },
                Element {
                    key: Name::new("rest", 34),
                    value: Some(num(f64::INFINITY, 35)),
                },
            ],
            range: Vec::new(),
        });
        assert_eq!(
            errors(&d),
            [(
                35,
                "the rest angle (rad) of joint `hip` must be finite, got inf".to_string()
            )]
        );
    }

    #[test]
    fn hints_quote_the_notation_of_the_declaration() {
        let mut d = decl(Vec::new());
        d.gravity.clear();
        let file = errors(&d);
        assert!(file[0]
            .1
            .ends_with("add `gravity = 9.81` (m/s^2) or `gravity = \"9.81 m/s^2\"`"));
        d.notation = Notation::Macro;
        let mac = errors(&d);
        assert!(mac[0]
            .1
            .ends_with("add `gravity: g;` (a parameter) or `gravity: 9.81;` (m/s^2)"));
        assert_eq!(file.len(), 2);
        assert_eq!(mac.len(), 2);
    }

    fn walker(segments: Vec<Segment<At>>, fields: Vec<Field<At>>) -> WalkerDeclaration<At> {
        let d = decl(segments);
        WalkerDeclaration {
            notation: Notation::Macro,
            name: d.name,
            keyword: 99,
            gravity: d.gravity,
            fields,
            dimensionless: Vec::new(),
            segments: d.segments,
        }
    }

    fn walker_errors(d: &WalkerDeclaration<At>) -> Vec<(At, String)> {
        match validate_walker(d) {
            Ok(_) => Vec::new(),
            Err(es) => es.into_iter().map(|e| (e.at, e.message)).collect(),
        }
    }

    #[test]
    fn a_walker_is_its_masses_and_one_leg_with_the_slope_as_a_parameter() {
        let d = walker(
            vec![rod("leg", 10)],
            vec![
                field("hip_mass", Value::Parameter(Name::new("m_hip", 5))),
                field("foot_mass", num(0.0, 6)),
            ],
        );
        let v = validate_walker(&d).expect("valid");
        assert_eq!(v.spec.slope, Expr::sym(Symbol::param(SLOPE_PARAMETER)));
        assert_eq!(v.spec.hip_mass, Expr::sym(Symbol::param("m_hip")));
        assert!(v.spec.leg.foot_mass.is_zero());
        assert_eq!(v.spec.leg.segments.len(), 1);
        assert_eq!(v.params[0].1, [Role::HipMass]);
        assert!(!v.dimensionless);
        // Left out, the point masses are zero; a massless leg is allowed with a foot.
        let mut massless = rod("leg", 10);
        massless.fields[1].value = num(0.0, 2);
        massless.fields[3] = field("inertia_cm", num(0.0, 4));
        let d = walker(
            vec![massless.clone()],
            vec![field("foot_mass", num(1e-9, 6))],
        );
        assert!(validate_walker(&d).unwrap().spec.hip_mass.is_zero());
        let d = walker(vec![massless], vec![]);
        assert_eq!(walker_errors(&d).len(), 1);
        assert!(walker_errors(&d)[0].1.contains("massless legs and feet"));
    }

    #[test]
    fn a_walker_legs_inertia_about_the_hip_is_at_least_its_mass_at_its_centre() {
        // mass 2 kg at 0.25 m: at least 0.125 kg m^2 about the hip.
        let mut point = rod("leg", 10);
        point.fields[3] = field("inertia", num(0.0, 4));
        let e = walker_errors(&walker(vec![point.clone()], Vec::new()));
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, 4);
        assert!(
            e[0].1.contains("at least mass x com^2 = 0.125, got 0"),
            "{}",
            e[0].1
        );
        assert!(e[0].1.contains("`inertia_cm = 0`"));
        // The same point mass about its centre, and exactly m C^2 about the hip, are valid.
        point.fields[3] = field("inertia_cm", num(0.0, 4));
        assert!(validate_walker(&walker(vec![point.clone()], Vec::new())).is_ok());
        point.fields[3] = field("inertia", num(0.125, 4));
        assert!(validate_walker(&walker(vec![point], Vec::new())).is_ok());
    }

    #[test]
    fn a_walker_needs_a_contact_point_and_at_most_a_knee() {
        let none = walker(Vec::new(), Vec::new());
        let e = walker_errors(&none);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, 99);
        assert!(e[0].1.starts_with("walker `m` has no contact point"));
        let three = walker(vec![rod("a", 10), rod("b", 20), rod("c", 30)], Vec::new());
        let e = walker_errors(&three);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, 30);
        let two = walker(vec![rod("thigh", 10), rod("shank", 20)], Vec::new());
        assert_eq!(validate_walker(&two).unwrap().spec.leg.segments.len(), 2);
    }

    #[test]
    fn a_walker_refuses_negative_masses_unknown_keys_and_the_slopes_name() {
        let d = walker(
            vec![rod("leg", 10)],
            vec![
                field("hip_mass", num(-1.0, 5)),
                field("knee_mass", num(1.0, 6)),
                field("foot_mass", Value::Parameter(Name::new("gamma", 7))),
            ],
        );
        let e: Vec<At> = walker_errors(&d).into_iter().map(|(at, _)| at).collect();
        assert_eq!(e, [5, 0, 7]);
        assert!(walker_errors(&d)[0]
            .1
            .contains("must be zero or positive, got -1"));
        // Two values for one parameter (a macro default given twice).
        let mut d = walker(vec![rod("leg", 10)], Vec::new());
        d.segments[0].fields[0].value = Value::NamedNumber {
            name: "L".into(),
            value: 1.0,
            at: 1,
        };
        d.segments[0].fields[2].value = Value::NamedNumber {
            name: "L".into(),
            value: 0.5,
            at: 3,
        };
        // (2 kg at 0.5 m: at least 0.5 kg m^2 about the hip.)
        d.segments[0].fields[3].value = num(0.6, 4);
        let e = walker_errors(&d);
        assert_eq!(
            e,
            [(
                3,
                "parameter `L` is given two values, 1 and 0.5; a parameter has one value"
                    .to_string()
            )]
        );
    }
}
