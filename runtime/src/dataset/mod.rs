//! Datasets: what a sample is (the spec and the drawing of a sample from it,
//! [`spec`]), the label images of a rendered frame ([`FrameLabels`] into
//! [`Labels`]) and the classes they name ([`classes`]).

pub mod classes;
pub mod columns;
pub mod folder;
pub mod sample;
pub mod shard;
pub use rainforge_presets::dataset as spec;

use classes::*;

/// A sample's pixel is paint (a lane marking) where the road's albedo
/// reaches this luminance (asphalt's is about 0.08, road paint's 0.5 to
/// 0.8, wet or dry).
pub const PAINT_ALBEDO: f32 = 0.25;
/// A road, pavement or kerb pixel is a puddle where the lighting shades at
/// least half of it as water (its weight is 25 x the water depth, of the
/// puddle depth).
pub const PUDDLE_WATER: f32 = 0.5 / 25.0;
/// An effect's class covers a pixel where the effect hides at least this
/// share of what is behind it.
pub const EFFECT_OPACITY: f32 = 0.1;
/// An effect that hides nothing (a glow) covers a pixel where it adds at
/// least this share of the pixel's light.
pub const GLOW_SHARE: f32 = 0.25;

/// What a labelled frame reads back ([`crate::Renderer::read_labels`]).
#[derive(Debug, Clone)]
pub struct FrameLabels {
    pub width: u32,
    pub height: u32,
    /// Per pixel: the class in the low 8 bits, a car's place among the
    /// cars (from 1) above them; 0 where nothing is drawn.
    pub ids: Vec<u32>,
    /// Per pixel: raw depth (1 where nothing is drawn), the effects'
    /// opacity, wetness, standing water (0 to 1 of the puddle depth).
    pub values: Vec<[f32; 4]>,
    /// Per pixel: the effect hiding most (its number from 1) plus 32 x the
    /// effect adding the largest share of light, how much the first hides,
    /// the share the second adds, the albedo's luminance.
    pub effects: Vec<[f32; 4]>,
    /// The frame without its effects, tone mapped.
    pub wet: image::RgbaImage,
    /// The frame's effects, in the order of their numbers.
    pub effect_names: Vec<String>,
    /// Per pixel: the opacity of the drops on the glass.
    pub lens: Vec<f32>,
    /// How many of the effects (the last ones) are lens effects.
    pub lens_effects: usize,
}

/// The label images of a frame.
#[derive(Debug, Clone)]
pub struct Labels {
    pub width: u32,
    pub height: u32,
    /// Metres along the view axis; +inf where nothing is drawn (the sky).
    pub depth_m: Vec<f32>,
    pub semantic: Vec<u8>,
    /// A car's instance (its place among the cars, from 1); 0 elsewhere.
    pub instance: Vec<u16>,
    /// The effects' opacity over the pixel, 0 to 1.
    pub rain: Vec<f32>,
    /// The surface's wetness, 0 to 1.
    pub wetness: Vec<f32>,
    /// Standing water, mm.
    pub water_mm: Vec<f32>,
    /// The opacity of the drops on the glass before the camera (the lens
    /// effects), 0 to 1; `rain` leaves them out.
    pub lens: Vec<f32>,
}

/// Metres along the view axis of a raw depth `d` (0 at the near plane, 1 at
/// the far), +inf for 1 (nothing drawn).
pub fn view_depth(d: f32) -> f32 {
    if d >= 1.0 {
        return f32::INFINITY;
    }
    let (near, far) = (crate::scene::NEAR_M as f64, crate::scene::FAR_M as f64);
    (near * far / (far - d as f64 * (far - near))) as f32
}

