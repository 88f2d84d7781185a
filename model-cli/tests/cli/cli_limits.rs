//! Requests too large to run, set-ups a run refuses, and an interrupted run: each is a
//! usage error (exit 2) naming its flag before any work, or, for the interrupt, leaves
//! no temporary file behind.

use super::common::{limb, scratch};
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `limb args` exits 2 at once, its message naming `flag`.
fn refused(args: &[&str], flag: &str) {
    let started = Instant::now();
    let (code, _, err) = limb(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(err.contains(flag), "{args:?} should name {flag}: {err}");
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "{args:?} took {:?}",
        started.elapsed()
    );
}

#[test]
fn counts_and_intervals_too_large_to_run_are_refused_by_name() {
    refused(&["chaos", "--t-end", "2s", "--tau", "1e-300s"], "--tau");
    refused(&["chaos", "--t-end", "2s", "--tau", "1e-12s"], "--tau");
    refused(
        &[
            "chaos",
            "--t-end",
            "2s",
            "--sweep",
            "theta=5deg..90deg",
            "--steps",
            "100000000",
        ],
        "steps",
    );
    refused(
        &[
            "fit",
            "--step-length",
            "0.3m",
            "--cadence",
            "84/min",
            "--starts",
            "100000000",
        ],
        "starts",
    );
    let sweep = [
        "walk",
        "--model",
        "simplest",
        "--sweep",
        "slope=0.01rad..0.02rad",
    ];
    refused(
        &[&sweep[..], &["--steps", "100000000000", "--strides", "4"]].concat(),
        "--steps",
    );
    refused(
        &[&sweep[..], &["--steps", "2", "--strides", "100000000000"]].concat(),
        "--strides",
    );
    refused(
        &["simulate", "--t-end", "1s", "--sample", "1e-9s"],
        "sample_interval",
    );
}

#[test]
fn set_ups_a_run_cannot_take_are_usage_errors() {
    refused(&["simulate", "--t-end", "1s", "--rtol", "1e-20"], "rtol");
    refused(&["gait", "--rtol", "2"], "rtol");
    refused(&["chaos", "--t-end", "2s", "--rtol", "1e-20"], "rtol");
    refused(
        &[
            "simulate",
            "--model",
            "leg-with-foot",
            "--theta",
            "20deg,10deg,0deg",
            "--stop",
            "toe=lock",
            "--t-end",
            "0.1s",
        ],
        "toe",
    );
    refused(
        &[
            "simulate", "--theta1", "9deg", "--theta2", "20deg", "--knee", "stop",
        ],
        "hyperextended",
    );
    // (--plot at one slope draws the gait, issue 23.)
    for flag in [["--steps", "5"], ["--strides", "10"]] {
        let walk = ["walk", "--model", "simplest", "--slope", "0.01rad"];
        refused(&[&walk[..], &flag[..]].concat(), flag[0]);
    }
    refused(
        &["asymmetry", "--harmonics", "0", "--t-end", "10s"],
        "--harmonics",
    );
    refused(
        &["asymmetry", "--harmonics", "50", "--t-end", "10s"],
        "--harmonics",
    );
    let dir = scratch("limits-out-dir");
    let d = dir.to_str().expect("a UTF-8 temp path");
    refused(
        &["simulate", "--t-end", "0.1s", "--out", d, "--format", "csv"],
        "directory",
    );
    refused(
        &[
            "simulate",
            "--t-end",
            "0.1s",
            "--out",
            &format!("{d}/"),
            "--format",
            "csv",
        ],
        "directory",
    );
}

