//! What a wheel stands on: the scene's upward-facing triangles indexed on
//! a grid over x and z, so a point finds the surface under it (its index,
//! its uv, normal and height there) without a walk over every triangle.
//! The water under a wheel is that surface's graph evaluated there.

use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// The surface under a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index into [`Scene::surfaces`].
    pub surface: usize,
    pub uv: [f32; 2],
    pub normal: Vec3,
    /// The surface's height at the point.
    pub height: f32,
}

/// Triangles facing up (normal y above this) are ground a wheel can stand
/// on.
const UPWARD: f32 = 0.5;
/// Most cells the grid holds (it coarsens its cells to stay under).
const MAX_CELLS: usize = 1 << 20;

/// The upward-facing triangles of a scene, by grid cell.
pub struct Ground {
    origin: Vec2,
    cell: f32,
    size: (usize, usize),
    /// Per cell: (surface, first index of the triangle).
    cells: Vec<Vec<(u32, u32)>>,
    /// Per surface: its corners (position, uv) a triangle, copied out.
    corners: Vec<Vec<[(Vec3, Vec2); 3]>>,
}

impl Ground {
    pub fn new(scene: &Scene) -> Ground {
        let mut corners: Vec<Vec<[(Vec3, Vec2); 3]>> = Vec::new();
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for s in &scene.surfaces {
            let mut kept = Vec::new();
            for t in s.triangles() {
                let p = t.map(|v| Vec3::from(v.position));
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                if n.y <= UPWARD {
                    continue;
                }
                for q in p {
                    lo = lo.min(Vec2::new(q.x, q.z));
                    hi = hi.max(Vec2::new(q.x, q.z));
                }
                kept.push([0, 1, 2].map(|k| (p[k], Vec2::from(t[k].uv))));
            }
            corners.push(kept);
        }
        let mut ground = Ground {
            origin: lo,
            cell: 2.0,
            size: (0, 0),
            cells: Vec::new(),
            corners,
        };
        if !(lo.x <= hi.x) {
            return ground;
        }
        let extent = hi - lo;
        while ((extent.x / ground.cell) as usize + 1) * ((extent.y / ground.cell) as usize + 1)
            > MAX_CELLS
        {
            ground.cell *= 2.0;
        }
        ground.size = (
            (extent.x / ground.cell) as usize + 1,
            (extent.y / ground.cell) as usize + 1,
        );
        ground.cells = vec![Vec::new(); ground.size.0 * ground.size.1];
        for (si, tris) in ground.corners.iter().enumerate() {
            for (ti, t) in tris.iter().enumerate() {
                let (a, b) = t.iter().fold(
                    (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                    |(a, b), (p, _)| (a.min(Vec2::new(p.x, p.z)), b.max(Vec2::new(p.x, p.z))),
                );
                let (x0, z0) = ground.cell_of(a);
                let (x1, z1) = ground.cell_of(b);
                for z in z0..=z1 {
                    for x in x0..=x1 {
                        ground.cells[z * ground.size.0 + x].push((si as u32, ti as u32));
                    }
                }
            }
        }
        ground
    }

    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let c = ((p - self.origin) / self.cell).max(Vec2::ZERO);
        (
            (c.x as usize).min(self.size.0.saturating_sub(1)),
            (c.y as usize).min(self.size.1.saturating_sub(1)),
        )
    }

    /// The highest upward-facing surface under `p` no higher than `p.y +
    /// reach` (a wheel's contact stands on it, not under a bridge over
    /// it); none where there is none.
    pub fn under(&self, p: Vec3, reach: f32) -> Option<Hit> {
        if self.cells.is_empty() {
            return None;
        }
        let q = Vec2::new(p.x, p.z);
        let rel = q - self.origin;
        if rel.x < 0.0
            || rel.y < 0.0
            || rel.x > self.size.0 as f32 * self.cell
            || rel.y > self.size.1 as f32 * self.cell
        {
            return None;
        }
        let (x, z) = self.cell_of(q);
        let mut best: Option<Hit> = None;
        for &(s, t) in &self.cells[z * self.size.0 + x] {
            let [(a, ua), (b, ub), (c, uc)] = self.corners[s as usize][t as usize];
            // barycentric weights of q in the triangle's xz projection
            let (a2, b2, c2) = (
                Vec2::new(a.x, a.z),
                Vec2::new(b.x, b.z),
                Vec2::new(c.x, c.z),
            );
            let d = (b2 - a2).perp_dot(c2 - a2);
            if d.abs() < 1e-12 {
                continue;
            }
            let wb = (q - a2).perp_dot(c2 - a2) / d;
            let wc = (b2 - a2).perp_dot(q - a2) / d;
            let wa = 1.0 - wb - wc;
            if wa < -1e-5 || wb < -1e-5 || wc < -1e-5 {
                continue;
            }
            let height = wa * a.y + wb * b.y + wc * c.y;
            if height > p.y + reach || best.is_some_and(|h| h.height >= height) {
                continue;
            }
            best = Some(Hit {
                surface: s as usize,
                uv: (ua * wa + ub * wb + uc * wc).to_array(),
                normal: (b - a).cross(c - a).normalize_or(Vec3::Y),
                height,
            });
        }
        best
    }
}

