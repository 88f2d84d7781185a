//! biorbd's `.bioMod` files (issue 25): the shipped files against their TOML twins, the
//! round trip bioMod -> TOML -> bioMod, the refusals of what lies outside the subset,
//! a grammar fuzz, and the relative angles: biorbd's mass matrix in its relative
//! coordinates, derived here directly from the kinematics of the frames in 3-D, equals
//! T^T M T of limb's M in absolute angles (T the lower-triangular matrix of ones).

use model_core::data::biomod::{self, BioModError};
use model_core::data::model_file::{ModelFile, ModelFileError};
use model_core::data::model_numbers::ModelNumbers;
use model_core::model::runtime::RuntimeModel;
use model_core::Dynamics;
use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::Config;

const PAPER_LEG_BIOMOD: &str = include_str!("../../../fixtures/models/paper-leg.bioMod");
const FOOT_BIOMOD: &str = include_str!("../../../fixtures/models/leg-with-foot.bioMod");

fn numbers_of_toml(name: &str) -> ModelNumbers {
    ModelNumbers::from_model_file(&ModelFile::shipped(name).expect("shipped")).expect("numbers")
}

fn runtime(file: &ModelFile) -> RuntimeModel {
    RuntimeModel::new(&file.spec, &file.values).expect("a physical chain")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
}

/// The shipped bioMods hold the TOML models' numbers: lengths, masses, centres of mass
/// and moments about the centre of mass (the TOML files give the paper's moments about
/// the joints, so I_cm = I - m C^2 there), and their derived mass matrices agree.
#[test]
fn the_shipped_biomods_are_the_shipped_models() {
    for (name, text) in [
        ("paper-leg", PAPER_LEG_BIOMOD),
        ("leg-with-foot", FOOT_BIOMOD),
    ] {
        let want = numbers_of_toml(name);
        let got = biomod::read(text, &format!("{name}.bioMod")).expect("reads");
        assert_eq!(got.segments.len(), want.segments.len());
        assert!(close(got.gravity, want.gravity, 1e-15));
        for (g, w) in got.segments.iter().zip(&want.segments) {
            assert_eq!(g.name, w.name);
            assert!(close(g.length, w.length, 1e-15), "{} L", g.name);
            assert!(close(g.mass, w.mass, 1e-15), "{} m", g.name);
            assert!(close(g.com, w.com, 1e-15), "{} C", g.name);
            assert_eq!(g.com_offset, 0.0);
            assert!(close(g.inertia_cm(), w.inertia_cm(), 1e-13), "{} I", g.name);
        }
        let from_toml = runtime(&ModelFile::shipped(name).unwrap());
        let from_biomod = runtime(&ModelFile::from_biomod_str(text, "x.bioMod").unwrap());
        let n = want.segments.len();
        let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.25 * i as f64).collect();
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        from_toml.mass_matrix(&q, &mut a);
        from_biomod.mass_matrix(&q, &mut b);
        for (x, y) in a.iter().zip(&b) {
            assert!(close(*x, *y, 1e-13), "{name}: {x} vs {y}");
        }
    }
}

