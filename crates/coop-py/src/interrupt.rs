//! Long calls: the core works on its own thread with the GIL released, while
//! the calling thread wakes every few milliseconds to let Python handle
//! signals. Ctrl-C sets the core's cancel flag, waits for the work to stop
//! and raises `coop.Interrupted` (a `KeyboardInterrupt`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::time::Duration;

use coop_core::RunError;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

use crate::errors::run_error;

/// How often the waiting thread checks for signals.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work(cancel)` off the GIL; Ctrl-C sets `cancel` and raises
/// `coop.Interrupted` once `work` has returned.
pub fn cancellable<T, F>(py: Python<'_>, work: F) -> PyResult<T>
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
