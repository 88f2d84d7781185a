//! Asymmetry and phase measures (paper Section 7.2) on synthetic signals with known
//! answers, and on a real treadmill trial read by the C3D reader.

use model_core::analysis::asymmetry::{
    analyse, circular_stats_cycles, delta_phi, detect_heel_strikes, fourier_series,
    interpret_delta_phi1, interpret_pd, interpret_pd_mean, paper_step_asymmetry,
    pd_cross_correlation, step_length_asymmetry, AsymmetryError, AsymmetryOptions, Lead,
    MeasuredGait, PdClass,
};
use model_core::data::c3d::{C3d, C3dError, Processor};
use std::f64::consts::PI;
use std::time::Instant;

fn fixture() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/treadmill_walking.c3d")
}

/// a0 + sum A_k cos(2 pi k tau + phi_k).
#[derive(Clone)]
struct Wave {
    a0: f64,
    terms: Vec<(f64, f64)>, // (A_k, phi_k), k = 1, 2, ...
}

impl Wave {
    fn at(&self, tau: f64) -> f64 {
        self.a0
            + self
                .terms
                .iter()
                .enumerate()
                .map(|(i, (a, p))| a * (2.0 * PI * (i + 1) as f64 * tau + p).cos())
                .sum::<f64>()
    }
}

fn hip_wave() -> Wave {
    Wave {
        a0: 15.0,
        terms: vec![(20.0, 0.3), (5.0, 1.1), (2.0, -0.7)],
    }
}

fn knee_wave() -> Wave {
    Wave {
        a0: 30.0,
        terms: vec![(20.0, -1.0), (15.0, 0.4), (4.0, 2.0)],
    }
}

const T: f64 = 1.13; // stride time (s)
const T0: f64 = 0.41; // first left heel strike (s)

/// 12 s at 100 Hz of a steady gait whose right waveforms are the left ones delayed by
/// `lag` of a cycle; normalised time tau = (t - T0) / T, left heel strikes at tau in Z,
/// right heel strikes at tau in Z + lag.
fn synthetic(lag: f64, right_hip: Option<Wave>, right_knee: Option<Wave>) -> MeasuredGait {
    let (hip, knee) = (hip_wave(), knee_wave());
    let rhip = right_hip.unwrap_or_else(|| hip.clone());
    let rknee = right_knee.unwrap_or_else(|| knee.clone());
    let time_s: Vec<f64> = (0..1200).map(|i| i as f64 * 0.01).collect();
    let tau = |t: f64| (t - T0) / T;
    let end = *time_s.last().unwrap();
    let strikes = |shift: f64| {
        (-1..12)
            .map(|n| T0 + (n as f64 + shift) * T)
            .filter(|&t| t >= 0.0 && t <= end)
            .collect::<Vec<_>>()
    };
    MeasuredGait {
        left_hip_deg: time_s.iter().map(|&t| hip.at(tau(t))).collect(),
        left_knee_deg: time_s.iter().map(|&t| knee.at(tau(t))).collect(),
        right_hip_deg: time_s.iter().map(|&t| rhip.at(tau(t) - lag)).collect(),
        right_knee_deg: time_s.iter().map(|&t| rknee.at(tau(t) - lag)).collect(),
        left_heel_strikes_s: strikes(0.0),
        right_heel_strikes_s: strikes(lag),
        time_s,
    }
}

