//! Inverse dynamics of the shipped treadmill trial (`fixtures/treadmill_walking.c3d`):
//! the swings found from its events, limb's swing moments against the moments the
//! recording system computed (Plug-in-Gait's `?HipMoment`, `?KneeMoment`, X component,
//! sagittal), and the peaks of the mean cycle against normal walking.
//!
//! Normal walking (D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th
//! ed., Wiley, 2009, Chapter 5, the moments of force over the stride at natural cadence):
//! the ankle's plantarflexor moment peaks in late stance at about 1.5 N m/kg, and the hip
//! and knee moments stay within about 1 N m/kg. The bounds below bracket those values
//! with room for one subject on a treadmill.

use model_core::analysis::inverse_dynamics::body::body_rows;
use model_core::analysis::inverse_dynamics::cycles::Side;
use model_core::analysis::inverse_dynamics::recording::{
    analyse, Analysis, MarkerMap, Recording, Request,
};
use model_core::analysis::inverse_dynamics::signal::correlation;
use model_core::analysis::inverse_dynamics::FilterSpec;
use model_core::data::bsp::{BspTable, Individual, Sex};
use model_core::data::c3d::C3d;
use model_core::model::chain::STANDARD_GRAVITY;

fn trial() -> C3d {
    C3d::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/treadmill_walking.c3d"
    ))
    .expect("trial")
}

fn analysis(c3d: &C3d) -> Analysis {
    let legs: Vec<(Side, MarkerMap)> = [Side::Left, Side::Right]
        .into_iter()
        .map(|s| (s, MarkerMap::hbm2(s)))
        .collect();
    let wanted: Vec<(String, String)> = legs
        .iter()
        .flat_map(|(_, m)| m.labels().map(|l| ("marker".to_string(), l.to_string())))
        .collect();
    let rec = Recording::from_c3d(c3d, &wanted).expect("markers");
    let individual = Individual::new(1.7197, 55.326, Sex::Male).unwrap();
    let request = Request {
        legs,
        filter: FilterSpec {
            cutoff_hz: Some(6.0),
        },
        max_gap: 10,
        body: body_rows(&individual, BspTable::Winter).unwrap(),
        gravity: STANDARD_GRAVITY,
    };
    analyse(&rec, &request).expect("analysis")
}

#[test]
fn the_trial_has_eleven_and_ten_swings_and_a_treadmill_plane() {
    let a = analysis(&trial());
    let left = &a.legs[0];
    let right = &a.legs[1];
    assert_eq!(left.swings.len(), 11);
    assert_eq!(right.swings.len(), 10);
    assert_eq!(a.plane.vertical_axis, "+Z");
    assert_eq!(a.plane.progression_axis, "-Y");
    // every stance has its plates or a note why not (on this split-belt treadmill the
    // right foot at times lands across both belts, and then a double support with both
    // feet on one plate cannot be separated)
    for leg in &a.legs {
        let with = leg.stances.iter().filter(|s| s.plate.is_some()).count();
        eprintln!(
            "{}: {} of {} stances with plates",
            leg.side.name(),
            with,
            leg.stances.len()
        );
        assert!(leg
            .stances
            .iter()
            .all(|s| s.plate.is_some() != s.note.is_some()));
        assert!(with >= 3);
    }
    eprintln!(
        "step {:.3} m, cadence {:.1}/min, notes {:?}, reversed {:?}",
        a.step_length_m, a.cadence_steps_per_min, a.notes, a.plates_reversed
    );
    assert!((0.3..0.9).contains(&a.step_length_m));
    assert!((80.0..130.0).contains(&a.cadence_steps_per_min));
}

#[test]
fn swing_moments_correlate_with_the_recording_systems_own() {
    let c3d = trial();
    let a = analysis(&c3d);
    for (leg, prefix) in a.legs.iter().zip(["L", "R"]) {
        for (joint, ours) in [
            ("Hip", &leg.frames.hip_moment_nm_per_kg),
            ("Knee", &leg.frames.knee_moment_nm_per_kg),
        ] {
            let theirs = c3d
                .point_component(&format!("{prefix}{joint}Moment"), 0)
                .unwrap();
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for k in 0..leg.frames.len() {
                if leg.frames.phase[k] == "swing" {
                    if let (Some(m), true) = (ours[k], theirs[k].is_finite()) {
                        x.push(m);
                        y.push(theirs[k]);
                    }
                }
            }
            let r = correlation(&x, &y);
            eprintln!(
                "{prefix}{joint}Moment vs limb, swing, {} frames: r = {r:.3}",
                x.len()
            );
            // Plug-in Gait's sagittal moment is positive for extension at hip and knee,
            // limb's for flexion: the correlation is strongly negative. (It is not -1:
            // Plug-in Gait works in 3D with joint centres and a moving pelvis.)
            assert!(r < -0.6, "{prefix}{joint}: r = {r}");
        }
    }
}

#[test]
fn peaks_of_the_mean_cycle_lie_in_the_normal_range() {
    let a = analysis(&trial());
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let mut sides_checked = 0;
    for leg in &a.legs {
        // Angles average over every stride; moments only over the strides whose stance
        // had its own plates (on this treadmill the right foot often lands across both
        // belts, and those double supports cannot be separated).
        let angle = &leg.cycles["knee_angle_rad"];
        assert_eq!(angle.strides, leg.strides.len());
        let Some(ankle) = leg.cycles.get("ankle_moment_nm_per_kg") else {
            eprintln!("{}: no stride with plates throughout", leg.side.name());
            continue;
        };
        let hip = &leg.cycles["hip_moment_nm_per_kg"];
        let knee = &leg.cycles["knee_moment_nm_per_kg"];
        eprintln!(
            "{}: {} of {} strides with moments; ankle plantarflexor peak {:.2}, hip {:.2}..{:.2}, knee {:.2}..{:.2} N m/kg; knee flexion peak {:.1} deg",
            leg.side.name(), ankle.strides, leg.strides.len(), max(&ankle.mean), min(&hip.mean),
            max(&hip.mean), min(&knee.mean), max(&knee.mean), max(&angle.mean).to_degrees()
        );
        assert!((1.0..2.0).contains(&max(&ankle.mean)));
        for v in [&hip.mean, &knee.mean] {
            assert!(max(v) < 1.5 && min(v) > -1.5);
        }
        // Knee flexion in swing peaks near 60 deg in normal walking (Winter 2009, Ch. 5).
        assert!((45.0..75.0).contains(&max(&angle.mean).to_degrees()));
        sides_checked += 1;
    }
    assert!(sides_checked >= 1);
}
