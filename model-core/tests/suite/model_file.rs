//! Model files: the shipped models read, validated and derived to the same equations as
//! the equivalent `limb_model!` declarations; the paper's leg equal to Table 1; bad
//! input reported with its line, column and allowed range.

use model_core::data::model_file::{shipped, ModelFile, ModelFileError};
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::limb_model;
use model_core::model::leg::{DrivenLeg, PaperLeg};
use model_core::EquationSet;
use model_symbolic::equations::{printed_equations, render_text};
use model_symbolic::InertiaReference;

limb_model! {
    /// The macro twin of `fixtures/models/leg-with-foot.toml`.
    pub LegWithFoot {
        gravity: g;
        segment thigh { length: L1, mass: m1, com: C1, inertia: I1 }
        segment shank { length: L2, mass: m2, com: C2, inertia: I2 }
        segment foot { length: L3, mass: m3, com: C3, inertia_cm: I3 }
    }
}

limb_model! {
    /// The macro twin of `fixtures/models/arm.toml`.
    pub Arm {
        gravity: g;
        segment upper_arm { length: L1, mass: m1, com: C1, inertia_cm: I1 }
        segment forearm { length: L2, mass: m2, com: C2, inertia_cm: I2 }
        segment hand { length: L3, mass: m3, com: C3, inertia_cm: I3 }
    }
}

limb_model! {
    /// The macro twin of `fixtures/models/paper-leg-knee-damper.toml`.
    pub KneeDamperLeg {
        gravity: g;
        segment thigh { length: L1, mass: m1, com: C1, inertia: I1 }
        segment shank {
            length: L2, mass: m2, com: C2, inertia: I2,
            joint knee { damping: c_knee }
        }
    }
}

