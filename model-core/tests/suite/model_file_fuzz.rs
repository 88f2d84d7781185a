//! Parser fuzzing of model files, bounded to run in the normal suite: random bytes,
//! random documents from a grammar of near-model files, and mutations of the shipped
//! models never panic, and each gives either a model that satisfies the declaration's
//! rules or errors that each name a place in the file.

use model_core::data::model_file::{shipped, ModelFile};
use model_symbolic::InertiaReference;
use proptest::prelude::*;
use proptest::test_runner::Config;

const ORIGIN: &str = "fuzz.toml";

/// What every outcome must satisfy: a model obeys the rules the validation promises;
/// an error report is one `fuzz.toml:LINE:COL: message` line per error, each place in
/// the text.
fn check_outcome(text: &str) -> Result<(), TestCaseError> {
    match ModelFile::from_toml_str(text, ORIGIN) {
        Ok(model) => check_model(&model),
        Err(e) => {
            let lines_in_text = text.lines().count() + 1;
            let report = e.to_string();
            prop_assert!(!e.errors().is_empty());
            prop_assert_eq!(report.lines().count(), e.errors().len(), "{}", report);
            for (line, error) in report.lines().zip(e.errors()) {
                prop_assert!(
                    line.starts_with(&format!("{ORIGIN}:{}: ", error.at)),
                    "{}",
                    line
                );
                prop_assert!(error.at.line >= 1 && error.at.line <= lines_in_text);
                prop_assert!(error.at.column >= 1);
                prop_assert!(!error.message.is_empty());
            }
            Ok(())
        }
    }
}

fn check_model(model: &ModelFile) -> Result<(), TestCaseError> {
    let value = |name: String| model.value(&name).expect("every parameter has a value");
    prop_assert!(!model.name.trim().is_empty());
    prop_assert!(!model.spec.segments.is_empty());
    prop_assert!(value("g".into()) > 0.0);
    for (i, segment) in model.spec.segments.iter().enumerate() {
        let n = i + 1;
        let (l, m, c, inertia) = (
            value(format!("L{n}")),
            value(format!("m{n}")),
            value(format!("C{n}")),
            value(format!("I{n}")),
        );
        prop_assert!(l > 0.0 && l.is_finite());
        prop_assert!(m > 0.0 && m.is_finite());
        prop_assert!((0.0..=l).contains(&c));
        match segment.inertia_reference {
            InertiaReference::ProximalJoint => prop_assert!(inertia > 0.0 && inertia.is_finite()),
            InertiaReference::CentreOfMass => prop_assert!(inertia >= 0.0 && inertia.is_finite()),
        }
    }
    for (joint, name) in model.spec.joints.iter().zip(&model.joint_names) {
        prop_assert_eq!(&joint.name, name);
        prop_assert!(joint.torque || joint.damping.is_some() || joint.stiffness.is_some());
        prop_assert!(joint.rest.is_none() || joint.stiffness.is_some());
    }
    let mut names: Vec<&String> = model.values.iter().map(|(n, _)| n).collect();
    let all = names.len();
    names.sort();
    names.dedup();
    prop_assert_eq!(names.len(), all, "each parameter once");
    Ok(())
}

// ---------------------------------------------------------------------------------
// A grammar of near-model files.

/// A value for any key: mostly plausible numbers and quantities, sometimes anything.
fn any_value() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        (0.0f64..2.0).prop_map(|x| format!("{x}")),
        (-2.0f64..0.0).prop_map(|x| format!("{x}")),
        (0i64..20).prop_map(|i| i.to_string()),
        Just("0".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
    ];
    let unit = prop::sample::select(vec![
        "m",
        "cm",
        "mm",
        "kg",
        "g",
        "kg m^2",
        "kg cm^2",
        "m/s^2",
        "N m s/rad",
        "N m/rad",
        "deg",
        "rad",
        "s",
        "furlong",
        "",
        " ",
    ]);
    let quantity = ((-1.0f64..100.0), unit).prop_map(|(x, u)| format!("\"{x}{u}\""));
    prop_oneof![
        4 => number,
        3 => quantity,
        1 => prop::bool::ANY.prop_map(|b| b.to_string()),
        1 => Just("1979-05-27".to_string()),
        1 => Just("[1, 2]".to_string()),
        1 => Just("{ a = 1 }".to_string()),
        1 => "[a-z ]{0,8}".prop_map(|s| format!("\"{s}\"")),
    ]
}

