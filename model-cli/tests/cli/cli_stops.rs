//! `--stop JOINT=lock|stop` and `--knee` as its shorthand beyond two segments (issue
//! 22): the trajectory keeps every stopped joint within its range (checked on the CSV,
//! not on what the run reports), the events are reported with the joint's name, the
//! two-segment `--stop knee=lock` agrees with `--knee lock` (a second engine), and
//! what cannot be stopped is refused with exit 2.

use crate::common::limb;

/// The CSV rows of `simulate`'s stdout: (t, theta_1..theta_N, omega_1..omega_N, ...).
fn csv_rows(out: &str) -> Vec<Vec<f64>> {
    out.lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect())
        .collect()
}

/// The times (s) of the stderr lines that say `what` (e.g. "locked at t = ").
fn event_times(err: &str, what: &str) -> Vec<f64> {
    err.lines()
        .filter_map(|l| l.split_once(what))
        .map(|(_, rest)| rest.split(' ').next().unwrap().parse().expect("a time"))
        .collect()
}

const FOOT: [&str; 10] = [
    "simulate",
    "--model",
    "leg-with-foot",
    "--theta",
    "20deg,10deg,0deg",
    "--omega",
    "0rad/s,4rad/s,0rad/s",
    "--t-end",
    "3s",
    "--sample",
];

#[test]
fn knee_lock_on_three_segments_keeps_the_knee_from_hyperextending() {
    let args = [&FOOT[..], &["5ms", "--knee", "lock"]].concat();
    let (code, out, err) = limb(&args);
    assert_eq!(code, 0, "{err}");
    let locks = event_times(&err, "joint `knee` locked at t = ");
    assert!(!locks.is_empty(), "{err}");
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 601);
    // theta2 - theta1 <= 0 at every sample, to the event location.
    let worst = rows.iter().map(|r| r[2] - r[1]).fold(f64::MIN, f64::max);
    assert!(worst < 1e-9, "hyperextended by {worst} rad");
    // While locked the knee is straight, and it does reach the stop.
    assert!(rows.iter().any(|r| (r[2] - r[1]).abs() < 1e-12));
    // The shorthand and the stop it stands for write the same bytes.
    let long = [&FOOT[..], &["5ms", "--stop", "knee=lock"]].concat();
    let (code2, out2, err2) = limb(&long);
    assert_eq!(code2, 0, "{err2}");
    assert_eq!(out, out2);
    assert_eq!(err, err2);
}

#[test]
fn stop_ends_the_run_where_the_joint_leaves_its_range() {
    let args = [&FOOT[..], &["1ms", "--stop", "knee=stop"]].concat();
    let (code, out, err) = limb(&args);
    assert_eq!(code, 0, "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("joint `knee` reached its upper bound at t = "))
        .unwrap_or_else(|| panic!("{err}"));
    let t: f64 = line
        .split("at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    let rows = csv_rows(&out);
    let last = rows.last().unwrap();
    // The last sample is the last grid time before the stop, and the knee is flexed
    // until there.
    assert!(
        last[0] <= t && t - last[0] < 1e-3 + 1e-12,
        "{} {t}",
        last[0]
    );
    assert!(rows.iter().all(|r| r[2] - r[1] <= 0.0));
}

#[test]
fn the_two_segment_knee_as_a_joint_stop_agrees_with_the_knee_policy() {
    let base = [
        "simulate", "--t-end", "6s", "--sample", "10ms", "--rtol", "1e-12", "--atol", "1e-12",
    ];
    let (c1, old, e1) = limb(&[&base[..], &["--knee", "lock"]].concat());
    let (c2, new, e2) = limb(&[&base[..], &["--stop", "knee=lock"]].concat());
    assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
    assert!(e2.contains("joint `knee` locked at t = 0 s"), "{e2}");
    let (a, b) = (csv_rows(&old), csv_rows(&new));
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-7, "{worst}");
}

#[test]
fn gait_takes_stops_and_chaos_refuses_them() {
    let (code, out, err) = limb(&[
        "gait",
        "--model",
        "leg-with-foot",
        "--theta",
        "20deg,10deg,0deg",
        "--omega",
        "0rad/s,4rad/s,0rad/s",
        "--t-end",
        "6s",
        "--knee",
        "lock",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Gait numbers"), "{out}");
    assert!(err.contains("joint `knee` locked at t = "), "{err}");
    let (code, _, err) = limb(&["chaos", "--t-end", "2s", "--stop", "knee=lock"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--stop makes the flow non-smooth"), "{err}");
}

#[test]
fn stops_without_a_range_or_a_joint_are_refused_with_exit_2() {
    for (extra, says) in [
        (vec!["--stop", "hip=lock"], "joint `hip` has no range"),
        (vec!["--stop", "knee=bend"], "unknown joint stop `bend`"),
        (vec!["--stop", "knee"], "give JOINT=lock or JOINT=stop"),
        (
            vec!["--stop", "knee=lock", "--knee", "stop"],
            "both stop the knee",
        ),
    ] {
        let args = [&["simulate", "--t-end", "0.1s"][..], &extra[..]].concat();
        let (code, out, err) = limb(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(out.is_empty());
        assert!(err.contains(says), "{extra:?}: {err}");
    }
}

#[test]
fn an_ankle_lock_on_its_range_keeps_the_foot_within_it() {
    let args = [
        &FOOT[..],
        &[
            "5ms",
            "--stop",
            "knee=lock",
            "--stop",
            "ankle=lock",
            "--range",
            "ankle=-30deg..20deg",
        ],
    ]
    .concat();
    let (code, out, err) = limb(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("joint `ankle` locked at t = "), "{err}");
    let (lo, hi) = (-30f64.to_radians(), 20f64.to_radians());
    for r in csv_rows(&out) {
        let (knee, ankle) = (r[2] - r[1], r[3] - r[2]);
        assert!(knee < 1e-9, "t = {}: knee {knee}", r[0]);
        assert!(
            ankle > lo - 1e-9 && ankle < hi + 1e-9,
            "t = {}: ankle {ankle}",
            r[0]
        );
    }
}

#[test]
fn knee_on_a_chain_without_a_knee_names_its_joints() {
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        "arm",
        "--theta",
        "20deg,10deg,0deg",
        "--knee",
        "lock",
        "--t-end",
        "0.1s",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shoulder, elbow, wrist"), "{err}");
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        "arm",
        "--theta",
        "20deg,10deg,0deg",
        "--stop",
        "elbow=lock",
        "--range",
        "elbow=-0.5rad..0rad",
        "--t-end",
        "0.5s",
    ]);
    assert_eq!(code, 0, "{err}");
}