fn load(name: &str) -> ModelFile {
    ModelFile::shipped(name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The file's derived equations as text, in the format of `EquationSet::to_text`.
fn file_equations(model: &ModelFile) -> String {
    render_text(&printed_equations(&model_symbolic::derive(&model.spec)))
}

/// Equation by equation first (so that a difference names its equation), then the whole
/// text.
fn assert_same_equations(model: &ModelFile, compiled: &EquationSet) {
    let derived = printed_equations(&model_symbolic::derive(&model.spec));
    assert_eq!(derived.len(), compiled.equations.len(), "{}", model.name);
    for (file, macro_) in derived.iter().zip(compiled.equations) {
        assert_eq!(
            (file.name.as_str(), file.group, file.text.as_str()),
            (macro_.name, macro_.group, macro_.text),
            "{}",
            model.name
        );
    }
    assert_eq!(file_equations(model), compiled.to_text());
}

#[test]
fn the_four_shipped_models_parse_and_validate() {
    let names: Vec<&str> = shipped().iter().map(|m| m.name).collect();
    assert_eq!(
        names,
        ["paper-leg", "leg-with-foot", "arm", "paper-leg-knee-damper"]
    );
    for (name, segments, joints, labels) in [
        ("paper-leg", vec!["thigh", "shank"], vec![], vec!["hip", "knee"]),
        (
            "leg-with-foot",
            vec!["thigh", "shank", "foot"],
            vec![],
            vec!["hip", "knee", "ankle"],
        ),
        (
            "arm",
            vec!["upper_arm", "forearm", "hand"],
            vec![],
            vec!["shoulder", "elbow", "wrist"],
        ),
        (
            "paper-leg-knee-damper",
            vec!["thigh", "shank"],
            vec!["knee"],
            vec!["hip", "knee"],
        ),
    ] {
        let model = load(name);
        assert_eq!(model.segment_names, segments, "{name}");
        assert_eq!(model.joint_names, joints, "{name}");
        assert_eq!(model.joint_labels, labels, "{name}");
        assert!(model.joint_ranges.iter().all(Option::is_none), "{name}");
        let step = (name == "leg-with-foot").then(|| "ankle".to_string());
        assert_eq!(model.step_point, step, "{name}");
        assert_eq!(model.spec.segments.len(), segments.len());
        // Every parameter symbol of the derivation has exactly one value.
        let mechanics = model_symbolic::derive(&model.spec);
        let mut symbols: Vec<String> = mechanics
            .parameters()
            .iter()
            .map(|s| s.name.to_string())
            .collect();
        let mut valued: Vec<String> = model.values.iter().map(|(n, _)| n.clone()).collect();
        symbols.sort();
        valued.sort();
        assert_eq!(symbols, valued, "{name}");
    }
}

#[test]
fn the_shipped_files_are_the_fixtures_on_disk() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/models/");
    for m in shipped() {
        let text = std::fs::read_to_string(format!("{dir}{}", m.file_name)).unwrap();
        assert_eq!(text, m.text, "{}", m.file_name);
        let from_disk = ModelFile::from_path(format!("{dir}{}", m.file_name)).unwrap();
        assert_eq!(from_disk.values, load(m.name).values);
    }
}

#[test]
fn the_paper_leg_file_derives_the_equations_of_paper_leg() {
    assert_same_equations(&load("paper-leg"), PaperLeg::equations());
}

#[test]
fn each_shipped_file_derives_the_equations_of_its_macro_twin() {
    assert_same_equations(&load("leg-with-foot"), LegWithFoot::equations());
    assert_same_equations(&load("arm"), Arm::equations());
    assert_same_equations(&load("paper-leg-knee-damper"), KneeDamperLeg::equations());
}

#[test]
fn a_file_with_every_element_derives_the_equations_of_driven_leg() {
    let text = r#"
name = "driven leg"
gravity = 9.81
[[segment]]
name = "thigh"
length = 0.5
mass = 10
com = 0.2
inertia = 0.6
[segment.joint]
name = "hip"
torque = true
damping = 0.1
stiffness = 2.0
rest = "5deg"
[[segment]]
name = "shank"
length = 0.4
mass = 3
com = 0.17
inertia = 0.1
joint = { name = "knee", torque = true, damping = "0.05 N m s/rad", stiffness = "1 N m/rad", rest = 0 }
"#;
    let model = ModelFile::from_toml_str(text, "driven.toml").unwrap();
    assert_same_equations(&model, DrivenLeg::equations());
    assert_eq!(model.joint_names, ["hip", "knee"]);
    assert!(model.spec.joints.iter().all(|j| j.torque));
    let r_hip = model.value("r_hip").unwrap();
    assert!((r_hip - 5f64.to_radians()).abs() < 1e-15);
    assert_eq!(model.value("c_knee"), Some(0.05));
}

#[test]
fn the_paper_leg_file_holds_the_bulgarian_leg_of_table_1() {
    let table = PopulationTable::embedded().unwrap();
    let chain = table
        .get("bulgarian")
        .unwrap()
        .chain_parameters(InertiaConvention::Paper);
    let model = load("paper-leg");
    let close = |symbol: &str, expected: f64| {
        let got = model.value(symbol).unwrap();
        assert!(
            (got - expected).abs() <= 1e-14 * expected.abs(),
            "{symbol}: file {got}, Table 1 {expected}"
        );
    };
    close("g", chain.gravity);
    for (i, s) in chain.segments.iter().enumerate() {
        let n = i + 1;
        close(&format!("L{n}"), s.length);
        close(&format!("m{n}"), s.mass);
        close(&format!("C{n}"), s.com);
        close(&format!("I{n}"), s.inertia);
    }
    assert_eq!(model.values.len(), 9);
    // In first-use order: gravity, then segment by segment.
    let order: Vec<&str> = model.values.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(order, ["g", "L1", "m1", "C1", "I1", "L2", "m2", "C2", "I2"]);
}

#[test]
fn the_foot_and_the_arm_declare_their_inertia_about_the_centre_of_mass() {
    let foot = load("leg-with-foot");
    assert_eq!(
        foot.spec.segments[2].inertia_reference,
        InertiaReference::CentreOfMass
    );
    // "37.86 kg cm^2" in SI.
    assert!((foot.value("I3").unwrap() - 37.86e-4).abs() < 1e-16);
    // The thigh and shank are the paper leg's.
    assert_eq!(foot.values[..9], load("paper-leg").values[..]);
    let arm = load("arm");
    assert!(arm
        .spec
        .segments
        .iter()
        .all(|s| s.inertia_reference == InertiaReference::CentreOfMass));
    assert_eq!(arm.value("g"), Some(9.80665));
    assert_eq!(load("paper-leg-knee-damper").value("c_knee"), Some(0.1));
}

// ---------------------------------------------------------------------------------
// Bad input: each error at its line and column, with the allowed range.

/// A valid two-segment file whose shank's lines are `shank`.
fn leg_with_shank(shank: &str) -> String {
    format!(
        "name = \"leg\"\ngravity = 9.81\n\n[[segment]]\nname = \"thigh\"\nlength = 0.5\nmass = 10.0\ncom = 0.2\ninertia = 0.6\n\n[[segment]]\n{shank}\n"
    )
}

/// The lines of the error report of `text`, which must be invalid.
fn errors(text: &str) -> Vec<String> {
    match ModelFile::from_toml_str(text, "leg.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string().lines().map(str::to_string).collect(),
    }
}

const SHANK: &str = "name = \"shank\"\nlength = 0.4\nmass = 3.0\ncom = 0.17\ninertia = 0.1";

#[test]
fn the_base_file_of_the_bad_input_tests_is_valid() {
    let model = ModelFile::from_toml_str(&leg_with_shank(SHANK), "leg.toml").unwrap();
    assert_eq!(model.name, "leg");
}

#[test]
fn a_negative_mass_is_refused_at_its_value() {
    let shank = SHANK.replace("mass = 3.0", "mass = -3.0");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:14:8: the mass (kg) of segment `shank` must be positive, got -3"]
    );
    let shank = SHANK.replace("mass = 3.0", "mass = \"-3 kg\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:14:8: the mass (kg) of segment `shank` must be positive, got -3"]
    );
}

