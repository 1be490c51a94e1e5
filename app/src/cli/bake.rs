//! `rainforge bake`: a field graph baked to textures (one file per output)
//! and `bake.json`.

use super::common::*;
use crate::fsutil::{write_atomic, write_image_atomic};
use rainforge_graph::document::GraphKind;
use rainforge_graph::{Value, ValueType};
use rainforge_runtime::Gpu;
use rainforge_runtime::bake::{self, Bits};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct BakeArgs {
    /// The field graph (.ron).
    pub file: PathBuf,
    /// Texels along each side: a power of two from 16 to 8192.
    #[arg(long, default_value_t = 1024, value_parser = parse_size)]
    pub size: u32,
    /// The bake's seed: every random node of the graph derives its own from
    /// it (and its own seed setting).
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Sets an exposed parameter: NAME=VALUE, a number or its components
    /// separated by commas (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Every output as 8-bit PNG, 16-bit PNG or float OpenEXR (default:
    /// each output's own bits).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// The folder to write into (made if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Bake again into the same folder whenever the graph, a function it
    /// calls or an image it reads changes: a line per bake, until
    /// interrupted. A graph that fails keeps the last textures.
    #[arg(long)]
    pub watch: bool,
    /// With --watch: stop after this many bakes (for scripts).
    #[arg(long, value_name = "N", requires = "watch")]
    pub watch_bakes: Option<u32>,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FormatArg {
    Png8,
    Png16,
    Exr,
}

fn parse_size(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number of texels"))?;
    if !n.is_power_of_two() || !(bake::MIN_SIZE..=bake::MAX_SIZE).contains(&n) {
        return Err(format!(
            "{n} is not a power of two from {} to {}",
            bake::MIN_SIZE,
            bake::MAX_SIZE
        ));
    }
    Ok(n)
}

/// `NAME=VALUE` against the graph's parameters.
fn parse_set(graph: &rainforge_graph::Graph, arg: &str) -> Result<(String, Value), Failure> {
    let usage = |m: String| Failure::Usage(format!("--set {arg}: {m}"));
    let (name, text) = arg
        .split_once('=')
        .ok_or_else(|| usage("expects NAME=VALUE".into()))?;
    let name = name.trim();
    let Some(p) = graph.parameter(name) else {
        let known: Vec<&str> = graph.parameters.iter().map(|p| p.name.as_str()).collect();
        return Err(usage(format!(
            "the graph exposes no parameter {name:?} (it exposes: {})",
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        )));
    };
    let parts: Result<Vec<f32>, _> = text.split(',').map(|c| c.trim().parse::<f32>()).collect();
    let parts = parts
        .ok()
        .filter(|c| c.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            usage(format!(
                "{text:?} is not a number or numbers separated by commas"
            ))
        })?;
    let value = match (p.ty, parts.as_slice()) {
        (ValueType::F32, [x]) => Value::F32(*x),
        (ValueType::Vec2, [x, y]) => Value::Vec2([*x, *y]),
        (ValueType::Vec3, [x, y, z]) => Value::Vec3([*x, *y, *z]),
        (ValueType::Vec4, [x, y, z, w]) => Value::Vec4([*x, *y, *z, *w]),
        (t, c) => {
            return Err(usage(format!(
                "{name} is a {t} ({} components), the value has {}",
                t.components(),
                c.len()
            )));
        }
    };
    Ok((name.to_string(), value))
}

pub fn bake(io: &mut Io, a: &BakeArgs) -> Result<(), Failure> {
    if a.watch {
        return watch(io, a);
    }
    bake_once(io, a)
}

/// `bake --watch`: bakes, then again after each change to a file the
/// bake reads.
fn watch(io: &mut Io, a: &BakeArgs) -> Result<(), Failure> {
    let folders = crate::watch::folders_of(&a.file.display().to_string(), None);
    repeat_on_change(io, "bake", &folders, &a.out, a.watch_bakes, |io| {
        bake_once(io, a)
    })
}