/// `key = value` lines from the keys of a segment, a joint, or the top level.
fn lines(keys: Vec<&'static str>, max: usize) -> impl Strategy<Value = String> {
    prop::collection::vec((prop::sample::select(keys), any_value()), 0..max).prop_map(|pairs| {
        pairs
            .into_iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect()
    })
}

fn name_line() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "name = \"thigh\"\n",
        "name = \"shank\"\n",
        "name = \"knee\"\n",
        "name = \"a b\"\n",
        "name = \"type\"\n",
        "name = 3\n",
        "",
    ])
    .prop_map(str::to_string)
}

fn joint() -> impl Strategy<Value = String> {
    let well_formed = (
        prop::sample::select(vec!["hip", "knee", "ankle", "wrist", "elbow", "shoulder"]),
        prop::bool::ANY,
        0.0f64..1.0,
        prop::option::of((0.0f64..5.0, -1.0f64..1.0)),
    )
        .prop_map(|(name, torque, c, spring)| {
            let spring = spring.map_or(String::new(), |(k, r)| {
                format!("stiffness = \"{k} N m/rad\"\nrest = {r}\n")
            });
            format!(
                "[segment.joint]\nname = \"{name}\"\ntorque = {torque}\ndamping = {c}\n{spring}"
            )
        });
    let arbitrary = (
        prop::sample::select(vec!["[segment.joint]\n", "[[segment.joint]]\n"]),
        name_line(),
        lines(
            vec![
                "torque",
                "damping",
                "stiffness",
                "rest",
                "viscosity",
                "name",
            ],
            5,
        ),
    )
        .prop_map(|(header, name, body)| format!("{header}{name}{body}"));
    prop_oneof![2 => well_formed, 1 => arbitrary]
}

fn segment() -> impl Strategy<Value = String> {
    let well_formed = (
        prop::sample::select(vec![
            "thigh",
            "shank",
            "foot",
            "hand",
            "upper_arm",
            "forearm",
            "trunk",
            "head",
            "tail",
            "link",
            "rod",
            "arm",
        ]),
        0.1f64..1.0,
        0.5f64..20.0,
        0.0f64..1.05,
        prop::sample::select(vec!["inertia", "inertia_cm"]),
        0.0f64..1.0,
    )
        .prop_map(|(name, l, m, c_fraction, key, i)| {
            format!(
                "name = \"{name}\"\nlength = {l}\nmass = {m}\ncom = {}\n{key} = {i}\n",
                c_fraction * l
            )
        });
    let arbitrary = (
        name_line(),
        lines(
            vec![
                "length",
                "mass",
                "com",
                "inertia",
                "inertia_cm",
                "density",
                "gravity",
            ],
            7,
        ),
    )
        .prop_map(|(name, body)| format!("{name}{body}"));
    (
        prop_oneof![6 => well_formed, 1 => arbitrary],
        prop_oneof![2 => Just(None), 1 => joint().prop_map(Some)],
    )
        .prop_map(|(body, joint)| format!("[[segment]]\n{body}{}", joint.unwrap_or_default()))
}

fn document() -> impl Strategy<Value = String> {
    (
        prop_oneof![
            8 => Just("name = \"model\"\n"),
            1 => Just("name = \"\"\n"),
            1 => Just(""),
        ],
        prop_oneof![
            4 => Just("gravity = 9.81\n"),
            4 => Just("gravity = \"9.8 m/s^2\"\n"),
            1 => Just(""),
        ],
        prop_oneof![
            8 => Just(String::new()),
            1 => lines(vec!["gravity", "joint", "colour", "segment"], 2),
        ],
        prop::collection::vec(segment(), 0..4),
    )
        .prop_map(|(name, gravity, extra, segments)| {
            format!("{name}{gravity}{extra}\n{}", segments.join("\n"))
        })
}

