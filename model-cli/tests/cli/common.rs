//! Helpers shared by the CLI tests: run the `limb` binary, make a scratch directory.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `limb` with `args`: (exit code, stdout, stderr).
pub fn limb(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_limb"))
        .args(args)
        .output()
        .expect("limb runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// An empty directory of its own for one test, removed when the test ends well (kept
/// after a failure, to look at).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A [`Scratch`] directory named after the test and this process.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("limb-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    Scratch(dir)
}

/// What `limb reproduce --out-dir DIR` on its default data did: run once per test binary
/// and shared by the tests that read its report (it is the slowest command, about 30 s
/// in the test build).
pub struct Reproduced {
    pub dir: PathBuf,
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// The shared run of `limb reproduce` (see [`Reproduced`]); its directory is left in
/// the temporary directory, since no one test owns it.
pub fn reproduced() -> &'static Reproduced {
    static RUN: std::sync::OnceLock<Reproduced> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir =
            std::env::temp_dir().join(format!("limb-cli-test-{}-reproduce", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (code, stdout, stderr) = limb(&["reproduce", "--out-dir", &dir.to_string_lossy()]);
        Reproduced {
            dir,
            code,
            stdout,
            stderr,
        }
    })
}