#[test]
fn a_centre_of_mass_beyond_the_segment_is_refused_with_the_range() {
    let shank = SHANK.replace("com = 0.17", "com = \"45 cm\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:15:7: the centre of mass of segment `shank` lies outside the segment: `com` is measured from the proximal joint and must be between 0 and the segment's length 0.4 m, got 0.45"]
    );
}

#[test]
fn an_unknown_key_is_refused_with_the_allowed_keys() {
    let shank = format!("{SHANK}\ndensity = 1100");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:17:1: unknown key `density` in segment `shank`; allowed keys: name, length, mass, com, com_offset (m off the axis, positive forward; optional), inertia (about the proximal joint) or inertia_cm (about the centre of mass), and a `[segment.joint]` table"]
    );
    assert_eq!(
        errors(&format!("colour = \"red\"\n{}", leg_with_shank(SHANK))),
        ["leg.toml:1:1: unknown key `colour` at the top of the model file; allowed keys: name, gravity, step_point and `[[segment]]` tables (a chain) or a `[walker]` table (a walker)"]
    );
}

#[test]
fn a_duplicated_segment_name_points_at_both() {
    let shank = SHANK.replace("\"shank\"", "\"thigh\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        [
            "leg.toml:12:8: segment name `thigh` is used twice; segment names must be unique",
            "leg.toml:5:8: first used here"
        ]
    );
}

#[test]
fn a_unit_that_does_not_fit_the_key_names_the_key_and_the_units_allowed() {
    let shank = SHANK.replace("length = 0.4", "length = \"3kg\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:13:10: `length` of segment `shank`: `3kg`: unknown length unit `kg`; accepted: `m`, `cm`, `mm`"]
    );
    let shank = SHANK.replace("inertia = 0.1", "inertia = \"0.1 kg\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:16:11: `inertia` of segment `shank`: `0.1 kg`: unknown moment of inertia unit `kg`; accepted: `kg m^2`, `kg cm^2`, `kg mm^2`, `kg*m^2`, `kg*cm^2`, `kgm^2`, `kgcm^2`"]
    );
    let shank = SHANK.replace("mass = 3.0", "mass = true");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:14:8: `mass` of segment `shank` must be a number in kg or a string with a unit (`kg`, `g`), got a boolean"]
    );
}

#[test]
fn units_convert_to_si() {
    let shank = "name = \"shank\"\nlength = \"40cm\"\nmass = \"3000 g\"\ncom = \"170 mm\"\ninertia = \"1000kg cm^2\"";
    let text = leg_with_shank(shank).replace("gravity = 9.81", "gravity = \"981 cm/s^2\"");
    let model = ModelFile::from_toml_str(&text, "leg.toml").unwrap();
    let close = |symbol: &str, expected: f64| {
        let got = model.value(symbol).unwrap();
        assert!((got - expected).abs() < 1e-15, "{symbol}: {got}");
    };
    close("g", 9.81);
    close("L2", 0.4);
    close("m2", 3.0);
    close("C2", 0.17);
    close("I2", 0.1);
}