impl FrameLabels {
    /// The label images, with standing water in mm of `puddle_depth_mm`.
    pub fn labels(&self, puddle_depth_mm: f32) -> Labels {
        let n = self.ids.len();
        // the lens effects (the last ones) are water on the glass
        let world = self.effect_names.len().saturating_sub(self.lens_effects);
        let effect_class: Vec<u8> = self
            .effect_names
            .iter()
            .enumerate()
            .map(|(i, e)| if i >= world { LENS_DROP } else { of_effect(e) })
            .collect();
        let of_effect_number =
            |k: usize| k.checked_sub(1).and_then(|i| effect_class.get(i).copied());
        let mut out = Labels {
            width: self.width,
            height: self.height,
            depth_m: Vec::with_capacity(n),
            semantic: Vec::with_capacity(n),
            instance: Vec::with_capacity(n),
            rain: Vec::with_capacity(n),
            wetness: Vec::with_capacity(n),
            water_mm: Vec::with_capacity(n),
            lens: Vec::with_capacity(n),
        };
        for i in 0..n {
            let id = self.ids[i];
            let [d, opacity, wetness, water] = self.values[i];
            let [code, hides, adds, albedo] = self.effects[i];
            let drawn = d < 1.0;
            let mut class = match (id & 0xff) as u8 {
                UNLABELLED if !drawn => SKY,
                c => c,
            };
            if class == ROAD && albedo >= PAINT_ALBEDO {
                class = LANE_MARKING;
            }
            if matches!(class, ROAD | LANE_MARKING | PAVEMENT | KERB | OTHER)
                && water >= PUDDLE_WATER
            {
                class = PUDDLE;
            }
            let instance = if (id & 0xff) as u8 == CAR {
                (id >> 8).min(u16::MAX as u32) as u16
            } else {
                0
            };
            let code = code.round().max(0.0) as usize;
            let (hider, adder) = (code % 32, code / 32);
            if hides >= EFFECT_OPACITY
                && let Some(c) = of_effect_number(hider)
            {
                class = c;
            } else if adds >= GLOW_SHARE
                && let Some(c) = of_effect_number(adder)
            {
                class = c;
            }
            out.depth_m.push(view_depth(d));
            out.semantic.push(class);
            out.instance.push(instance);
            out.rain.push(opacity.clamp(0.0, 1.0));
            out.lens
                .push(self.lens.get(i).copied().unwrap_or(0.0).clamp(0.0, 1.0));
            out.wetness
                .push(if drawn { wetness.clamp(0.0, 1.0) } else { 0.0 });
            out.water_mm.push(if drawn {
                water.max(0.0) * puddle_depth_mm
            } else {
                0.0
            });
        }
        out
    }
}

/// 16-bit channels from values: `v x scale`, rounded and clamped.
fn u16s(v: &[f32], scale: f32) -> Vec<u16> {
    v.iter()
        .map(|x| (x * scale).round().clamp(0.0, u16::MAX as f32) as u16)
        .collect()
}

