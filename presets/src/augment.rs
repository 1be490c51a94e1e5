//! An augment spec (RON, versioned): rain on frames recorded elsewhere.
//!
//! A folder of frames: per frame an RGB image, its depth and, where there
//! are any, its classes, each in a sub-folder under the same file stem
//! (`rgb/000042.png`, `depth/000042.png`, `semantic/000042.png`: the layout
//! `examples/carla/record.py` writes). The spec says how the depth and the
//! classes are encoded, the camera's intrinsics, the poses where there are
//! any, and the rain: the preset, the rate, the time, the seed.

#![warn(missing_docs)]

use crate::dataset::SpecError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The spec's format version this build reads.
pub const FORMAT_VERSION: u32 = 1;

/// How a depth image holds metres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DepthEncoding {
    /// KITTI's: a 16-bit grey PNG of metres x 256; 0 where nothing was
    /// measured.
    Kitti,
    /// CARLA's depth camera saved raw: an 8-bit RGB PNG whose
    /// (R + 256 G + 65536 B) / (2^24 - 1) is the depth over 1000 m.
    Carla,
    /// An EXR whose first channel is metres.
    Exr,
}

/// What a class of surface is to the rain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Role {
    /// Wetted by the preset's material, mirrors what the frame shows.
    Road,
    /// Wetted as the road is.
    Pavement,
    /// Kept as it is (the looks' rain falls in front of it).
    Building,
    /// Kept as it is.
    Vehicle,
    /// Far away: the fog's sky.
    Sky,
    /// Kept as it is.
    Other,
}

impl Role {
    /// Every role, in the order of their codes.
    pub const ALL: [Role; 6] = [
        Role::Road,
        Role::Pavement,
        Role::Building,
        Role::Vehicle,
        Role::Sky,
        Role::Other,
    ];

    /// Its name in metadata.
    pub fn name(self) -> &'static str {
        match self {
            Role::Road => "road",
            Role::Pavement => "pavement",
            Role::Building => "building",
            Role::Vehicle => "vehicle",
            Role::Sky => "sky",
            Role::Other => "other",
        }
    }

    /// Its number in the role map the runtime reads (0 unknown).
    pub fn code(self) -> u8 {
        Role::ALL
            .iter()
            .position(|r| *r == self)
            .map_or(0, |i| i as u8 + 1)
    }
}

/// How class images number their classes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ClassIds {
    /// CARLA 0.9.14 and later (the red channel of its semantic camera's
    /// raw image; Cityscapes-like tags: 1 roads, 2 sidewalks, 3 building,
    /// 11 sky, 14 car ...).
    Carla,
    /// CARLA up to 0.9.13 (7 road, 8 sidewalk, 1 building, 13 sky, 10
    /// vehicles ...).
    CarlaLegacy,
    /// Cityscapes' label ids (a grey PNG: 7 road, 8 sidewalk, 11 building,
    /// 23 sky, 26 car ...).
    Cityscapes,
    /// Ids of one's own (the red channel, or the grey level), each to a
    /// role.
    Ids(BTreeMap<u8, Role>),
    /// Colour-coded classes: each RGB colour to a role.
    Colours(Vec<([u8; 3], Role)>),
}

impl ClassIds {
    /// The role of class id (or colour) `c`; none: not in the palette.
    pub fn role(&self, rgb: [u8; 3]) -> Option<Role> {
        let id = rgb[0];
        let table: &[(u8, Role)] = match self {
            ClassIds::Carla => &CARLA,
            ClassIds::CarlaLegacy => &CARLA_LEGACY,
            ClassIds::Cityscapes => &CITYSCAPES,
            ClassIds::Ids(m) => return m.get(&id).copied(),
            ClassIds::Colours(c) => return c.iter().find(|(k, _)| *k == rgb).map(|(_, r)| *r),
        };
        table.iter().find(|(k, _)| *k == id).map(|(_, r)| *r)
    }

    /// Whether the id is read from the colour (not the red channel or grey
    /// level).
    pub fn by_colour(&self) -> bool {
        matches!(self, ClassIds::Colours(_))
    }
}

use Role::{Building as B, Other as O, Pavement as P, Road as R, Sky as S, Vehicle as V};

