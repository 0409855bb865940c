//! The `imagine-tamp` command line: a thin layer over the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;

// Planning allocates many small, short-lived vectors and maps (grounded facts, candidate
// bindings, sphere lists); mimalloc serves them with about half the instructions of the
// system allocator, which cut the decision bench's instruction count by 12 %.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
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
