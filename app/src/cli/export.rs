//! `rainforge export` and `rainforge presets export`: bundles for the
//! runtime, their fields baked.

use super::common::*;
use rainforge_presets::Preset;
use rainforge_presets::bundle;
use rainforge_presets::weather::Weather;
use std::path::{Path, PathBuf};

pub(super) fn do_export(
    io: &mut Io,
    source: Option<&Path>,
    preset: &Preset,
    base: &Path,
    out: &Path,
    force: bool,
) -> Result<(), Failure> {
    // the fields the preset bakes need a GPU (a machine without one can
    // still export a preset that bakes none)
    let fields = if preset.fields.is_empty() {
        Vec::new()
    } else {
        if out.exists() && !force {
            return Err(report_bundle_error(
                io,
                &bundle::BundleError::Exists(out.to_path_buf()),
                source,
            ));
        }
        let gpu = rainforge_runtime::Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
        match rainforge_runtime::fields::bake_for_bundle(&gpu, preset, base) {
            Ok(f) => f,
            Err(e) => {
                let label = source.map_or(preset.name.clone(), |s| s.display().to_string());
                let _ = writeln!(io.err, "{label}: error: {e}");
                return Err(Failure::Invalid);
            }
        }
    };
    match bundle::export(preset, base, out, force, &fields) {
        Ok(m) => {
            let _ = writeln!(
                io.out,
                "exported {:?} to {} ({} files)",
                preset.name,
                out.display(),
                m.files.len()
            );
            Ok(())
        }
        Err(e) => Err(report_bundle_error(io, &e, source)),
    }
}

pub fn export_file(io: &mut Io, file: &Path, out: &Path, force: bool) -> Result<(), Failure> {
    match load_document(io, file)? {
        Document::Preset(loaded, base) => {
            do_export(io, Some(file), &loaded.preset, &base, out, force)
        }
        Document::Graph(graph) => {
            // a bare graph exports as a preset with the default (dry) weather
            let name = file
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "graph".into());
            let mut preset = Preset::new(&name, graph, Weather::default());
            // textures named after the asphalt field's outputs come from it
            preset.fields = rainforge_presets::fields::defaults_for(&preset.graph);
            let base = file
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            do_export(io, Some(file), &preset, &base, out, force)
        }
        Document::Bundle(_) => Err(Failure::Usage(format!(
            "{} is a bundle already",
            file.display()
        ))),
        other => Err(Failure::Usage(format!(
            "{} is {}, not a graph or preset",
            file.display(),
            other.kind_name()
        ))),
    }
}
