//! The frames of a folder recorded elsewhere: which files make a frame,
//! and reading them (RGB, depth in metres, each pixel's role). Every error
//! names the file and the frame; nothing is read half.

#![warn(missing_docs)]

use glam::Mat4;
use rainforge_presets::augment::{AugmentSpec, ClassIds, DepthEncoding, Role};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a frame (or the folder) cannot be read: the file, the frame's stem,
/// what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: frame {frame}: {message}", file.display())]
pub struct InputError {
    /// The file at fault.
    pub file: PathBuf,
    /// The frame's stem (`-` for the folder's own files).
    pub frame: String,
    /// What is wrong.
    pub message: String,
    /// Whether it is the disk's (a folder that cannot be listed) rather
    /// than the frame's.
    pub io: bool,
}

fn fail(file: &Path, frame: &str, message: impl Into<String>) -> InputError {
    InputError {
        file: file.to_path_buf(),
        frame: frame.to_string(),
        message: message.into(),
        io: false,
    }
}

/// The files of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFiles {
    /// The file stem the files share.
    pub stem: String,
    /// The RGB image.
    pub rgb: PathBuf,
    /// None: no depth file of that stem (an error when read).
    pub depth: Option<PathBuf>,
    /// The class image, where the spec names classes.
    pub classes: Option<PathBuf>,
}

const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// The file of stem `stem` in `dir` with one of `extensions`.
fn find(dir: &Path, stem: &str, extensions: &[&str]) -> Option<PathBuf> {
    extensions
        .iter()
        .map(|e| dir.join(format!("{stem}.{e}")))
        .find(|p| p.is_file())
}

/// The frames of the folder `dir` (the spec's `frames`, resolved): one per
/// RGB image, sorted by stem, with the depth and class files of its stem.
pub fn list(dir: &Path, spec: &AugmentSpec) -> Result<Vec<FrameFiles>, InputError> {
    let rgb_dir = dir.join(&spec.rgb);
    let entries = std::fs::read_dir(&rgb_dir).map_err(|e| InputError {
        file: rgb_dir.clone(),
        frame: "-".into(),
        message: format!("cannot list the RGB images: {e}"),
        io: true,
    })?;
    let mut stems: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            p.extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| IMAGE_EXTENSIONS.contains(&x.to_ascii_lowercase().as_str()))
        })
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().to_string()))
        .collect();
    stems.sort();
    stems.dedup();
    let depth_ext: &[&str] = match spec.depth.encoding {
        DepthEncoding::Exr => &["exr"],
        _ => &["png"],
    };
    Ok(stems
        .into_iter()
        .map(|stem| FrameFiles {
            rgb: find(&rgb_dir, &stem, &IMAGE_EXTENSIONS).expect("listed"),
            depth: find(&dir.join(&spec.depth.folder), &stem, depth_ext),
            classes: spec.classes.as_ref().map(|c| {
                find(&dir.join(&c.folder), &stem, &["png"])
                    .unwrap_or_else(|| dir.join(&c.folder).join(format!("{stem}.png")))
            }),
            stem,
        })
        .collect())
}

/// A frame read: its RGB (sRGB, 8 bits), the depth along the view axis in
/// metres (0 where nothing was measured: the sky), each pixel's role
/// ([`Role::code`]; none without classes).
#[derive(Debug, Clone)]
pub struct FrameInput {
    /// The file stem.
    pub stem: String,
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// The recorded image.
    pub rgb: image::RgbaImage,
    /// Metres along the view axis per pixel, row by row.
    pub depth_m: Vec<f32>,
    /// Each pixel's role code, row by row.
    pub roles: Option<Vec<u8>>,
}

/// Reads a frame's files, checking that they agree.
pub fn read(files: &FrameFiles, spec: &AugmentSpec) -> Result<FrameInput, InputError> {
    let stem = &files.stem;
    let rgb = image::open(&files.rgb)
        .map_err(|e| fail(&files.rgb, stem, format!("cannot read the RGB image: {e}")))?
        .to_rgba8();
    let (w, h) = rgb.dimensions();
    let Some(depth_path) = &files.depth else {
        let dir = files
            .rgb
            .parent()
            .and_then(|p| p.parent())
            .map(|p| p.join(&spec.depth.folder))
            .unwrap_or_default();
        return Err(fail(
            &dir.join(format!("{stem}.*")),
            stem,
            "no depth for this frame",
        ));
    };
    let depth_m = read_depth(depth_path, stem, spec.depth.encoding)?;
    // what measured nothing (NaN, infinities, below zero) is no surface:
    // the sky's 0
    let (dw, dh, mut depth_m) = depth_m;
    for d in &mut depth_m {
        if !(d.is_finite() && *d > 0.0) {
            *d = 0.0;
        }
    }
    if (dw, dh) != (w, h) {
        return Err(fail(
            depth_path,
            stem,
            format!("the depth is {dw}x{dh}, the RGB image {w}x{h}"),
        ));
    }
    let roles = match (&spec.classes, &files.classes) {
        (Some(c), Some(path)) => Some(read_roles(path, stem, &c.ids, (w, h))?),
        _ => None,
    };
    Ok(FrameInput {
        stem: stem.clone(),
        width: w,
        height: h,
        rgb,
        depth_m,
        roles,
    })
}

