//! `limb convert` and `--model FILE.bioMod` (issue 25): each written file starts with
//! a comment naming limb, its version and the source; a model written as TOML and as a
//! bioMod has the original's mass matrix and accelerations (`limb dynamics`, the
//! derivation of each file read back); an individual is written as a model file; a
//! bioMod outside the subset exits 2 naming the file, the line and the keyword.

use crate::common::{limb, scratch};

/// M and theta'' of `model` at one state, through the hidden `limb dynamics`.
fn dynamics(model: &str, state: &[f64], dir: &std::path::Path) -> (Vec<f64>, Vec<f64>) {
    let states = dir.join("states.json");
    std::fs::write(&states, format!("[{state:?}]")).unwrap();
    let (code, out, err) = limb(&[
        "dynamics",
        "--model",
        model,
        "--states",
        states.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let row = &rows[0];
    (flat(&row["mass_matrix"]), flat(&row["accelerations"]))
}

/// The numbers of a JSON array of numbers or of arrays of them, in order.
fn flat(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(items) => items.iter().flat_map(flat).collect(),
        x => vec![x.as_f64().expect("a number")],
    }
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * scale, "{x} vs {y}");
    }
}

#[test]
fn a_model_converts_to_each_format_and_back_to_the_same_dynamics() {
    let dir = scratch("convert-formats");
    let state = [0.3, -0.1, 0.4, 1.0, -2.0, 0.5];
    let (m0, a0) = dynamics("leg-with-foot", &state, &dir);
    for ext in ["toml", "bioMod", "osim"] {
        let out = dir.join(format!("leg.{ext}"));
        let (code, stdout, err) = limb(&[
            "convert",
            "--model",
            "leg-with-foot",
            "--to",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            stdout.contains("3 segments: thigh, shank, foot"),
            "{stdout}"
        );
        let text = std::fs::read_to_string(&out).unwrap();
        let first = match ext {
            "osim" => text.lines().nth(1).unwrap(),
            _ => text.lines().next().unwrap(),
        };
        let version = env!("CARGO_PKG_VERSION");
        assert!(
            first.contains(&format!(
                "Written by limb {version} from model `leg with foot` (leg-with-foot)"
            )),
            "{first}"
        );
        if ext != "osim" {
            let (m, a) = dynamics(out.to_str().unwrap(), &state, &dir);
            assert_close(&m, &m0, 1e-13);
            assert_close(&a, &a0, 1e-12);
        }
    }
    // The shipped bioMod is the shipped TOML model.
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/models/leg-with-foot.bioMod"
    );
    let (m, a) = dynamics(shipped, &state, &dir);
    assert_close(&m, &m0, 1e-13);
    assert_close(&a, &a0, 1e-12);
}

#[test]
fn an_individual_is_written_as_a_model_file() {
    let dir = scratch("convert-individual");
    let out = dir.join("me.toml");
    let (code, _, err) = limb(&[
        "convert",
        "--height",
        "180cm",
        "--mass",
        "78kg",
        "--sex",
        "male",
        "--to",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# Written by limb "), "{text}");
    assert!(text.contains("180cm, 78kg, male"), "{text}");
    assert_eq!(text.matches("[[segment]]").count(), 2);
    let (m, _) = dynamics(out.to_str().unwrap(), &[0.0; 4], &dir);
    assert!(m[0] > 0.0 && m[3] > 0.0);
}

#[test]
fn a_biomod_outside_the_subset_and_a_wrong_extension_exit_2() {
    let dir = scratch("convert-refusals");
    let bad = dir.join("bad.bioMod");
    std::fs::write(
        &bad,
        "version 4\nsegment a\n  rotations xyz\n  mass 1\nendsegment\n",
    )
    .unwrap();
    let (code, _, err) = limb(&["equations", "--model", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.bioMod:3: `rotations xyz`"), "{err}");
    let (code, _, err) = limb(&[
        "convert",
        "--model",
        "paper-leg",
        "--to",
        dir.join("x.json").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--to") && err.contains(".bioMod"), "{err}");
    assert!(!dir.join("x.json").exists());
}
