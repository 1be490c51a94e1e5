//! Levels of detail: a surface's triangles made coarser by vertex
//! clustering (Rossignac and Borrel): the vertices that fall in one cell of
//! a grid, and face the same way, become one; triangles with two corners
//! in one cell vanish. A level is drawn where its cell is smaller than a
//! pixel (or a texel of the rain map), so the picture keeps its shape while
//! far meshes cost a fraction of their triangles.
//!
//! A cell's vertex is its member farthest from the surface's centre, so a
//! mesh keeps its outline (a box keeps its corners: its faces still meet).
//!
//! A level's error is how far it moved the surface: the farthest any
//! vertex lies off the plane of the vertex it became (0 on a flat face),
//! and a tenth of the cell for what moves along the surface (shading and
//! uvs, not the outline). A pass draws the coarsest level whose error
//! covers at most a pixel where the surface is.

use crate::scene::RoadVertex;
use glam::Vec3;
use std::collections::HashMap;

/// A coarser copy of a surface and the size of the cells that made it.
#[derive(Debug, Clone)]
pub struct Level {
    /// Metres: a cell's edge.
    pub cell: f32,
    /// Metres: how far the level moved the surface (see the module).
    pub error: f32,
    pub vertices: Vec<RoadVertex>,
    pub indices: Vec<u32>,
}

/// The surface's triangles with every vertex of a cell of `cell` metres
/// (facing within about 30 degrees of one another) merged, and the error
/// (metres).
pub fn cluster(
    vertices: &[RoadVertex],
    indices: &[u32],
    cell: f32,
) -> (Vec<RoadVertex>, Vec<u32>, f32) {
    let (lo, hi) = crate::scene::bounds_of(vertices);
    let centre = (lo + hi) * 0.5;
    // cell of each vertex: its grid cell and its normal, quantized
    let key = |v: &RoadVertex| {
        let p = (Vec3::from(v.position) - lo) / cell;
        let n = Vec3::from(v.normal) * 2.0;
        (
            [p.x as i32, p.y as i32, p.z as i32],
            [n.x.round() as i8, n.y.round() as i8, n.z.round() as i8],
        )
    };
    let mut cells: HashMap<([i32; 3], [i8; 3]), u32> = HashMap::new();
    let mut out: Vec<RoadVertex> = Vec::new();
    let mut reach: Vec<f32> = Vec::new();
    let remap: Vec<u32> = vertices
        .iter()
        .map(|v| {
            let far = Vec3::from(v.position).distance_squared(centre);
            match cells.get(&key(v)) {
                Some(&i) => {
                    if far > reach[i as usize] {
                        out[i as usize] = *v;
                        reach[i as usize] = far;
                    }
                    i
                }
                None => {
                    let i = out.len() as u32;
                    cells.insert(key(v), i);
                    out.push(*v);
                    reach.push(far);
                    i
                }
            }
        })
        .collect();
    // how far each vertex lies off the plane of the vertex it became
    let off_plane = vertices
        .iter()
        .zip(&remap)
        .map(|(v, &i)| {
            let r = &out[i as usize];
            (Vec3::from(v.position) - Vec3::from(r.position))
                .dot(Vec3::from(r.normal))
                .abs()
        })
        .fold(0.0f32, f32::max);
    let error = off_plane.max(0.1 * cell);
    let mut kept = Vec::with_capacity(indices.len() / 2);
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| remap[i as usize]);
        if a == b || b == c || a == c {
            continue;
        }
        // a triangle turned over by the merge is left out
        let (pa, pb, pc) = (
            Vec3::from(out[a as usize].position),
            Vec3::from(out[b as usize].position),
            Vec3::from(out[c as usize].position),
        );
        let face = (pb - pa).cross(pc - pa);
        let n = Vec3::from(out[a as usize].normal);
        if face.dot(n) <= 0.0 {
            continue;
        }
        kept.extend([a, b, c]);
    }
    // the vertices no triangle uses are dropped
    let mut used = vec![u32::MAX; out.len()];
    let mut vertices_kept = Vec::new();
    for i in kept.iter_mut() {
        if used[*i as usize] == u32::MAX {
            used[*i as usize] = vertices_kept.len() as u32;
            vertices_kept.push(out[*i as usize]);
        }
        *i = used[*i as usize];
    }
    (vertices_kept, kept, error)
}

