//! Body-segment parameters of individuals against independent truths: de Leva's own
//! reference subjects (Table 4 lengths in mm and mass percentages times body mass),
//! the pendulum laws (omega ~ 1/sqrt(length) at fixed proportions, independent of
//! body mass), the parallel-axis theorem, and plausible ranges for an adult male.

use model_core::analysis::modes::{normal_modes, NormalMode};
use model_core::data::bsp::{
    individual_chain, individual_report, BspError, BspReport, BspTable, Individual, SegmentRadii,
    Sex, SAGITTAL_SWING_RADIUS,
};
use model_core::data::population::{InertiaConvention, PopulationTable};
use model_core::model::chain::{check_chain, ChainParameters, STANDARD_GRAVITY};
use model_core::model::leg::PaperLeg;
use model_core::Dynamics;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn individual(height_m: f64, mass_kg: f64, sex: Sex) -> Individual {
    Individual::new(height_m, mass_kg, sex).expect("valid individual")
}

fn report(ind: &Individual, table: BspTable) -> BspReport {
    individual_report(ind, table).expect("report")
}

/// Slow and fast modes of the generated paper leg filled with `chain`.
fn modes(chain: &ChainParameters) -> (NormalMode, NormalMode) {
    let leg = PaperLeg::from_chain(chain).expect("chain fills the paper leg");
    let mut m = normal_modes(&leg.linearisation())
        .expect("stable leg")
        .into_iter();
    (m.next().unwrap(), m.next().unwrap())
}

/// The conventions each table supports.
fn conventions(table: BspTable) -> Vec<InertiaConvention> {
    match table {
        BspTable::DeLeva => InertiaConvention::ALL.to_vec(),
        BspTable::Winter => vec![InertiaConvention::Rigid],
    }
}

// ---------------------------------------------------------------------------------
// de Leva's reference subjects

/// de Leva (1996) Table 4 as printed: (segment, length mm, mass % of body mass).
const DE_LEVA_MALE: [(&str, f64, f64); 2] = [("thigh", 422.2, 14.16), ("shank", 434.0, 4.33)];
const DE_LEVA_FEMALE: [(&str, f64, f64); 2] = [("thigh", 368.5, 14.78), ("shank", 432.3, 4.81)];

#[test]
fn de_leva_reference_subjects_reproduce_table_4() {
    for (sex, stature, body_mass, rows, masses_kg) in [
        // Masses in kg: Table 4 % x 73.0 kg and x 61.9 kg, by hand.
        (Sex::Male, 1.741, 73.0, DE_LEVA_MALE, [10.3368, 3.1609]),
        (Sex::Female, 1.735, 61.9, DE_LEVA_FEMALE, [9.14882, 2.97739]),
    ] {
        let r = report(&individual(stature, body_mass, sex), BspTable::DeLeva);
        assert_eq!(r.segments.len(), 2);
        for (((name, length_mm, percent), seg), kg) in rows.iter().zip(&r.segments).zip(masses_kg) {
            assert_eq!(seg.name, *name);
            // Height / stature is exactly 1, so the length is the table's, to the bit.
            assert_eq!(seg.length, length_mm / 1000.0, "{sex} {name} length");
            assert!(rel(seg.length * 1000.0, *length_mm) < 1e-15);
            assert!(rel(seg.mass, percent / 100.0 * body_mass) < 1e-15);
            assert!(
                rel(seg.mass, kg) < 1e-12,
                "{sex} {name}: {} kg vs {kg} kg",
                seg.mass
            );
        }
    }
}

