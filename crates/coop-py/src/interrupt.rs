//! Long calls: the core works on its own thread with the GIL released, while
//! the calling thread wakes every few milliseconds to let Python handle
//! signals. Ctrl-C sets the core's cancel flag, waits for the work to stop
//! and raises `coop.Interrupted` (a `KeyboardInterrupt`). Python code the
//! work runs on its threads (a policy's `decide`) never sees the signal,
//! which only the main thread handles: [`Running`] interrupts it.

use std::os::raw::{c_long, c_ulong};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

use coop_core::RunError;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

use crate::errors::run_error;

/// How often the waiting thread checks for signals.
const POLL: Duration = Duration::from_millis(20);

/// The threads running Python code for a cancellable call (a policy's
/// `decide` on the engine's threads), so that Ctrl-C can interrupt it there
/// and not only once it returns. Only touched with the GIL held.
#[derive(Default)]
pub struct Running(Mutex<Vec<c_ulong>>);

impl Running {
    fn threads(&self) -> std::sync::MutexGuard<'_, Vec<c_ulong>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Runs `f` (Python code, on this thread) where [`Running::interrupt`]
    /// reaches it.
    pub fn run<T>(&self, _py: Python<'_>, f: impl FnOnce() -> T) -> T {
        // SAFETY: the GIL is held (`_py`).
        let me = unsafe { pyo3::ffi::PyThread_get_thread_ident() };
        self.threads().push(me);
        let out = f();
        let mut threads = self.threads();
        if let Some(i) = threads.iter().position(|&t| t == me) {
            threads.swap_remove(i);
        }
        drop(threads);
        // An interruption that came as `f` returned must not go off in the
        // next Python code this thread runs: clear it.
        // SAFETY: the GIL is held; NULL clears this thread's pending one.
        unsafe {
            pyo3::ffi::PyThreadState_SetAsyncExc(me as c_long, std::ptr::null_mut());
        }
        out
    }

    /// Raises `KeyboardInterrupt` in the Python code of every thread inside
    /// [`Running::run`].
    pub fn interrupt(&self, _py: Python<'_>) {
        for &t in self.threads().iter() {
            // SAFETY: the GIL is held; the thread is inside `run`, which
            // clears what it did not raise before it leaves.
            unsafe {
                pyo3::ffi::PyThreadState_SetAsyncExc(
                    t as c_long,
                    pyo3::ffi::PyExc_KeyboardInterrupt,
                );
            }
        }
    }
}

/// Runs `work(cancel)` off the GIL; Ctrl-C sets `cancel` and raises
/// `coop.Interrupted` once `work` has returned.
pub fn cancellable<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    cancellable_with(py, work, &[])
}

/// [`cancellable`], also interrupting the Python code `running` tracks
/// (which `work` calls on its threads).
pub fn cancellable_with<T, F>(py: Python<'_>, work: F, running: &[&Running]) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let cancel = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, mut rx) = sync_channel::<()>(1);
        let flag = &cancel;
        let worker = s.spawn(move || {
            let out = work(flag);
            // The receiver may be gone if the caller stopped waiting.
            let _ = tx.send(());
            out
        });
        loop {
            let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
            rx = back;
            match got {
                Ok(()) | Err(RecvTimeoutError::Disconnected) => break,
                Err(RecvTimeoutError::Timeout) => {}
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::SeqCst);
                // Python code on the work's threads never sees the signal:
                // interrupt it, again at every poll (a policy may start
                // deciding after the first), until the work returns.
                loop {
                    for r in running {
                        r.interrupt(py);
                    }
                    let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
                    rx = back;
                    if !matches!(got, Err(RecvTimeoutError::Timeout)) {
                        break;
                    }
                }
                let _ = py.detach(move || worker.join());
                if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                    let stop = run_error(py, &RunError::Cancelled);
                    stop.set_cause(py, Some(e));
                    return Err(stop);
                }
                return Err(e);
            }
        }
        match py.detach(move || worker.join()) {
            Ok(v) => Ok(v),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}