/// bioMod -> TOML -> bioMod gives the same numbers, bit for bit.
#[test]
fn a_biomod_survives_the_round_trip_through_a_model_file() {
    let text = "version 4\ngravity 0 0 -9.81\nsegment a\n rotations x\n rangesQ -10*pi 10*pi\n mass 2.5\n com 0.01 0.03 -0.21\n inertia 0.04 0.001 0 0.001 0.03 0.002 0 0.002 0.01\nendsegment\nsegment b\n parent a\n rt 0 0 0 xyz 0 0 -0.45\n rotations x\n mass 1.5\n com 0 -0.02 -0.2\n inertia 0.02 0 0 0 0.02 0 0 0 0.001\nendsegment\nmarker b_tip\n parent b\n position 0 0 -0.4\nendmarker\n";
    let first = biomod::read(text, "two.bioMod").expect("reads");
    assert_eq!(first.segments[0].com_offset, 0.03);
    assert_eq!(first.segments[1].com_offset, -0.02);
    assert_eq!(first.segments[1].length, 0.4);
    assert_eq!(first.segments[0].inertia, 0.04);
    let range = first.joints[0].range.expect("a range");
    assert_eq!(
        range,
        (-10.0 * std::f64::consts::PI, 10.0 * std::f64::consts::PI)
    );
    let file = ModelFile::from_biomod_str(text, "two.bioMod").expect("a model");
    let again = ModelNumbers::from_model_file(&file).expect("numbers");
    let written = biomod::write(&again, "limb test");
    let back = biomod::read(&written, "back.bioMod").expect("reads back");
    assert_eq!(back.gravity, first.gravity);
    assert_eq!(back.segments, first.segments);
    // The range of `a` survives, on the same joint, and `b` has none.
    assert_eq!(back.joints, first.joints);
    assert_eq!(back.joints.len(), 1);
    assert!(written.starts_with("// limb test\n"));
    // Through the TOML text itself, as `limb convert --to FILE.toml` writes it.
    let toml = again.to_toml("limb test");
    assert!(
        toml.contains("range = [-31.41592653589793, 31.41592653589793]"),
        "{toml}"
    );
    let from_toml = ModelFile::from_toml_str(&toml, "two.toml").expect("a model file");
    assert_eq!(from_toml.joint_ranges, file.joint_ranges);
    assert_eq!(from_toml.joint_labels, file.joint_labels);
}

/// biorbd's position of each segment's centre of mass at relative angles q, from the
/// frames directly (segment i turned by q_0 + .. + q_i about `axis`, each frame at its
/// parent's translated by the rotated `rt`), and the potential energy g sum m_i z_i of
/// `gravity 0 0 -g`.
fn biorbd_potential(segs: &[Seg], axis: usize, q: &[f64], g: f64) -> f64 {
    let mut phi = 0.0;
    let mut origin = Vector3::zeros();
    let mut v = 0.0;
    for (i, s) in segs.iter().enumerate() {
        if i > 0 {
            let t = Vector3::new(0.0, 0.0, -segs[i - 1].length);
            origin += rotation(axis, phi).0 * t;
        }
        phi += q[i];
        let com = origin + rotation(axis, phi).0 * Vector3::from(s.com);
        v += s.mass * g * com.z;
    }
    v
}