/// The coarser levels of a surface: cells of 1/64, 1/16, 1/4 and 1/2 of
/// its bounding box's diagonal, each kept where it halves the triangles of
/// the level before it. Surfaces of fewer than 64 triangles have none.
pub fn levels(vertices: &[RoadVertex], indices: &[u32]) -> Vec<Level> {
    let mut out: Vec<Level> = Vec::new();
    if indices.len() / 3 < 64 {
        return out;
    }
    let (lo, hi) = crate::scene::bounds_of(vertices);
    let diagonal = (hi - lo).length();
    if !(diagonal > 0.0) {
        return out;
    }
    let mut triangles = indices.len() / 3;
    for part in [64.0, 16.0, 4.0, 2.0] {
        let cell = diagonal / part;
        let (v, i, error) = cluster(vertices, indices, cell);
        if i.is_empty() || i.len() / 3 > triangles / 2 {
            continue;
        }
        triangles = i.len() / 3;
        out.push(Level {
            cell,
            error,
            vertices: v,
            indices: i,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Meshes, SurfaceMaterial};

    fn boxed(n: usize) -> crate::scene::Surface {
        let mut m = Meshes::default();
        m.subdivided_box(
            Vec3::new(10.0, 0.0, 40.0),
            Vec3::new(2.0, 6.0, 3.0),
            n,
            SurfaceMaterial::plain("b", Vec3::ONE, 0.5),
        );
        m.into_surfaces().0.remove(0)
    }

    #[test]
    fn a_subdivided_box_clusters_to_a_box_of_the_same_bounds_facing_out() {
        let s = boxed(13);
        assert_eq!(s.triangle_count(), 12 * 13 * 13);
        let levels = levels(&s.vertices, &s.indices);
        assert!(levels.len() >= 2, "{} levels", levels.len());
        let coarse = levels.last().unwrap();
        assert!(
            coarse.indices.len() / 3 <= 12 * 16,
            "{} triangles",
            coarse.indices.len() / 3
        );
        for l in &levels {
            let lod = crate::scene::Surface {
                name: "b".into(),
                material: 0,
                vertices: l.vertices.clone(),
                indices: l.indices.clone(),
            };
            // the outline stays: the corners are kept
            let (a, b) = (s.bounds(), lod.bounds());
            assert!(
                a.0.distance(b.0) < 1e-5 && a.1.distance(b.1) < 1e-5,
                "{a:?} {b:?}"
            );
            // every triangle still faces out of the box
            let centre = (a.0 + a.1) * 0.5;
            for [p, q, r] in lod.triangles() {
                let (p, q, r) = (
                    Vec3::from(p.position),
                    Vec3::from(q.position),
                    Vec3::from(r.position),
                );
                let face = (q - p).cross(r - p);
                assert!(face.dot((p + q + r) / 3.0 - centre) > 0.0);
            }
            // a box's faces are flat: the error is along them only
            assert!((l.error - 0.1 * l.cell).abs() < 1e-4, "{l:?}");
            // and the faces cover the box: their area is the box's
            let area: f32 = lod
                .triangles()
                .map(|[p, q, r]| {
                    let (p, q, r) = (
                        Vec3::from(p.position),
                        Vec3::from(q.position),
                        Vec3::from(r.position),
                    );
                    (q - p).cross(r - p).length() / 2.0
                })
                .sum();
            let whole = 2.0 * (2.0 * 6.0 + 2.0 * 3.0 + 6.0 * 3.0);
            assert!(
                (area - whole).abs() < 0.02 * whole,
                "cell {}: {area} of {whole}",
                l.cell
            );
        }
    }

    #[test]
    fn a_curved_surface_counts_how_far_a_level_moves_it() {
        // a bump: a grid whose height rises to 1 m in the middle
        let n = 32;
        let mut vertices = Vec::new();
        for a in 0..=n {
            for b in 0..=n {
                let (x, z) = (a as f32 / n as f32 * 10.0, b as f32 / n as f32 * 10.0);
                let y = (-((x - 5.0).powi(2) + (z - 5.0).powi(2)) / 4.0).exp();
                vertices.push(RoadVertex {
                    position: [x, y, z],
                    normal: [0.0, 1.0, 0.0],
                    uv: [x, z],
                    tangent: [1.0, 0.0, 0.0, 1.0],
                });
            }
        }
        let mut indices = Vec::new();
        let g = |a: u32, b: u32| a * (n + 1) + b;
        for a in 0..n {
            for b in 0..n {
                indices.extend([
                    g(a, b),
                    g(a, b + 1),
                    g(a + 1, b + 1),
                    g(a, b),
                    g(a + 1, b + 1),
                    g(a + 1, b),
                ]);
            }
        }
        let levels = levels(&vertices, &indices);
        assert!(!levels.is_empty());
        // coarser levels move the bump further, and the coarsest by most
        // of its metre
        for w in levels.windows(2) {
            assert!(
                w[1].error >= w[0].error,
                "{} then {}",
                w[0].error,
                w[1].error
            );
        }
        let last = levels.last().unwrap();
        assert!(last.error > 0.3 && last.error <= 1.0, "{}", last.error);
    }

    #[test]
    fn small_surfaces_have_no_levels() {
        let s = boxed(2);
        assert!(levels(&s.vertices, &s.indices).is_empty());
    }
}