#[test]
fn a_heel_strike_file_s_errors_name_that_file() {
    let dir = scratch("limits-heel-strikes");
    let angles = dir.join("angles.csv");
    let text = crate::cli_asymmetry::sine_table(None);
    std::fs::write(&angles, text).expect("write angles");
    let events = dir.join("events.csv");
    std::fs::write(&events, "side,time_s\nmiddle,0.5\n").expect("write events");
    let (code, _, err) = limb(&[
        "asymmetry",
        "--measured",
        angles.to_str().expect("UTF-8"),
        "--heel-strikes",
        events.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("events.csv") && !err.contains("angles.csv"),
        "{err}"
    );
    assert!(err.contains("middle"), "{err}");
}

/// Waits (up to 30 s) until a run `child` writing into `dir` has made its temporary
/// output file; fails if it ends first.
fn wait_for_temporary_file(dir: &std::path::Path, child: &mut std::process::Child) {
    let started = Instant::now();
    while !std::fs::read_dir(dir)
        .expect("scratch lists")
        .filter_map(|e| e.ok())
        .any(|e| e.file_name().to_string_lossy().contains(".tmp-"))
    {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no temporary file appeared"
        );
        assert!(
            child.try_wait().expect("limb waits").is_none(),
            "limb ended early"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts the child with SIGINT at its default action, whatever the test runner
/// inherited: a shell ignores SIGINT in a command it starts in the background (`&`,
/// POSIX), and limb keeps a signal its caller ignores ignored, so a suite run as a
/// background job would otherwise see the interrupted run go on to its end.
fn default_sigint(command: &mut Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: only an async-signal-safe call between fork and exec.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
}

#[test]
fn an_interrupted_run_leaves_no_temporary_file() {
    let dir = scratch("limits-interrupt");
    let out = dir.join("long.csv");
    // 10^7 rows: far longer than the test waits.
    let mut command = Command::new(env!("CARGO_BIN_EXE_limb"));
    command
        .args(["simulate", "--t-end", "1000s", "--sample", "0.1ms", "--out"])
        .arg(&out)
        .stderr(Stdio::null());
    default_sigint(&mut command);
    let mut child = command.spawn().expect("limb starts");
    wait_for_temporary_file(&dir, &mut child);
    let pid = libc::pid_t::try_from(child.id()).expect("a pid");
    // SAFETY: kill only sends a signal to the child started above.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = child.wait().expect("limb ends");
    assert_eq!(status.signal(), Some(libc::SIGINT), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(&*dir)
        .expect("scratch lists")
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn no_output_is_written_when_another_output_cannot_be() {
    let dir = scratch("limits-paired-outputs");
    let csv = dir.join("run.csv");
    let svg = dir.join("missing").join("run.svg");
    let (csv_s, svg_s) = (csv.to_str().expect("UTF-8"), svg.to_str().expect("UTF-8"));
    refused(
        &["simulate", "--t-end", "1s", "--out", csv_s, "--plot", svg_s],
        "--plot",
    );
    refused(
        &[
            "control",
            "--step-length",
            "0.7m",
            "--cadence",
            "110/min",
            "--out",
            csv_s,
            "--plot",
            svg_s,
        ],
        "--plot",
    );
    assert!(!csv.exists(), "{} was written", csv.display());
}

#[test]
fn a_failed_minimum_effort_solve_writes_no_files() {
    let dir = scratch("limits-control-failed");
    let (csv, svg) = (dir.join("stride.csv"), dir.join("stride.svg"));
    // Hip only with the knee bound: no stride qualifies (`limb reproduce`, Section 8).
    let (code, _, err) = limb(&[
        "control",
        "--step-length",
        "0.682m",
        "--cadence",
        "110/min",
        "--knee",
        "no-hyperextension",
        "--out",
        csv.to_str().expect("UTF-8"),
        "--plot",
        svg.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not written"), "{err}");
    assert!(!csv.exists() && !svg.exists());
}

#[test]
fn an_under_resolved_optimal_stride_is_flagged() {
    let (code, out, err) = limb(&["control", "--step-length", "0.7m", "--cadence", "1/min"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("status: optimal"), "{out}");
    assert!(err.contains("warning") && err.contains("--nodes"), "{err}");
}

#[test]
fn a_run_whose_energy_drifts_is_flagged() {
    let (code, _, err) = limb(&[
        "simulate", "--method", "rk4", "--step", "0.5s", "--t-end", "1s",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning: the energy drifted"), "{err}");
    let (code, _, err) = limb(&["simulate", "--t-end", "1s"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn flags_that_would_be_ignored_are_refused() {
    let individual = ["--height", "180cm", "--mass", "78kg", "--sex", "male"];
    refused(
        &[&["modes"][..], &individual[..], &["--population", "german"]].concat(),
        "--population",
    );
    refused(&["asymmetry", "--heel-strikes", "events.csv"], "--measured");
    refused(
        &[
            "asymmetry",
            "--t-end",
            "5s",
            "--height",
            "150cm",
            "--mass",
            "40kg",
            "--sex",
            "female",
        ],
        "--height",
    );
    let c3d = format!(
        "{}/../fixtures/treadmill_walking.c3d",
        env!("CARGO_MANIFEST_DIR")
    );
    refused(
        &["asymmetry", "--measured", &c3d, "--right-scale", "2"],
        "--right-scale",
    );
    let (code, _, err) = limb(&["asymmetry", "--measured", &c3d]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn fit_options_out_of_range_name_their_flag() {
    let fit = ["fit", "--step-length", "0.3m", "--cadence", "84/min"];
    refused(&[&fit[..], &["--free", "theta1,theta1"]].concat(), "--free");
    refused(&[&fit[..], &["--tol", "2"]].concat(), "--tol");
    refused(&[&fit[..], &["--starts", "0"]].concat(), "--starts");
    refused(
        &["fit", "--step-length", "0m", "--cadence", "84/min"],
        "--step-length",
    );
}

#[test]
fn a_model_file_s_values_past_any_body_are_refused_by_name() {
    let dir = scratch("limits-model-file");
    let shipped = format!(
        "{}/../fixtures/models/paper-leg.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(shipped).expect("the shipped paper leg");
    let (head, rest) = text.split_once("length").expect("a length");
    let (_, tail) = rest.split_once('\n').expect("a line");
    let path = dir.join("huge.toml");
    std::fs::write(&path, format!("{head}length = 1e300\n{tail}")).expect("write");
    let (code, _, err) = limb(&["modes", "--model", path.to_str().expect("UTF-8")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("length (m) = 1e300") && err.contains("up to 1e6"),
        "{err}"
    );
}

#[test]
fn a_signal_the_caller_ignores_stays_ignored() {
    use std::os::unix::process::CommandExt;
    let dir = scratch("limits-nohup");
    let mut command = Command::new(env!("CARGO_BIN_EXE_limb"));
    command
        .args(["simulate", "--t-end", "1000s", "--sample", "0.1ms", "--out"])
        .arg(dir.join("long.csv"))
        .stderr(Stdio::null());
    // SAFETY: only an async-signal-safe call between fork and exec, as `nohup` makes.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGHUP, libc::SIG_IGN);
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut child = command.spawn().expect("limb starts");
    wait_for_temporary_file(&dir, &mut child);
    let pid = libc::pid_t::try_from(child.id()).expect("a pid");
    // SAFETY: kill only sends signals to the child started above.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGHUP) }, 0);
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().expect("limb waits").is_none(),
        "an ignored SIGHUP ended limb"
    );
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let status = child.wait().expect("limb ends");
    assert_eq!(status.signal(), Some(libc::SIGINT), "{status:?}");
}

#[test]
fn a_link_or_a_pipe_named_by_out_stays_what_it_is() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("limits-special-outputs");
    // A symbolic link: the file it points to gets the rows, the link stays a link.
    let real = dir.join("real.csv");
    std::fs::write(&real, "old\n").expect("write");
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&real, &link).expect("symlink");
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "0.1s",
        "--out",
        link.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(&link)
        .expect("link")
        .file_type()
        .is_symlink());
    // The rows follow the file's `#` metadata lines.
    assert!(std::fs::read_to_string(&real)
        .expect("read")
        .lines()
        .find(|l| !l.starts_with('#'))
        .is_some_and(|l| l.starts_with("t_s,")));
    // A FIFO (as /dev/null is a device): written in place, never renamed over.
    let fifo = dir.join("pipe.csv");
    let c = std::ffi::CString::new(fifo.to_str().expect("UTF-8")).expect("a C path");
    // SAFETY: mkfifo reads the NUL-terminated path only.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).expect("the pipe reads"))
    };
    let (code, _, err) = limb(&[
        "simulate",
        "--t-end",
        "0.1s",
        "--out",
        fifo.to_str().expect("UTF-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    // Checked before joining: a reader of a pipe that was replaced would wait for ever.
    assert!(std::fs::symlink_metadata(&fifo)
        .expect("fifo")
        .file_type()
        .is_fifo());
    let text = reader.join().expect("the reader ends");
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(rows[0].starts_with("t_s,") && rows.len() == 12, "{text}");
}