impl Labels {
    /// `_depth.png`: 16-bit, metres x 256 (the KITTI convention); 0 where
    /// unknown: the sky, and beyond 255.996 m.
    pub fn depth_png(&self) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
        let v = self
            .depth_m
            .iter()
            .map(|&d| {
                let x = (d as f64 * 256.0).round();
                if d.is_finite() && x <= u16::MAX as f64 {
                    x as u16
                } else {
                    0
                }
            })
            .collect();
        image::ImageBuffer::from_raw(self.width, self.height, v).expect("one value per pixel")
    }

    /// `_depth.exr`: one float channel `Y` (what OpenCV reads as a grey
    /// image), metres along the view axis, +inf for the sky.
    pub fn depth_exr(&self) -> Result<Vec<u8>, String> {
        depth_exr(self.width, self.height, &self.depth_m)
    }

    /// `_semantic.png`: 8-bit class ids ([`classes::CLASSES`]).
    pub fn semantic_png(&self) -> image::GrayImage {
        image::GrayImage::from_raw(self.width, self.height, self.semantic.clone())
            .expect("one value per pixel")
    }

    /// `_instance.png`: 16-bit car instances, 0 elsewhere.
    pub fn instance_png(&self) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
        image::ImageBuffer::from_raw(self.width, self.height, self.instance.clone())
            .expect("one value per pixel")
    }

    /// `_rain.png`: 16-bit opacity of the effects (65535: opaque).
    pub fn rain_png(&self) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
        image::ImageBuffer::from_raw(self.width, self.height, u16s(&self.rain, 65535.0))
            .expect("one value per pixel")
    }

    /// `_lens.png`: 16-bit opacity of the drops on the glass (65535:
    /// opaque).
    pub fn lens_png(&self) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
        image::ImageBuffer::from_raw(self.width, self.height, u16s(&self.lens, 65535.0))
            .expect("one value per pixel")
    }

    /// `_water.png`: 16-bit RGB: wetness x 65535, standing water in µm
    /// (mm x 1000), 0.
    pub fn water_png(&self) -> image::ImageBuffer<image::Rgb<u16>, Vec<u16>> {
        let wet = u16s(&self.wetness, 65535.0);
        let water = u16s(&self.water_mm, 1000.0);
        let v = wet
            .iter()
            .zip(&water)
            .flat_map(|(a, b)| [*a, *b, 0])
            .collect();
        image::ImageBuffer::from_raw(self.width, self.height, v).expect("three values per pixel")
    }

    /// Each car instance's pixels: (instance, pixels, [x0, y0, x1, y1]
    /// inclusive).
    pub fn instance_boxes(&self) -> Vec<(u16, u64, [u32; 4])> {
        let mut boxes: std::collections::BTreeMap<u16, (u64, [u32; 4])> = Default::default();
        let w = self.width as usize;
        for (i, &k) in self.instance.iter().enumerate() {
            if k == 0 {
                continue;
            }
            let (x, y) = ((i % w) as u32, (i / w) as u32);
            let e = boxes.entry(k).or_insert((0, [x, y, x, y]));
            e.0 += 1;
            e.1 = [e.1[0].min(x), e.1[1].min(y), e.1[2].max(x), e.1[3].max(y)];
        }
        boxes.into_iter().map(|(k, (n, b))| (k, n, b)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_depth_inverts_the_projection() {
        let cam = crate::scene::Camera::preset(crate::scene::CameraPreset::Driver);
        let vp = cam.view_proj(1.0);
        for metres in [0.5f32, 5.0, 42.0, 300.0] {
            let forward = (cam.target - cam.position).normalize();
            let p = cam.position + forward * metres;
            let clip = vp * p.extend(1.0);
            let d = clip.z / clip.w;
            assert!((view_depth(d) / metres - 1.0).abs() < 1e-3, "{metres}");
        }
        assert!(view_depth(1.0).is_infinite());
    }

    fn frame(ids: Vec<u32>, values: Vec<[f32; 4]>, effects: Vec<[f32; 4]>) -> FrameLabels {
        FrameLabels {
            width: ids.len() as u32,
            height: 1,
            ids,
            values,
            effects,
            wet: image::RgbaImage::new(1, 1),
            effect_names: vec!["rain".into(), "glow".into()],
            lens: Vec::new(),
            lens_effects: 0,
        }
    }

    #[test]
    fn classes_come_from_ids_paint_water_and_effects() {
        let f = frame(
            vec![
                0,
                ROAD as u32,
                ROAD as u32,
                PAVEMENT as u32,
                CAR as u32 | (3 << 8),
                ROAD as u32,
                KERB as u32,
            ],
            vec![
                [1.0, 0.0, 0.0, 0.0],
                [0.9, 0.0, 0.5, 0.0],
                [0.9, 0.0, 0.5, 0.0],
                [0.9, 0.0, 0.9, 0.03],
                [0.9, 0.5, 0.0, 0.0],
                [0.9, 0.0, 0.0, 0.0],
                [0.9, 0.0, 0.0, 0.0],
            ],
            vec![
                [0.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.08],
                [0.0, 0.0, 0.0, 0.7],
                [0.0, 0.0, 0.0, 0.3],
                [1.0, 0.5, 0.0, 0.3],
                [64.0, 0.0, 0.6, 0.08],
                [1.0, 0.05, 0.0, 0.3],
            ],
        );
        let l = f.labels(10.0);
        assert_eq!(
            l.semantic,
            [SKY, ROAD, LANE_MARKING, PUDDLE, RAIN_STREAK, GLOW, KERB]
        );
        assert_eq!(l.instance, [0, 0, 0, 0, 3, 0, 0]);
        assert!(l.depth_m[0].is_infinite());
        assert!((l.water_mm[3] - 0.3).abs() < 1e-6);
        assert_eq!(l.wetness[0], 0.0);
        assert_eq!(l.depth_png().as_raw()[0], 0);
        assert_eq!(l.rain_png().as_raw()[4], 32768);
        assert_eq!(l.instance_boxes(), vec![(3, 1, [4, 0, 4, 0])]);
        let exr = l.depth_exr().unwrap();
        assert!(exr.starts_with(&[0x76, 0x2f, 0x31, 0x01]));
    }

    #[test]
    fn the_lens_effects_are_drops_on_the_glass_with_their_own_mask() {
        // the second effect drawn on the glass, whatever its name
        let mut f = frame(
            vec![ROAD as u32, ROAD as u32],
            vec![[0.9, 0.2, 0.0, 0.0]; 2],
            vec![[2.0, 0.5, 0.0, 0.3], [1.0, 0.5, 0.0, 0.3]],
        );
        f.lens = vec![0.5, 0.0];
        f.lens_effects = 1;
        let l = f.labels(10.0);
        assert_eq!(l.semantic, [LENS_DROP, RAIN_STREAK]);
        assert_eq!(l.lens_png().as_raw(), &[32768, 0]);
        assert_eq!(l.rain_png().as_raw()[0], 13107);
    }
}

/// A depth EXR: one float channel `Y`, metres, row by row.
pub fn depth_exr(width: u32, height: u32, depth: &[f32]) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    let w = width as usize;
    let channels = SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|p: Vec2<usize>| (depth[p.y() * w + p.x()],));
    let image = Image::from_channels((w, height as usize), channels);
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut bytes)
        .map_err(|e| e.to_string())?;
    Ok(bytes.into_inner())
}
