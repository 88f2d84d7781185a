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

/// The paper's leg about y (forward -x) with asymmetric ranges on both joints, in
/// multiples of pi and plain: the hip [-pi/6, 2pi/3], the knee [-1.5, 0.4].
const RANGED_ABOUT_Y: &str = "version 4
gravity 0 0 -9.8
segment thigh
    rotations y
    rangesQ -pi/6 2*pi/3
    mass 11
    com -0.01 0 -0.21114
    inertia 0.12 0 0 0 0.141015 0 0 0 0.03
endsegment
segment shank
    parent thigh
    rt 0 0 0 xyz 0 0 -0.51
    rotations y
    ranges -1.5 0.4
    mass 3.3
    com 0 0 -0.165912
    inertia 0.02 0 0 0 0.02149 0 0 0 0.004
endsegment
marker shank_tip
    parent shank
    position 0 0 -0.372
endmarker
";

/// A bioMod's ranges are its joints' ranges for `--stop`: the knee, started inside
/// [-1.5, 0.4] and turning forward, locks at its upper bound and never leaves the
/// range (checked on the trajectory); the joints are named after their segments.
#[test]
fn a_biomods_ranges_stop_its_joints() {
    let dir = scratch("biomod-ranges-stop");
    let path = dir.join("ranged.bioMod");
    std::fs::write(&path, RANGED_ABOUT_Y).unwrap();
    let p = path.to_str().unwrap();
    let (code, out, err) = limb(&[
        "simulate",
        "--model",
        p,
        "--theta",
        "0deg,0deg",
        "--omega",
        "0rad/s,5rad/s",
        "--t-end",
        "1s",
        "--sample",
        "5ms",
        "--stop",
        "shank_joint=lock",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("joint `shank_joint` locked at t = ")
            && err.contains("at its upper bound 0.4 rad"),
        "the knee reaches its upper bound: {err}"
    );
    let rows: Vec<Vec<f64>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), 201);
    let knee = |r: &Vec<f64>| r[2] - r[1];
    let top = rows.iter().map(knee).fold(f64::MIN, f64::max);
    assert!(top <= 0.4 + 1e-9, "left the range: {top} rad");
    assert!(rows.iter().all(|r| knee(r) >= -1.5 - 1e-9));
    // The hip's range is the file's too: turning back, it leaves at -pi/6.
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        p,
        "--theta",
        "0deg,0deg",
        "--omega",
        "-3rad/s,-3rad/s",
        "--t-end",
        "1s",
        "--stop",
        "thigh_joint=stop",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("joint `thigh_joint` reached its lower bound at t = "),
        "{err}"
    );
    let (code, _, err) = limb(&["simulate", "--model", p, "--stop", "ankle=lock"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("its joints are thigh_joint, shank_joint"),
        "{err}"
    );
}

/// `limb convert` carries a bioMod's ranges into each format: TOML's `range`, the
/// .osim's coordinate `<range>` under the joint's name, and `rangesQ` again.
#[test]
fn convert_keeps_a_biomods_ranges_and_names() {
    let dir = scratch("biomod-ranges-convert");
    let path = dir.join("ranged.bioMod");
    std::fs::write(&path, RANGED_ABOUT_Y).unwrap();
    let convert = |ext: &str| {
        let out = dir.join(format!("out.{ext}"));
        let (code, _, err) = limb(&[
            "convert",
            "--model",
            path.to_str().unwrap(),
            "--to",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        std::fs::read_to_string(out).unwrap()
    };
    let pi = std::f64::consts::PI;
    let (lo, hi) = (-pi / 6.0, 2.0 * pi / 3.0);
    let toml = convert("toml");
    assert!(
        toml.contains(&format!("range = [{lo:?}, {hi:?}]")),
        "{toml}"
    );
    assert!(toml.contains("range = [-1.5, 0.4]"), "{toml}");
    assert!(toml.contains("name = \"shank_joint\""), "{toml}");
    let osim = convert("osim");
    assert!(osim.contains("<Coordinate name=\"thigh_joint\">"), "{osim}");
    assert!(
        osim.contains(&format!("<range>{lo:?} {hi:?}</range>")),
        "{osim}"
    );
    assert!(osim.contains("<range>-1.5 0.4</range>"), "{osim}");
    let biomod = convert("bioMod");
    assert!(
        biomod.contains(&format!("rangesQ {lo:?} {hi:?}")),
        "{biomod}"
    );
    assert!(biomod.contains("rangesQ -1.5 0.4"), "{biomod}");
}

/// `limb control` on a bioMod imposes the file's knee range on the path (and reports
/// it under the joint's name) instead of the default knee range: the optimum of this
/// stride presses the knee against its upper bound 0.4 rad and goes no further.
#[test]
fn control_takes_a_biomods_knee_range() {
    let dir = scratch("biomod-ranges-control");
    let path = dir.join("ranged.bioMod");
    std::fs::write(&path, RANGED_ABOUT_Y).unwrap();
    let (code, out, err) = limb(&[
        "control",
        "--model",
        path.to_str().unwrap(),
        "--step-length",
        "0.6m",
        "--cadence",
        "100/min",
        "--nodes",
        "20",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["status"], "optimal");
    let ranges = v["joint_ranges"].as_array().expect("joint_ranges");
    let knee = ranges
        .iter()
        .find(|r| r["name"] == "shank_joint")
        .unwrap_or_else(|| panic!("{ranges:?}"));
    assert_eq!(knee["lower_rad"], -1.5);
    assert_eq!(knee["upper_rad"], 0.4);
    let hip = ranges
        .iter()
        .find(|r| r["name"] == "thigh_joint")
        .unwrap_or_else(|| panic!("{ranges:?}"));
    assert_eq!(hip["lower_rad"], -std::f64::consts::PI / 6.0);
    let column = |k: &str| -> Vec<f64> {
        v["samples"][k]
            .as_array()
            .expect("samples")
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (t1, t2) = (column("theta1_rad"), column("theta2_rad"));
    let top = t1
        .iter()
        .zip(&t2)
        .map(|(a, b)| b - a)
        .fold(f64::MIN, f64::max);
    assert!((top - 0.4).abs() <= 1e-6, "knee at most {top} rad");
}
