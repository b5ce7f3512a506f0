//! The `speedbump` binary: parses the command line, runs it, prints errors with their cause
//! chain and maps the outcome to the exit code: 0 done (flagged cases are results, not
//! failures), 1 flagged cases under `study --strict`, 2 unusable input, 3 failure to write,
//! 130 a study run stopped by Ctrl-C (nothing written).

use std::process::ExitCode;

/// mimalloc keeps the memory a case frees for the next one, where the system allocator gave
/// the large buffers of a long case (a rough road's forces) back to the kernel and took them
/// again page by page.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::Parser;
use speedbump::cli::{Cli, Outcome, is_input_error, is_interrupted, run};

fn main() -> ExitCode {
    restore_sigpipe();
    no_huge_pages();
    let cli = Cli::parse();
    match run(cli) {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::FlaggedUnderStrict) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            if is_interrupted(&e) {
                ExitCode::from(130)
            } else if is_input_error(&e) {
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

/// Transparent huge pages off for this process. The first touch of a 2 MiB page zeroes all of
/// it, and the engine's buffers are small: backed so, a 2 420-case grid held about 35 MB more
/// (88 against 52 MB) and, on some runs, the kernel spent a tenth of a second zeroing and
/// compacting. mimalloc is built not to ask for them (its `no_thp` feature, in `Cargo.toml`:
/// it would otherwise advise them on its first arena before `main` runs, where this call is too
/// late, and a run could start with tens of milliseconds of zeroing); this call covers a kernel
/// that gives them to every mapping unasked. Set before the cases allocate, it holds for every
/// later page fault of the process.
fn no_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: PR_SET_THP_DISABLE takes plain integers and changes only how the kernel backs
    // this process's memory; a kernel without it returns an error, which changes nothing.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}