/// CARLA 0.9.14+ semantic tags (0 unlabelled to 28 guard rail).
const CARLA: [(u8, Role); 29] = [
    (0, O),
    (1, R),
    (2, P),
    (3, B),
    (4, B),
    (5, O),
    (6, O),
    (7, O),
    (8, O),
    (9, O),
    (10, O),
    (11, S),
    (12, O),
    (13, O),
    (14, V),
    (15, V),
    (16, V),
    (17, V),
    (18, V),
    (19, V),
    (20, O),
    (21, O),
    (22, O),
    (23, O),
    (24, R),
    (25, P),
    (26, O),
    (27, O),
    (28, O),
];
/// CARLA up to 0.9.13 (0 unlabelled to 22 terrain).
const CARLA_LEGACY: [(u8, Role); 23] = [
    (0, O),
    (1, B),
    (2, O),
    (3, O),
    (4, O),
    (5, O),
    (6, R),
    (7, R),
    (8, P),
    (9, O),
    (10, V),
    (11, B),
    (12, O),
    (13, S),
    (14, P),
    (15, O),
    (16, O),
    (17, O),
    (18, O),
    (19, O),
    (20, O),
    (21, O),
    (22, O),
];
/// Cityscapes label ids (0 unlabelled to 33 bicycle; -1 is not stored).
const CITYSCAPES: [(u8, Role); 34] = [
    (0, O),
    (1, O),
    (2, O),
    (3, O),
    (4, O),
    (5, O),
    (6, O),
    (7, R),
    (8, P),
    (9, P),
    (10, R),
    (11, B),
    (12, B),
    (13, O),
    (14, O),
    (15, O),
    (16, O),
    (17, O),
    (18, O),
    (19, O),
    (20, O),
    (21, O),
    (22, O),
    (23, S),
    (24, O),
    (25, O),
    (26, V),
    (27, V),
    (28, V),
    (29, V),
    (30, V),
    (31, V),
    (32, V),
    (33, V),
];

/// Where the classes are and how they are numbered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Classes {
    /// The class images' sub-folder.
    pub folder: String,
    /// How they number their classes.
    pub ids: ClassIds,
}

/// Where the depth is and how it is encoded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Depth {
    /// The depth images' sub-folder.
    pub folder: String,
    /// How they hold metres.
    pub encoding: DepthEncoding,
}

/// The camera's intrinsics, the same for every frame of the folder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Intrinsics {
    /// A horizontal field of view, degrees, centred (CARLA's cameras).
    Fov(f32),
    /// Focal lengths and principal point, pixels (KITTI's calibration).
    Pinhole {
        /// Focal length across, pixels.
        fx: f32,
        /// Focal length down, pixels.
        fy: f32,
        /// Principal point from the left edge, pixels.
        cx: f32,
        /// Principal point from the top edge, pixels.
        cy: f32,
    },
}

/// An augment spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AugmentSpec {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    #[serde(default)]
    /// A name, for people.
    pub name: String,
    /// A built-in preset, a preset file or a bundle folder (relative to
    /// the spec).
    pub preset: String,
    /// The folder of frames (relative to the spec).
    pub frames: String,
    /// The RGB images' sub-folder.
    #[serde(default = "default_rgb")]
    pub rgb: String,
    /// Where the depth is and how it is encoded.
    pub depth: Depth,
    #[serde(default)]
    /// Where the classes are, if anywhere (without: what lies level below the camera is road).
    pub classes: Option<Classes>,
    /// The camera's intrinsics.
    pub intrinsics: Intrinsics,
    /// A JSON-lines file of camera poses (relative to the frames' folder):
    /// `{"frame": STEM, "camera_to_world": [16 numbers, column-major]}`,
    /// in rainforge's world (metres, y up, the camera looking down its
    /// -z). Given, the frames are a sequence: the rain moves on from one
    /// to the next. Without, each frame stands alone, the camera
    /// `camera_height_m` over level ground.
    #[serde(default)]
    pub poses: Option<String>,
    /// The frames' rate where they are a sequence, frames a second.
    #[serde(default = "default_fps")]
    pub fps: f32,
    /// The camera's height over the road where no poses are given, and no
    /// road is seen to measure it from, m.
    #[serde(default = "default_height")]
    pub camera_height_m: f32,
    /// The rain rate instead of the preset's, mm/h.
    #[serde(default)]
    pub rain_mm_h: Option<f32>,
    /// Seconds since the rain began (how wet things are): the first frame's.
    #[serde(default = "default_time")]
    pub time_s: f32,
    #[serde(default)]
    /// The seed of the rain (a frame that stands alone adds its number to it).
    pub seed: u64,
}

fn default_rgb() -> String {
    "rgb".into()
}
fn default_fps() -> f32 {
    10.0
}
fn default_height() -> f32 {
    1.6
}
fn default_time() -> f32 {
    1200.0
}

