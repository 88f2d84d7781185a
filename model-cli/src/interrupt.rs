//! Temporary files removed when the process is interrupted.
//!
//! Results are written into a temporary file beside their target and renamed over it
//! when complete ([`crate::output::write_atomic_with`]), so a failed run leaves nothing
//! half-written. An interrupt (Ctrl-C), a `kill` or a closed terminal ends the process
//! without unwinding, and a long run's temporary file (gigabytes for a fine-sampled
//! trajectory) would stay behind. So each temporary file is registered here while it
//! exists, and a handler for SIGINT, SIGTERM and SIGHUP removes the registered files,
//! then ends the process by the same signal, as it would have ended without the handler
//! (exit status 128 + the signal's number in a shell).
//!
//! The handler only reads atomics and calls `unlink`, `signal` and `raise`, which are
//! async-signal-safe. A path's C string is never freed once registered, since the
//! handler may be reading it while the main thread unregisters it; the few paths of one
//! run cost a few bytes.

use std::ffi::{c_char, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::Path;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Once;

/// Temporary files that may exist at once (one per output file being written).
const SLOTS: usize = 16;

static PATHS: [AtomicPtr<c_char>; SLOTS] = [const { AtomicPtr::new(std::ptr::null_mut()) }; SLOTS];
static INSTALL: Once = Once::new();

/// A registered temporary file; dropping it unregisters the path (the file itself is
/// renamed or removed by its writer).
pub struct Registered {
    slot: Option<usize>,
}

impl Drop for Registered {
    fn drop(&mut self) {
        if let Some(slot) = self.slot {
            // Leaked on purpose: see the module documentation.
            PATHS[slot].store(std::ptr::null_mut(), Ordering::SeqCst);
        }
    }
}

/// Registers `path` for removal on an interrupt until the returned guard is dropped.
/// With every slot taken (more than [`SLOTS`] files at once) the file is not
/// registered, which only loses the clean-up.
pub fn register(path: &Path) -> Registered {
    INSTALL.call_once(install);
    let Ok(c) = CString::new(path.as_os_str().as_bytes()) else {
        return Registered { slot: None };
    };
    let ptr = c.into_raw();
    for (slot, entry) in PATHS.iter().enumerate() {
        if entry
            .compare_exchange(
                std::ptr::null_mut(),
                ptr,
                Ordering::SeqCst,
                Ordering::SeqCst,
            )
            .is_ok()
        {
            return Registered { slot: Some(slot) };
        }
    }
    // SAFETY: `ptr` came from `into_raw` just above and was stored nowhere.
    drop(unsafe { CString::from_raw(ptr) });
    Registered { slot: None }
}

fn install() {
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: `on_signal` is an `extern "C" fn(c_int)` that only performs
        // async-signal-safe calls.
        unsafe {
            let before = libc::signal(signal, on_signal as *const () as libc::sighandler_t);
            // A signal the caller ignores (`nohup`, a background job's SIGINT) stays
            // ignored: the process would not have ended by it.
            if before == libc::SIG_IGN {
                libc::signal(signal, libc::SIG_IGN);
            }
        }
    }
}

extern "C" fn on_signal(signal: libc::c_int) {
    for entry in &PATHS {
        let ptr = entry.swap(std::ptr::null_mut(), Ordering::SeqCst);
        if !ptr.is_null() {
            // SAFETY: a registered pointer is a NUL-terminated string that is never freed.
            unsafe {
                libc::unlink(ptr);
            }
        }
    }
    // SAFETY: restoring the default action and raising the signal again are
    // async-signal-safe; the process then ends as the signal would have ended it.
    unsafe {
        libc::signal(signal, libc::SIG_DFL);
        libc::raise(signal);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_guard_frees_its_slot() {
        let before = PATHS
            .iter()
            .filter(|p| !p.load(Ordering::SeqCst).is_null())
            .count();
        {
            let _a = register(Path::new("/nonexistent/a"));
            let _b = register(Path::new("/nonexistent/b"));
            let now = PATHS
                .iter()
                .filter(|p| !p.load(Ordering::SeqCst).is_null())
                .count();
            assert_eq!(now, before + 2);
        }
        let after = PATHS
            .iter()
            .filter(|p| !p.load(Ordering::SeqCst).is_null())
            .count();
        assert_eq!(after, before);
    }
}
