//! `limb reproduce` on its default data: it writes a whole report whose numbers are the
//! library's own (computed here independently through model-core's API).

use model_core::analysis::modes::normal_modes;
use model_core::data::population::{InertiaConvention, PaperResults, PopulationTable};
use model_core::gait::GaitOptions;
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate, SimulationOptions};
use model_core::Dynamics;

/// The report's numbers and the library's agree to rounding (the binary and this test
/// are compiled separately, so the last bit may differ).
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
}

#[test]
fn reproduce_writes_a_report_matching_the_library() {
    let run = crate::common::reproduced();
    assert!(run.code == 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("report.md"),
        "it says where the report is"
    );
    let dir = &run.dir;

    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    for heading in [
        "Table 1",
        "derived equations",
        "Normal modes",
        "Figures 3-5",
        "Section 6",
    ] {
        assert!(md.contains(heading), "report lacks {heading}");
    }
    // Every figure it links exists and is SVG, or an animated GIF.
    let mut gifs = Vec::new();
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let file = &line[line.rfind('(').unwrap() + 1..line.len() - 1];
        let bytes = std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        if file.ends_with(".gif") {
            assert!(bytes.starts_with(b"GIF89a"), "{file}");
            gifs.push(file.to_string());
        } else {
            assert!(bytes.starts_with(b"<svg"), "{file}");
        }
    }
    // The Figure 5 swing (20 s), the Section 8 stride and the paper walker; Figure 5's
    // 20 s at 30 frames per second is 600 frames.
    assert_eq!(gifs.len(), 3, "{gifs:?}");
    let figure5 = std::fs::File::open(dir.join("figures/figure5-swing.gif")).unwrap();
    let mut decoder = gif::DecodeOptions::new().read_info(figure5).unwrap();
    let mut frames = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 600);

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let table = PopulationTable::embedded().unwrap();
    for conv in [InertiaConvention::Paper, InertiaConvention::Rigid] {
        for name in table.names() {
            let leg =
                PaperLeg::from_chain(&table.get(name).unwrap().chain_parameters(conv)).unwrap();
            let modes = normal_modes(&leg.linearisation()).unwrap();
            let row = json["modes"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["population"] == name && r["inertia"] == conv.as_str())
                .expect("modes row");
            assert!(
                same(row["slow_omega_rad_s"].as_f64().unwrap(), modes[0].omega),
                "{} vs {}",
                row["slow_omega_rad_s"].as_f64().unwrap(),
                modes[0].omega
            );
            assert!(
                same(row["fast_omega_rad_s"].as_f64().unwrap(), modes[1].omega),
                "{} vs {}",
                row["fast_omega_rad_s"].as_f64().unwrap(),
                modes[1].omega
            );
        }
    }
    // The Figure 5 run's gait numbers, recomputed through the library.
    let printed = PaperResults::embedded().unwrap();
    let f = &printed.figure5;
    let leg = PaperLeg::from_chain(
        &table
            .get("bulgarian")
            .unwrap()
            .chain_parameters(InertiaConvention::Paper),
    )
    .unwrap();
    let run = simulate(
        &leg,
        &[f.theta1_0.si, f.theta2_0.si, f.omega1_0.si, f.omega2_0.si],
        f.duration.si,
        &SimulationOptions::default(),
    )
    .unwrap();
    let gait = run.gait_numbers(&GaitOptions::default()).unwrap();
    let row = json["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| {
            r["figure"] == "figure5"
                && r["population"] == "bulgarian"
                && r["inertia"] == "paper"
                && r["knee"] == "ignore"
        })
        .expect("figure 5 row");
    assert!(same(
        row["half_period_swings_s"].as_f64().unwrap(),
        gait.half_period_s
    ));
    assert!(
        same(row["step_length_m"].as_f64().unwrap(), gait.step_length_m),
        "{} vs {}",
        row["step_length_m"].as_f64().unwrap(),
        gait.step_length_m
    );
    assert!(
        same(row["speed_km_h"].as_f64().unwrap(), gait.speed_km_h),
        "{} vs {}",
        row["speed_km_h"].as_f64().unwrap(),
        gait.speed_km_h
    );
    assert!(md.contains(&format!("{:.4} s by swings", gait.half_period_s)));

    // Section 8 answered: 4.5 km/h at 110 steps/min is a step of 4.5 / 3.6 / (110 / 60)
    // m; the hip-and-knee stride without hyperextension is a solution, its knee within
    // [0, 90 deg] of flexion and its periodic motion doing no net work at either joint.
    assert!(
        md.contains("## 7. Section 8 answered"),
        "report lacks Section 8"
    );
    let s8 = &json["section8"];
    let step = 4.5 / 3.6 / (110.0 / 60.0);
    assert!(same(s8["step_length_m"].as_f64().unwrap(), step));
    let cases = s8["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    let both = cases
        .iter()
        .find(|c| c["actuation"] == "hip,knee" && c["knee"] == "no-hyperextension")
        .expect("the hip-and-knee case");
    let sol = &both["solution"];
    assert_eq!(sol["status"]["status"], "optimal", "{}", sol["status"]);
    for joint in sol["joints"].as_array().unwrap() {
        let (plus, minus) = (
            joint["positive_work_j"].as_f64().unwrap(),
            joint["negative_work_j"].as_f64().unwrap(),
        );
        assert!(plus > 0.0 && (plus + minus).abs() < 1e-3 * plus, "{joint}");
    }
    for sample in sol["samples"].as_array().unwrap() {
        let x = sample["state"].as_array().unwrap();
        let flexion = x[0].as_f64().unwrap() - x[1].as_f64().unwrap();
        assert!(
            (-1e-6..=std::f64::consts::FRAC_PI_2 + 1e-6).contains(&flexion),
            "{flexion}"
        );
    }
    assert_eq!(s8["normative"].as_array().unwrap().len(), 5);

    // Is walking chaotic? Garcia's long gait at gamma = 0.009 as published (theta* =
    // 0.20031090049483), his cascade (stable below about 0.015, chaos before the fall
    // near 0.019) and Goswami's first doubling near 4.4 deg, in the report and its JSON.
    assert!(
        md.contains("## 8. Is walking chaotic?"),
        "report lacks the walkers"
    );
    let w = &json["walking"];
    let theta = w["simplest_long_gait"]["state_after_strike"][0]
        .as_f64()
        .unwrap();
    assert!((theta - 0.20031090049483).abs() < 1e-7, "{theta}");
    let c = &w["simplest_cascade"];
    let flip = c["first_period_doubling_rad"].as_f64().unwrap();
    assert!((flip - 0.015).abs() < 5e-4, "{flip}");
    let band = c["chaotic_band_rad"].as_array().unwrap();
    assert!(band[0].as_f64().unwrap() > flip && band[1].as_f64().unwrap() < 0.0195);
    let fall = c["falling_slope_rad"].as_f64().unwrap();
    assert!((fall - 0.019).abs() < 1e-3, "{fall}");
    let compass_flip = w["compass_cascade"]["first_period_doubling_rad"]
        .as_f64()
        .unwrap();
    assert!(
        (compass_flip.to_degrees() - 4.4).abs() < 0.1,
        "{compass_flip}"
    );
    assert!(w["compass_gait"]["stable"].as_bool().unwrap());
    // The paper's leg as a walker: its numbers consistent with one another, its hip the
    // body less two legs (77.7 - 2 x (11.0 + 3.3) kg).
    let pg = &w["paper_gait"];
    let period = pg["step_period"].as_f64().unwrap();
    let cadence = w["paper_cadence_steps_per_min"].as_f64().unwrap();
    assert!((cadence - 60.0 / period).abs() < 1e-9);
    let speed = pg["speed"].as_f64().unwrap();
    assert!((speed - pg["step_length"].as_f64().unwrap() / period).abs() < 1e-12);
    assert!((w["paper_hip_mass_kg"].as_f64().unwrap() - 49.1).abs() < 1e-9);
    assert!(md.contains("The paper's leg as a passive walker"));
}