fn field(field: &str, message: impl Into<String>) -> SpecError {
    SpecError::Field {
        field: field.into(),
        message: message.into(),
    }
}

impl AugmentSpec {
    /// Parses a spec and checks it.
    pub fn from_ron(text: &str) -> Result<AugmentSpec, SpecError> {
        let spec: AugmentSpec = crate::dataset::parse_spec(text)?;
        spec.check()?;
        Ok(spec)
    }

    /// Checks every field.
    pub fn check(&self) -> Result<(), SpecError> {
        crate::dataset::check_version(self.format_version, FORMAT_VERSION)?;
        if self.preset.is_empty() {
            return Err(field("preset", "name a preset"));
        }
        for (name, folder) in [
            ("frames", &self.frames),
            ("rgb", &self.rgb),
            ("depth.folder", &self.depth.folder),
        ] {
            if folder.is_empty() {
                return Err(field(name, "name a folder"));
            }
        }
        match self.intrinsics {
            Intrinsics::Fov(f) if !(1.0..=170.0).contains(&f) => {
                return Err(field(
                    "intrinsics",
                    format!("a field of view of {f} degrees is outside 1 to 170"),
                ));
            }
            Intrinsics::Pinhole { fx, fy, cx, cy }
                if !(fx > 0.0 && fy > 0.0 && cx.is_finite() && cy.is_finite()) =>
            {
                return Err(field("intrinsics", "fx and fy must be above 0"));
            }
            _ => {}
        }
        if !(self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(field("fps", format!("{} is outside 0 to 1000", self.fps)));
        }
        if !(0.1..=100.0).contains(&self.camera_height_m) {
            return Err(field(
                "camera_height_m",
                format!("{} is outside 0.1 to 100", self.camera_height_m),
            ));
        }
        if let Some(r) = self.rain_mm_h
            && !(0.0..=200.0).contains(&r)
        {
            return Err(field("rain_mm_h", format!("{r} is outside 0 to 200")));
        }
        if !(0.0..=1e7).contains(&self.time_s) {
            return Err(field(
                "time_s",
                format!("{} is outside 0 to 1e7", self.time_s),
            ));
        }
        if let Some(ClassIds::Colours(c)) = self.classes.as_ref().map(|c| &c.ids)
            && c.is_empty()
        {
            return Err(field("classes.ids", "the palette is empty"));
        }
        Ok(())
    }

    /// What the frames are a function of (the spec, as JSON text): a
    /// folder holds the frames of one spec.
    pub fn identity(&self) -> String {
        serde_json::to_string(self).expect("a spec serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"(
        format_version: 1,
        preset: "heavy-rain",
        frames: "drive",
        depth: (folder: "depth", encoding: Carla),
        classes: Some((folder: "semantic", ids: Carla)),
        intrinsics: Fov(90.0),
    )"#;

    #[test]
    fn a_spec_reads_with_its_defaults() {
        let s = AugmentSpec::from_ron(SPEC).unwrap();
        assert_eq!(s.rgb, "rgb");
        assert_eq!(s.time_s, 1200.0);
        assert_eq!(s.classes.unwrap().ids.role([1, 0, 0]), Some(Role::Road));
    }

    #[test]
    fn a_bad_field_is_named() {
        let bad = SPEC.replace("Fov(90.0)", "Fov(200.0)");
        let e = AugmentSpec::from_ron(&bad).unwrap_err().to_string();
        assert!(e.starts_with("intrinsics:"), "{e}");
        let bad = SPEC.replace("preset:", "presett:");
        assert!(AugmentSpec::from_ron(&bad).is_err());
    }

    #[test]
    fn the_class_sets_give_their_roles() {
        assert_eq!(ClassIds::Carla.role([2, 0, 0]), Some(Role::Pavement));
        assert_eq!(ClassIds::Carla.role([11, 0, 0]), Some(Role::Sky));
        assert_eq!(ClassIds::Carla.role([14, 0, 0]), Some(Role::Vehicle));
        assert_eq!(ClassIds::CarlaLegacy.role([7, 0, 0]), Some(Role::Road));
        assert_eq!(ClassIds::CarlaLegacy.role([13, 0, 0]), Some(Role::Sky));
        assert_eq!(ClassIds::Cityscapes.role([26, 26, 26]), Some(Role::Vehicle));
        assert_eq!(ClassIds::Cityscapes.role([200, 0, 0]), None);
        let c = ClassIds::Colours(vec![([128, 64, 128], Role::Road)]);
        assert_eq!(c.role([128, 64, 128]), Some(Role::Road));
        assert_eq!(c.role([128, 64, 129]), None);
    }
}