/// `ranges` and `rangesQ` are the joints' ranges in limb, for rotations about x and
/// about y: biorbd's q_i is limb's relative angle theta_i - theta_(i-1) with the same
/// sign, so an asymmetric range reads as written, and the chain at q on a bound is the
/// same chain in limb at theta = T q (the potential energy of both, the centres of mass
/// off the axis so that a wrong sign would show).
#[test]
fn ranges_about_x_and_y_are_the_joints_ranges() {
    let segs = [
        Seg {
            length: 0.42,
            mass: 3.0,
            com: [0.0, 0.0, -0.2],
            inertia: [[0.05, 0.0, 0.0], [0.0, 0.04, 0.0], [0.0, 0.0, 0.01]],
        },
        Seg {
            length: 0.37,
            mass: 1.5,
            com: [0.0, 0.0, -0.15],
            inertia: [[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.004]],
        },
        Seg {
            length: 0.2,
            mass: 0.8,
            com: [0.0, 0.0, -0.08],
            inertia: [[0.004, 0.0, 0.0], [0.0, 0.005, 0.0], [0.0, 0.0, 0.001]],
        },
    ];
    let pi = std::f64::consts::PI;
    let ranges = [(-0.25, 1.3), (-pi / 6.0, 2.0 * pi / 3.0), (-1.1, -0.4)];
    for (axis, name) in [(0usize, 'x'), (1, 'y')] {
        // A centre of mass ahead of the axis: +y about x, -x about y (forward).
        let mut segs = segs.clone();
        for s in &mut segs {
            s.com[1 - axis] = if axis == 0 { 0.03 } else { -0.03 };
        }
        let mut text = biomod_text(&segs, name);
        // The ranges after each `rotations` line: a plain pair, arithmetic, rangesQ.
        let lines = [
            "ranges -0.25 1.3",
            "ranges -pi/6 2*pi/3",
            "rangesQ -1.1 -0.4",
        ];
        let mut k = 0;
        text = text
            .lines()
            .map(|l| {
                let mut l = l.to_string();
                if l.trim_start().starts_with("rotations") {
                    l = format!("{l}\n {}", lines[k]);
                    k += 1;
                }
                l
            })
            .collect::<Vec<_>>()
            .join("\n");
        let file = ModelFile::from_biomod_str(&text, "ranged.bioMod").expect("a model");
        assert_eq!(
            file.joint_ranges,
            ranges.map(Some).to_vec(),
            "rotations {name}"
        );
        assert_eq!(file.joint_labels, ["s0_joint", "s1_joint", "s2_joint"]);
        let model = runtime(&file);
        let zero = [0.0; 3];
        for corner in 0..8 {
            let q: Vec<f64> = (0..3)
                .map(|i| {
                    if corner >> i & 1 == 0 {
                        ranges[i].0
                    } else {
                        ranges[i].1
                    }
                })
                .collect();
            let theta: Vec<f64> = q
                .iter()
                .scan(0.0, |s, x| {
                    *s += x;
                    Some(*s)
                })
                .collect();
            let got = model.potential_energy(&theta) - model.potential_energy(&zero);
            let want = biorbd_potential(&segs, axis, &q, 9.81)
                - biorbd_potential(&segs, axis, &zero, 9.81);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "rotations {name}, q = {q:?}: {got} vs {want}"
            );
        }
    }
}

/// A range in a model file, written by limb's `.bioMod` writer and read back, is the
/// same range on the same joint; so is one in multiples of pi.
#[test]
fn a_range_written_as_a_biomod_reads_back() {
    let toml = "name = \"ranged\"\ngravity = 9.81\n[[segment]]\nname = \"thigh\"\nlength = 0.5\nmass = 8.0\ncom = 0.2\ninertia_cm = 0.1\n[segment.joint]\nname = \"hip\"\nrange = [\"-30deg\", \"120deg\"]\n[[segment]]\nname = \"shank\"\nlength = 0.4\nmass = 3.0\ncom = 0.17\ninertia_cm = 0.04\n[segment.joint]\nname = \"knee\"\nrange = [\"-135deg\", \"0deg\"]\n[[segment]]\nname = \"foot\"\nlength = 0.25\nmass = 1.0\ncom = 0.1\ninertia_cm = 0.004\n";
    let file = ModelFile::from_toml_str(toml, "ranged.toml").expect("a model file");
    let numbers = ModelNumbers::from_model_file(&file).expect("numbers");
    let written = biomod::write(&numbers, "limb test");
    assert!(written.contains("rangesQ "), "{written}");
    let back = ModelFile::from_biomod_str(&written, "ranged.bioMod").expect("reads back");
    let deg = std::f64::consts::PI / 180.0;
    let want = [
        Some((-30.0 * deg, 120.0 * deg)),
        Some((-135.0 * deg, 0.0)),
        None,
    ];
    for (got, want) in back.joint_ranges.iter().zip(&want) {
        match (got, want) {
            (Some((a, b)), Some((c, d))) => {
                assert!(
                    close(*a, *c, 1e-15) && (b - d).abs() <= 1e-15,
                    "{got:?} vs {want:?}"
                );
            }
            (None, None) => {}
            _ => panic!("{got:?} vs {want:?}"),
        }
    }
    assert_eq!(back.joint_ranges, file.joint_ranges);
    // A bioMod names no joints: the hip's and the knee's names are lost.
    assert_eq!(
        back.joint_labels,
        ["thigh_joint", "shank_joint", "foot_joint"]
    );

    let pi = std::f64::consts::PI;
    let text = "version 4\nsegment a\n rotations y\n rangesQ -10*pi 10*pi\n mass 1\n com 0 0 -0.5\n inertia 0.1 0 0 0 0.1 0 0 0 0.01\nendsegment\nsegment b\n parent a\n rt 0 0 0 xyz 0 0 -1\n rotations y\n ranges -pi/2 3*pi/4\n mass 1\n com 0 0 -0.5\n inertia 0.1 0 0 0 0.1 0 0 0 0.01\nendsegment\nmarker b_tip\n parent b\n position 0 0 -1\nendmarker\n";
    let file = ModelFile::from_biomod_str(text, "pi.bioMod").expect("a model");
    assert_eq!(
        file.joint_ranges,
        [
            Some((-10.0 * pi, 10.0 * pi)),
            Some((-pi / 2.0, 3.0 * pi / 4.0))
        ]
    );
    let equal = text.replace("-pi/2 3*pi/4", "pi/2 2*pi/4");
    let e = refusal(&equal);
    assert_eq!(e.line, 13);
    assert!(e.message.contains("lower bound must be below"), "{e}");
}