#[test]
fn de_leva_reference_male_thigh_all_numbers() {
    let r = report(&individual(1.741, 73.0, Sex::Male), BspTable::DeLeva);
    let t = &r.segments[0];
    let SegmentRadii::DeLeva {
        sagittal,
        transverse,
        longitudinal,
    } = t.radii
    else {
        panic!("de Leva radii");
    };
    for (got, printed) in [
        (sagittal, 0.329),
        (transverse, 0.329),
        (longitudinal, 0.149),
    ] {
        assert!(rel(got, printed) < 1e-15, "{got} vs {printed}");
    }
    let (l, m) = (0.4222, 10.3368);
    let c = 0.4095 * l;
    assert!(rel(t.com, c) < 1e-15);
    // The swing radius is the Transverse column.
    assert_eq!(t.swing_radius, transverse);
    let icm = m * (0.329 * l) * (0.329 * l);
    assert!(rel(t.moment_cm, icm) < 1e-14);
    assert!(rel(t.joint_inertia_rigid, icm + m * c * c) < 1e-14);
    let izz = m * (0.149 * l) * (0.149 * l);
    let paper = t.joint_inertia_paper.unwrap();
    assert!(rel(paper, icm - izz / 2.0 + m * c * c) < 1e-14);
    // paper is smaller than rigid by (Izz + Iyy - Ixx)/2 = Izz/2 here (Ixx = Iyy).
    assert!(rel(t.joint_inertia_rigid - paper, izz / 2.0) < 1e-12);
}

// ---------------------------------------------------------------------------------
// The pendulum laws

#[test]
fn modes_scale_as_one_over_sqrt_of_length_and_ignore_body_mass() {
    for table in BspTable::ALL {
        for sex in [Sex::Male, Sex::Female] {
            for conv in conventions(table) {
                let base = individual(1.741, 73.0, sex);
                let (slow0, fast0) = modes(&individual_chain(&base, table, conv).unwrap());
                for k in [0.6, 0.9, 1.1, 1.4] {
                    for mass in [30.0, 73.0, 140.0] {
                        let ind = individual(1.741 * k, mass, sex);
                        let chain = individual_chain(&ind, table, conv).unwrap();
                        // Fixed proportions: every length scales by k exactly (to rounding).
                        let c0 = individual_chain(&base, table, conv).unwrap();
                        for (s, s0) in chain.segments.iter().zip(&c0.segments) {
                            assert!(rel(s.length, k * s0.length) < 1e-14);
                            assert!(rel(s.com, k * s0.com) < 1e-14);
                            assert!(rel(s.mass, mass / 73.0 * s0.mass) < 1e-14);
                        }
                        let (slow, fast) = modes(&chain);
                        let ctx = format!("{table} {sex} {conv} k = {k}, {mass} kg");
                        let expect_slow = slow0.omega / k.sqrt();
                        let expect_fast = fast0.omega / k.sqrt();
                        assert!(
                            rel(slow.omega, expect_slow) < 1e-12,
                            "{ctx}: slow {} vs {expect_slow}",
                            slow.omega
                        );
                        assert!(
                            rel(fast.omega, expect_fast) < 1e-12,
                            "{ctx}: fast {} vs {expect_fast}",
                            fast.omega
                        );
                        // The mode shapes (amplitude ratios) do not change at all.
                        assert!((slow.shape[1] - slow0.shape[1]).abs() < 1e-12, "{ctx}");
                        assert!((fast.shape[1] - fast0.shape[1]).abs() < 1e-12, "{ctx}");
                    }
                }
            }
        }
    }
}

#[test]
fn single_segment_limit_is_the_compound_pendulum() {
    // An independent truth for the derived inertia: the thigh alone, hanging from the
    // hip, swings with omega^2 = g m C / I_joint.
    let ind = individual(1.80, 78.0, Sex::Male);
    for table in BspTable::ALL {
        let r = report(&ind, table);
        let t = &r.segments[0];
        let omega2 = STANDARD_GRAVITY * t.mass * t.com / t.joint_inertia_rigid;
        // Same from the radius of gyration about the joint, k^2 = r^2 L^2 + C^2.
        let k2 = (t.swing_radius * t.length).powi(2) + t.com.powi(2);
        assert!(
            rel(omega2, STANDARD_GRAVITY * t.com / k2) < 1e-14,
            "{table}"
        );
    }
}

// ---------------------------------------------------------------------------------
// Conventions

