//! File helpers: atomic writes.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: to a temporary file in the same
/// folder, flushed, then renamed over the target. A failure leaves no file
/// behind and the old content (if any) untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    // missing folders above the file are made, as for every `--out`
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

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