#[test]
fn rest_without_stiffness_and_a_joint_name_twice_are_refused() {
    let text = leg_with_shank(&format!(
        "{SHANK}\n[segment.joint]\nname = \"knee\"\ndamping = 0.1\nrest = \"5deg\""
    ));
    assert_eq!(
        errors(&text),
        ["leg.toml:20:1: `rest` without `stiffness` in joint `knee`: the rest angle belongs to the spring; add `stiffness = k` (N m/rad)"]
    );
    let text = leg_with_shank(SHANK)
        .replace(
            "inertia = 0.6\n",
            "inertia = 0.6\njoint = { name = \"knee\", torque = true }\n",
        )
        .replace(
            "inertia = 0.1",
            "inertia = 0.1\njoint = { name = \"knee\", stiffness = 2.0 }",
        );
    assert_eq!(
        errors(&text),
        [
            "leg.toml:18:18: joint name `knee` is used twice; joint names must be unique",
            "leg.toml:10:18: first used here"
        ]
    );
}

#[test]
fn missing_fields_are_named_and_a_joint_without_elements_is_a_free_hinge() {
    let shank = "name = \"shank\"\nlength = 0.4\ncom = 0.17\n[segment.joint]\nname = \"knee\"\ntorque = false";
    assert_eq!(
        errors(&leg_with_shank(shank)),
        [
            "leg.toml:12:8: segment `shank` is missing `mass`",
            "leg.toml:12:8: segment `shank` is missing `inertia` (about the proximal joint) or `inertia_cm` (about the centre of mass)",
        ]
    );
    assert_eq!(
        errors("gravity = 9.81\n"),
        [
            "leg.toml:1:1: the model file has no `name`: add `name = \"...\"` at the top",
            "leg.toml:1:1: model `leg.toml` has no segments: add at least one `[[segment]]` table with `name`, `length`, `mass`, `com` and `inertia` (or `inertia_cm`)"
        ]
    );
}

#[test]
fn every_error_is_listed_not_only_the_first() {
    let shank =
        "name = \"shank\"\nlength = -0.4\nmass = 0\ncom = 0.17\ninertia = 0.1\nstiffness = 3";
    let text = leg_with_shank(shank).replace("gravity = 9.81", "gravity = -9.81");
    assert_eq!(
        errors(&text),
        [
            "leg.toml:2:11: gravity must be positive (m/s^2), got -9.81",
            "leg.toml:17:1: unknown key `stiffness` in segment `shank`; allowed keys: name, length, mass, com, com_offset (m off the axis, positive forward; optional), inertia (about the proximal joint) or inertia_cm (about the centre of mass), and a `[segment.joint]` table",
            "leg.toml:13:10: the length (m) of segment `shank` must be positive, got -0.4",
            "leg.toml:14:8: the mass (kg) of segment `shank` must be positive, got 0",
        ]
    );
}

#[test]
fn a_syntax_error_is_reported_at_its_place() {
    let e = errors("name = \"leg\"\ngravity = = 9.81\n");
    assert_eq!(e.len(), 1);
    assert!(e[0].starts_with("leg.toml:2:11: "), "{e:?}");
    let e = errors("name = \"leg\"\nname = \"again\"\n");
    assert_eq!(e, ["leg.toml:2:1: duplicate key `name` in document root"]);
}

#[test]
fn segment_and_joint_names_must_be_identifiers() {
    let shank = SHANK.replace("\"shank\"", "\"lower leg\"");
    assert_eq!(
        errors(&leg_with_shank(&shank)),
        ["leg.toml:12:8: the name `lower leg` of segment 2 must be letters, digits and `_`, starting with a letter or `_`, and not a Rust keyword (it names the segment in the equations and in the equivalent `limb_model!` declaration)"]
    );
}

#[test]
fn a_file_that_cannot_be_read_is_an_error_naming_the_path() {
    let e = ModelFile::from_path("no/such/model.toml").unwrap_err();
    assert!(matches!(e, ModelFileError::Read { .. }));
    assert!(
        e.to_string()
            .starts_with("no/such/model.toml: cannot read the model file: "),
        "{e}"
    );
}

#[test]
fn load_takes_a_shipped_name_or_a_path() {
    assert_eq!(ModelFile::load("paper-leg").unwrap().name, "paper leg");
    let e = ModelFile::load("paper_leg").unwrap_err().to_string();
    assert_eq!(e, "unknown model `paper_leg`: the shipped models are `paper-leg`, `leg-with-foot`, `arm`, `paper-leg-knee-damper`; a file is given by its path (ending in `.toml` or `.bioMod`)");
    let e = ModelFile::load("missing.toml").unwrap_err();
    assert!(matches!(e, ModelFileError::Read { .. }));
}