/// A known lag, right lagging (PD > 0.5), is recovered by all three methods to 1e-3,
/// and the harmonic phase shifts are -2 pi k lag (mod 2 pi).
#[test]
fn known_lag_recovered_by_all_three_methods() {
    for lag in [0.5, 0.537, 0.462] {
        let g = synthetic(lag, None, None);
        let r = analyse(&g, &AsymmetryOptions::default()).unwrap();
        assert_eq!(r.strides, 10, "lag {lag}");
        assert!(
            (r.pd_heel_strike.mean - lag).abs() < 1e-9,
            "{}",
            r.pd_heel_strike.mean
        );
        assert!(r.pd_heel_strike.sd < 1e-6);
        for (name, j) in [("hip", &r.hip), ("knee", &r.knee)] {
            assert!(
                (j.pd_xcorr.mean - lag).abs() < 1e-3,
                "{name} xcorr {} vs {lag}",
                j.pd_xcorr.mean
            );
            assert!(
                (j.pd_harmonic.mean - lag).abs() < 1e-3,
                "{name} harmonic {}",
                j.pd_harmonic.mean
            );
            assert!(j.peak_correlation.mean > 0.999);
            for h in &j.delta_phi[..3] {
                let want = (-2.0 * PI * h.k as f64 * lag).rem_euclid(2.0 * PI);
                let err = (h.mean_rad - want + PI).rem_euclid(2.0 * PI) - PI;
                assert!(
                    err.abs() < 1e-3,
                    "{name} k={} dphi {} vs {want}",
                    h.k,
                    h.mean_rad
                );
            }
        }
        let hip = &r.hip;
        assert!((hip.delta_phi[0].left_amplitude_deg - 20.0).abs() < 1e-2);
        assert!((hip.delta_phi[1].right_amplitude_deg - 5.0).abs() < 1e-2);
        if lag > 0.5 {
            assert_eq!(r.pd_heel_strike_reading.lead, Lead::RightLags);
            assert_eq!(hip.pd_xcorr_reading.lead, Lead::RightLags);
            assert!(hip.delta_phi[0].mean_rad < PI); // right lags: delta phi_1 < pi
        }
    }
}

/// Right waveforms with their own harmonic phases (not a pure delay): delta phi_k is
/// phi_k,R - phi_k,L exactly.
#[test]
fn known_harmonic_phases_recovered() {
    let rhip = Wave {
        a0: 12.0,
        terms: vec![(19.0, 0.3 + 3.0), (5.5, 1.1 + 0.4), (2.0, -0.7 - 0.9)],
    };
    let g = synthetic(0.0, Some(rhip), None);
    let r = analyse(&g, &AsymmetryOptions::default()).unwrap();
    for (h, want) in r.hip.delta_phi.iter().zip([3.0, 0.4, 2.0 * PI - 0.9]) {
        let err = (h.mean_rad - want + PI).rem_euclid(2.0 * PI) - PI;
        assert!(err.abs() < 1e-3, "k={} {} vs {want}", h.k, h.mean_rad);
    }
    assert!((r.hip.delta_phi[0].right_amplitude_deg - 19.0).abs() < 1e-2);

    // The Fourier series itself is exact on a trigonometric polynomial.
    let w = hip_wave();
    let x: Vec<f64> = (0..64).map(|j| w.at(j as f64 / 64.0)).collect();
    let (a0, hs) = fourier_series(&x, 4).unwrap();
    assert!((a0 - 15.0).abs() < 1e-12);
    for (h, &(a, p)) in hs.iter().zip(&w.terms) {
        assert!((h.amplitude - a).abs() < 1e-12 && (h.phase_rad - p).abs() < 1e-12);
    }
    assert!(hs[3].amplitude < 1e-12);
    assert!((delta_phi(0.3, 0.3 - 0.5) - (2.0 * PI - 0.5)).abs() < 1e-15);
}

/// The cross-correlation sign convention on its own: the right waveform equal to the
/// left one delayed by D gives PD = D.
#[test]
fn cross_correlation_sign_convention() {
    let w = hip_wave();
    let m = 100;
    for d in [0.1, 0.5, 0.537, 0.9] {
        let l: Vec<f64> = (0..m).map(|j| w.at(j as f64 / m as f64)).collect();
        let r: Vec<f64> = (0..m).map(|j| w.at(j as f64 / m as f64 - d)).collect();
        let p = pd_cross_correlation(&l, &r).unwrap();
        assert!((p.pd - d).abs() < 1e-4, "{} vs {d}", p.pd);
    }
    assert!(matches!(
        pd_cross_correlation(&[1.0; 10], &[1.0; 10]),
        Err(AsymmetryError::ConstantWaveform)
    ));
}

