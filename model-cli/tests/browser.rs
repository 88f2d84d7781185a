//! `--animate FILE.html` in a real browser (issue 23): Debian's chromium, driven
//! headless through chromedriver (WebDriver), loads the pages `limb` writes from
//! `file://` URLs with networking disabled. Then: no console errors and no resource
//! fetched; the scrubber, set to t = T/2 through the DOM, shows the joint positions
//! the trajectory has at T/2 (computed here from the CSV by the forward kinematics of
//! docs/conventions.md) to 1e-6 m; the screenshot is not blank.
//!
//! Its own test binary, so the rest of the suite does not wait for a browser.
//! Without chromium and chromedriver (install them with `scripts/install-browser`,
//! which `.ci/run` calls) the test says so on stderr and passes without checking.
//! `LIMB_CHROMIUM` and `LIMB_CHROMEDRIVER` name other binaries.
//!
//! WebDriver is JSON over HTTP to a process on 127.0.0.1; the few requests made here
//! go through the minimal HTTP/1.1 client below (std's TcpStream) rather than an HTTP
//! crate's stack.

use base64::Engine as _;
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// An executable: `env` if set, else the first of `names` on PATH.
fn find(env: &str, names: &[&str]) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(env) {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    names.iter().find_map(|n| {
        std::env::split_paths(&path)
            .map(|d| d.join(n))
            .find(|p| p.is_file())
    })
}

/// One HTTP/1.1 request to 127.0.0.1:`port` with a JSON body; the reply's `value`.
fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Result<Value, String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(Duration::from_secs(120)))
        .map_err(|e| e.to_string())?;
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json; charset=utf-8\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .map_err(|e| e.to_string())?;
    // chromedriver may keep the connection open: read the head, then the body by its
    // Content-Length (or its chunks up to the last one).
    let mut raw = Vec::new();
    let mut buf = [0u8; 65536];
    let mut read = |raw: &mut Vec<u8>| -> Result<usize, String> {
        let n = s.read(&mut buf).map_err(|e| e.to_string())?;
        raw.extend_from_slice(&buf[..n]);
        Ok(n)
    };
    let head_end = loop {
        if let Some(i) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break i;
        }
        if read(&mut raw)? == 0 {
            return Err(format!(
                "{method} {path}: the connection closed before a reply"
            ));
        }
    };
    let head = String::from_utf8_lossy(&raw[..head_end]).to_ascii_lowercase();
    let status: u16 = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{method} {path}: bad status line {head}"))?;
    let header = |name: &str| {
        head.lines()
            .find_map(|l| l.split_once(':').filter(|(k, _)| k.trim() == name))
            .map(|(_, v)| v.trim().to_string())
    };
    let chunked = header("transfer-encoding").is_some_and(|v| v.contains("chunked"));
    let length: Option<usize> = header("content-length").and_then(|v| v.parse().ok());
    let start = head_end + 4;
    loop {
        let have = raw.len() - start;
        let done = match (chunked, length) {
            (true, _) => raw[start..].windows(5).any(|w| w == b"0\r\n\r\n"),
            (false, Some(n)) => have >= n,
            (false, None) => false,
        };
        if done || read(&mut raw)? == 0 {
            break;
        }
    }
    let rest = String::from_utf8_lossy(&raw[start..]).into_owned();
    let body = if chunked { dechunk(&rest) } else { rest };
    let v: Value = serde_json::from_str(&body).map_err(|e| format!("{method} {path}: {e}"))?;
    if status != 200 {
        return Err(format!("{method} {path}: HTTP {status}: {v}"));
    }
    Ok(v["value"].clone())
}

/// The body of a chunked transfer.
fn dechunk(mut rest: &str) -> String {
    let mut out = String::new();
    while let Some((size, tail)) = rest.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || tail.len() < n {
            break;
        }
        out.push_str(&tail[..n]);
        rest = tail[n..].trim_start_matches("\r\n");
    }
    out
}

/// chromedriver on a free local port, ended when dropped.
struct Driver {
    child: Child,
    port: u16,
}