/// The shipped files run at run time (`RuntimeModel`) exactly as their macro twins
/// compiled with the files' values: accelerations and state Jacobian to 1e-14 at
/// states across the swing.
#[test]
fn the_shipped_files_and_their_macro_twins_give_the_same_accelerations_and_jacobian() {
    use model_core::model::runtime::RuntimeModel;
    use model_core::Dynamics;

    fn check(name: &str, twin: &dyn Dynamics) {
        let file = load(name);
        let runtime = RuntimeModel::new(&file.spec, &file.values).expect("a runtime model");
        let n = twin.dof();
        assert_eq!(runtime.dof(), n, "{name}");
        for k in 0..25 {
            let s = k as f64;
            let q: Vec<f64> = (0..n).map(|i| 0.9 * (0.7 * s + i as f64).sin()).collect();
            let w: Vec<f64> = (0..n)
                .map(|i| 3.0 * (1.3 * s - 2.0 * i as f64).cos())
                .collect();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            runtime.accelerations(&q, &w, &mut a);
            twin.accelerations(&q, &w, &mut b);
            let (mut ja, mut jb) = (vec![0.0; 4 * n * n], vec![0.0; 4 * n * n]);
            runtime.state_jacobian(&q, &w, &mut ja);
            twin.state_jacobian(&q, &w, &mut jb);
            for (what, got, want) in [("theta''", &a, &b), ("jacobian", &ja, &jb)] {
                let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (g, e) in got.iter().zip(want.iter()) {
                    assert!((g - e).abs() <= 1e-14 * scale, "{name} {what}: {g} vs {e}");
                }
            }
        }
    }

    let v = |file: &ModelFile, symbol: &str| file.value(symbol).expect("a value");
    let leg = load("paper-leg");
    check(
        "paper-leg",
        &PaperLeg::new(model_core::model::leg::PaperLegParams {
            g: v(&leg, "g"),
            L1: v(&leg, "L1"),
            m1: v(&leg, "m1"),
            C1: v(&leg, "C1"),
            I1: v(&leg, "I1"),
            L2: v(&leg, "L2"),
            m2: v(&leg, "m2"),
            C2: v(&leg, "C2"),
            I2: v(&leg, "I2"),
        }),
    );
    let damper = load("paper-leg-knee-damper");
    check(
        "paper-leg-knee-damper",
        &KneeDamperLeg::new(KneeDamperLegParams {
            g: v(&damper, "g"),
            L1: v(&damper, "L1"),
            m1: v(&damper, "m1"),
            C1: v(&damper, "C1"),
            I1: v(&damper, "I1"),
            L2: v(&damper, "L2"),
            m2: v(&damper, "m2"),
            C2: v(&damper, "C2"),
            I2: v(&damper, "I2"),
            c_knee: v(&damper, "c_knee"),
        }),
    );
    let foot = load("leg-with-foot");
    check(
        "leg-with-foot",
        &LegWithFoot::new(LegWithFootParams {
            g: v(&foot, "g"),
            L1: v(&foot, "L1"),
            m1: v(&foot, "m1"),
            C1: v(&foot, "C1"),
            I1: v(&foot, "I1"),
            L2: v(&foot, "L2"),
            m2: v(&foot, "m2"),
            C2: v(&foot, "C2"),
            I2: v(&foot, "I2"),
            L3: v(&foot, "L3"),
            m3: v(&foot, "m3"),
            C3: v(&foot, "C3"),
            I3: v(&foot, "I3"),
        }),
    );
    let arm = load("arm");
    check(
        "arm",
        &Arm::new(ArmParams {
            g: v(&arm, "g"),
            L1: v(&arm, "L1"),
            m1: v(&arm, "m1"),
            C1: v(&arm, "C1"),
            I1: v(&arm, "I1"),
            L2: v(&arm, "L2"),
            m2: v(&arm, "m2"),
            C2: v(&arm, "C2"),
            I2: v(&arm, "I2"),
            L3: v(&arm, "L3"),
            m3: v(&arm, "m3"),
            C3: v(&arm, "C3"),
            I3: v(&arm, "I3"),
        }),
    );
}