#[test]
fn circular_statistics_wrap() {
    let s = circular_stats_cycles(&[0.99, 0.01]);
    assert!(s.mean.min(1.0 - s.mean) < 1e-12, "{}", s.mean);
    assert!((s.sd - 0.01).abs() < 1e-5);
    let s = circular_stats_cycles(&[0.49, 0.51]);
    assert!((s.mean - 0.5).abs() < 1e-12 && (s.sd - 0.01).abs() < 1e-5);
}

#[test]
fn interpretation_and_step_asymmetry() {
    assert_eq!(interpret_pd(0.5).lead, Lead::AntiPhase);
    assert_eq!(interpret_pd(0.515).class, PdClass::HealthyVariability);
    assert_eq!(interpret_pd(0.485).lead, Lead::RightLeads);
    assert_eq!(interpret_pd(0.55).class, PdClass::PathologicalRange);
    assert_eq!(interpret_pd(0.46).class, PdClass::PathologicalRange);
    assert_eq!(interpret_pd(0.65).class, PdClass::OutsideStatedRanges);
    let d = interpret_delta_phi1(PI);
    assert!(d.deviation_from_pi_rad.abs() < 1e-15 && (d.equivalent_pd - 0.5).abs() < 1e-15);
    let d = interpret_delta_phi1(2.0 * PI * (1.0 - 0.56));
    assert!((d.equivalent_pd - 0.56).abs() < 1e-12);
    assert_eq!(d.pd_reading.lead, Lead::RightLags);

    let s = step_length_asymmetry(0.62, 0.58).unwrap();
    assert!((s.symmetry_index - 2.0 * 0.04 / 1.2).abs() < 1e-15);
    assert!((s.ratio_left_to_right - 0.62 / 0.58).abs() < 1e-15);
    assert!(matches!(
        step_length_asymmetry(0.0, 0.5),
        Err(AsymmetryError::BadStepLength { .. })
    ));
    let s = paper_step_asymmetry((0.45, 0.42, 0.3), (0.45, 0.42, 0.3)).unwrap();
    assert!(s.symmetry_index == 0.0 && (s.left_m - 0.87 * 0.6f64.sin()).abs() < 1e-15);
}

fn to_csv(g: &MeasuredGait) -> (String, String) {
    let mut a = String::from(
        "# synthetic\ntime_s,left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n",
    );
    for i in 0..g.time_s.len() {
        a += &format!(
            "{},{},{},{},{}\n",
            g.time_s[i],
            g.left_hip_deg[i],
            g.left_knee_deg[i],
            g.right_hip_deg[i],
            g.right_knee_deg[i]
        );
    }
    let mut h = String::from("side,time_s\n");
    for t in &g.left_heel_strikes_s {
        h += &format!("Left,{t}\n");
    }
    for t in &g.right_heel_strikes_s {
        h += &format!("right,{t}\n");
    }
    (a, h)
}

