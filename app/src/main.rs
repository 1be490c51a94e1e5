//! The `rainforge` command. Thin glue over the crates; exit codes are decided
//! in `cli::run` only: 0 ok, 1 the input is invalid, 2 usage or I/O.

use std::process::ExitCode;

fn main() -> ExitCode {
    // Mesa's window-system code complains on stderr when XDG_RUNTIME_DIR is
    // unset (headless machines, CI); give it a private folder instead.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join("rainforge-xdg-runtime");
        if std::fs::create_dir_all(&dir).is_ok() {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            // SAFETY: single-threaded here, before anything reads the environment
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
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
