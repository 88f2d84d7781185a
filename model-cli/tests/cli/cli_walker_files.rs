//! Walkers from model files as a user runs them: `limb walk --model FILE` finds the
//! gait of the shipped walker with the same numbers, `limb equations` prints a walker's
//! derivation, and a walker file's mistakes are bad input listed at their lines.

use crate::common::{limb, scratch};

fn fixture(name: &str) -> String {
    format!("{}/../fixtures/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = limb(args);
    assert_eq!(code, 0, "{stderr}");
    serde_json::from_str(&stdout).expect("valid JSON")
}

#[test]
fn a_walker_file_walks_as_the_shipped_walker_with_its_numbers() {
    let file = fixture("compass-walker.toml");
    let from_file = json(&["walk", "--model", &file, "--slope", "3deg", "--json"]);
    let shipped = json(&["walk", "--model", "compass", "--slope", "3deg", "--json"]);
    assert_eq!(from_file["status"], "ok");
    let (a, b) = (&from_file["gaits"], &shipped["gaits"]);
    assert_eq!(a.as_array().unwrap().len(), b.as_array().unwrap().len());
    for (ga, gb) in a.as_array().unwrap().iter().zip(b.as_array().unwrap()) {
        for key in ["theta1", "theta2", "omega1", "omega2"] {
            let (x, y) = (
                ga["state_after_strike"][key].as_f64().unwrap(),
                gb["state_after_strike"][key].as_f64().unwrap(),
            );
            // Newton stops at |P(z) - z| < 1e-11 (GaitSearch's default), so the two
            // derivations' gaits agree to about that (model-core/tests/suite/walk_files.rs
            // checks them to 1e-11).
            assert!((x - y).abs() < 1e-10, "{key}: {x} vs {y}");
        }
        assert_eq!(ga["step_period_unit"], "s");
        assert_eq!(ga["stable"], gb["stable"]);
    }
    // The dimensionless simplest walker keeps its units from the file.
    let simplest = json(&[
        "walk",
        "--model",
        &fixture("simplest-walker.toml"),
        "--slope",
        "0.009rad",
        "--json",
    ]);
    assert_eq!(simplest["gaits"][0]["step_period_unit"], "sqrt(L/g)");
    assert_eq!(simplest["gaits"].as_array().unwrap().len(), 2);
}

#[test]
fn equations_print_a_walkers_impact_maps() {
    for model in ["simplest", "compass", &fixture("compass-walker.toml")] {
        let (code, stdout, stderr) = limb(&["equations", "--model", model]);
        assert_eq!(code, 0, "{model}: {stderr}");
        for needle in [
            "# mass_matrix",
            "M11 = ",
            "f2 = ",
            "# contact_jacobian",
            "J_c24 = ",
            "theta1+ = theta2\n",
            "G11 = ",
            "Pi22 = ",
        ] {
            assert!(stdout.contains(needle), "{model}: {needle} in {stdout}");
        }
    }
    // A file keeps its parameters symbolic and lists their values.
    let (_, stdout, _) = limb(&["equations", "--model", &fixture("compass-walker.toml")]);
    assert!(stdout.contains("m_hip = 10"), "{stdout}");
    assert!(stdout.contains("M22 = "), "{stdout}");
    let (code, _, stderr) = limb(&["equations", "--model", "compass", "--format", "latex"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("as text only"), "{stderr}");
}

#[test]
fn a_walker_file_with_mistakes_is_bad_input_at_its_lines() {
    let dir = scratch("walker-file-mistakes");
    let path = dir.join("stump.toml");
    std::fs::write(
        &path,
        "name = \"stump\"\ngravity = 9.81\n[walker]\nhip_mass = -1.0\n",
    )
    .unwrap();
    let path = path.to_str().unwrap();
    let (code, _, stderr) = limb(&["walk", "--model", path, "--slope", "3deg"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains(
            "stump.toml:4:12: the hip mass (kg) of walker `stump` must be zero or positive, got -1"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("stump.toml:3:2: walker `stump` has no contact point"),
        "{stderr}"
    );
    // A chain file is not a walker, and a walker file is not a chain.
    let (code, _, stderr) = limb(&[
        "walk",
        "--model",
        &fixture("paper-leg.toml"),
        "--slope",
        "3deg",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("not a walker"), "{stderr}");
    let (code, _, stderr) = limb(&["modes", "--model", &fixture("compass-walker.toml")]);
    assert_eq!(code, 2);
    assert!(stderr.contains("declares a walker"), "{stderr}");
}

#[test]
fn a_kneed_walker_file_walks_as_the_shipped_kneed_walker() {
    // fixtures/models/kneed-walker.toml has the numbers of the shipped `kneed` (Hsu
    // Chen 2007): the same gait at her slope, from a file derived at run time.
    let file = fixture("kneed-walker.toml");
    let from_file = json(&["walk", "--model", &file, "--slope", "0.0504rad", "--json"]);
    let shipped = json(&["walk", "--model", "kneed", "--slope", "0.0504rad", "--json"]);
    let (a, b) = (&from_file["gaits"][0], &shipped["gaits"][0]);
    assert_eq!(a["kind"], b["kind"]);
    for key in ["theta1", "theta2", "theta3", "omega1", "omega2", "omega3"] {
        let (x, y) = (
            a["state_after_strike"][key].as_f64().unwrap(),
            b["state_after_strike"][key].as_f64().unwrap(),
        );
        assert!((x - y).abs() < 1e-9, "{key}: {x} vs {y}");
    }
    assert_eq!(a["stable"], b["stable"]);
    // And its equations are the kneed walker's: two phases and two impacts.
    for model in [file.as_str(), "kneed", "paper"] {
        let (code, stdout, stderr) = limb(&["equations", "--model", model]);
        assert_eq!(code, 0, "{model}: {stderr}");
        for needle in [
            "phase unlocked",
            "phase locked",
            "impact knee lock",
            "heel strike",
        ] {
            assert!(
                stdout.contains(needle),
                "{model}: no `{needle}` in\n{stdout}"
            );
        }
    }
}
