//! `rainforge validate`: graphs, presets and bundles checked through to
//! naga.

use super::common::*;
use std::path::PathBuf;

pub(super) fn validate(io: &mut Io, files: &[PathBuf]) -> Result<(), Failure> {
    let (mut invalid, mut unreadable) = (0, 0);
    for f in files {
        match compile_file(io, f) {
            Ok((_, c)) => drop(writeln!(
                io.out,
                "{}: ok ({} nodes, {} naga expressions)",
                f.display(),
                c.stats.nodes,
                c.stats.naga_expressions
            )),
            Err(Failure::Invalid) => invalid += 1,
            Err(e) => {
                e.report(io);
                unreadable += 1;
            }
        }
    }
    if unreadable > 0 {
        Err(Failure::Usage(format!(
            "{unreadable} of {} files could not be read",
            files.len()
        )))
    } else if invalid > 0 {
        let _ = writeln!(io.err, "{invalid} of {} files are invalid", files.len());
        Err(Failure::Invalid)
    } else {
        Ok(())
    }
}
