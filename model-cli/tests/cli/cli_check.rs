//! `limb equations --model FILE --format json|rust` and `limb check` as a user's CI runs
//! them: an unchanged model passes (exit 0), a changed value or element fails (exit 1)
//! with a diff that names the parameter, the equations and the terms, a malformed pinned
//! file or model file is bad input (exit 2), and the printed declaration derives the
//! file's own equations through the macro's parser and validator.

use crate::common::{limb, scratch};
use model_symbolic::equations::printed_equations;
use std::path::{Path, PathBuf};

const SHIPPED: [&str; 4] = ["paper-leg", "leg-with-foot", "arm", "paper-leg-knee-damper"];

/// The text of a shipped model file.
fn fixture(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/models")
        .join(format!("{name}.toml"));
    std::fs::read_to_string(&path).expect("the shipped model file")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// `limb equations --model MODEL --format json` into `dir/pinned.json`.
fn pin(dir: &Path, model: &str) -> PathBuf {
    let (code, stdout, stderr) = limb(&["equations", "--model", model, "--format", "json"]);
    assert_eq!(code, 0, "{stderr}");
    write(dir, "pinned.json", &stdout)
}

fn check(model: &str, pinned: &Path) -> (i32, String, String) {
    limb(&[
        "check",
        "--model",
        model,
        "--against",
        pinned.to_str().unwrap(),
    ])
}

#[test]
fn an_unchanged_model_passes() {
    let dir = scratch("check-unchanged");
    for model in SHIPPED {
        let pinned = pin(&dir, model);
        let (code, stdout, stderr) = check(model, &pinned);
        assert_eq!(code, 0, "{model}: {stdout}{stderr}");
        assert!(stdout.contains("unchanged"), "{stdout}");
    }
    // A file pinned under its path passes under the same path.
    let path = write(&dir, "leg.toml", &fixture("paper-leg"));
    let pinned = pin(&dir, path.to_str().unwrap());
    assert_eq!(check(path.to_str().unwrap(), &pinned).0, 0);
}

#[test]
fn a_changed_mass_fails_naming_the_parameter_and_its_equations() {
    let dir = scratch("check-mass");
    let path = write(&dir, "leg.toml", &fixture("paper-leg"));
    let pinned = pin(&dir, path.to_str().unwrap());
    let heavier = fixture("paper-leg").replace("mass = \"3.3 kg\"", "mass = \"3.5 kg\"");
    assert_ne!(heavier, fixture("paper-leg"));
    std::fs::write(&path, heavier).unwrap();
    let (code, stdout, stderr) = check(path.to_str().unwrap(), &pinned);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(stdout.contains("parameter m2: 3.3 -> 3.5 kg"), "{stdout}");
    // m2 is in the kinetic and potential energies and the mass matrix, not in M[2][2] = I2.
    let line = stdout
        .lines()
        .find(|l| l.starts_with("parameter m2"))
        .unwrap();
    for eq in ["K", "V", "M[1][1]", "EL1"] {
        assert!(
            line.contains(&format!(" {eq},")) || line.contains(&format!(" {eq})")),
            "{eq}: {line}"
        );
    }
    assert!(!line.contains("M[2][2]"), "{line}");
    assert!(
        stdout.contains("0 equations and 1 parameter differ"),
        "{stdout}"
    );
}

#[test]
fn a_knee_damper_shows_the_terms_it_adds() {
    let dir = scratch("check-damper");
    let path = write(&dir, "leg.toml", &fixture("paper-leg"));
    let pinned = pin(&dir, path.to_str().unwrap());
    let damped = fixture("paper-leg").replace(
        "[segment.joint]\nname = \"knee\"\n",
        "[segment.joint]\nname = \"knee\"\ndamping = \"0.1 N m s/rad\"\n",
    );
    assert!(damped.contains("damping"), "the shipped leg names its knee");
    std::fs::write(&path, damped).unwrap();
    let (code, stdout, stderr) = check(path.to_str().unwrap(), &pinned);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stdout.contains("parameter c_knee added: 0.1 N m s/rad"),
        "{stdout}"
    );
    assert!(
        stdout.contains("equation tau_knee (generalised_forces) added"),
        "{stdout}"
    );
    // f2 = ... gains the damper's torque -c_knee (omega2 - omega1) as two terms.
    let f2 = stdout
        .split("equation f2 (forces) changed: 0 terms removed, 2 added\n")
        .nth(1)
        .unwrap_or_else(|| panic!("f2 changed: {stdout}"));
    let added: Vec<&str> = f2.lines().take(2).collect();
    assert!(
        added
            .iter()
            .all(|l| l.starts_with("    added    ") && l.contains("c_knee")),
        "{added:?}"
    );
}