#[test]
fn paper_convention_with_winter_is_a_typed_error() {
    let ind = individual(1.80, 78.0, Sex::Male);
    let e = individual_chain(&ind, BspTable::Winter, InertiaConvention::Paper).unwrap_err();
    assert_eq!(
        e,
        BspError::MissingLongitudinalMoment {
            table: BspTable::Winter
        }
    );
    let msg = e.to_string();
    assert!(
        msg.contains("winter") && msg.contains("Izz") && msg.contains("rigid"),
        "{msg}"
    );
    // The report itself is still available, with the rigid numbers.
    let r = report(&ind, BspTable::Winter);
    assert!(r.segments.iter().all(|s| s.joint_inertia_paper.is_none()));
    assert!(r.chain(InertiaConvention::Rigid).is_ok());
}

#[test]
fn winter_rigid_moment_agrees_with_its_printed_proximal_radius() {
    // Table 4.1 prints the radius about the proximal end too; the parallel-axis value
    // from the centre-of-gravity radius must agree to the table's 3-digit rounding.
    let r = report(&individual(1.80, 78.0, Sex::Male), BspTable::Winter);
    for s in &r.segments {
        let printed = s.joint_inertia_from_proximal_radius.unwrap();
        assert!(
            rel(s.joint_inertia_rigid, printed) < 3e-3,
            "{}: {} vs {printed}",
            s.name,
            s.joint_inertia_rigid
        );
    }
}

#[test]
fn chains_pass_the_chain_checks_and_paper_is_below_rigid() {
    for table in BspTable::ALL {
        for sex in [Sex::Male, Sex::Female] {
            for h in [0.5, 1.2, 1.8, 2.5] {
                let ind = individual(h, 70.0, sex);
                for conv in conventions(table) {
                    let chain = individual_chain(&ind, table, conv).unwrap();
                    check_chain(&chain, 2).unwrap();
                    assert_eq!(chain.gravity, STANDARD_GRAVITY);
                    assert_eq!(chain.segments[0].name, "thigh");
                    assert_eq!(chain.segments[1].name, "shank");
                }
                for s in report(&ind, table).segments {
                    if let Some(p) = s.joint_inertia_paper {
                        assert!(p < s.joint_inertia_rigid);
                        assert!(p > s.mass * s.com * s.com);
                    }
                }
            }
        }
    }
}

#[test]
fn the_sagittal_swing_uses_de_levas_transverse_radius() {
    let r = report(&individual(1.735, 61.9, Sex::Female), BspTable::DeLeva);
    for s in &r.segments {
        let SegmentRadii::DeLeva { transverse, .. } = s.radii else {
            panic!("de Leva radii");
        };
        assert_eq!(s.swing_radius, transverse);
        assert!(s.swing_radius_column.contains("Transverse"));
        let p = s.principal_moments.unwrap();
        assert!(rel(p.yy, s.moment_cm) < 1e-15);
    }
    assert!(SAGITTAL_SWING_RADIUS.contains("TRANSVERSE"));
    assert_eq!(r.sagittal_swing_radius, SAGITTAL_SWING_RADIUS);
}

// ---------------------------------------------------------------------------------
// Validation and parsing

#[test]
fn validation_errors_name_the_field_and_the_range() {
    for (h, m, field, range) in [
        (0.3, 70.0, "height", "between 0.5 m and 2.5 m"),
        (2.6, 70.0, "height", "between 0.5 m and 2.5 m"),
        (f64::NAN, 70.0, "height", "between 0.5 m and 2.5 m"),
        (1.8, 5.0, "mass", "between 10 kg and 300 kg"),
        (1.8, 301.0, "mass", "between 10 kg and 300 kg"),
        (1.8, f64::INFINITY, "mass", "between 10 kg and 300 kg"),
    ] {
        let e = Individual::new(h, m, Sex::Male).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, BspError::OutOfRange { field: f, .. } if f == field),
            "{msg}"
        );
        assert!(msg.starts_with(&format!("{field} = ")), "{msg}");
        assert!(msg.contains(range), "{msg}");
        // The struct literal bypasses `new`; the derivations validate again.
        let ind = Individual {
            height_m: h,
            mass_kg: m,
            sex: Sex::Male,
        };
        // (Messages compared: NaN != NaN.)
        let again = individual_report(&ind, BspTable::DeLeva).unwrap_err();
        assert_eq!(again.to_string(), msg);
    }
    // The bounds themselves are accepted.
    for (h, m) in [(0.5, 10.0), (2.5, 300.0)] {
        assert!(Individual::new(h, m, Sex::Female).is_ok());
    }
}