/// The joints of a bioMod are named as a model file names a joint it does not name,
/// `<segment>_joint`; a model file's own names and ranges reach the other formats.
#[test]
fn joints_are_named_from_their_segments() {
    let file = ModelFile::from_biomod_str(PAPER_LEG_BIOMOD, "paper-leg.bioMod").expect("a model");
    assert_eq!(file.joint_labels, ["thigh_joint", "shank_joint"]);
    let numbers = biomod::read(PAPER_LEG_BIOMOD, "paper-leg.bioMod").expect("reads");
    assert_eq!(numbers.joint_name(0), "thigh_joint");
    assert_eq!(numbers.joint_name(1), "shank_joint");
    // The same chain as a model file without joint tables names them alike.
    let toml = numbers.to_toml("");
    assert!(!toml.contains("[segment.joint]"), "{toml}");
    let unnamed = ModelFile::from_toml_str(&toml, "p.toml").expect("a model file");
    assert_eq!(unnamed.joint_labels, file.joint_labels);
    // leg-with-foot names its ankle: the name survives into the numbers (the .osim's
    // coordinate), where it used to become `joint3`.
    let foot = numbers_of_toml("leg-with-foot");
    let names: Vec<String> = (0..3).map(|i| foot.joint_name(i)).collect();
    assert_eq!(names, ["hip", "knee", "ankle"]);
    let osim = model_core::data::osim::write(&foot, "limb test");
    assert!(osim.contains("<Coordinate name=\"ankle\">"), "{osim}");
    assert!(!osim.contains("joint3"), "{osim}");
}

fn refusal(text: &str) -> BioModError {
    match ModelFile::from_biomod_str(text, "m.bioMod") {
        Err(ModelFileError::BioMod(e)) => e,
        other => panic!("not refused as a bioMod: {other:?}"),
    }
}

const ONE: &str = " mass 1\n com 0 0 -0.5\n inertia 0.1 0 0 0 0.1 0 0 0 0.01\n";

