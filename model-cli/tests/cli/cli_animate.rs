//! `--animate FILE.gif|FILE.html` on `simulate`, `control` and `walk` (issue 23): the
//! GIF's frame count against duration x fps, its first and last frames against the
//! trajectory's end points mapped by the documented view (docs/animation.md), the HTML
//! page's size, and the flags' refusals. The page in a real browser is
//! `model-cli/tests/browser.rs`.

use crate::common::{limb, scratch};
use std::path::Path;

/// A model file shipped in fixtures/.
fn model(name: &str) -> String {
    format!("{}/../fixtures/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The lengths (m) `fixtures/models/leg-with-foot.toml` declares: thigh 51 cm, shank
/// 37.2 cm, foot 253.5 mm.
const LEG_WITH_FOOT: [f64; 3] = [0.51, 0.372, 0.2535];

/// A decoded GIF: each frame composited (every frame of limb's keeps the one before
/// and replaces a rectangle), as palette indices, with its delay (1/100 s).
struct Decoded {
    width: usize,
    frames: Vec<Vec<u8>>,
    delays: Vec<u16>,
}

fn decode(path: &Path) -> Decoded {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let file = std::fs::File::open(path).expect("the GIF exists");
    let mut decoder = options.read_info(file).expect("a GIF");
    let (width, height) = (decoder.width() as usize, decoder.height() as usize);
    let mut screen = vec![0u8; width * height];
    let (mut frames, mut delays) = (Vec::new(), Vec::new());
    while let Some(f) = decoder.read_next_frame().expect("a frame") {
        assert_eq!(f.dispose, gif::DisposalMethod::Keep);
        let (left, top, w) = (f.left as usize, f.top as usize, f.width as usize);
        for (row, line) in f.buffer.chunks(w).enumerate() {
            let start = (top + row) * width + left;
            screen[start..start + w].copy_from_slice(line);
        }
        frames.push(screen.clone());
        delays.push(f.delay);
    }
    Decoded {
        width,
        frames,
        delays,
    }
}

/// The palette index of the distal end's disk (docs/animation.md).
const DISTAL: u8 = 6;

/// The centre (px) of the pixels of palette index `colour` in a frame.
fn centroid(frame: &[u8], width: usize, colour: u8) -> Option<[f64; 2]> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (i, &p) in frame.iter().enumerate() {
        if p == colour {
            sx += (i % width) as f64;
            sy += (i / width) as f64;
            n += 1.0;
        }
    }
    (n > 0.0).then(|| [sx / n, sy / n])
}

/// The first and last data rows of a trajectory CSV.
fn ends(csv: &str) -> (Vec<f64>, Vec<f64>) {
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (rows[0].clone(), rows[rows.len() - 1].clone())
}

/// The distal end (m) of a chain hanging from the hip: sum L_i (sin theta_i,
/// -cos theta_i), docs/conventions.md "Angles".
fn distal_end(lengths: &[f64], theta: &[f64]) -> [f64; 2] {
    lengths.iter().zip(theta).fold([0.0, 0.0], |p, (l, th)| {
        [p[0] + l * th.sin(), p[1] - l * th.cos()]
    })
}

#[test]
fn gif_frame_count_is_duration_times_fps_and_the_delays_add_up() {
    let dir = scratch("animate-count");
    for (fps, speed, frames) in [("30", "1", 60), ("12", "0.5", 48)] {
        let gif = dir.join(format!("a-{fps}.gif"));
        let (code, _, err) = limb(&[
            "simulate",
            "--t-end",
            "2s",
            "--out",
            dir.join("t.csv").to_str().unwrap(),
            "--animate",
            gif.to_str().unwrap(),
            "--fps",
            fps,
            "--speed",
            speed,
        ]);
        assert_eq!(code, 0, "{err}");
        let d = decode(&gif);
        // 2 s played at `speed` for `fps` frames per second of playback.
        assert_eq!(d.frames.len(), frames, "--fps {fps} --speed {speed}");
        let played_cs: u32 = d.delays.iter().map(|&c| c as u32).sum();
        let expected = frames as f64 / fps.parse::<f64>().unwrap() * 100.0;
        assert!((played_cs as f64 - expected).abs() <= 1.0, "{played_cs} cs");
    }
}

#[test]
fn gif_first_and_last_frames_show_the_distal_end_where_the_trajectory_puts_it() {
    let dir = scratch("animate-ends");
    let (csv, gif) = (dir.join("t.csv"), dir.join("a.gif"));
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        &model("leg-with-foot.toml"),
        "--t-end",
        "2s",
        "--out",
        csv.to_str().unwrap(),
        "--animate",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (first, last) = ends(&std::fs::read_to_string(&csv).unwrap());
    assert_eq!(last[0], 2.0, "the last row is at t_end");
    let d = decode(&gif);
    // The documented view of a hanging chain: a 400 px square, the hip at its centre,
    // the reach R = sum L_i at 200 - 24 px.
    assert_eq!(d.width, 400);
    let scale = (200.0 - 24.0) / LEG_WITH_FOOT.iter().sum::<f64>();
    for (frame, row) in [(&d.frames[0], &first), (d.frames.last().unwrap(), &last)] {
        let p = distal_end(&LEG_WITH_FOOT, &row[1..4]);
        let expected = [200.0 + scale * p[0], 200.0 - scale * p[1]];
        let seen = centroid(frame, d.width, DISTAL).expect("the distal end is drawn");
        let off = (seen[0] - expected[0]).hypot(seen[1] - expected[1]);
        assert!(
            off <= 2.0,
            "t = {}: distal end at {seen:?} px, the trajectory puts it at {expected:?} px",
            row[0]
        );
    }
    // The foot moved between the two frames (the test could tell them apart).
    let a = centroid(&d.frames[0], d.width, DISTAL).unwrap();
    let b = centroid(d.frames.last().unwrap(), d.width, DISTAL).unwrap();
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) > 10.0);
}

