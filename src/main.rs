//! The `imagine-tamp` command line: a thin layer over the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

// Planning allocates many small, short-lived vectors and maps (grounded facts, candidate
// bindings, sphere lists); mimalloc serves them with about half the instructions of the
// system allocator, which cut the decision bench's instruction count by 12 %.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A closed standard output (`imagine-tamp solve | head -1`) ends the program quietly, as
/// with other command-line tools, instead of the panic Rust's printing macros raise when
/// SIGPIPE is ignored (Rust's default).
#[cfg(unix)]
fn die_quietly_on_closed_pipes() {
    // SAFETY: restoring a signal's default disposition at start-up, before any thread
    // exists, has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn die_quietly_on_closed_pipes() {}

fn main() -> ExitCode {
    die_quietly_on_closed_pipes();
    // Before anything sizeable is allocated: see the function's docs for the stalls it ends.
    imagine_tamp::runner::avoid_transparent_huge_pages();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(cli::EXIT_BAD_INPUT)
        }
    }
}