impl Driver {
    fn start(binary: &Path) -> Driver {
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let child = Command::new(binary)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let driver = Driver { child, port };
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(30) {
            if let Ok(v) = http(port, "GET", "/status", None) {
                if v["ready"] == json!(true) {
                    return driver;
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("chromedriver did not become ready in 30 s");
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A headless chromium session with networking disabled.
struct Session<'a> {
    driver: &'a Driver,
    id: String,
}

impl<'a> Session<'a> {
    fn new(driver: &'a Driver, chromium: &Path, profile: &Path) -> Session<'a> {
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--window-size=1100,560",
            // No network: every host resolves to nothing and every fetch goes to a
            // proxy that is not there.
            "--proxy-server=127.0.0.1:9",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            &format!("--user-data-dir={}", profile.display()),
        ];
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium.to_str().unwrap(), "args": args},
            "goog:loggingPrefs": {"browser": "ALL"},
        }}});
        let v = http(driver.port, "POST", "/session", Some(&caps)).expect("a session");
        Session {
            driver,
            id: v["sessionId"].as_str().expect("a session id").to_string(),
        }
    }

    fn call(&self, method: &str, path: &str, body: Option<&Value>) -> Value {
        let path = format!("/session/{}{path}", self.id);
        http(self.driver.port, method, &path, body).unwrap_or_else(|e| panic!("{e}"))
    }

    fn open(&self, page: &Path) {
        let url = format!("file://{}", page.canonicalize().unwrap().display());
        self.call("POST", "/url", Some(&json!({ "url": url })));
    }

    fn script(&self, script: &str, args: Value) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            Some(&json!({"script": script, "args": args})),
        )
    }

    /// The browser's console entries of level SEVERE (errors) since the last call.
    fn console_errors(&self) -> Vec<String> {
        let log = self.call("POST", "/se/log", Some(&json!({"type": "browser"})));
        log.as_array()
            .unwrap()
            .iter()
            .filter(|e| e["level"] == "SEVERE")
            .map(|e| e["message"].to_string())
            .collect()
    }

    /// The window as RGBA pixels: (width, height, pixels).
    fn screenshot(&self) -> (u32, u32, Vec<u8>) {
        let b64 = self.call("GET", "/screenshot", None);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64.as_str().unwrap())
            .expect("base64");
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info().expect("a PNG");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("a frame");
        buf.truncate(info.buffer_size());
        let channels = info.color_type.samples();
        let rgba = buf
            .chunks(channels)
            .flat_map(|p| match channels {
                4 => [p[0], p[1], p[2], p[3]],
                3 => [p[0], p[1], p[2], 255],
                _ => [p[0], p[0], p[0], 255],
            })
            .collect();
        (info.width, info.height, rgba)
    }
}

impl Drop for Session<'_> {
    fn drop(&mut self) {
        let _ = http(
            self.driver.port,
            "DELETE",
            &format!("/session/{}", self.id),
            None,
        );
    }
}

