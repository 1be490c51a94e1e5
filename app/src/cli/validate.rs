//! `rainforge validate`: graphs, presets and bundles checked through to
//! naga; dataset specs checked as a run would before it renders (fields,
//! presets, cameras on their scenes); scene bindings and glTF scenes read
//! with the graphs they bind. A folder that is not a bundle is checked
//! document by document.

use super::common::*;
use std::path::{Path, PathBuf};

pub(super) fn validate(io: &mut Io, given: &[PathBuf]) -> Result<(), Failure> {
    let mut files = Vec::new();
    for f in given {
        documents_in(f, &mut files);
    }
    let (mut invalid, mut unreadable) = (0, 0);
    for f in &files {
        match validate_one(io, f) {
            Ok(summary) => drop(writeln!(io.out, "{}: ok ({summary})", f.display())),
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

/// `path` itself where it is a file or a bundle (a folder with a
/// manifest), else the documents in it (RON files and glTF scenes, in
/// its folders too), sorted.
fn documents_in(path: &Path, out: &mut Vec<PathBuf>) {
    if !path.is_dir() || path.join("manifest.ron").exists() {
        out.push(path.to_path_buf());
        return;
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    entries.sort();
    for p in entries {
        // a link to a folder is not followed (it may lead back up)
        if std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_symlink()) && p.is_dir() {
            continue;
        }
        let document = p.extension().is_some_and(|e| {
            ["ron", "gltf", "glb"]
                .iter()
                .any(|x| e.eq_ignore_ascii_case(x))
        });
        if p.is_dir() || document {
            documents_in(&p, out);
        }
    }
}

/// Checks one document; its summary, or its errors printed naming it.
fn validate_one(io: &mut Io, path: &Path) -> Result<String, Failure> {
    let gltf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    if gltf {
        return scene_summary(io, path, "a glTF scene");
    }
    let doc = load_document(io, path)?;
    match doc {
        Document::DatasetSpec(_) => {
            let checked = super::dataset::check_spec(io, path)?;
            Ok(format!("a dataset spec: {checked}"))
        }
        Document::SceneBinding(..) => scene_summary(io, path, "a scene binding"),
        Document::AugmentSpec(spec, base) => super::augment::check_spec(io, path, &spec, &base),
        doc => {
            let kind = doc.kind_name();
            let graph = graph_of_document(doc).map_err(|_| Failure::Invalid)?;
            let (_, c) = compile_graph(io, path, graph)?;
            Ok(format!(
                "{kind}: {} nodes, {} naga expressions",
                c.stats.nodes, c.stats.naga_expressions
            ))
        }
    }
}

/// A scene file read with the graphs it binds.
fn scene_summary(io: &mut Io, path: &Path, kind: &str) -> Result<String, Failure> {
    let loaded = super::scene::load_scene(io, path)?;
    let s = &loaded.scene;
    Ok(format!(
        "{kind}: {} surfaces, {} bound graphs, {} lanes, {} cameras, {} lights",
        s.surfaces.len(),
        loaded.bound.len(),
        s.lanes.len(),
        s.cameras.len(),
        s.lights.len()
    ))
}
