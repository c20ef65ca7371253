//! Counting MuJoCo's warnings (its `mju_warning`: physics and rendering alike) while a
//! [`WarningCount`] lives. Each warning is still printed to stderr as MuJoCo prints it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

static WARNINGS: AtomicU64 = AtomicU64::new(0);
/// Serialises counters: MuJoCo has one process-wide warning handler.
static HANDLER: Mutex<()> = Mutex::new(());

type Handler = Option<unsafe extern "C" fn(*const std::os::raw::c_char)>;

unsafe extern "C" fn count_warning(msg: *const std::os::raw::c_char) {
    WARNINGS.fetch_add(1, Ordering::Relaxed);
    // SAFETY: MuJoCo passes a NUL-terminated message that lives for the call
    let text = unsafe { std::ffi::CStr::from_ptr(msg) }.to_string_lossy();
    eprintln!("WARNING: {text}");
}

/// While alive, every MuJoCo warning of the process is counted; the handler that was
/// installed before comes back on drop. Counters made at the same time wait for each other.
pub struct WarningCount {
    previous: Handler,
    start: u64,
    _one_at_a_time: std::sync::MutexGuard<'static, ()>,
}

impl WarningCount {
    /// Starts counting.
    pub fn start() -> WarningCount {
        let guard = HANDLER
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        // SAFETY: the handler pointer is only written here and in `drop`, under `HANDLER`;
        // MuJoCo reads it when it warns
        let previous = unsafe {
            let p = mujoco_rs::mujoco_c::mju_user_warning;
            mujoco_rs::mujoco_c::mju_user_warning = Some(count_warning);
            p
        };
        WarningCount {
            previous,
            start: WARNINGS.load(Ordering::Relaxed),
            _one_at_a_time: guard,
        }
    }

    /// Warnings since [`WarningCount::start`].
    pub fn count(&self) -> u64 {
        WARNINGS.load(Ordering::Relaxed) - self.start
    }
}

impl Drop for WarningCount {
    fn drop(&mut self) {
        // SAFETY: as in `start`, under `HANDLER` (still held by this value)
        unsafe { mujoco_rs::mujoco_c::mju_user_warning = self.previous };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_are_counted_while_the_counter_lives() {
        let warn = || {
            let msg = std::ffi::CString::new("a test warning").unwrap();
            // SAFETY: a NUL-terminated message; mju_warning formats it with "%s"
            unsafe {
                mujoco_rs::mujoco_c::mju_warning(c"%s".as_ptr(), msg.as_ptr());
            }
        };
        let c = WarningCount::start();
        warn();
        warn();
        assert_eq!(c.count(), 2);
        drop(c);
        let c = WarningCount::start();
        assert_eq!(c.count(), 0);
    }
}