/// The four refusals of the issue, each at its line, naming the keyword.
#[test]
fn what_lies_outside_the_subset_is_refused_at_its_line() {
    let three = format!("version 4\nsegment a\n rotations xyz\n{ONE}endsegment\n");
    let e = refusal(&three);
    assert_eq!(e.line, 3);
    assert!(
        e.message.contains("`rotations xyz`") && e.message.contains("not supported"),
        "{e}"
    );
    assert!(e.to_string().starts_with("m.bioMod:3: "), "{e}");

    let sliding = format!("version 4\nsegment a\n rotations x\n{ONE}endsegment\nsegment b\n parent a\n rt 0 0 0 xyz 0 0 -1\n translations z\n rotations x\n{ONE}endsegment\n");
    let e = refusal(&sliding);
    assert_eq!(e.line, 11);
    assert!(e.message.contains("`translations`"), "{e}");

    let rotated = format!("version 4\nsegment a\n rotations x\n{ONE}endsegment\nsegment b\n parent a\n rt 0.1 0 0 xyz 0 0 -1\n rotations x\n{ONE}endsegment\n");
    let e = refusal(&rotated);
    assert_eq!(e.line, 10);
    assert!(
        e.message.contains("`rt`") && e.message.contains("rotated"),
        "{e}"
    );
    let in_matrix = format!("version 4\nsegment a\n rotations x\n{ONE}endsegment\nsegment b\n parent a\n rtinmatrix 1\n rt 1 0 0 0  0 0 -1 0  0 1 0 -1  0 0 0 1\n rotations x\n{ONE}endsegment\n");
    let e = refusal(&in_matrix);
    assert_eq!(e.line, 11);
    assert!(e.message.contains("rotated `rt`"), "{e}");

    let floating =
        format!("version 4\nsegment pelvis\n translations xyz\n rotations xyz\n{ONE}endsegment\n");
    let e = refusal(&floating);
    assert_eq!(e.line, 3);
    assert!(
        e.message.contains("`translations`") && e.message.contains("free-floating root"),
        "{e}"
    );
}

/// The last segment's length: from `<segment>_tip`, else the last marker on the axis,
/// else refused with the way to give it.
#[test]
fn the_last_segments_length_comes_from_a_marker() {
    let base = format!("version 4\nsegment a\n rotations y\n{ONE}endsegment\n");
    let e = refusal(&base);
    assert_eq!(e.line, 2);
    assert!(
        e.message
            .contains("marker a_tip parent a position 0 0 -L endmarker"),
        "{e}"
    );
    let on_axis = format!("{base}marker knee\n parent a\n position 0 0 -0.7\nendmarker\nmarker side\n parent a\n position 0.1 0 -0.2\nendmarker\n");
    assert_eq!(biomod::read(&on_axis, "m").unwrap().segments[0].length, 0.7);
    let tip = format!("{on_axis}marker a_tip\n parent a\n position 0 0 -0.9\nendmarker\n");
    assert_eq!(biomod::read(&tip, "m").unwrap().segments[0].length, 0.9);
    let off = format!("{base}marker a_tip\n parent a\n position 0.1 0 -0.9\nendmarker\n");
    assert_eq!(refusal(&off).line, 8);
}

/// `rotations y` turns the chain towards -x, so a centre of mass at -x is forward;
/// `rotations z` with gravity along -y turns it towards +x.
#[test]
fn forward_is_the_rotation_axis_cross_down() {
    let y = "segment a\n rotations y\n mass 1\n com -0.05 0.3 -0.5\n inertia 0.2 0 0 0 0.1 0 0 0 0.3\nendsegment\nmarker a_tip\n parent a\n position 0 0 -1\nendmarker\n";
    let m = biomod::read(y, "y").unwrap();
    assert_eq!(m.segments[0].com_offset, 0.05);
    assert_eq!(m.segments[0].inertia, 0.1);
    assert_eq!(m.gravity, 9.81);
    let z = "gravity 0 -9.8 0\nsegment a\n rotations z\n mass 1\n com 0.05 -0.5 0.3\n inertia 0.2 0 0 0 0.1 0 0 0 0.3\nendsegment\nmarker a_tip\n parent a\n position 0 -1 0\nendmarker\n";
    let m = biomod::read(z, "z").unwrap();
    assert_eq!(m.segments[0].com_offset, 0.05);
    assert_eq!(m.segments[0].com, 0.5);
    assert_eq!(m.segments[0].inertia, 0.3);
    let vertical = "gravity 0 0 -9.8\nsegment a\n rotations z\n mass 1\n com 0 0 -0.5\n inertia 0.2 0 0 0 0.1 0 0 0 0.3\nendsegment\n";
    assert_eq!(refusal(vertical).line, 1);
}

