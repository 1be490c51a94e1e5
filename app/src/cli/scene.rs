//! `rainforge scene`: the built-in street written as glTF, and what a scene
//! file holds; and the `--scene` flag's loading, which `render` shares.

use super::common::*;
use clap::Subcommand;
use rainforge_runtime::scene::file::LoadedScene;
use rainforge_runtime::{SceneOptions, scene};
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum SceneCommand {
    /// Write the built-in street as a glTF binary (.glb): its surfaces and
    /// materials, lamps, cameras and lanes (the cars drive the lanes; they
    /// are not in it).
    Export {
        /// The .glb file to write.
        #[arg(long)]
        out: PathBuf,
        /// Scene seed (the buildings).
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// What a scene (.gltf, .glb, or a .ron scene binding) holds and how
    /// its surfaces are drawn.
    Info { file: PathBuf },
}

pub fn scene(io: &mut Io, c: &SceneCommand) -> Result<(), Failure> {
    match c {
        SceneCommand::Export { out, seed } => {
            let s = scene::build(&SceneOptions {
                seed: *seed,
                cars: false,
                ..Default::default()
            });
            let bytes = scene::gltf_export::to_glb(&s);
            crate::fsutil::write_atomic(out, &bytes)
                .map_err(|e| io_error("cannot write", out, e))?;
            let _ = writeln!(
                io.out,
                "wrote the built-in street (seed {seed}: {} surfaces, {} materials, {} lights, {} cameras, {} triangles) to {}",
                s.surfaces.len(),
                s.materials.len(),
                s.lights.len(),
                s.cameras.len(),
                s.triangles(),
                out.display()
            );
            Ok(())
        }
        SceneCommand::Info { file } => {
            let loaded = load_scene(io, file)?;
            let s = &loaded.scene;
            let slots = scene::binding::slots(s, &loaded.bindings);
            let _ = writeln!(
                io.out,
                "{}: {} surfaces, {} materials, {} lights, {} triangles",
                file.display(),
                s.surfaces.len(),
                s.materials.len(),
                s.lights.len(),
                s.triangles()
            );
            let names: Vec<String> = s
                .cameras
                .iter()
                .map(|(n, _)| match s.camera_paths.iter().find(|(p, _)| p == n) {
                    Some((_, keys)) => format!(
                        "{n} (animated, {:.2} to {:.2} s)",
                        keys.first().map_or(0.0, |k| k.0),
                        keys.last().map_or(0.0, |k| k.0)
                    ),
                    None => n.clone(),
                })
                .collect();
            let _ = writeln!(io.out, "cameras: {}", names.join(", "));
            let _ = writeln!(io.out, "lights: {}", s.lights.len());
            for l in &s.lights {
                let p = l.position;
                let kind = match l.spot {
                    Some((d, cos)) => format!(
                        "spot towards ({:.2}, {:.2}, {:.2}), cone {:.0} deg",
                        d.x,
                        d.y,
                        d.z,
                        2.0 * cos.clamp(-1.0, 1.0).acos().to_degrees()
                    ),
                    None => "point".into(),
                };
                let _ = writeln!(
                    io.out,
                    "  {kind} at ({:.2}, {:.2}, {:.2}), intensity ({:.1}, {:.1}, {:.1}), range {:.1} m{}",
                    p.x,
                    p.y,
                    p.z,
                    l.color.x,
                    l.color.y,
                    l.color.z,
                    l.range,
                    if l.night_only { ", at night only" } else { "" }
                );
            }
            let lanes: Vec<String> = s
                .lanes
                .iter()
                .map(|l| {
                    format!(
                        "{} ({} points, {:.1} m)",
                        l.name,
                        l.points().len(),
                        l.length()
                    )
                })
                .collect();
            let _ = writeln!(
                io.out,
                "lanes: {}",
                if lanes.is_empty() {
                    "none (no cars drive)".to_string()
                } else {
                    lanes.join(", ")
                }
            );
            for (surface, slot) in s.surfaces.iter().zip(slots) {
                let drawn = match slot {
                    scene::binding::Slot::Road => "the preset's material".to_string(),
                    scene::binding::Slot::WetLayer => "the wet layer".to_string(),
                    scene::binding::Slot::Bound(i) => format!("bound graph {}", i + 1),
                };
                let _ = writeln!(
                    io.out,
                    "  {} (material {:?}, {} triangles): {drawn}",
                    surface.name,
                    s.materials
                        .get(surface.material)
                        .map_or("", |m| m.name.as_str()),
                    surface.triangle_count()
                );
            }
            Ok(())
        }
    }
}

/// Loads a scene file, printing its warnings; an invalid scene exits 1
/// naming the file and the place in it.
pub(crate) fn load_scene(io: &mut Io, path: &Path) -> Result<LoadedScene, Failure> {
    // as a frame draws it, without traffic
    scene_of(io, Some(path), 0, None)
}