/// Runs `limb` with `args`, which must succeed.
fn limb(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_limb"))
        .args(args)
        .output()
        .expect("limb runs");
    assert!(
        out.status.success(),
        "limb {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The lengths (m) `fixtures/models/leg-with-foot.toml` declares.
const LEG_WITH_FOOT: [f64; 3] = [0.51, 0.372, 0.2535];

/// The hip, knee, ankle and toe (m) for absolute angles from the downward vertical:
/// joint k + 1 at sum_{i <= k} L_i (sin theta_i, -cos theta_i).
fn chain(lengths: &[f64], theta: &[f64]) -> Vec<[f64; 2]> {
    let mut p = [0.0, 0.0];
    let mut out = vec![p];
    for (l, th) in lengths.iter().zip(theta) {
        p = [p[0] + l * th.sin(), p[1] - l * th.cos()];
        out.push(p);
    }
    out
}

/// Reads a page's state after the scrubber is set to `t` through the DOM: the time
/// shown, its points (m), the number of resources fetched, the scrubber's range.
const SCRUB: &str = "
    const s = document.getElementById('limb-scrubber');
    s.value = String(arguments[0]);
    s.dispatchEvent(new Event('input', { bubbles: true }));
    const o = document.getElementById('limb-state');
    return { t: Number(o.dataset.t), points: JSON.parse(o.dataset.points),
             resources: performance.getEntriesByType('resource').length,
             min: Number(s.min), max: Number(s.max), ready: document.readyState };";

#[test]
fn pages_play_in_headless_chromium_without_network() {
    let chromium = find(
        "LIMB_CHROMIUM",
        &["chromium", "chromium-browser", "google-chrome"],
    );
    let driver_bin = find("LIMB_CHROMEDRIVER", &["chromedriver"]);
    let (Some(chromium), Some(driver_bin)) = (chromium, driver_bin) else {
        eprintln!(
            "SKIPPED: the browser test needs chromium and chromedriver on PATH (scripts/install-browser installs Debian's); none found, so nothing was checked"
        );
        return;
    };
    let dir = std::env::temp_dir().join(format!("limb-browser-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let model = format!(
        "{}/../fixtures/models/leg-with-foot.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let (csv, swing) = (dir.join("t.csv"), dir.join("swing.html"));
    limb(&[
        "simulate",
        "--model",
        &model,
        "--t-end",
        "2s",
        "--out",
        csv.to_str().unwrap(),
        "--animate",
        swing.to_str().unwrap(),
    ]);
    let (stride, walk) = (dir.join("stride.html"), dir.join("walk.html"));
    limb(&[
        "control",
        "--step-length",
        "0.7m",
        "--cadence",
        "110/min",
        "--actuate",
        "hip,knee",
        "--animate",
        stride.to_str().unwrap(),
    ]);
    limb(&[
        "walk",
        "--model",
        "compass",
        "--slope",
        "3deg",
        "--animate",
        walk.to_str().unwrap(),
    ]);

    let driver = Driver::start(&driver_bin);
    let session = Session::new(&driver, &chromium, &dir.join("profile"));

    // The swing: positions at T/2 against the trajectory's.
    session.open(&swing);
    let half = 1.0;
    let state = session.script(SCRUB, json!([half]));
    assert_eq!(state["ready"], "complete");
    assert_eq!(state["min"].as_f64(), Some(0.0));
    assert_eq!(
        state["max"].as_f64(),
        Some(2.0),
        "the scrubber spans the run"
    );
    assert_eq!(state["t"].as_f64(), Some(half), "{state}");
    assert_eq!(state["resources"], json!(0), "the page fetched something");
    let row: Vec<f64> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .find(|r| (r[0] - half).abs() < 1e-12)
        .expect("a sample at T/2");
    let expected = chain(&LEG_WITH_FOOT, &row[1..4]);
    let shown = state["points"].as_array().unwrap();
    assert_eq!(shown.len(), expected.len());
    for (p, e) in shown.iter().zip(&expected) {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        assert!(
            (x - e[0]).abs() < 1e-6 && (y - e[1]).abs() < 1e-6,
            "at T/2 the page shows ({x}, {y}) m, the trajectory has {e:?} m"
        );
    }
    // Play for a moment: time advances and nothing is logged as an error.
    session.script(
        "document.getElementById('limb-play').click(); return 0;",
        json!([]),
    );
    std::thread::sleep(Duration::from_millis(300));
    let playing = session.script("return window.limb.time();", json!([]));
    assert!(
        playing.as_f64().unwrap() > half,
        "play moves time on: {playing}"
    );
    let errors = session.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
    let (w, h, rgba) = session.screenshot();
    assert_not_blank(w, h, &rgba, "swing");

    // The controlled stride (torque traces) and the walker (ground, strikes).
    for page in [&stride, &walk] {
        session.open(page);
        let state = session.script(SCRUB, json!([0.25]));
        assert_eq!(state["resources"], json!(0), "{}", page.display());
        assert!(state["points"].as_array().unwrap().len() >= 3);
        let errors = session.console_errors();
        assert!(
            errors.is_empty(),
            "{}: console errors: {errors:?}",
            page.display()
        );
        let (w, h, rgba) = session.screenshot();
        assert_not_blank(w, h, &rgba, &page.display().to_string());
    }
    drop(session);
    drop(driver);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A screenshot that shows the page: many colours, a fair share of non-white pixels,
/// and the red of the distal end's disk.
fn assert_not_blank(w: u32, h: u32, rgba: &[u8], what: &str) {
    assert!(w >= 400 && h >= 300, "{what}: screenshot {w} x {h}");
    let pixels: Vec<&[u8]> = rgba.chunks(4).collect();
    let inked = pixels
        .iter()
        .filter(|p| p[0] < 240 || p[1] < 240 || p[2] < 240)
        .count();
    let mut colours: Vec<[u8; 3]> = pixels.iter().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    let red = pixels
        .iter()
        .filter(|p| (p[0] as i32 - 214).abs() < 12 && p[1] < 70 && p[2] < 70)
        .count();
    assert!(
        inked * 100 > pixels.len(),
        "{what}: {inked} of {} pixels drawn",
        pixels.len()
    );
    assert!(colours.len() > 20, "{what}: {} colours", colours.len());
    assert!(
        red > 20,
        "{what}: the distal end (red) is not on the screenshot"
    );
}
