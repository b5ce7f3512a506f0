//! The `speedbump` binary: parses the command line, runs it, prints errors with their cause
//! chain and maps the outcome to the exit code: 0 done (flagged cases are results, not
//! failures), 1 flagged cases under `study --strict`, 2 unusable input, 3 failure to write.

use std::process::ExitCode;

/// mimalloc keeps the memory a case frees for the next one, where the system allocator gave
/// the large buffers of a long case (a rough road's forces) back to the kernel and took them
/// again page by page.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::Parser;
use speedbump::cli::{Cli, Outcome, is_input_error, run};

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    match run(cli) {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::FlaggedUnderStrict) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            if is_input_error(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::from(3)
            }
        }
    }
}

/// Rust ignores SIGPIPE, so `speedbump study ... | head` would panic on the closed pipe; a
/// command-line tool should end quietly instead, as `cat` does.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