#[test]
fn a_malformed_pinned_file_is_bad_input() {
    let dir = scratch("check-malformed");
    for (name, text) in [
        ("broken.json", "{ \"format\": "),
        ("other.json", "{\"format\": \"something/2\", \"model\": \"x\", \"parameters\": [], \"equations\": []}"),
        ("list.json", "[1, 2, 3]"),
    ] {
        let path = write(&dir, name, text);
        let (code, _, stderr) = check("paper-leg", &path);
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(stderr.contains(&format!("--against {}", path.display())), "{stderr}");
    }
    let (code, _, stderr) = check("paper-leg", &dir.join("missing.json"));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("cannot read it"), "{stderr}");
}

#[test]
fn bad_model_files_are_bad_input_naming_the_key() {
    let dir = scratch("check-bad-model");
    let leg = fixture("paper-leg");
    let cases = [
        (
            "negative mass",
            leg.replace("mass = \"11 kg\"", "mass = -11.0"),
            "mass",
        ),
        (
            "com beyond the segment",
            leg.replace("com = 0.21114", "com = 0.6"),
            "com",
        ),
        (
            "unknown key",
            leg.replace("com = 0.21114", "com = 0.21114\ncolour = \"red\""),
            "colour",
        ),
        (
            "duplicated segment",
            leg.replace("name = \"shank\"", "name = \"thigh\""),
            "thigh",
        ),
        (
            "unit of another quantity",
            leg.replace("length = \"51 cm\"", "length = \"3kg\""),
            "length",
        ),
    ];
    for (what, text, key) in cases {
        assert_ne!(text, leg, "{what}: the fixture changed");
        let path = write(&dir, "bad.toml", &text);
        for args in [
            vec!["equations", "--model", path.to_str().unwrap()],
            vec![
                "check",
                "--model",
                path.to_str().unwrap(),
                "--against",
                "pinned.json",
            ],
        ] {
            let (code, _, stderr) = limb(&args);
            assert_eq!(code, 2, "{what}: {stderr}");
            assert!(stderr.contains("bad.toml:"), "{what}: {stderr}");
            assert!(stderr.contains(key), "{what}: {stderr}");
        }
    }
}

#[test]
fn the_paper_leg_file_derives_the_compiled_legs_equations() {
    let strip = |s: &str| {
        s.lines()
            .skip_while(|l| l.starts_with('#') || l.is_empty())
            .collect::<Vec<_>>()
            .join("\n")
    };
    let (_, compiled, _) = limb(&["equations"]);
    let (code, file, stderr) = limb(&["equations", "--model", "paper-leg"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(strip(&file), strip(&compiled));
}

/// The equations (group, name, text) the macro derives from the `limb_model!` body in
/// a Rust source.
fn macro_equations(source: &str) -> Vec<(String, String, String)> {
    let start = source
        .find("limb_model! {\n")
        .expect("a limb_model! invocation")
        + "limb_model! {\n".len();
    let end = start + source[start..].find("\n}\n").expect("its closing brace");
    let body = &source[start..end];
    let decl: model_macros_core::ast::ModelDecl =
        syn::parse_str(body).unwrap_or_else(|e| panic!("the declaration parses: {e}\n{body}"));
    let v = model_macros_core::validate::validate(&decl)
        .unwrap_or_else(|e| panic!("the declaration validates: {e}\n{body}"));
    printed_equations(&model_symbolic::derive(&v.spec))
        .into_iter()
        .map(|e| (e.group.to_string(), e.name, e.text))
        .collect()
}

#[test]
fn format_rust_round_trips_every_shipped_model() {
    for model in SHIPPED {
        let (code, rust, stderr) = limb(&["equations", "--model", model, "--format", "rust"]);
        assert_eq!(code, 0, "{stderr}");
        let (_, json, _) = limb(&["equations", "--model", model, "--format", "json"]);
        let pinned = model_symbolic::pinned::Pinned::from_json(&json).unwrap();
        let file: Vec<(String, String, String)> = pinned
            .equations
            .into_iter()
            .map(|e| (e.group, e.name, e.text))
            .collect();
        assert_eq!(macro_equations(&rust), file, "{model}:\n{rust}");
        // Every value is in the parameter literal, to the bit.
        for p in &pinned.parameters {
            let line = rust
                .lines()
                .find(|l| l.trim_start().starts_with(&format!("{}: ", p.name)))
                .unwrap_or_else(|| panic!("{model}: {} in the literal\n{rust}", p.name));
            let value: f64 = line
                .split(':')
                .nth(1)
                .unwrap()
                .split(',')
                .next()
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            assert_eq!(value.to_bits(), p.value.to_bits(), "{line}");
        }
    }
}

#[test]
fn equations_out_writes_what_stdout_prints_and_nothing_on_a_bad_path() {
    let dir = scratch("equations-out");
    let out = dir.join("pinned.json");
    let (code, _, stderr) = limb(&[
        "equations",
        "--model",
        "paper-leg",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (_, stdout, _) = limb(&["equations", "--model", "paper-leg", "--format", "json"]);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), stdout);
    assert_eq!(check("paper-leg", &out).0, 0);
    // A directory that does not exist is refused before any work, naming the path.
    let missing = dir.join("no-such-dir").join("x.json");
    let (code, _, stderr) = limb(&["equations", "--out", missing.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("no-such-dir"), "{stderr}");
}
