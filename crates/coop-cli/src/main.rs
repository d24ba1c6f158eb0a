//! The `coop` binary: the CLI of [`coop_cli::main`].

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(coop_cli::main_with(
        std::env::args_os(),
        closed_stdout::was_closed(),
    ))
}

/// Whether file descriptor 1 was closed when the process started (`>&-`).
///
/// The Rust runtime puts /dev/null in place of a closed standard stream
/// before `main`, after which a closed stdout cannot be told from one a
/// caller opened on /dev/null (Python's `subprocess.DEVNULL`, a service
/// manager). So the descriptor is looked at earlier, from the ELF
/// constructors that run before the runtime starts.
#[cfg(target_os = "linux")]
mod closed_stdout {
    use std::sync::atomic::{AtomicBool, Ordering};

    static CLOSED: AtomicBool = AtomicBool::new(false);

    extern "C" {
        fn fcntl(fd: i32, cmd: i32, ...) -> i32;
    }

    /// `F_GETFD` and `EBADF` on Linux.
    const F_GETFD: i32 = 1;
    const EBADF: i32 = 9;

    extern "C" fn look() {
        // SAFETY: F_GETFD only reads descriptor 1's flags.
        let r = unsafe { fcntl(1, F_GETFD) };
        if r == -1 && std::io::Error::last_os_error().raw_os_error() == Some(EBADF) {
            CLOSED.store(true, Ordering::Relaxed);
        }
    }

    #[used]
    #[link_section = ".init_array"]
    static LOOK: extern "C" fn() = look;

    pub fn was_closed() -> bool {
        CLOSED.load(Ordering::Relaxed)
    }
}

#[cfg(not(target_os = "linux"))]
mod closed_stdout {
    pub fn was_closed() -> bool {
        false
    }
}