/// A depth image's size and metres.
fn read_depth(
    path: &Path,
    stem: &str,
    encoding: DepthEncoding,
) -> Result<(u32, u32, Vec<f32>), InputError> {
    if encoding == DepthEncoding::Exr {
        return read_exr_depth(path, stem);
    }
    let img =
        image::open(path).map_err(|e| fail(path, stem, format!("cannot read the depth: {e}")))?;
    let (w, h) = (img.width(), img.height());
    let metres = match (encoding, &img) {
        (DepthEncoding::Kitti, image::DynamicImage::ImageLuma16(g)) => {
            g.pixels().map(|p| p[0] as f32 / 256.0).collect()
        }
        (DepthEncoding::Kitti, other) => {
            return Err(fail(
                path,
                stem,
                format!(
                    "KITTI's depth is a 16-bit grey PNG (metres x 256); this is {:?}",
                    other.color()
                ),
            ));
        }
        (
            DepthEncoding::Carla,
            image::DynamicImage::ImageRgb8(_) | image::DynamicImage::ImageRgba8(_),
        ) => img
            .to_rgb8()
            .pixels()
            .map(|p| {
                let n =
                    (p[0] as f64 + 256.0 * p[1] as f64 + 65536.0 * p[2] as f64) / (16_777_215.0);
                (1000.0 * n) as f32
            })
            .collect(),
        (DepthEncoding::Carla, other) => {
            return Err(fail(
                path,
                stem,
                format!(
                    "CARLA's depth is an 8-bit RGB PNG ((R + 256 G + 65536 B) / (2^24 - 1) x 1000 m); this is {:?}",
                    other.color()
                ),
            ));
        }
        (DepthEncoding::Exr, _) => unreachable!("read above"),
    };
    Ok((w, h, metres))
}

/// An EXR's depth: its channel `Y`, `Z`, `R` or `depth`, else its first.
fn read_exr_depth(path: &Path, stem: &str) -> Result<(u32, u32, Vec<f32>), InputError> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| fail(path, stem, format!("cannot read the depth EXR: {e}")))?;
    let layer = image.layer_data;
    let size = layer.size;
    let channels = &layer.channel_data.list;
    let named = |n: &str| channels.iter().find(|c| c.name.to_string() == n);
    let Some(channel) = ["Y", "Z", "R", "depth"]
        .iter()
        .find_map(|n| named(n))
        .or(channels.first())
    else {
        return Err(fail(path, stem, "the EXR has no channel"));
    };
    let metres: Vec<f32> = channel.sample_data.values_as_f32().collect();
    Ok((size.width() as u32, size.height() as u32, metres))
}

/// Each pixel's role from a class image.
fn read_roles(
    path: &Path,
    stem: &str,
    ids: &ClassIds,
    (w, h): (u32, u32),
) -> Result<Vec<u8>, InputError> {
    let img =
        image::open(path).map_err(|e| fail(path, stem, format!("cannot read the classes: {e}")))?;
    if img.dimensions_wh() != (w, h) {
        return Err(fail(
            path,
            stem,
            format!(
                "the classes are {}x{}, the RGB image {w}x{h}",
                img.width(),
                img.height()
            ),
        ));
    }
    let rgb = img.to_rgb8();
    let mut roles = Vec::with_capacity((w * h) as usize);
    let mut known: BTreeMap<[u8; 3], u8> = BTreeMap::new();
    for (i, p) in rgb.pixels().enumerate() {
        // the id is the red channel (CARLA's raw semantic image) or the
        // grey level; a palette reads the colour
        let key = if ids.by_colour() { p.0 } else { [p[0], 0, 0] };
        let code = match known.get(&key) {
            Some(c) => *c,
            None => {
                let Some(role) = ids.role(key) else {
                    let (x, y) = (i as u32 % w, i as u32 / w);
                    let what = if ids.by_colour() {
                        format!("colour {:?}", key)
                    } else {
                        format!("class id {}", key[0])
                    };
                    return Err(fail(
                        path,
                        stem,
                        format!("{what} at pixel ({x}, {y}) is not in the palette"),
                    ));
                };
                known.insert(key, role.code());
                role.code()
            }
        };
        roles.push(code);
    }
    Ok(roles)
}

trait Dimensions {
    fn dimensions_wh(&self) -> (u32, u32);
}

impl Dimensions for image::DynamicImage {
    fn dimensions_wh(&self) -> (u32, u32) {
        (self.width(), self.height())
    }
}

/// The poses of a JSON-lines file: frame stem to camera-to-world.
pub fn read_poses(path: &Path) -> Result<BTreeMap<String, Mat4>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError {
        file: path.to_path_buf(),
        frame: "-".into(),
        message: format!("cannot read the poses: {e}"),
        io: true,
    })?;
    let mut out = BTreeMap::new();
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let at = |m: String| fail(path, "-", format!("line {}: {m}", n + 1));
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| at(e.to_string()))?;
        let frame = v["frame"]
            .as_str()
            .map(String::from)
            .or_else(|| v["frame"].as_u64().map(|f| format!("{f:06}")))
            .ok_or_else(|| at("no \"frame\"".into()))?;
        let m: Vec<f32> = v["camera_to_world"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_f64())
                    .map(|x| x as f32)
                    .collect()
            })
            .unwrap_or_default();
        if m.len() != 16 || m.iter().any(|x| !x.is_finite()) {
            return Err(at(
                "\"camera_to_world\" must be 16 numbers (column-major)".into()
            ));
        }
        out.insert(frame, Mat4::from_cols_slice(&m));
    }
    Ok(out)
}

/// The role code of `role` in a frame's roles.
pub fn is(code: u8, role: Role) -> bool {
    code == role.code()
}
