//! The `rainforge` command. Thin glue over the crates; exit codes are decided
//! in `cli::run` only: 0 ok, 1 the input is invalid, 2 usage or I/O.

use std::process::ExitCode;

fn main() -> ExitCode {
    let (mut out, mut err) = (std::io::stdout().lock(), std::io::stderr().lock());
    let code = rainforge::cli::run(
        std::env::args_os(),
        &mut rainforge::cli::Io {
            out: &mut out,
            err: &mut err,
        },
    );
    ExitCode::from(code)
}