// ---------------------------------------------------------------------------------
// Mutations of the shipped files.

#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    ChangeNumber(usize, f64),
    ChangeUnit(usize, &'static str),
    SwapKeys(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let unit = prop::sample::select(vec![
        "kg",
        "cm",
        "mm",
        "m",
        "deg",
        "kg cm^2",
        "N m s/rad",
        "m/s^2",
        "s",
        "",
        "%",
    ]);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), -1.0f64..2.0).prop_map(|(i, x)| Mutation::ChangeNumber(i, x)),
        (any::<usize>(), unit).prop_map(|(i, u)| Mutation::ChangeUnit(i, u)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapKeys(i, j)),
    ]
}

/// The line's key and the rest from the `=` on, for a `key = value` line.
fn split_key(line: &str) -> Option<(&str, &str)> {
    let eq = line.find('=')?;
    (!line.trim_start().starts_with('#')).then(|| (line[..eq].trim_end(), &line[eq..]))
}

fn apply(text: &str, mutation: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = lines.len();
    match *mutation {
        Mutation::DeleteLine(i) => {
            lines.remove(i % n);
        }
        Mutation::DuplicateLine(i) => {
            let line = lines[i % n].clone();
            lines.insert(i % n, line);
        }
        Mutation::ChangeNumber(i, x) => {
            let line = &mut lines[i % n];
            if let Some(start) = line.find(|c: char| c.is_ascii_digit()) {
                let end = line[start..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                    .map_or(line.len(), |e| start + e);
                line.replace_range(start..end, &format!("{x}"));
            }
        }
        Mutation::ChangeUnit(i, unit) => {
            let line = &mut lines[i % n];
            let quotes = (line.find('"'), line.rfind('"'));
            if let (Some(open), Some(close)) = quotes.0.zip(quotes.1).filter(|(o, c)| o < c).unzip()
            {
                let inner = &line[open + 1..close];
                if let Some(u) = inner.find(|c: char| c.is_ascii_alphabetic()) {
                    let number = inner[..u].to_string();
                    line.replace_range(open + 1..close, &format!("{number}{unit}"));
                }
            }
        }
        Mutation::SwapKeys(i, j) => {
            let (a, b) = (lines[i % n].clone(), lines[j % n].clone());
            if let (Some((ka, ra)), Some((kb, rb))) = (split_key(&a), split_key(&b)) {
                lines[i % n] = format!("{kb} {ra}");
                lines[j % n] = format!("{ka} {rb}");
            }
        }
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(Config { cases: 256, failure_persistence: None, ..Config::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        check_outcome(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn random_near_model_documents_give_a_valid_model_or_placed_errors(text in document()) {
        check_outcome(&text)?;
    }

    #[test]
    fn mutated_shipped_files_give_a_valid_model_or_placed_errors(
        which in 0usize..4,
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = shipped()[which].text.to_string();
        for m in &mutations {
            text = apply(&text, m);
        }
        check_outcome(&text)?;
    }
}

/// The grammar reaches both outcomes, so the properties above test something.
#[test]
fn the_grammar_produces_valid_and_invalid_files() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut valid, mut invalid) = (0, 0);
    for _ in 0..256 {
        let text = document().new_tree(&mut runner).unwrap().current();
        match ModelFile::from_toml_str(&text, ORIGIN) {
            Ok(_) => valid += 1,
            Err(_) => invalid += 1,
        }
    }
    assert!(
        valid >= 20 && invalid >= 20,
        "valid {valid}, invalid {invalid}"
    );
}

/// A mutation that changes a number to one out of range is caught at that line.
#[test]
fn a_mutated_mass_is_reported_at_its_line() {
    let text = shipped()[0].text;
    let line = text.lines().position(|l| l.starts_with("mass")).unwrap();
    let mutated = apply(text, &Mutation::ChangeNumber(line, -0.5));
    let e = ModelFile::from_toml_str(&mutated, ORIGIN).unwrap_err();
    assert_eq!(e.errors().len(), 1, "{e}");
    assert_eq!(e.errors()[0].at.line, line + 1);
    assert!(e.errors()[0].message.contains("must be positive"), "{e}");
}