/// One segment of a random chain in biorbd's terms.
#[derive(Clone, Debug)]
struct Seg {
    length: f64,
    mass: f64,
    /// com in the segment frame (m), all three components.
    com: [f64; 3],
    /// Inertia about the centre of mass (symmetric, with products).
    inertia: [[f64; 3]; 3],
}

fn seg() -> impl Strategy<Value = Seg> {
    (
        0.2f64..0.6,
        0.5f64..10.0,
        0.3f64..0.7,
        -0.1f64..0.1,
        -0.1f64..0.1,
        prop::array::uniform3(0.01f64..0.2),
        prop::array::uniform3(-0.005f64..0.005),
    )
        .prop_map(|(length, mass, along, off, out, diag, prod)| Seg {
            length,
            mass,
            com: [out, off, -along * length],
            inertia: [
                [diag[0], prod[0], prod[1]],
                [prod[0], diag[1], prod[2]],
                [prod[1], prod[2], diag[2]],
            ],
        })
}

/// A chain about x or y as a bioMod file.
fn biomod_text(segs: &[Seg], axis: char) -> String {
    let mut s = String::from("version 4\ngravity 0 0 -9.81\n");
    for (i, g) in segs.iter().enumerate() {
        s.push_str(&format!("segment s{i}\n"));
        if i > 0 {
            s.push_str(&format!(
                " parent s{}\n rt 0 0 0 xyz 0 0 {:?}\n",
                i - 1,
                -segs[i - 1].length
            ));
        }
        let m = &g.inertia;
        s.push_str(&format!(
            " rotations {axis}\n mass {:?}\n com {:?} {:?} {:?}\n inertia\n {:?} {:?} {:?}\n {:?} {:?} {:?}\n {:?} {:?} {:?}\nendsegment\n",
            g.mass, g.com[0], g.com[1], g.com[2],
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]
        ));
    }
    let last = segs.len() - 1;
    s.push_str(&format!(
        "marker s{last}_tip\n parent s{last}\n position 0 0 {:?}\nendmarker\n",
        -segs[last].length
    ));
    s
}

/// The rotation by `angle` about coordinate axis `axis` (0 = x, 1 = y) and its
/// derivative in the angle.
fn rotation(axis: usize, angle: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => (
            Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Matrix3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s),
        ),
        _ => (
            Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Matrix3::new(-s, 0.0, c, 0.0, 0.0, 0.0, -c, 0.0, -s),
        ),
    }
}

/// biorbd's mass matrix in relative coordinates q, from the frames directly: segment i
/// turns by phi_i = q_0 + .. + q_i about the axis, its frame at the sum of the rotated
/// translations of the frames before it, its centre of mass at R(phi_i) com_i; so the
/// Jacobian of the centre of mass in q_k (k <= i) is sum_{k <= j < i} R'(phi_j) t_j +
/// R'(phi_i) com_i, the angular velocity is (q_0' + .. + q_i') r, and
/// M = sum_i m_i J_i^T J_i + I_rr,i E_i (E_i ones in the first i+1 rows and columns).
fn relative_mass_matrix(segs: &[Seg], axis: usize, q: &[f64]) -> DMatrix<f64> {
    let n = segs.len();
    let phi: Vec<f64> = q
        .iter()
        .scan(0.0, |sum, x| {
            *sum += x;
            Some(*sum)
        })
        .collect();
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        let com = Vector3::from(segs[i].com);
        let mut jac = vec![Vector3::zeros(); n];
        for (k, column) in jac.iter_mut().enumerate().take(i + 1) {
            for j in k..i {
                let t = Vector3::new(0.0, 0.0, -segs[j].length);
                *column += rotation(axis, phi[j]).1 * t;
            }
            *column += rotation(axis, phi[i]).1 * com;
        }
        let moment = segs[i].inertia[axis][axis];
        for a in 0..n {
            for b in 0..n {
                m[(a, b)] += segs[i].mass * jac[a].dot(&jac[b]);
                if a <= i && b <= i {
                    m[(a, b)] += moment;
                }
            }
        }
    }
    m
}