/// CSV in, the same numbers out; without a heel-strike table the events come from
/// peak hip flexion, which for a pure delay shifts both sides alike.
#[test]
fn csv_reader_and_detected_heel_strikes() {
    let lag = 0.537;
    let g = synthetic(lag, None, None);
    let (a, h) = to_csv(&g);
    let read = MeasuredGait::from_csv_str(&a, Some(&h)).unwrap();
    assert_eq!(read.time_s.len(), 1200);
    assert_eq!(read.left_heel_strikes_s, g.left_heel_strikes_s);
    let r = analyse(&read, &AsymmetryOptions::default()).unwrap();
    assert!((r.hip.pd_xcorr.mean - lag).abs() < 1e-3);

    let detected = MeasuredGait::from_csv_str(&a, None).unwrap();
    assert!(detected.left_heel_strikes_s.len() >= 9);
    for w in detected.left_heel_strikes_s.windows(2) {
        assert!((w[1] - w[0] - T).abs() < 1e-3, "stride {}", w[1] - w[0]);
    }
    let r = analyse(&detected, &AsymmetryOptions::default()).unwrap();
    assert!(
        (r.pd_heel_strike.mean - lag).abs() < 1e-3,
        "{}",
        r.pd_heel_strike.mean
    );
    assert!((r.hip.pd_xcorr.mean - lag).abs() < 1e-3);
    assert!((r.knee.pd_xcorr.mean - lag).abs() < 1e-3);

    let bad = "time_s,left_hip_deg,left_knee_deg,right_hip_deg\n0,1,2,3\n";
    assert!(matches!(
        MeasuredGait::from_csv_str(bad, Some(&h)),
        Err(AsymmetryError::Csv { line: 1, .. })
    ));
    let bad = "time_s,left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n0,1,x,3,4\n";
    assert!(matches!(
        MeasuredGait::from_csv_str(bad, Some(&h)),
        Err(AsymmetryError::Csv { line: 2, .. })
    ));
    let one = MeasuredGait {
        left_heel_strikes_s: vec![1.0],
        ..g.clone()
    };
    assert!(matches!(
        analyse(&one, &AsymmetryOptions::default()),
        Err(AsymmetryError::TooFewHeelStrikes { found: 1 })
    ));
    let _ = detect_heel_strikes(&g.time_s, &g.left_hip_deg).unwrap();
}

/// Header, points and events of the real trial (fixtures/LICENSES.md): 1206 frames at
/// 100 Hz, 43 events, strides of 1.12 to 1.15 s (data README).
#[test]
fn c3d_header_points_and_events() {
    let c = C3d::read(fixture()).unwrap();
    assert_eq!(c.processor, Processor::Intel);
    assert_eq!(c.frames, 1206);
    assert_eq!(c.point_rate_hz, 100.0);
    assert_eq!(c.first_frame, 45);
    assert_eq!(c.point_count(), 124);
    assert_eq!(c.events.len(), 43);
    for side in ["Left", "Right"] {
        let hs = c.event_times("Foot Strike", side);
        assert_eq!(hs.len(), 11, "{side}");
        assert_eq!(
            c.event_times("Foot Off", side).len(),
            11 - (side == "Right") as usize
        );
        for w in hs.windows(2) {
            let stride = w[1] - w[0];
            assert!(
                (1.12 - 1e-9..=1.15 + 1e-9).contains(&stride),
                "{side} stride {stride}"
            );
        }
    }
    assert_eq!(c.event_times("Foot Strike", "Left")[0], 1.07);
    // Markers in mm within a lab volume; the PiG hip angle in degrees within a
    // physiological range, never missing.
    let z = c.point_component("LASIS", 2).unwrap();
    assert!(z.iter().all(|v| v.is_finite() && *v > 500.0 && *v < 1500.0));
    for label in ["LHipAngles", "RHipAngles", "LKneeAngles", "RKneeAngles"] {
        let x = c.point_component(label, 0).unwrap();
        assert_eq!(x.len(), 1206);
        assert!(x.iter().all(|v| v.is_finite() && v.abs() < 90.0), "{label}");
    }
    assert!(matches!(
        c.point_index("NoSuchMarker"),
        Err(C3dError::NoSuchPoint(_))
    ));
    assert_eq!(
        c.parameter("point", "units").and_then(|p| p.strings()),
        Some(vec!["mm".to_string()])
    );
    assert!((c.time_of_sample(0) - 0.44).abs() < 1e-12);
}