fn bake_once(io: &mut Io, a: &BakeArgs) -> Result<(), Failure> {
    let graph = load(io, &a.file)?;
    if graph.kind != GraphKind::Field {
        let _ = writeln!(
            io.err,
            "{}: error: a {} graph, not a field graph: only field graphs bake",
            a.file.display(),
            graph.kind
        );
        return Err(Failure::Invalid);
    }
    let mut values = BTreeMap::new();
    for s in &a.set {
        let (name, v) = parse_set(&graph, s)?;
        values.insert(name, v);
    }
    // --format: every output at its depth
    let graph = match a.format {
        Some(FormatArg::Png8) => bake::at_bits(&graph, Bits::Eight),
        Some(FormatArg::Png16) => bake::at_bits(&graph, Bits::Sixteen),
        Some(FormatArg::Exr) => bake::at_bits(&graph, Bits::Float),
        None => graph,
    };
    let (graph, compiled) = compile_graph(io, &a.file, graph)?;
    // the images its field.image nodes read, beside it: one missing or
    // unreadable is the input's fault (exit 1), named
    let images = bake::load_images(
        &compiled.interface,
        &rainforge_presets::document::folder_of(&a.file),
    )
    .map_err(|e| {
        let _ = writeln!(io.err, "{}: error: {e}", a.file.display());
        Failure::Invalid
    })?;
    let gpu = Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
    let baked = bake::bake_with(
        &gpu,
        &compiled.wgsl,
        &compiled.interface,
        a.size,
        a.seed,
        &values,
        &images,
    )
    .map_err(|e| Failure::Usage(e.to_string()))?;
    std::fs::create_dir_all(&a.out).map_err(|e| io_error("cannot create", &a.out, e))?;
    let mut files = Vec::new();
    for o in &baked.outputs {
        let (file, format) = match o.bits {
            Bits::Float => (format!("{}.exr", o.name), image::ImageFormat::OpenExr),
            _ => (format!("{}.png", o.name), image::ImageFormat::Png),
        };
        let path = a.out.join(&file);
        write_image_atomic(&path, image_of(o), format)
            .map_err(|e| Failure::Usage(format!("{}: {e}", path.display())))?;
        files.push(serde_json::json!({
            "name": o.name,
            "file": file,
            "channels": o.channels,
            "bits": o.bits.name(),
        }));
    }
    // every parameter at the value it baked with
    let parameters: serde_json::Map<String, serde_json::Value> = graph
        .parameters
        .iter()
        .map(|p| {
            let v = values.get(&p.name).copied().unwrap_or(p.default);
            (p.name.clone(), serde_json::json!(v.components()))
        })
        .collect();
    let field = compiled.interface.field.as_ref();
    let meta = serde_json::json!({
        "graph": graph.name,
        "graph_hash": rainforge_presets::preset::graph_hash(&graph),
        "seed": a.seed,
        "size": a.size,
        "parameters": parameters,
        "adapter": gpu.adapter_info.name,
        "outputs": files,
        "passes": baked.passes.iter().map(|t| {
            let outputs: Vec<&str> = field
                .and_then(|f| f.passes.iter().find(|p| p.entry == t.entry).map(|p| {
                    p.outputs.iter().map(|&i| f.outputs[i].name.as_str()).collect()
                }))
                .unwrap_or_default();
            serde_json::json!({
                "entry": t.entry,
                "outputs": outputs,
                "gpu_ms": t.computed.as_secs_f64() * 1e3,
                "read_back_ms": t.read_back.as_secs_f64() * 1e3,
            })
        }).collect::<Vec<_>>(),
    });
    let json = a.out.join("bake.json");
    let mut text = serde_json::to_string_pretty(&meta).expect("json");
    text.push('\n');
    write_atomic(&json, text.as_bytes()).map_err(|e| io_error("cannot write", &json, e))?;
    let total: f64 = baked
        .passes
        .iter()
        .map(|t| (t.computed + t.read_back).as_secs_f64())
        .sum();
    let _ = writeln!(
        io.out,
        "baked {} output(s) of {:?} at {n}x{n}, seed {}, in {:.0} ms on {} to {}",
        baked.outputs.len(),
        graph.name,
        a.seed,
        total * 1e3,
        gpu.adapter_info.name,
        a.out.display(),
        n = a.size
    );
    Ok(())
}

/// A baked texture as an image of its channels and bits.
fn image_of(o: &bake::Baked) -> image::DynamicImage {
    use image::{DynamicImage as D, ImageBuffer};
    let n = o.size;
    let words16 = || -> Vec<u16> {
        o.data
            .chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
            .collect()
    };
    let floats = || -> Vec<f32> {
        o.data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    };
    let full = "the buffer holds the whole image";
    match (o.bits, o.channels) {
        (Bits::Eight, 1) => D::ImageLuma8(ImageBuffer::from_raw(n, n, o.data.clone()).expect(full)),
        (Bits::Eight, 3) => D::ImageRgb8(ImageBuffer::from_raw(n, n, o.data.clone()).expect(full)),
        (Bits::Eight, _) => D::ImageRgba8(ImageBuffer::from_raw(n, n, o.data.clone()).expect(full)),
        (Bits::Sixteen, 1) => D::ImageLuma16(ImageBuffer::from_raw(n, n, words16()).expect(full)),
        (Bits::Sixteen, 3) => D::ImageRgb16(ImageBuffer::from_raw(n, n, words16()).expect(full)),
        (Bits::Sixteen, _) => D::ImageRgba16(ImageBuffer::from_raw(n, n, words16()).expect(full)),
        // OpenEXR takes colour: grey fills all three
        (Bits::Float, 1) => D::ImageRgb32F(
            ImageBuffer::from_raw(n, n, floats().iter().flat_map(|&v| [v, v, v]).collect())
                .expect(full),
        ),
        (Bits::Float, 3) => D::ImageRgb32F(ImageBuffer::from_raw(n, n, floats()).expect(full)),
        (Bits::Float, _) => D::ImageRgba32F(ImageBuffer::from_raw(n, n, floats()).expect(full)),
    }
}