#[test]
fn parsing_with_units_and_names() {
    let ind = Individual::parse("180cm", "78kg", "male").unwrap();
    assert!(rel(ind.height_m, 1.8) < 1e-15);
    assert_eq!(ind.mass_kg, 78.0);
    assert_eq!(ind.sex, Sex::Male);
    assert_eq!(
        Individual::parse("1.65 m", "61900g", "Female").unwrap().sex,
        Sex::Female
    );
    let e = Individual::parse("180", "78kg", "male")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("height:") && e.contains("no unit"), "{e}");
    let e = Individual::parse("180cm", "78", "male")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("mass:"), "{e}");
    let e = Individual::parse("18m", "78kg", "male")
        .unwrap_err()
        .to_string();
    assert!(e.contains("height = 18 m") && e.contains("2.5 m"), "{e}");
    let e = Individual::parse("180cm", "78kg", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("sex") && e.contains("male, female"), "{e}");
    assert_eq!("de-leva".parse::<BspTable>().unwrap(), BspTable::DeLeva);
    assert_eq!("Winter".parse::<BspTable>().unwrap(), BspTable::Winter);
    let e = "dempster".parse::<BspTable>().unwrap_err().to_string();
    assert!(e.contains("de-leva, winter"), "{e}");
    for t in BspTable::ALL {
        assert_eq!(t.to_string().parse::<BspTable>().unwrap(), t);
        let source = t.source().unwrap();
        assert!(!source.citation.is_empty() && source.doi.is_some());
    }
}

// ---------------------------------------------------------------------------------
// A 1.80 m, 78 kg male

#[test]
fn a_180cm_78kg_male_is_plausible_by_both_tables() {
    let ind = individual(1.80, 78.0, Sex::Male);
    for table in BspTable::ALL {
        let r = report(&ind, table);
        let (thigh, shank) = (&r.segments[0], &r.segments[1]);
        assert!(
            (7.5..12.0).contains(&thigh.mass),
            "{table} thigh {} kg",
            thigh.mass
        );
        assert!(
            (0.38..0.48).contains(&thigh.length),
            "{table} thigh {} m",
            thigh.length
        );
        assert!(
            (3.0..4.0).contains(&shank.mass),
            "{table} shank {} kg",
            shank.mass
        );
        assert!(
            (0.40..0.48).contains(&shank.length),
            "{table} shank {} m",
            shank.length
        );
        for s in [thigh, shank] {
            assert!((0.35..0.46).contains(&s.com_fraction), "{table} {}", s.name);
        }
        // The natural swing: a slow mode of 0.5-1.1 Hz, a fast mode well above it.
        for conv in conventions(table) {
            let (slow, fast) = modes(&r.chain(conv).unwrap());
            assert!(
                (3.0..7.0).contains(&slow.omega),
                "{table} {conv} slow {}",
                slow.omega
            );
            assert!(fast.omega > 2.0 * slow.omega, "{table} {conv}");
        }
    }
    // The tables agree where they should: de Leva's thigh (HJC-KJC) and Winter's
    // (0.245 H) within 2 %, and the masses differ as published (14.16 % vs 10.0 %).
    let d = report(&ind, BspTable::DeLeva);
    let w = report(&ind, BspTable::Winter);
    assert!(rel(d.segments[0].length, w.segments[0].length) < 0.02);
    assert!(rel(d.segments[0].mass / w.segments[0].mass, 1.416) < 1e-12);
}

