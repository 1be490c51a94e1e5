//! The `rainforge` command. Thin glue over the crates: parse arguments, read
//! files, call the library, report. Exit codes are decided here only:
//! 0 ok, 1 the input is invalid, 2 usage or I/O.

mod cli;
mod fsutil;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run(std::env::args_os()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            e.report();
            ExitCode::from(e.code())
        }
    }
}
