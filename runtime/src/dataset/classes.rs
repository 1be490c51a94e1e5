//! The semantic classes of a dataset's labels: their ids, names and
//! palette, and which class a scene's surface or an effect belongs to.

/// A semantic class: its id in `_semantic.png`, its name, its colour in
/// the palette.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Class {
    pub id: u8,
    pub name: &'static str,
    pub color: [u8; 3],
}

pub const UNLABELLED: u8 = 0;
pub const ROAD: u8 = 1;
pub const LANE_MARKING: u8 = 2;
pub const PAVEMENT: u8 = 3;
pub const KERB: u8 = 4;
pub const BUILDING: u8 = 5;
pub const CAR: u8 = 6;
pub const LAMP: u8 = 7;
pub const SKY: u8 = 8;
pub const PUDDLE: u8 = 9;
pub const RAIN_STREAK: u8 = 10;
pub const SPLASH: u8 = 11;
pub const SPRAY: u8 = 12;
pub const GLOW: u8 = 13;
pub const OTHER: u8 = 14;
/// Water on the glass before the camera (a lens effect's drops).
pub const LENS_DROP: u8 = 15;

/// Every class, by id.
pub const CLASSES: [Class; 16] = [
    Class {
        id: UNLABELLED,
        name: "unlabelled",
        color: [0, 0, 0],
    },
    Class {
        id: ROAD,
        name: "road",
        color: [128, 64, 128],
    },
    Class {
        id: LANE_MARKING,
        name: "lane_marking",
        color: [255, 255, 255],
    },
    Class {
        id: PAVEMENT,
        name: "pavement",
        color: [244, 35, 232],
    },
    Class {
        id: KERB,
        name: "kerb",
        color: [196, 196, 0],
    },
    Class {
        id: BUILDING,
        name: "building",
        color: [70, 70, 70],
    },
    Class {
        id: CAR,
        name: "car",
        color: [0, 0, 142],
    },
    Class {
        id: LAMP,
        name: "lamp",
        color: [250, 170, 30],
    },
    Class {
        id: SKY,
        name: "sky",
        color: [70, 130, 180],
    },
    Class {
        id: PUDDLE,
        name: "puddle",
        color: [0, 200, 255],
    },
    Class {
        id: RAIN_STREAK,
        name: "rain_streak",
        color: [220, 220, 255],
    },
    Class {
        id: SPLASH,
        name: "splash",
        color: [255, 0, 0],
    },
    Class {
        id: SPRAY,
        name: "spray",
        color: [160, 255, 160],
    },
    Class {
        id: GLOW,
        name: "glow",
        color: [255, 240, 120],
    },
    Class {
        id: OTHER,
        name: "other",
        color: [110, 90, 60],
    },
    Class {
        id: LENS_DROP,
        name: "lens_drop",
        color: [0, 90, 255],
    },
];

/// The class of a scene's surface, by its name (and its material's):
/// the road's surfaces (those the preset's material draws) are road; the
/// others go by the first word their name holds, case aside (kerb or
/// curb, pavement or sidewalk, building, facade, wall, roof or window,
/// lamp or pole, car or vehicle), else other.
pub fn of_surface(name: &str, material: &str, road: bool) -> u8 {
    if road {
        return ROAD;
    }
    let words = [
        (&["kerb", "curb"][..], KERB),
        (&["pavement", "sidewalk", "footpath"][..], PAVEMENT),
        (&["road", "street", "asphalt", "lane"][..], ROAD),
        (
            &["building", "facade", "wall", "roof", "window"][..],
            BUILDING,
        ),
        (&["lamp", "pole", "streetlight"][..], LAMP),
        (&["car", "vehicle"][..], CAR),
    ];
    for text in [name, material] {
        let lower = text.to_lowercase();
        for (keys, class) in words {
            if keys.iter().any(|k| lower.contains(k)) {
                return class;
            }
        }
    }
    OTHER
}

/// The class of an effect's particles, by the effect's name: splash,
/// spray (spray and mist), glow, else rain streak.
pub fn of_effect(name: &str) -> u8 {
    let lower = name.to_lowercase();
    if lower.contains("splash") {
        SPLASH
    } else if lower.contains("spray") || lower.contains("mist") {
        SPRAY
    } else if lower.contains("glow") {
        GLOW
    } else {
        RAIN_STREAK
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_their_places_and_colours_differ() {
        for (i, c) in CLASSES.iter().enumerate() {
            assert_eq!(c.id as usize, i);
        }
        let mut colors: Vec<_> = CLASSES.iter().map(|c| c.color).collect();
        colors.sort();
        colors.dedup();
        assert_eq!(colors.len(), CLASSES.len());
    }

    #[test]
    fn the_built_in_streets_surfaces_have_their_classes() {
        assert_eq!(of_surface("Road", "Road", true), ROAD);
        assert_eq!(of_surface("Kerb", "Kerb", false), KERB);
        assert_eq!(of_surface("Pavement", "Pavement", false), PAVEMENT);
        assert_eq!(of_surface("Facade.003", "Facade.003", false), BUILDING);
        assert_eq!(of_surface("Window.003", "Window.003", false), BUILDING);
        assert_eq!(of_surface("LampPole", "LampPole", false), LAMP);
        assert_eq!(of_surface("LampHead", "LampHead", false), LAMP);
        assert_eq!(of_surface("Bench", "Wood", false), OTHER);
        assert_eq!(of_effect("rain"), RAIN_STREAK);
        assert_eq!(of_effect("spray_mist"), SPRAY);
        assert_eq!(of_effect("glow"), GLOW);
    }
}
