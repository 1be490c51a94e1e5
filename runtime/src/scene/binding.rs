//! Which material graph draws each surface of a scene: the scene's
//! bindings first (by glTF material name or mesh name, `*` matching any
//! run of characters), then the road's material for surfaces named like a
//! road, then the built-in wet layer over the surface's own material.

use crate::scene::Scene;

/// A binding of the surfaces whose material or mesh name matches `pattern`
/// to graph `graph` (an index into the bound graphs the caller holds).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Binding {
    pub pattern: String,
    pub graph: usize,
}

/// What draws a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Slot {
    /// The preset's (road) material.
    Road,
    /// The built-in wet layer over the surface's own material.
    WetLayer,
    /// A graph the scene binds, by index.
    Bound(usize),
}

/// Whether `name` matches `pattern`, where `*` stands for any run of
/// characters (none included); letters compare without case.
pub fn matches(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (
        pattern.to_lowercase().chars().collect(),
        name.to_lowercase().chars().collect(),
    );
    // the classic two-pointer wildcard match with one backtrack point
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && p[i] != '*' && p[i] == n[j] {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The names a road surface goes by, when no binding names it.
pub const ROAD_PATTERNS: [&str; 2] = ["Road*", "*road*"];

/// The slot of every surface of `scene`, in its order.
pub fn slots(scene: &Scene, bindings: &[Binding]) -> Vec<Slot> {
    scene
        .surfaces
        .iter()
        .map(|s| {
            let material = scene
                .materials
                .get(s.material)
                .map(|m| m.name.as_str())
                .unwrap_or("");
            let hit = |p: &str| matches(p, material) || matches(p, &s.name);
            if let Some(b) = bindings.iter().find(|b| hit(&b.pattern)) {
                Slot::Bound(b.graph)
            } else if ROAD_PATTERNS.iter().any(|p| hit(p)) {
                Slot::Road
            } else {
                Slot::WetLayer
            }
        })
        .collect()
}

/// The height of the plane the planar reflection mirrors: the mean height
/// of the road's upward-facing triangles, weighted by their area (0 for a
/// scene without a road).
pub fn mirror_height(scene: &Scene, slots: &[Slot]) -> f32 {
    let (mut sum, mut area) = (0.0f64, 0.0f64);
    for (s, slot) in scene.surfaces.iter().zip(slots) {
        if *slot != Slot::Road {
            continue;
        }
        for t in s.triangles() {
            let [a, b, c] = t.map(|v| glam::Vec3::from(v.position));
            let n = (b - a).cross(c - a);
            let twice = n.length();
            if twice > 0.0 && n.y / twice > 0.9 {
                sum += (twice * (a.y + b.y + c.y) / 3.0) as f64;
                area += twice as f64;
            }
        }
    }
    if area > 0.0 { (sum / area) as f32 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_match_runs_of_characters() {
        assert!(matches("Road*", "Road"));
        assert!(matches("Road*", "road.001"));
        assert!(matches("*road*", "MainRoadSurface"));
        assert!(matches("Facade*", "Facade.012"));
        assert!(matches("*.0*2", "Facade.012"));
        assert!(!matches("Facade*", "Window.012"));
        assert!(!matches("Road", "Road.001"));
        assert!(matches("*", ""));
        assert!(!matches("a*b", "ac"));
    }

    #[test]
    fn bindings_come_before_roads_and_the_rest_is_wet_layer() {
        let scene = crate::scene::build(&crate::scene::SceneOptions::default());
        let slot_of = |slots: &[Slot], name: &str| {
            let i = scene.surfaces.iter().position(|s| s.name == name).unwrap();
            slots[i]
        };
        let plain = slots(&scene, &[]);
        assert_eq!(slot_of(&plain, "Road"), Slot::Road);
        assert_eq!(slot_of(&plain, "Kerb"), Slot::WetLayer);
        assert_eq!(slot_of(&plain, "Facade.001"), Slot::WetLayer);
        let bound = slots(
            &scene,
            &[
                Binding {
                    pattern: "Facade*".into(),
                    graph: 0,
                },
                Binding {
                    pattern: "Road".into(),
                    graph: 1,
                },
            ],
        );
        assert_eq!(slot_of(&bound, "Facade.001"), Slot::Bound(0));
        assert_eq!(slot_of(&bound, "Road"), Slot::Bound(1));
        assert_eq!(slot_of(&bound, "Kerb"), Slot::WetLayer);
    }
}
