//! Population data: the embedded fixtures parse and validate, conversion to SI under
//! both inertia conventions, each validation error on a crafted bad file, lookups, and
//! the paper's printed results.

use std::f64::consts::PI;

use model_core::data::population::{
    Age, InertiaConvention, PaperResults, PopulationError, PopulationTable, EMBEDDED_POPULATIONS,
};

fn table() -> PopulationTable {
    match PopulationTable::embedded() {
        Ok(t) => t,
        Err(e) => panic!("embedded populations: {e}"),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn fixtures_parse_and_all_four_validate() {
    let t = table();
    assert_eq!(
        t.names(),
        vec!["bulgarian", "russian", "german", "us-american"]
    );
    assert_eq!(t.gravity, 9.8);
    assert_eq!(t.densities.get("thigh"), Some(&1062.0));
    assert_eq!(t.densities.get("shank"), Some(&1088.0));
    let source = t.source.as_ref().expect("source");
    assert_eq!(source.doi.as_deref(), Some("10.3390/biomechanics6020042"));
    for p in &t.populations {
        assert_eq!(p.segments.len(), 2, "{}", p.name);
        assert_eq!(p.segments[0].name, "thigh");
        assert_eq!(p.segments[1].name, "shank");
        for c in InertiaConvention::ALL {
            let chain = p.chain_parameters(c);
            assert_eq!(chain.gravity, 9.8);
            for s in &chain.segments {
                assert!(
                    s.length > 0.0
                        && s.mass > 0.0
                        && s.com > 0.0
                        && s.com < s.length
                        && s.inertia > 0.0
                );
            }
        }
    }
    // Only the German shank needs (and has) the triangle waiver.
    let warnings = t.warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("german") && warnings[0].contains("shank"));
    let bg = t.get("bulgarian").expect("known");
    assert_eq!(bg.n, Some(2435));
    assert_eq!(bg.age, Some(Age::Range([30.0, 40.0])));
    assert_eq!(bg.body_height, Some(1.71));
    assert_eq!(bg.study.as_deref(), Some("Nikolova and Toshev"));
    assert_eq!(
        t.get("us-american").expect("known").age,
        Some(Age::Mean(27.4))
    );
}

#[test]
fn si_conversion_and_inertia_conventions() {
    let t = table();
    let bg = t.get("bulgarian").expect("known");
    let thigh = &bg.segments[0];
    assert!(rel(thigh.length, 0.51) < 1e-15);
    assert!(rel(thigh.com_fraction, 0.414) < 1e-15);
    assert_eq!(thigh.printed.length, 51.0);
    assert_eq!(thigh.printed.moments.zz, 307.7);
    let c1 = 0.414 * 0.51;
    let paper = (1564.0 + 1564.0 - 307.7) / 2.0 * 1e-4 + 11.0 * c1 * c1;
    let rigid = (1564.0 + 1564.0) / 2.0 * 1e-4 + 11.0 * c1 * c1;
    let p = bg.chain_parameters(InertiaConvention::Paper);
    let r = bg.chain_parameters(InertiaConvention::Rigid);
    assert!(
        rel(p.segments[0].inertia, paper) < 1e-14,
        "{}",
        p.segments[0].inertia
    );
    assert!(rel(r.segments[0].inertia, rigid) < 1e-14);
    assert!(rel(p.segments[0].com, c1) < 1e-15);
    // rigid - paper = Izz/2 for every segment.
    for pop in &t.populations {
        let p = pop.chain_parameters(InertiaConvention::Paper);
        let r = pop.chain_parameters(InertiaConvention::Rigid);
        for (i, s) in pop.segments.iter().enumerate() {
            let d = r.segments[i].inertia - p.segments[i].inertia;
            assert!(
                (d - s.moments.zz / 2.0).abs() < 1e-15,
                "{} {}",
                pop.name,
                s.name
            );
        }
    }
}

#[test]
fn same_data_in_si_units_gives_the_same_chain() {
    let si = r#"
gravity = 980.0
[units]
length = "m"
mass = "g"
centre_of_mass = "fraction"
principal_moments = "kg m^2"
gravity = "cm/s^2"
[[population]]
name = "bg-si"
[[population.segment]]
name = "thigh"
length = 0.51
mass = 11000.0
com = 0.414
ixx = 0.1564
iyy = 0.1564
izz = 0.03077
[[population.segment]]
name = "shank"
length = 0.372
mass = 3300.0
com = 0.446
ixx = 0.02319
iyy = 0.02319
izz = 0.0034
"#;
    let t = PopulationTable::from_toml_str(si).expect("valid SI file");
    let a = t
        .get("bg-si")
        .expect("known")
        .chain_parameters(InertiaConvention::Paper);
    let b = table()
        .get("bulgarian")
        .expect("known")
        .chain_parameters(InertiaConvention::Paper);
    assert!(rel(a.gravity, b.gravity) < 1e-15);
    for (x, y) in a.segments.iter().zip(&b.segments) {
        for (u, v) in [
            (x.length, y.length),
            (x.mass, y.mass),
            (x.com, y.com),
            (x.inertia, y.inertia),
        ] {
            assert!(rel(u, v) < 1e-12, "{} {u} vs {v}", x.name);
        }
    }
}

#[test]
fn lookup_and_convention_names() {
    let t = table();
    assert_eq!(t.get("German").expect("case-insensitive").name, "german");
    let err = t.get("french").unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("french"), "{msg}");
    for name in ["bulgarian", "russian", "german", "us-american"] {
        assert!(msg.contains(name), "{msg}");
    }
    for c in InertiaConvention::ALL {
        assert_eq!(c.as_str().parse::<InertiaConvention>(), Ok(c));
        assert_eq!(c.to_string(), c.as_str());
    }
    assert_eq!(
        "Rigid".parse::<InertiaConvention>(),
        Ok(InertiaConvention::Rigid)
    );
    let err = "thin-rod"
        .parse::<InertiaConvention>()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("thin-rod") && err.contains("paper") && err.contains("rigid"),
        "{err}"
    );
}

