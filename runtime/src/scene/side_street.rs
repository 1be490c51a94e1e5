//! The side street of `examples/scenes/side_street.glb`: a street that is
//! not the built-in one, for checking a look on a scene that came in
//! through glTF. An asphalt road 7 m wide between kerbs, pavements 3 m
//! wide, facades of 11 to 19 m on both sides with a gap between blocks, an
//! awning over the right pavement, a parked car (paint and glass), two
//! lamps lit at night, and a camera from the driver's seat.
//!
//! `cargo test -p rainforge-runtime side_street` checks the file is what
//! this writes; `RAINFORGE_BLESS=1` writes it again.

use super::{Camera, Light, Meshes, Scene, SurfaceMaterial};
use glam::Vec3;

/// The scene.
pub fn side_street() -> Scene {
    let mut m = Meshes::default();
    let asphalt = SurfaceMaterial::plain("Road asphalt", Vec3::new(0.07, 0.07, 0.075), 0.85);
    let pavement = SurfaceMaterial::plain("Pavement slabs", Vec3::new(0.33, 0.32, 0.3), 0.8);
    let kerb = SurfaceMaterial::plain("Kerb granite", Vec3::new(0.42, 0.42, 0.43), 0.7);
    let plaster = SurfaceMaterial::plain("Facade plaster", Vec3::new(0.55, 0.5, 0.43), 0.9);
    let brick = SurfaceMaterial::plain("Facade brick", Vec3::new(0.32, 0.17, 0.12), 0.85);
    let awning = SurfaceMaterial::plain("Awning canvas", Vec3::new(0.15, 0.3, 0.2), 0.7);
    let paint = SurfaceMaterial {
        metallic: 0.2,
        ..SurfaceMaterial::plain("Car paint", Vec3::new(0.45, 0.05, 0.04), 0.3)
    };
    let glass = SurfaceMaterial::plain("Car glass", Vec3::new(0.03, 0.035, 0.04), 0.05);
    let pole = SurfaceMaterial::plain("Lamp pole", Vec3::new(0.2, 0.2, 0.21), 0.5);
    let head = SurfaceMaterial {
        emissive: [6.0, 5.2, 4.0],
        night_only: true,
        ..SurfaceMaterial::plain("Lamp head", Vec3::new(0.8, 0.8, 0.75), 0.4)
    };
    let length = 90.0;
    m.cuboid(
        Vec3::new(-3.5, -0.2, -5.0),
        Vec3::new(3.5, 0.0, length),
        asphalt,
    );
    for side in [-1.0f32, 1.0] {
        let x = |a: f32, b: f32| (side * a).min(side * b);
        let xx = |a: f32, b: f32| (side * a).max(side * b);
        m.cuboid(
            Vec3::new(x(3.5, 3.7), -0.2, -5.0),
            Vec3::new(xx(3.5, 3.7), 0.14, length),
            kerb.clone(),
        );
        m.cuboid(
            Vec3::new(x(3.7, 6.7), -0.2, -5.0),
            Vec3::new(xx(3.7, 6.7), 0.14, length),
            pavement.clone(),
        );
        // two blocks, a gap between them
        for (z0, z1, height, material) in [
            (-5.0, 38.0, if side < 0.0 { 15.0 } else { 11.0 }, &plaster),
            (44.0, length, if side < 0.0 { 12.0 } else { 19.0 }, &brick),
        ] {
            m.cuboid(
                Vec3::new(x(6.7, 16.0), 0.0, z0),
                Vec3::new(xx(6.7, 16.0), height, z1),
                material.clone(),
            );
        }
        // a lamp on each side, staggered
        let z = if side < 0.0 { 14.0 } else { 30.0 };
        m.cuboid(
            Vec3::new(side * 6.2 - 0.06, 0.14, z - 0.06),
            Vec3::new(side * 6.2 + 0.06, 5.6, z + 0.06),
            pole.clone(),
        );
        m.cuboid(
            Vec3::new(side * 5.7 - 0.25, 5.35, z - 0.2),
            Vec3::new(side * 5.7 + 0.25, 5.6, z + 0.2),
            head.clone(),
        );
    }
    // an awning over the right pavement
    m.cuboid(Vec3::new(4.4, 2.8, 18.0), Vec3::new(6.7, 2.9, 26.0), awning);
    // a parked car by the right kerb: a body and its glass
    m.cuboid(
        Vec3::new(1.6, 0.3, 33.0),
        Vec3::new(3.35, 1.05, 37.4),
        paint,
    );
    m.cuboid(
        Vec3::new(1.75, 1.05, 34.2),
        Vec3::new(3.2, 1.45, 36.4),
        glass,
    );
    let (surfaces, materials) = m.into_surfaces();
    let lamp = |side: f32, z: f32| Light {
        position: Vec3::new(side * 5.7, 5.2, z),
        color: Vec3::new(1.0, 0.85, 0.6) * 45.0,
        range: 28.0,
        spot: None,
        night_only: true,
    };
    Scene {
        surfaces,
        materials,
        lights: vec![lamp(-1.0, 14.0), lamp(1.0, 30.0)],
        cameras: vec![(
            "driver".into(),
            Camera {
                position: Vec3::new(-1.6, 1.3, 0.0),
                target: Vec3::new(-0.6, 1.0, 30.0),
                up: Vec3::Y,
                fov_y: 50.0,
                projection: None,
            },
        )],
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_example_side_street_is_what_this_writes() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../examples/scenes/side_street.glb");
        let bytes = super::super::gltf_export::to_glb(&super::side_street());
        if std::env::var("RAINFORGE_BLESS").is_ok_and(|v| v == "1") {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &bytes).unwrap();
        }
        let on_disk = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            on_disk == bytes,
            "{} is not what side_street() writes",
            path.display()
        );
    }
}