/// The trial's PD is near 0.5 for hip and knee, and the three methods agree within
/// the sum of their stride-to-stride SDs.
#[test]
fn c3d_phase_analysis() {
    let c = C3d::read(fixture()).unwrap();
    let g = MeasuredGait::from_c3d(&c).unwrap();
    let r = analyse(&g, &AsymmetryOptions::default()).unwrap();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    assert_eq!(r.strides, 10);
    assert!(r.skipped.is_empty());
    let hs = r.pd_heel_strike;
    assert!((hs.mean - 0.5).abs() < 0.02, "heel-strike PD {}", hs.mean);
    for (name, j) in [("hip", &r.hip), ("knee", &r.knee)] {
        let (x, h) = (j.pd_xcorr, j.pd_harmonic);
        println!(
            "{name}: PD xcorr {:.4} +- {:.4}, heel strike {:.4} +- {:.4}, harmonic {:.4} +- {:.4}, dphi1 {:.4} +- {:.4} rad",
            x.mean, x.sd, hs.mean, hs.sd, h.mean, h.sd, j.delta_phi[0].mean_rad, j.delta_phi[0].sd_rad
        );
        assert!((x.mean - 0.5).abs() < 0.02, "{name} xcorr {}", x.mean);
        assert!((h.mean - 0.5).abs() < 0.02, "{name} harmonic {}", h.mean);
        assert!((j.delta_phi[0].mean_rad - PI).abs() < 0.15);
        for (a, b, what) in [
            (x, hs, "xcorr/heel"),
            (h, hs, "harmonic/heel"),
            (x, h, "xcorr/harmonic"),
        ] {
            assert!(
                (a.mean - b.mean).abs() <= a.sd + b.sd,
                "{name} {what}: {} vs {}",
                a.mean,
                b.mean
            );
        }
    }

    // Heel strikes detected from peak hip flexion instead of the recorded ones: the
    // events run early (late swing) but alike on both sides, so the PD agrees.
    let detected = MeasuredGait {
        left_heel_strikes_s: detect_heel_strikes(&g.time_s, &g.left_hip_deg).unwrap(),
        right_heel_strikes_s: detect_heel_strikes(&g.time_s, &g.right_hip_deg).unwrap(),
        ..g.clone()
    };
    for (d, h) in detected
        .left_heel_strikes_s
        .iter()
        .zip(&g.left_heel_strikes_s)
    {
        let early = (h - d) / r.stride_time_s.mean;
        assert!(
            (0.1..0.2).contains(&early),
            "peak hip flexion {early} of a cycle early"
        );
    }
    let rd = analyse(&detected, &AsymmetryOptions::default()).unwrap();
    let dh = rd.pd_heel_strike;
    println!(
        "detected events: heel-strike PD {:.4} +- {:.4} over {} strides",
        dh.mean, dh.sd, dh.count
    );
    assert!((dh.mean - hs.mean).abs() <= dh.sd + hs.sd);
}

/// Wall time of reading the file and analysing it (report only; run with --release
/// for the figure that matters).
#[test]
fn c3d_analysis_timing() {
    let start = Instant::now();
    let c = C3d::read(fixture()).unwrap();
    let read = start.elapsed();
    let g = MeasuredGait::from_c3d(&c).unwrap();
    let r = analyse(&g, &AsymmetryOptions::default()).unwrap();
    let total = start.elapsed();
    println!(
        "c3d read {:.2} ms, read + analyse {:.2} ms ({} strides; {} build)",
        read.as_secs_f64() * 1e3,
        total.as_secs_f64() * 1e3,
        r.strides,
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        }
    );
}

// ---- Malformed and non-Intel files, built in memory ----

/// Encodes words for a processor type.
fn enc_u16(p: Processor, v: u16) -> [u8; 2] {
    match p {
        Processor::Mips => v.to_be_bytes(),
        _ => v.to_le_bytes(),
    }
}

fn enc_f32(p: Processor, v: f32) -> [u8; 4] {
    match p {
        Processor::Intel => v.to_le_bytes(),
        Processor::Mips => v.to_be_bytes(),
        Processor::Dec => {
            // VAX F: words swapped, exponent larger by 2 (value bits = IEEE / 4).
            let b = v.to_le_bytes();
            if v == 0.0 {
                [0; 4]
            } else {
                [b[2], b[3] + 1, b[0], b[1]]
            }
        }
    }
}