#[test]
fn control_gif_is_one_stride_at_fps() {
    let dir = scratch("animate-control");
    let gif = dir.join("c.gif");
    let (code, out, err) = limb(&[
        "control",
        "--step-length",
        "0.7m",
        "--cadence",
        "110/min",
        "--actuate",
        "hip,knee",
        "--json",
        "--animate",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let period = json["period_s"].as_f64().unwrap();
    // The stride lasts 2 steps at 110 steps/min.
    assert!((period - 120.0 / 110.0).abs() < 1e-9, "{period}");
    let d = decode(&gif);
    assert_eq!(d.frames.len(), (period * 30.0).round() as usize);
    // Torque arrows (palette index 7) are drawn in some frame.
    assert!(d.frames.iter().any(|f| f.contains(&7)));
}

#[test]
fn walk_gif_has_four_strides_and_their_heel_strikes() {
    let dir = scratch("animate-walk");
    let gif = dir.join("w.gif");
    let (code, out, err) = limb(&[
        "walk",
        "--model",
        "compass",
        "--slope",
        "3deg",
        "--json",
        "--animate",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let gaits = json["gaits"].as_array().unwrap();
    let gait = gaits
        .iter()
        .find(|g| g["stable"].as_bool() == Some(true))
        .unwrap_or(&gaits[0]);
    let step = gait["step_period"].as_f64().unwrap();
    let d = decode(&gif);
    assert_eq!(d.frames.len(), (4.0 * step * 30.0).round() as usize);
    // No strike is marked at the start; by the last frame (the fourth strike) all are.
    let strike = 8u8;
    assert!(!d.frames[0].contains(&strike));
    assert!(d.frames.last().unwrap().contains(&strike));
    // Stance leg and swing leg in two colours (palette 3 and 4).
    assert!(d.frames[0].contains(&3) && d.frames[0].contains(&4));
}

#[test]
fn html_for_20_s_sampled_at_10_ms_stays_under_2_mb() {
    let dir = scratch("animate-html-size");
    let html = dir.join("a.html");
    let (code, _, err) = limb(&[
        "simulate",
        "--model",
        &model("leg-with-foot.toml"),
        "--t-end",
        "20s",
        "--sample",
        "10ms",
        "--out",
        dir.join("t.csv").to_str().unwrap(),
        "--animate",
        html.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.len() < 2_000_000, "{} bytes", page.len());
    // Self-contained: no resource from anywhere.
    for needle in ["src=", "href=", "http:", "https:", "@import", "url("] {
        assert!(!page.contains(needle), "the page mentions {needle}");
    }
    // All 2001 samples are embedded.
    let start = page.find("id=\"limb-data\">").unwrap() + "id=\"limb-data\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    assert_eq!(data["t"].as_array().unwrap().len(), 2001);
    assert_eq!(data["segments"][2], "foot");
}

#[test]
fn bad_animate_flags_are_refused_before_any_file_is_written() {
    let dir = scratch("animate-refused");
    let csv = dir.join("t.csv");
    let csv = csv.to_str().unwrap();
    let gif = dir.join("a.gif");
    let gif = gif.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["simulate", "--out", csv, "--animate", "x.svg"],
            "--animate",
        ),
        (
            vec!["simulate", "--out", csv, "--animate", gif, "--fps", "0"],
            "--fps",
        ),
        (
            vec!["simulate", "--out", csv, "--animate", gif, "--speed", "0"],
            "--speed",
        ),
        (vec!["simulate", "--out", csv, "--fps", "10"], "--fps"),
        // 1000 s at 30 fps is 30 000 frames, over the 20 000 a GIF may have.
        (
            vec![
                "simulate",
                "--out",
                csv,
                "--t-end",
                "1000s",
                "--animate",
                gif,
            ],
            "--fps",
        ),
        (
            vec![
                "simulate",
                "--out",
                csv,
                "--animate",
                "/nonexistent/dir/a.gif",
            ],
            "--animate",
        ),
        (
            vec![
                "walk",
                "--model",
                "compass",
                "--sweep",
                "slope=0.01rad..0.02rad",
                "--animate",
                gif,
            ],
            "--animate",
        ),
    ];
    for (args, flag) in cases {
        let (code, _, err) = limb(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(
            !Path::new(csv).exists() && !Path::new(gif).exists(),
            "{args:?}"
        );
    }
}

/// What `walk --animate` draws, `Walking::stride_samples` and `Walking::points`,
/// against the mechanics: between impacts a passive walker's energy H is conserved,
/// the legs keep their length, and the stride ends with the swing foot on the slope
/// (the heel strike, theta1 + theta2 = 0) in the state the stride map reports.
#[test]
fn walker_strides_drawn_conserve_energy_and_end_with_the_foot_on_the_slope() {
    use model_core::walk::{builtin_walker, find_gaits, GaitSearch};
    for (name, slope) in [("compass", 3f64.to_radians()), ("kneed", 0.0504)] {
        let walker = builtin_walker(name, slope).unwrap().unwrap();
        let gait = find_gaits(walker.as_ref(), &GaitSearch::default())
            .into_iter()
            .next()
            .expect("a gait");
        let samples = walker.stride_samples(&gait.z, 0.01).unwrap();
        let (t_end, x_end) = samples.last().unwrap();
        assert!((t_end - gait.step_period).abs() < 1e-9, "{name}: {t_end}");
        // The stride map's state just before the strike (a kneed walker's with the
        // locked shank at the thigh's angle and rate, as the samples have it).
        let before = &gait.stride.before;
        assert_eq!(x_end.len(), before.len());
        for (a, b) in x_end.iter().zip(before) {
            assert!((a - b).abs() < 1e-9, "{name}: {x_end:?} vs {before:?}");
        }
        let foot = *walker.points(x_end).last().unwrap();
        assert!(
            foot[1].abs() < 1e-9,
            "{name}: swing foot {foot:?} off the slope"
        );
        // Energy: conserved by the flow; a kneed walker loses some once, at the plastic
        // knee lock inside the stride.
        let leg = walker.leg_length();
        let h: Vec<f64> = samples.iter().map(|(_, x)| walker.energy(x)).collect();
        let scale = h[0].abs().max(1.0);
        let jumps: Vec<f64> = h
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| d.abs() > 1e-8 * scale)
            .collect();
        let allowed = if name == "kneed" { 1 } else { 0 };
        assert_eq!(jumps.len(), allowed, "{name}: energy jumps {jumps:?}");
        assert!(
            jumps.iter().all(|d| *d < 0.0),
            "{name}: an impact added energy"
        );
        for (_, x) in &samples {
            let p = walker.points(x);
            let stance = (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]);
            let swing_end = p[p.len() - 1];
            let swing_reach = (swing_end[0] - p[1][0]).hypot(swing_end[1] - p[1][1]);
            assert!((stance - leg).abs() < 1e-12, "{name}: stance leg {stance}");
            assert!(
                swing_reach <= leg + 1e-12,
                "{name}: swing leg {swing_reach}"
            );
        }
    }
}