#[test]
fn print_the_180cm_78kg_male() {
    // Not an assertion: `cargo test -p model-core --test suite bsp:: -- --nocapture print` shows the numbers.
    let ind = individual(1.80, 78.0, Sex::Male);
    for table in BspTable::ALL {
        let r = report(&ind, table);
        println!("{table}:");
        for s in &r.segments {
            println!(
                "  {:5}: L = {:.4} m, m = {:.4} kg, C = {:.4} m, r = {:.3} L, I_cm = {:.5} kg m^2, I_joint rigid = {:.5} kg m^2, paper = {}",
                s.name,
                s.length,
                s.mass,
                s.com,
                s.swing_radius,
                s.moment_cm,
                s.joint_inertia_rigid,
                s.joint_inertia_paper
                    .map_or("-".to_string(), |p| format!("{p:.5} kg m^2"))
            );
        }
        for conv in conventions(table) {
            let (slow, fast) = modes(&r.chain(conv).unwrap());
            println!(
                "  {conv}: slow omega = {:.4} rad/s (r = {:.4}), fast omega = {:.4} rad/s (r = {:.4})",
                slow.omega, slow.shape[1], fast.omega, fast.shape[1]
            );
        }
    }
}

// ---------------------------------------------------------------------------------
// The population-file rendering

#[test]
fn population_toml_round_trips_through_the_population_loader() {
    let ind = individual(1.80, 78.0, Sex::Female);
    let r = report(&ind, BspTable::DeLeva);
    let text = r.population_toml("individual").unwrap();
    let table = PopulationTable::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let p = table.get("individual").unwrap();
    assert_eq!(p.body_height, Some(1.80));
    assert_eq!(p.body_mass, Some(78.0));
    let ours = r.chain(InertiaConvention::Paper).unwrap();
    let theirs = p.chain_parameters(InertiaConvention::Paper);
    assert_eq!(theirs.gravity, ours.gravity);
    for (a, b) in ours.segments.iter().zip(&theirs.segments) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.length, b.length);
        assert_eq!(a.mass, b.mass);
        assert!(rel(a.com, b.com) < 1e-15);
        assert!(rel(a.inertia, b.inertia) < 1e-14);
    }
    // Under `rigid` the population loader averages Ixx and Iyy; the difference is
    // (Ixx - Iyy)/2, as the file's note says.
    let ours = r.chain(InertiaConvention::Rigid).unwrap();
    let theirs = p.chain_parameters(InertiaConvention::Rigid);
    for ((a, b), s) in ours.segments.iter().zip(&theirs.segments).zip(&r.segments) {
        let m = s.principal_moments.unwrap();
        assert!(rel(b.inertia - a.inertia, (m.xx - m.yy) / 2.0) < 1e-9);
    }
    assert!(text.contains("(Ixx - Iyy)/2"));
    // Winter has no Izz to write.
    let w = report(&ind, BspTable::Winter);
    assert_eq!(
        w.population_toml("individual").unwrap_err(),
        BspError::MissingLongitudinalMoment {
            table: BspTable::Winter
        }
    );
}

#[test]
fn population_toml_is_valid_toml_that_keeps_names_with_quotes_and_backslashes() {
    let ind = individual(1.80, 78.0, Sex::Male);
    let r = report(&ind, BspTable::DeLeva);
    let name = r#"a"b\c"#;
    let text = r.population_toml(name).unwrap();
    // The header is comments, then the data: the same reader takes it back.
    assert!(text.starts_with("# An individual by limb's body-segment module"));
    let table = PopulationTable::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(table.names(), vec![name]);
    let p = table.get(name).unwrap();
    assert_eq!(p.segments.len(), r.segments.len());
    for (a, b) in r.segments.iter().zip(&p.segments) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.length, b.length);
        assert_eq!(a.mass, b.mass);
    }
    assert_eq!(table.gravity, r.gravity);
    let source = table.source.as_ref().unwrap();
    assert_eq!(source.citation, r.citation);
    assert_eq!(source.table.as_deref(), Some(r.source_table.as_str()));
}
