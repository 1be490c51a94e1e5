//! `cargo run --release -p rainforge-runtime --example host -- [SOURCE] [-o FILE.png]
//! [--size WxH] [--time S] [--rain MM_H] [--no-looks]`
//!
//! A small wgpu renderer of its own (mesh, camera, pipeline, lighting and
//! tone map) that draws its ground with a rainforge preset's wet material
//! and the preset's rain, splashes and fog over its frame, headless, to a
//! PNG. SOURCE is a built-in preset (default `heavy-rain`), a preset file
//! or a bundle folder written by `rainforge export`.

#[path = "host.rs"]
mod host;

fn main() {
    let mut o = host::Options::default();
    let mut out = std::path::PathBuf::from("host.png");
    let mut args = std::env::args().skip(1);
    let usage = |m: &str| -> ! {
        eprintln!(
            "host: {m}\nusage: host [SOURCE] [-o FILE.png] [--size WxH] [--time S] [--rain MM_H] [--no-looks]"
        );
        std::process::exit(2)
    };
    while let Some(a) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .unwrap_or_else(|| usage(&format!("{name} takes a value")))
        };
        match a.as_str() {
            "-o" => out = value("-o").into(),
            "--size" => {
                let v = value("--size");
                let (w, h) = v.split_once('x').unwrap_or_else(|| usage("--size is WxH"));
                o.width = w.parse().unwrap_or_else(|_| usage("--size is WxH"));
                o.height = h.parse().unwrap_or_else(|_| usage("--size is WxH"));
            }
            "--time" => {
                o.time = value("--time")
                    .parse()
                    .unwrap_or_else(|_| usage("--time is seconds"))
            }
            "--rain" => {
                o.rain_mm_h = Some(
                    value("--rain")
                        .parse()
                        .unwrap_or_else(|_| usage("--rain is mm/h")),
                )
            }
            "--no-looks" => o.looks = false,
            s if s.starts_with('-') => usage(&format!("unknown option {s}")),
            s => o.source = s.to_string(),
        }
    }
    let frame = match host::render(&o) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("host: {e}");
            std::process::exit(1);
        }
    };
    let tmp = out.with_extension("png.tmp");
    if let Err(e) = frame
        .image
        .save_with_format(&tmp, image::ImageFormat::Png)
        .and_then(|_| std::fs::rename(&tmp, &out).map_err(image::ImageError::IoError))
    {
        eprintln!("host: cannot write {}: {e}", out.display());
        std::process::exit(2);
    }
    eprintln!(
        "host: {} ({}x{}, {}) on {}; the block at {:?}, the ground from row {}",
        out.display(),
        o.width,
        o.height,
        o.source,
        frame.adapter,
        frame.block,
        frame.horizon_row
    );
}