/// A minimal C3D: 2 points x 3 frames, the given scale (negative = float data),
/// POINT:LABELS and an EVENT group with two events.
fn tiny_c3d(p: Processor, scale: f32) -> Vec<u8> {
    let mut f = vec![0u8; 3 * 512];
    f[0] = 2;
    f[1] = 0x50;
    let put16 = |f: &mut Vec<u8>, at: usize, v: u16| f[at..at + 2].copy_from_slice(&enc_u16(p, v));
    let putf = |f: &mut Vec<u8>, at: usize, v: f32| f[at..at + 4].copy_from_slice(&enc_f32(p, v));
    put16(&mut f, 2, 2); // points
    put16(&mut f, 4, 0); // analog
    put16(&mut f, 6, 1); // first frame
    put16(&mut f, 8, 3); // last frame
    putf(&mut f, 12, scale);
    put16(&mut f, 16, 3); // data block
    putf(&mut f, 20, 50.0);
    // Parameter section.
    let ps = 512;
    f[ps] = 1;
    f[ps + 1] = 0x50;
    f[ps + 2] = 1;
    f[ps + 3] = match p {
        Processor::Intel => 84,
        Processor::Dec => 85,
        Processor::Mips => 86,
    };
    let mut at = ps + 4;
    let mut rec = |f: &mut Vec<u8>, body: Vec<u8>, name: &str, id: i8| {
        f[at] = name.len() as u8;
        f[at + 1] = id as u8;
        f[at + 2..at + 2 + name.len()].copy_from_slice(name.as_bytes());
        let off = at + 2 + name.len();
        f[off..off + 2].copy_from_slice(&enc_u16(p, (2 + body.len()) as u16));
        f[off + 2..off + 2 + body.len()].copy_from_slice(&body);
        at = off + 2 + body.len();
    };
    rec(&mut f, vec![0], "POINT", -1);
    rec(&mut f, vec![0], "EVENT", -2);
    let mut labels = vec![0xffu8, 2, 4, 2]; // char, dims [4, 2]
    labels.extend_from_slice(b"A   B   ");
    labels.push(0);
    rec(&mut f, labels, "LABELS", 1);
    let mut times = vec![4u8, 2, 2, 2];
    for v in [0.0f32, 1.25, 1.0, 0.5] {
        times.extend_from_slice(&enc_f32(p, v));
    }
    times.push(0);
    rec(&mut f, times, "TIMES", 2);
    let mut ctx = vec![0xffu8, 2, 5, 2];
    ctx.extend_from_slice(b"Left Right");
    ctx.push(0);
    rec(&mut f, ctx, "CONTEXTS", 2);
    // Terminator: a zero name length.
    // Data: point A at (frame, 2 frame, -frame) mm, point B invalid in frame 1.
    let mut d = 2 * 512;
    for fr in 0..3 {
        for pt in 0..2 {
            let vals = [fr as f32 + 1.0, 2.0 * (fr as f32 + 1.0), -(fr as f32 + 1.0)];
            let invalid = pt == 1 && fr == 1;
            if scale < 0.0 {
                for v in vals {
                    f[d..d + 4].copy_from_slice(&enc_f32(p, v));
                    d += 4;
                }
                f[d..d + 4].copy_from_slice(&enc_f32(p, if invalid { -1.0 } else { 3.0 }));
                d += 4;
            } else {
                for v in vals {
                    let i = (v / scale).round() as i16;
                    f[d..d + 2].copy_from_slice(&enc_u16(p, i as u16));
                    d += 2;
                }
                let r: i16 = if invalid { -1 } else { 3 };
                f[d..d + 2].copy_from_slice(&enc_u16(p, r as u16));
                d += 2;
            }
        }
    }
    f
}

