//! The `mavplan` binary: parse the command line, run it, and leave with the exit code that
//! [`cli::exit`] decides. The library (`mavplan::…`) is the domain; `cli` is this binary's
//! edge to files and the terminal.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(err) => return cli::exit::usage(&err),
    };
    cli::init_tracing(args.verbose);
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => cli::exit::report(&err),
    }
}