/// A one-population file in the fixture's units; `thigh` replaces the thigh's fields.
fn file_with(gravity: &str, units_length: &str, thigh: &str) -> String {
    format!(
        r#"gravity = {gravity}
[units]
length = "{units_length}"
mass = "kg"
centre_of_mass = "%"
principal_moments = "kg cm^2"
gravity = "m/s^2"
[[population]]
name = "crafted"
[[population.segment]]
name = "thigh"
{thigh}
[[population.segment]]
name = "shank"
length = 37.2
mass = 3.3
com = 44.6
ixx = 231.9
iyy = 231.9
izz = 34.0
"#
    )
}

const GOOD_THIGH: &str =
    "length = 51.0\nmass = 11.0\ncom = 41.4\nixx = 1564.0\niyy = 1564.0\nizz = 307.7";

fn thigh_with(key: &str, value: &str) -> String {
    GOOD_THIGH
        .lines()
        .map(|l| {
            if l.starts_with(&format!("{key} ")) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn error_of(text: &str) -> String {
    match PopulationTable::from_toml_str(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn crafted_file_is_valid_before_breaking_it() {
    PopulationTable::from_toml_str(&file_with("9.8", "cm", GOOD_THIGH))
        .expect("the template is valid");
}

#[test]
fn each_validation_error_names_the_field() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "length",
            "0.0",
            &["crafted", "thigh", "length", "cm", "> 0"],
        ),
        ("length", "-51.0", &["crafted", "thigh", "length", "> 0"]),
        ("mass", "-11.0", &["crafted", "thigh", "mass", "kg", "> 0"]),
        ("mass", "0.0", &["mass", "> 0"]),
        ("com", "101.0", &["thigh", "com", "[0, 100]", "%"]),
        ("com", "-0.5", &["thigh", "com", "[0, 100]"]),
        ("ixx", "-1.0", &["thigh", "ixx", "kg cm^2", ">= 0"]),
        ("izz", "-1.0", &["thigh", "izz", ">= 0"]),
        ("mass", "nan", &["thigh", "mass", "finite"]),
        ("length", "inf", &["thigh", "length", "finite"]),
        // Triangle inequalities, each permutation.
        (
            "izz",
            "3200.0",
            &["crafted", "thigh", "Ixx + Iyy >= Izz", "ixx = 1564"],
        ),
        (
            "ixx",
            "2000.0",
            &[
                "crafted",
                "thigh",
                "Iyy + Izz >= Ixx",
                "waive_triangle_inequality",
            ],
        ),
        ("iyy", "2000.0", &["crafted", "thigh", "Ixx + Izz >= Iyy"]),
    ];
    for (key, value, needles) in cases {
        let msg = error_of(&file_with("9.8", "cm", &thigh_with(key, value)));
        for n in *needles {
            assert!(msg.contains(n), "{key} = {value}: `{msg}` lacks `{n}`");
        }
    }
}

#[test]
fn triangle_waiver() {
    let waived = format!(
        "{}\nwaive_triangle_inequality = \"as printed\"",
        thigh_with("ixx", "2000.0")
    );
    let t = PopulationTable::from_toml_str(&file_with("9.8", "cm", &waived)).expect("waived");
    assert_eq!(t.warnings().len(), 1);
    assert!(t.warnings()[0].contains("as printed"));
    // The axial inequality Eq. 32 relies on cannot be waived.
    let axial = format!(
        "{}\nwaive_triangle_inequality = \"as printed\"",
        thigh_with("izz", "3200.0")
    );
    assert!(error_of(&file_with("9.8", "cm", &axial)).contains("cannot be waived"));
    // A waiver must give a reason.
    let empty = format!(
        "{}\nwaive_triangle_inequality = \" \"",
        thigh_with("ixx", "2000.0")
    );
    assert!(error_of(&file_with("9.8", "cm", &empty)).contains("reason"));
    // The German shank without its waiver is rejected: Iyy + Izz < Ixx as printed.
    let stripped: String = EMBEDDED_POPULATIONS
        .lines()
        .filter(|l| !l.starts_with("waive_triangle_inequality"))
        .collect::<Vec<_>>()
        .join("\n");
    let msg = error_of(&stripped);
    assert!(
        msg.contains("german") && msg.contains("shank") && msg.contains("Iyy + Izz >= Ixx"),
        "{msg}"
    );
}

#[test]
fn file_level_errors() {
    let msg = error_of(&file_with("0.0", "cm", GOOD_THIGH));
    assert!(msg.contains("gravity") && msg.contains("> 0"), "{msg}");
    let msg = error_of(&file_with("9.8", "inch", GOOD_THIGH));
    assert!(
        msg.contains("units.length") && msg.contains("inch") && msg.contains("cm"),
        "{msg}"
    );
    // Missing and misspelt keys: the TOML error names the key.
    let missing: String = GOOD_THIGH
        .lines()
        .filter(|l| !l.starts_with("mass"))
        .collect::<Vec<_>>()
        .join("\n");
    let msg = error_of(&file_with("9.8", "cm", &missing));
    assert!(msg.contains("mass"), "{msg}");
    let typo = GOOD_THIGH.replace("length", "lenght");
    let msg = error_of(&file_with("9.8", "cm", &typo));
    assert!(msg.contains("lenght"), "{msg}");
    let msg = error_of("gravity = 9.8\n[units]\nlength = \"cm\"\nmass = \"kg\"\ncentre_of_mass = \"%\"\nprincipal_moments = \"kg cm^2\"\ngravity = \"m/s^2\"\n");
    assert!(msg.contains("population") && msg.contains("empty"), "{msg}");
    // Duplicate population and segment names, bad names.
    let base = file_with("9.8", "cm", GOOD_THIGH);
    let dup_pop = format!("{base}\n[[population]]\nname = \"crafted\"\n[[population.segment]]\nname = \"thigh\"\n{GOOD_THIGH}\n");
    assert!(error_of(&dup_pop).contains("more than once"));
    let dup_seg = base.replace("name = \"shank\"", "name = \"thigh\"");
    let msg = error_of(&dup_seg);
    assert!(
        msg.contains("thigh") && msg.contains("more than once"),
        "{msg}"
    );
    let msg = error_of(&base.replace("name = \"crafted\"", "name = \"my people\""));
    assert!(msg.contains("whitespace"), "{msg}");
    // Optional fields are range-checked too.
    let msg = error_of(&base.replace(
        "name = \"crafted\"",
        "name = \"crafted\"\nbody_mass = -70.0",
    ));
    assert!(
        msg.contains("body_mass") && msg.contains("crafted"),
        "{msg}"
    );
    let msg = error_of(&base.replace("name = \"crafted\"", "name = \"crafted\"\nage = 30.0"));
    assert!(msg.contains("units.age"), "{msg}");
    let msg = error_of(&base.replace("centre_of_mass = \"%\"", "centre_of_mass = \"percent\""));
    assert!(
        msg.contains("centre_of_mass") && msg.contains("fraction"),
        "{msg}"
    );
    let msg = error_of(&base.replace("centre_of_mass = \"%\"", "centre_of_mass = \"fraction\""));
    assert!(msg.contains("com") && msg.contains("[0, 1]"), "{msg}");
}

#[test]
fn from_path() {
    let dir = std::env::temp_dir().join(format!("limb-population-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = dir.join("good.toml");
    std::fs::write(&good, EMBEDDED_POPULATIONS).expect("write");
    let t = PopulationTable::from_path(&good).expect("valid");
    assert_eq!(t, table());
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, file_with("9.8", "cm", &thigh_with("mass", "-1.0"))).expect("write");
    let err = PopulationTable::from_path(&bad).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("bad.toml") && msg.contains("mass"), "{msg}");
    assert!(matches!(err.root(), PopulationError::OutOfRange { field, .. } if field == "mass"));
    let missing = dir.join("missing.toml");
    let msg = PopulationTable::from_path(&missing)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("missing.toml"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_results_parse_with_units() {
    let r = match PaperResults::embedded() {
        Ok(r) => r,
        Err(e) => panic!("embedded paper results: {e}"),
    };
    let t = table();
    // Eq. 38 for exactly the four populations.
    assert_eq!(r.eq38.keys().map(String::as_str).collect::<Vec<_>>(), {
        let mut n = t.names();
        n.sort();
        n
    });
    let printed = [
        ("bulgarian", 4.709, 1.618),
        ("russian", 4.641, 1.642),
        ("german", 4.503, 1.409),
        ("us-american", 4.512, 1.417),
    ];
    for (name, omega, ratio) in printed {
        let m = r.eq38(name).expect("printed");
        assert_eq!((m.omega.si, m.r.si), (omega, ratio));
        assert_eq!(m.omega.unit, "rad/s");
        assert!(m.omega.location.contains("Eq. (38)"));
    }
    assert_eq!(r.figure4.theta1_0.si, 5.0 * PI / 100.0);
    assert_eq!(r.figure4.theta2_0.si, 5.0 * PI / 100.0);
    assert_eq!(r.figure5.theta1_0.si, 5.0 * PI / 36.0);
    assert_eq!(r.figure5.omega2_0.si, 0.1);
    assert_eq!(r.figure4.half_period.si, 0.81);
    assert_eq!(r.figure5.half_period.si, 0.44);
    assert_eq!(r.conclusion.max_speed.value, 3.0);
    assert!(rel(r.conclusion.max_speed.si, 3.0 / 3.6) < 1e-15);
    // The paper's own arithmetic where it is consistent: 2400 steps/h x 0.6 m = 1.44 km/h.
    let s = &r.small_angle;
    assert!(rel(s.cadence.si * s.assumed_step_length.si, s.speed.si) < 1e-12);
    // ... and where it is not (docs/paper-notes.md item 3): one step per T1/2 = 0.67 s is ~5400/h.
    assert!((1.0 / s.half_period.si * 3600.0 - 5373.1).abs() < 0.1);
    // Figure 4: 2.67 km/h = the assumed 0.6 m per 0.81 s, not the 0.27 m step.
    assert!((s.assumed_step_length.si / r.figure4.half_period.si * 3.6 - 2.67).abs() < 0.005);
    // Step lengths (L1 + L2) sin(angle) with the Bulgarian legs, to the printed digits.
    let bg = t.get("bulgarian").expect("known");
    let leg = bg.segments[0].length + bg.segments[1].length;
    for f in [&r.figure4, &r.figure5] {
        assert!(
            (leg * f.step_angle.si.sin() - f.step_length.si).abs() < 0.005,
            "{}",
            f.step_length
        );
    }
    assert!(rel(r.literature.slow_walk.speed.si, 0.5) < 1e-15);
}

#[test]
fn paper_results_reject_a_wrong_unit() {
    let text = model_core::data::population::EMBEDDED_PAPER_RESULTS.replacen(
        "half_period = { value = 0.67, unit = \"s\"",
        "half_period = { value = 0.67, unit = \"m\"",
        1,
    );
    let msg = PaperResults::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        msg.contains("small_angle.half_period") && msg.contains("time"),
        "{msg}"
    );
    let text = model_core::data::population::EMBEDDED_PAPER_RESULTS.replacen(
        "unit = \"km/h\"",
        "unit = \"furlong\"",
        1,
    );
    let msg = PaperResults::from_toml_str(&text).unwrap_err().to_string();
    assert!(msg.contains("furlong"), "{msg}");
}

/// `embedded_chain` is the embedded table's population under the convention, and an
/// unknown name is the table's own error.
#[test]
fn embedded_chain_is_the_tables_population() {
    let table = PopulationTable::embedded().expect("embedded Table 1");
    for name in ["bulgarian", "german"] {
        for convention in [InertiaConvention::Paper, InertiaConvention::Rigid] {
            let chain = PopulationTable::embedded_chain(name, convention).expect(name);
            let expected = table.get(name).expect(name).chain_parameters(convention);
            assert_eq!(chain, expected, "{name}");
        }
    }
    let unknown = PopulationTable::embedded_chain("atlantean", InertiaConvention::Paper);
    assert_eq!(
        unknown.unwrap_err(),
        table.get("atlantean").unwrap_err(),
        "the table's error for an unknown population"
    );
}
