//! MuJoCo's process-global error and warning hooks.
//!
//! The hooks are installed once, before the first model is loaded, and never changed: per-run
//! state lives in thread-locals, because MuJoCo calls the hooks synchronously on the thread that
//! made the failing call.

use std::cell::RefCell;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Once;

use super::MjError;
use super::sys;

/// Panic payload carried from [`on_error`] up to [`guard`].
struct EnginePayload(String);

thread_local! {
    /// The most recent warning text raised on this thread, consumed by [`take_warning`].
    static LAST_WARNING: RefCell<Option<String>> = const { RefCell::new(None) };
}

static INSTALL: Once = Once::new();

/// Installs the hooks (idempotent).
pub(super) fn install() {
    INSTALL.call_once(|| {
        // SAFETY: the hooks are plain function-pointer globals read by MuJoCo when it reports;
        // they are written exactly once here, inside a `Once`, before any model exists, so no
        // MuJoCo call on another thread can read them concurrently with this write.
        unsafe {
            sys::mju_user_error = Some(on_error);
            sys::mju_user_warning = Some(on_warning);
        }
    });
}

fn message(msg: *const c_char) -> String {
    if msg.is_null() {
        return "(no message)".to_string();
    }
    // SAFETY: MuJoCo passes a NUL-terminated buffer that stays valid for the duration of the
    // callback; we copy it before returning or unwinding.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .trim()
        .to_string()
}

/// `mju_user_error` must not return. It unwinds (without invoking the panic hook, so nothing is
/// printed) through the C frames back to the [`guard`] that made the call.
unsafe extern "C-unwind" fn on_error(msg: *const c_char) {
    resume_unwind(Box::new(EnginePayload(message(msg))));
}

/// Warnings are recorded; the wrapper turns them into errors after the call that raised them.
unsafe extern "C-unwind" fn on_warning(msg: *const c_char) {
    let text = message(msg);
    LAST_WARNING.with(|w| *w.borrow_mut() = Some(text));
}

/// Takes the last warning text raised on this thread.
pub(super) fn take_warning() -> Option<String> {
    LAST_WARNING.with(|w| w.borrow_mut().take())
}

/// Runs a MuJoCo call; an engine error raised inside it becomes [`MjError::Engine`]. Genuine
/// Rust panics are passed on unchanged.
pub(super) fn guard<R>(f: impl FnOnce() -> R) -> Result<R, MjError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => Ok(r),
        Err(payload) => match payload.downcast::<EnginePayload>() {
            Ok(p) => Err(MjError::Engine(p.0)),
            Err(other) => resume_unwind(other),
        },
    }
}