/// The water under a wheel, from the graph of the surface it stands on:
/// the road's material where a road surface (or nothing but the ground
/// plane) is under it, the wet layer or a bound graph elsewhere, each
/// evaluated at the surface's uv with its own material's factors.
pub(crate) struct WheelWater {
    ground: Ground,
    /// Per surface: how it is drawn, and its material's factors.
    slots: Vec<crate::scene::binding::Slot>,
    assets: Vec<rainforge_graph::eval::AssetSurface>,
    /// The wet layer's probe, then each bound graph's.
    probes: Vec<Option<std::sync::Arc<crate::material::WaterProbe>>>,
}

impl WheelWater {
    pub(crate) fn new(
        scene: &Scene,
        slots: &[crate::scene::binding::Slot],
        probes: Vec<Option<std::sync::Arc<crate::material::WaterProbe>>>,
    ) -> WheelWater {
        let assets = scene
            .surfaces
            .iter()
            .map(|s| {
                let m = scene.materials.get(s.material);
                rainforge_graph::eval::AssetSurface {
                    base_color: m.map_or([1.0; 3], |m| {
                        [m.base_color[0], m.base_color[1], m.base_color[2]]
                    }),
                    roughness: m.map_or(1.0, |m| m.roughness),
                    metallic: m.map_or(0.0, |m| m.metallic),
                    normal: [0.0, 0.0, 1.0],
                    emission: m.map_or([0.0; 3], |m| m.emissive),
                }
            })
            .collect();
        WheelWater {
            ground: Ground::new(scene),
            slots: slots.to_vec(),
            assets,
            probes,
        }
    }

    /// The standing water (0 to 1 of the frame's puddle depth) under a
    /// wheel touching `at`; `road`: the road material's probe.
    pub(crate) fn puddle(
        &self,
        f: &crate::frame::FrameState,
        road: Option<&crate::material::WaterProbe>,
        at: Vec3,
    ) -> f32 {
        use crate::scene::binding::Slot;
        let Some(hit) = self.ground.under(at, 0.3) else {
            return road.map_or(0.0, |p| p.depth(&f.surface_at(at)));
        };
        let probe = match self.slots.get(hit.surface) {
            Some(Slot::Road) | None => road,
            Some(Slot::WetLayer) => self.probes.first().and_then(|p| p.as_deref()),
            Some(Slot::Bound(i)) => self.probes.get(1 + i).and_then(|p| p.as_deref()),
        };
        let Some(probe) = probe else {
            return 0.0;
        };
        let mut point = f.surface_at(Vec3::new(at.x, hit.height, at.z));
        point.uv = hit.uv;
        point.normal = hit.normal.to_array();
        point.asset = self.assets[hit.surface];
        probe.depth(&point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Meshes, SurfaceMaterial};

    #[test]
    fn a_point_finds_the_top_it_stands_on_with_its_uv() {
        let mut m = Meshes::default();
        // a road, and a raised slab over part of it
        m.cuboid(
            Vec3::new(-5.0, -0.1, 0.0),
            Vec3::new(5.0, 0.0, 50.0),
            SurfaceMaterial::plain("Road", Vec3::ONE, 0.5),
        );
        m.cuboid(
            Vec3::new(0.0, 0.0, 10.0),
            Vec3::new(5.0, 0.3, 20.0),
            SurfaceMaterial::plain("Slab", Vec3::ONE, 0.5),
        );
        let (surfaces, materials) = m.into_surfaces();
        let scene = Scene {
            surfaces,
            materials,
            ..Default::default()
        };
        let g = Ground::new(&scene);
        let road = g.under(Vec3::new(-2.0, 0.0, 15.0), 0.5).unwrap();
        assert_eq!(road.surface, 0);
        assert!(road.height.abs() < 1e-5 && road.normal.y > 0.99);
        // the cuboid's top maps u, v to x, z in metres
        assert!(
            (road.uv[0] - -2.0).abs() < 1e-4 && (road.uv[1] - 15.0).abs() < 1e-4,
            "{road:?}"
        );
        let slab = g.under(Vec3::new(2.0, 0.3, 15.0), 0.5).unwrap();
        assert_eq!(slab.surface, 1);
        assert!((slab.height - 0.3).abs() < 1e-5);
        // within a reach that does not take the slab: the road
        assert_eq!(
            g.under(Vec3::new(2.0, -0.1, 15.0), 0.3).map(|h| h.surface),
            Some(0)
        );
        assert!(g.under(Vec3::new(20.0, 0.0, 15.0), 0.5).is_none());
    }
}