#[test]
fn c3d_processor_types_and_int_data() {
    for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
        for scale in [-0.1f32, 0.1] {
            let c = C3d::from_bytes(&tiny_c3d(p, scale)).unwrap();
            assert_eq!(c.processor, p);
            assert_eq!(
                (c.frames, c.point_count(), c.point_rate_hz),
                (3, 2, 50.0),
                "{p:?} {scale}"
            );
            assert_eq!(c.point_labels, vec!["A", "B"]);
            let x = c.point_component("A", 0).unwrap();
            let z = c.point_component("A", 2).unwrap();
            for fr in 0..3 {
                assert!(
                    (x[fr] - (fr as f64 + 1.0)).abs() < 1e-5,
                    "{p:?} {scale} {x:?}"
                );
                assert!((z[fr] + (fr as f64 + 1.0)).abs() < 1e-5);
            }
            assert!(c.point_at(1, 1).is_none() && c.point_at(1, 0).is_some());
            assert!(c.point_component("B", 1).unwrap()[1].is_nan());
            assert_eq!(c.events.len(), 2);
            assert_eq!(c.events[0].time_s, 1.25);
            assert_eq!(c.events[1].time_s, 60.5); // 1 min + 0.5 s
            assert_eq!(c.events[1].context, "Right");
        }
    }
}

#[test]
fn c3d_malformed_files_are_typed_errors() {
    assert!(matches!(
        C3d::from_bytes(&[0u8; 100]),
        Err(C3dError::NotC3d(_))
    ));
    let mut f = tiny_c3d(Processor::Intel, -0.1);
    f[1] = 0x51;
    assert!(matches!(C3d::from_bytes(&f), Err(C3dError::NotC3d(_))));
    let mut f = tiny_c3d(Processor::Intel, -0.1);
    f[512 + 3] = 99;
    assert!(matches!(
        C3d::from_bytes(&f),
        Err(C3dError::UnknownProcessor(99))
    ));
    let f = tiny_c3d(Processor::Intel, -0.1);
    assert!(matches!(
        C3d::from_bytes(&f[..1100]),
        Err(C3dError::Truncated { .. })
    ));
    let mut f = tiny_c3d(Processor::Intel, -0.1);
    f[0] = 9; // parameter block past the end
    assert!(matches!(
        C3d::from_bytes(&f),
        Err(C3dError::Truncated { .. })
    ));
    assert!(matches!(
        C3d::read("/nonexistent.c3d"),
        Err(C3dError::Io { .. })
    ));
}

/// A mean PD is read as a range only when 0.5 lies outside two standard errors of it
/// (2 SD/sqrt(n)): 0.55 +- 0.01 over 10 strides is a lag in the pathological range,
/// 0.55 +- 0.2 over 4 strides cannot be told from anti-phase, and a mean within the
/// healthy band stays healthy whatever its scatter.
#[test]
fn a_mean_pd_within_its_scatter_of_one_half_is_not_distinguishable() {
    use model_core::analysis::asymmetry::MeanSd;
    let mean = |mean, sd, count| MeanSd { mean, sd, count };
    assert_eq!(
        interpret_pd_mean(&mean(0.55, 0.01, 10)).class,
        PdClass::PathologicalRange
    );
    assert_eq!(
        interpret_pd_mean(&mean(0.55, 0.2, 4)).class,
        PdClass::NotDistinguishable
    );
    // On the boundary: 2 SE = 2 x 0.1/sqrt(16) = 0.05 = |PD - 0.5|.
    assert_eq!(
        interpret_pd_mean(&mean(0.45, 0.1, 16)).class,
        PdClass::NotDistinguishable
    );
    assert_eq!(
        interpret_pd_mean(&mean(0.62, 0.01, 1)).class,
        PdClass::OutsideStatedRanges
    );
    assert_eq!(
        interpret_pd_mean(&mean(0.51, 0.5, 3)).class,
        PdClass::HealthyVariability
    );
}