/// `leg_with_shank` with a three-segment foot appended and `top` at the top.
fn leg_with_foot(top: &str, shank_joint: &str, foot_joint: &str) -> String {
    format!(
        "name = \"leg\"\ngravity = 9.81\n{top}\n[[segment]]\nname = \"thigh\"\nlength = 0.5\nmass = 10.0\ncom = 0.2\ninertia = 0.6\n\n[[segment]]\n{SHANK}\n{shank_joint}\n[[segment]]\nname = \"foot\"\nlength = 0.25\nmass = 1.0\ncom = 0.1\ninertia_cm = 0.004\n{foot_joint}\n"
    )
}

#[test]
fn unnamed_joints_get_the_default_label_and_named_free_hinges_add_no_element() {
    let text = leg_with_foot("", "[segment.joint]\nname = \"knee\"\n", "");
    let model = ModelFile::from_toml_str(&text, "leg.toml").unwrap();
    assert_eq!(model.joint_labels, ["thigh_joint", "knee", "foot_joint"]);
    assert!(model.joint_names.is_empty());
    assert!(model.spec.joints.is_empty());
    assert_eq!(model.step_point, None);
    // A declared name equal to another joint's default label would name two joints.
    let text = leg_with_foot("", "[segment.joint]\nname = \"foot_joint\"\n", "");
    assert_eq!(
        errors(&text),
        ["leg.toml:18:8: joint name `foot_joint` is the default name of the unnamed joint of segment `foot`; name that joint, or choose another name"]
    );
}

#[test]
fn a_joint_range_is_read_in_rad_from_angles_with_units() {
    let knee = "[segment.joint]\nname = \"knee\"\nrange = [\"-90deg\", \"0deg\"]\n";
    let ankle = "[segment.joint]\nname = \"ankle\"\nrange = [1.0, \"2 rad\"]\ntorque = true\n";
    let model = ModelFile::from_toml_str(&leg_with_foot("", knee, ankle), "leg.toml").unwrap();
    assert_eq!(model.joint_labels, ["thigh_joint", "knee", "ankle"]);
    let (lo, hi) = model.joint_ranges[1].unwrap();
    assert!((lo + std::f64::consts::FRAC_PI_2).abs() < 1e-15 && hi == 0.0);
    assert_eq!(model.joint_ranges[2], Some((1.0, 2.0)));
    assert_eq!(model.joint_ranges[0], None);
    // Only the ankle has an element: a range adds none, and no parameter.
    assert_eq!(model.joint_names, ["ankle"]);
    assert!(model.values.iter().all(|(n, _)| !n.is_empty()));
}

#[test]
fn a_bad_joint_range_is_refused_at_its_value_with_the_allowed_form() {
    let with = |range: &str| {
        leg_with_foot(
            "",
            &format!("[segment.joint]\nname = \"knee\"\nrange = {range}\n"),
            "",
        )
    };
    let e = errors(&with("[\"0deg\", \"-90deg\"]"));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("leg.toml:19:18: the range of joint `knee` is empty or inverted: the lower bound 0 rad must be below the upper bound -1.5707963267948966 rad; write `range = [\"-90deg\", \"0deg\"]`"), "{}", e[0]);
    let e = errors(&with("\"-90deg..0deg\""));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("leg.toml:19:9: `range` of joint `knee` is an array of two angles"), "{}", e[0]);
    let e = errors(&with("[\"1deg\"]"));
    assert!(e[0].contains("has 1 values; it has two"), "{}", e[0]);
    let e = errors(&with("[\"1 m\", 2.0]"));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("leg.toml:19:10: the lower bound in `range` of joint `knee`"), "{}", e[0]);
}

#[test]
fn the_step_point_names_a_joint_below_the_first() {
    let named = |top: &str| {
        leg_with_foot(
            top,
            "[segment.joint]\nname = \"knee\"\n",
            "[segment.joint]\nname = \"ankle\"\n",
        )
    };
    let model = ModelFile::from_toml_str(&named("step_point = \"ankle\""), "leg.toml").unwrap();
    assert_eq!(model.step_point.as_deref(), Some("ankle"));
    let e = errors(&named("step_point = \"toe\""));
    assert_eq!(e, ["leg.toml:3:14: `step_point`: `toe` is not a joint of model `leg`; allowed: `knee`, `ankle` (or leave `step_point` out for the chain's distal end)"]);
    let e = errors(&named("step_point = \"thigh_joint\""));
    assert!(e[0].contains("`thigh_joint` is the chain's first joint, where the leg starts"), "{}", e[0]);
    let e = errors(&named("step_point = 2"));
    assert!(e[0].starts_with("leg.toml:3:14: `step_point` names the joint"), "{}", e[0]);
}
