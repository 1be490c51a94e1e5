//! File helpers: atomic writes.

use std::path::Path;

pub use rainforge_presets::fsutil::write_atomic;

/// Why an image could not be written.
#[derive(Debug)]
pub enum ImageWriteError {
    Encode(String),
    Io(std::io::Error),
}

impl std::fmt::Display for ImageWriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ImageWriteError::Encode(m) => write!(f, "cannot encode: {m}"),
            ImageWriteError::Io(e) => write!(f, "cannot write: {e}"),
        }
    }
}

/// Encodes `image` as `format` and writes it to `path` atomically.
pub fn write_image_atomic(
    path: &Path,
    image: image::DynamicImage,
    format: image::ImageFormat,
) -> Result<(), ImageWriteError> {
    let mut bytes = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .map_err(|e| ImageWriteError::Encode(e.to_string()))?;
    write_atomic(path, &bytes).map_err(ImageWriteError::Io)
}

/// `W x H` (either case of x, spaces allowed) as two numbers.
pub fn parse_wxh<T: std::str::FromStr>(s: &str) -> Option<(T, T)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    Some((w.trim().parse().ok()?, h.trim().parse().ok()?))
}