proptest! {
    #![proptest_config(Config::with_cases(if cfg!(debug_assertions) { 16 } else { 64 }))]

    /// M_rel = T^T M_abs T, limb's M from the bioMod read as absolute angles theta = T q.
    #[test]
    fn relative_angles_give_biorbds_mass_matrix(
        segs in prop::collection::vec(seg(), 2..=6),
        about_y in any::<bool>(),
        q in prop::collection::vec(-1.5f64..1.5, 6),
    ) {
        let n = segs.len();
        let axis = usize::from(about_y);
        let text = biomod_text(&segs, if about_y { 'y' } else { 'x' });
        let file = ModelFile::from_biomod_str(&text, "random.bioMod").expect("a model");
        let model = runtime(&file);
        let q = &q[..n];
        let theta: Vec<f64> = q.iter().scan(0.0, |s, x| { *s += x; Some(*s) }).collect();
        let mut abs = vec![0.0; n * n];
        model.mass_matrix(&theta, &mut abs);
        let abs = DMatrix::from_row_slice(n, n, &abs);
        let t = DMatrix::from_fn(n, n, |i, j| if j <= i { 1.0 } else { 0.0 });
        let got = t.transpose() * abs * &t;
        let want = relative_mass_matrix(&segs, axis, q);
        let scale = want.amax();
        for i in 0..n {
            for j in 0..n {
                prop_assert!((got[(i, j)] - want[(i, j)]).abs() <= 1e-12 * scale,
                    "M_rel[{},{}]: {} vs {}", i, j, got[(i, j)], want[(i, j)]);
            }
        }
    }

    /// Mutated bioMods never panic; each is a model or one error at a line of the file.
    #[test]
    fn mutated_biomods_are_read_or_refused_at_a_line(
        cuts in prop::collection::vec((0usize..400, 0usize..6, 0usize..12), 1..4),
    ) {
        let words = ["segment", "endsegment", "rotations", "xyz", "-pi", "1e400", "rt", "marker", "(", "*"];
        let mut tokens: Vec<String> = FOOT_BIOMOD.split(' ').map(str::to_string).collect();
        for (at, op, w) in cuts {
            let at = at % tokens.len();
            match op {
                0 => { tokens.remove(at); }
                1 => { let t = tokens[at].clone(); tokens.insert(at, t); }
                2 => tokens[at] = words[w % words.len()].to_string(),
                3 => tokens.insert(at, words[w % words.len()].to_string()),
                4 => tokens[at] = tokens[at].replace('\n', " "),
                _ => tokens[at].push_str("\n//"),
            }
            if tokens.is_empty() { break; }
        }
        let text = tokens.join(" ");
        let lines = text.lines().count().max(1);
        match ModelFile::from_biomod_str(&text, "fuzz.bioMod") {
            Ok(model) => prop_assert!(!model.spec.segments.is_empty()),
            Err(ModelFileError::BioMod(e)) => {
                prop_assert!(e.line >= 1 && e.line <= lines, "line {} of {}", e.line, lines);
                prop_assert!(!e.message.is_empty());
                let shown = e.to_string();
                let prefix = format!("fuzz.bioMod:{}: ", e.line);
                prop_assert!(shown.starts_with(&prefix), "{}", shown);
            }
            Err(ModelFileError::Converted { errors, .. }) => prop_assert!(!errors.is_empty()),
            Err(other) => prop_assert!(false, "unexpected error {other}"),
        }
    }
}
