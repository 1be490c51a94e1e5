//! Rain physics: drop sizes, fall speeds, flux, splashes, tyre spray, glows.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/rain.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("rain.terminal_velocity", "Terminal velocity", Rain, "Fall speed of a raindrop in still air at sea level, Gunn & Kinzer (1949): their table, linear between points.")
            .r("diameter", F, f(1.0), (0.0, 8.0), "Drop diameter, mm.")
            .o("speed", OF, "Fall speed, m/s.").helper().0,
        node("rain.drop_diameter", "Drop diameter", Rain, "Samples a drop diameter from Marshall-Palmer N(D) = N0 exp(-Lambda D), Lambda = 4.1 R^-0.21, truncated to [min, max]. weight flux draws from N(D) v(D): the drops that cross a plane, which is how drops born at the top of a volume must be drawn for the volume to hold N(D).")
            .r("u", F, f(0.5), (0.0, 1.0), "A uniform random number.")
            .sizes()
            .o("diameter", OF, "Diameter, mm.")
            .s("weight", SettingKind::Choice(&["number", "flux"]), Setting::Text("flux".into()), "number: as the drops in a volume; flux: as the drops crossing a plane.")
            .helper().0,
        node("rain.drop_flux", "Drop flux", Rain, "Drops crossing a horizontal m² per second with diameters in [min, max]: the integral of N(D) v(D).")
            .sizes()
            .o("flux", OF, "Drops per m² per s.").helper().0,
        node("rain.drop_density", "Drop density", Rain, "Drops per m³ with diameters in [min, max]: N0 / Lambda (exp(-Lambda min) - exp(-Lambda max)).")
            .sizes()
            .o("density", OF, "Drops per m³.").helper().0,
        node("rain.container", "Rain container", Rain, "The thesis's rain container: a box that follows the camera (width across the view, depth along it from `near`, drops born at `top` and falling to the ground). Points are denser near the camera: the density falls linearly to far_density at the far end, and `scale` (1 / density) grows the drops there so the rain keeps its weight. `area` is the box's top area weighted by that density: spawn rate = drop flux x area keeps the volume at the physical drop density.")
            .i("u", V2, vec2(0.5, 0.5), "Two uniform random numbers (across, along).")
            .r("width", F, f(10.0), (0.1, 200.0), "Width across the view, m.")
            .r("depth", F, f(12.0), (0.1, 400.0), "Depth along the view, m.")
            .r("near", F, f(-1.0), (-50.0, 50.0), "Where the box starts along the view from the camera, m (negative: behind it).")
            .r("top", F, f(6.0), (0.1, 100.0), "Height of the box's top above the road, m.")
            .r("far_density", F, f(0.25), (0.01, 1.0), "Density at the far end relative to the near end.")
            .r("across", F, f(0.0), (-100.0, 100.0), "Offset of the box's middle across the view, m (right positive).")
            .r("density", F, f(1.0), (0.01, 1.0), "Density at the near end, relative to the drop density (a box cut from a larger one starts where that one is thinner).")
            .o("position", OV3, "A point on the box's top, world space.")
            .o("scale", OF, "1 / relative density at that point.")
            .o("area", OF, "Density-weighted top area, m².")
            .helper().only(&[Stage::Spawn, Stage::Initialize]).0,
        node("rain.lod", "Rain level of detail", Rain, "Where rain stops being drawn drop by drop: the distance along the view at which a drop of `diameter` is `pixels` wide at the frame's resolution and field of view, so that it follows the image size and the camera. Gives the rain box that holds only the nearer drops (its depth, ending at start + band, and its far density, so that its drops keep the density the whole box gives them) and a particle's weight, 1 before start, fading to 0 at start + band, where rain.layer takes over. With full rain detail (render --rain-detail full) the start is infinitely far: the box and the weights are as given.")
            .r("near", F, f(-1.0), (-50.0, 50.0), "The whole box's near end along the view, m.")
            .r("depth", F, f(10.0), (0.1, 400.0), "The whole box's depth along the view, m.")
            .r("far_density", F, f(0.25), (0.01, 1.0), "The whole box's density at its far end, relative to its near end.")
            .r("diameter", F, f(1.5), (0.05, 8.0), "The diameter the distance is worked out for, mm.")
            .r("pixels", F, f(1.0), (0.05, 100.0), "How many pixels wide that drop is at the start (larger: fewer particles, more layer).")
            .r("band", F, f(1.0), (0.0, 50.0), "Depth over which the particles fade out and the layer in, m.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "A particle's position, for its weight.")
            .r("width", F, f(8.0), (0.1, 200.0), "The whole box's width across the view, m.")
            .r("top", F, f(6.0), (0.1, 100.0), "The whole box's top, m.")
            .r("min_diameter", F, f(0.5), (0.05, 8.0), "The smallest drop of the box, mm (the slowest, which the wind carries furthest as it falls).")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "A drop's velocity at `position`, for born_inside (zero: inside).")
            .o("start", OF, "Where the layer starts along the view, m.")
            .o("box_depth", OF, "Depth of the whole box's part nearer than start + band, m (at most the whole box's).")
            .o("box_far_density", OF, "That part's far density: the whole box's density where it ends.")
            .o("weight", OF, "The particle's weight: 1 before start, 0 past start + band (smooth between).")
            .o("view_near", OF, "The box of particles: the part of the box nearer than start + band that the view sees (its pyramid, widened upwind by the slowest drop's drift as it falls from the top, raised by a streak and a step); where it starts along the view, m.")
            .o("view_depth", OF, "Its depth along the view, m.")
            .o("view_width", OF, "Its width across the view, m.")
            .o("view_across", OF, "Its middle's offset across the view, m.")
            .o("view_top", OF, "Its top, m: the drops are born there (the whole box's top, or lower where the view sees no higher).")
            .o("view_density", OF, "The whole box's density at its near end (for rain.container's density).")
            .o("view_far_density", OF, "Its density at its far end relative to its near end.")
            .o("born_inside", OF, "1 if a drop at `position` falling at `velocity` (relative to the camera's motion) left the whole box's top inside it, else 0: a drop born lower, on the view box's top, stands for one of the whole box's only then (its lifetime times this), so that both hold the same drops.")
            .o("in_view", OF, "1 if a drop at `position` falling at `velocity` (relative to the camera's motion) comes within a streak and a step of the view's pyramid to start + band before it falls below the pyramid's lowest point, else 0: a drop the view never sees need not be a particle (its lifetime times this). 1 where the view is not known or at full detail.")
            .helper().only(&Stage::EFFECT).0,
        node("rain.splash_fraction", "Splash fraction", Rain, "Fraction of the drops landing that splash, after the thesis (Table 4.4): 0.5 for light rain (2 mm/h and below), 0.33 for moderate (5 mm/h), 0.25 for heavy (10 mm/h and above), interpolated in log R between; 0 without rain. The weather model's splash probability is the same function.")
            .r("rain_rate", F, f(10.0), (0.0, 300.0), "Rain rate, mm/h.")
            .o("fraction", OF, "Splashing fraction, 0 to 1.").helper().0,
        node("rain.extinction", "Extinction", Rain, "Extinction coefficient of the air this frame, 1/m: the rain's drops (large-sphere extinction of the Marshall-Palmer distribution) plus the fog, as the weather model derives it.")
            .o("beta", OF, "Extinction, 1/m.").only(&Stage::EFFECT).0,
        node("spray.water", "Tyre water", Rain, "Water a tyre can throw, Flintsch et al.: M_w = v b WFD rho_w (kg/s), spent on the mechanisms in Flintsch's order: capillary adhesion (the first `capillary` mm of water: fine mist behind the tyre), tread pickup (up to `tread` mm: drops flung up and back), then bow and side waves (the rest: large drops, low and sideways). Thrown water fades in between the onset and full speeds (no measurable spray below about 48 km/h).")
            .r("speed", F, f(25.0), (0.0, 80.0), "Tyre speed, m/s.")
            .r("width", F, f(0.205), (0.05, 0.5), "Tyre width, m.")
            .r("depth", F, f(1.0), (0.0, 100.0), "Water depth under the tyre, mm.")
            .r("capillary", F, f(0.3), (0.0, 5.0), "Water depth capillary adhesion takes, mm.")
            .r("tread", F, f(1.0), (0.0, 10.0), "Water depth up to which tread pickup takes the rest, mm.")
            .r("onset_kmh", F, f(48.0), (0.0, 200.0), "Speed below which nothing is thrown, km/h.")
            .r("full_kmh", F, f(64.0), (0.0, 250.0), "Speed from which all the water is thrown, km/h.")
            .o("available", OF, "M_w: water under the tyre's path, kg/s.")
            .o("mist", OF, "Thrown by capillary adhesion, kg/s.")
            .o("tread_pickup", OF, "Thrown by tread pickup, kg/s.")
            .o("waves", OF, "Thrown by the bow and side waves, kg/s.").helper().0,
        node("light.glow", "Glow", Rain, "Glow of a point light seen through rain, after Sun et al. (2005): light scattered once on its way to the camera, whose share grows with the optical thickness T = beta d (strength T exp(-T)) and whose angular size grows with it; zero in clear air. Gives the halo's size at the light and its mean radiance over it.")
            .i("position", V3, vec3(0.0, 5.0, 0.0), "The light's position.")
            .i("intensity", V3, vec3(10.0, 10.0, 10.0), "Its radiant intensity (linear RGB).")
            .i("direction", V3, vec3(0.0, 0.0, 0.0), "A spot's axis (zero: omni).")
            .r("cone", F, f(-2.0), (-2.0, 1.0), "A spot's cone cosine (-2: omni).")
            .r("beta", F, f(0.0), (0.0, 1.0), "Extinction coefficient, 1/m.")
            .r("spread", F, f(1.0), (0.0, 10.0), "Gain on the halo's angular size.")
            .o("radius", OF, "Halo radius at the light, m.")
            .o("radiance", OV3, "Mean radiance over the halo (linear RGB).")
            .helper().only(&[Stage::Output]).0,
        node("rain.drop_radiance", "Drop radiance", Rain, "Radiance of a raindrop, after Garg & Nayar: a drop refracts a wide view (about 165 degrees) of its surroundings, passing about 94 % of it, so it looks like the mean radiance around it, brighter than the background it covers. Here: 0.94 x (sky light + the irradiance of the lamps and headlights at the drop / pi).")
            .i("position", V3, vec3(0.0, 1.0, 0.0), "The drop's world position.")
            .o("radiance", OV3, "Radiance, linear RGB.").helper().only(&[Stage::Output])
            .preview_note("sky light only: the lamps and headlights shine in the live preview").0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "rain.terminal_velocity" => |a| vec![f(crate::rain::terminal_velocity(a.f(0)))],
        "rain.drop_diameter" => |a| {
            let flux = a.text_setting("weight") != "number";
            vec![f(crate::rain::drop_diameter(
                a.f(0),
                a.f(1),
                a.f(2),
                a.f(3),
                flux,
            ))]
        },
        "rain.drop_flux" => |a| vec![f(crate::rain::drop_flux(a.f(0), a.f(1), a.f(2)))],
        "rain.drop_density" => |a| vec![f(crate::rain::drop_density(a.f(0), a.f(1), a.f(2)))],
        "rain.container" => rain_container,
        "rain.lod" => rain_lod,
        "rain.splash_fraction" => |a| vec![f(crate::rain::splash_fraction(a.f(0)))],
        "rain.extinction" => |a| vec![f(a.surface.effect.extinction)],
        "spray.water" => |a| {
            crate::rain::spray_water(a.f(0), a.f(1), a.f(2), a.f(3), a.f(4), a.f(5), a.f(6))
                .map(f)
                .to_vec()
        },
        "light.glow" => |a| {
            let (r, l) = crate::rain::glow(
                a.v3(0),
                a.v3(1),
                a.v3(2),
                a.f(3),
                a.f(4),
                a.f(5),
                a.surface.effect.camera_position,
            );
            vec![f(r), v3(l)]
        },
        "rain.drop_radiance" => |a| {
            // the sky light alone: the lamps of a frame are the runtime's
            vec![v3(scale3(a.surface.effect.ambient, 0.94))]
        },
        _ => return None,
    };
    Some(e)
}

fn rain_lod(a: &Args) -> Vec<Value> {
    let (near, depth, far, diameter, pixels, band, p) =
        (a.f(0), a.f(1), a.f(2), a.f(3), a.f(4), a.f(5), a.v3(6));
    let (width, top, min_diameter, velocity) = (a.f(7), a.f(8), a.f(9), a.v3(10));
    let e = &a.surface.effect;
    let wind = a.surface.weather.wind;
    let l = crate::rain::lod(
        crate::rain::LodInput {
            near,
            depth,
            far_density: far,
            diameter,
            pixels,
            band,
            width,
            top,
            min_diameter,
            pixel_angle: e.pixel_angle,
            full_detail: e.full_detail,
        },
        std::array::from_fn(|i| p[i] - e.camera_position[i]),
        &crate::rain::LodView {
            position: e.camera_position,
            forward: e.camera_forward,
            right: e.camera_right,
            corners: e.view_corners,
            drift: [
                wind[0] - e.camera_velocity[0],
                wind[1] - e.camera_velocity[2],
            ],
            exposure: e.exposure,
            dt: e.dt,
            velocity: e.camera_velocity,
        },
        velocity,
    );
    [
        l.start,
        l.box_depth,
        l.box_far_density,
        l.weight,
        l.view_near,
        l.view_depth,
        l.view_width,
        l.view_across,
        l.view_top,
        l.view_density,
        l.view_far_density,
        l.born_inside,
        l.in_view,
    ]
    .into_iter()
    .map(f)
    .collect()
}

fn rain_container(a: &Args) -> Vec<Value> {
    let (u, width, depth, near, top, far) = (a.v2(0), a.f(1), a.f(2), a.f(3), a.f(4), a.f(5));
    let (across, near_density) = (a.f(6), clamp(a.f(7), k(0.01), 1.0));
    let p = &a.surface.effect;
    let far = clamp(far, k(0.01), 1.0);
    // density along the view falls linearly from 1 to `far`: sample z by
    // inverting its cumulative distribution
    let z01 = if (1.0 - far).abs() < k(1e-4) {
        u[1]
    } else {
        let b = far - 1.0;
        (-1.0 + (1.0 + 2.0 * b * u[1] * (1.0 + far) * 0.5).max(0.0).sqrt()) / b
    };
    let density = near_density * (1.0 + (far - 1.0) * z01);
    let x = across + (u[0] - 0.5) * width;
    let z = near + z01 * depth;
    let (c, fw, r) = (p.camera_position, p.camera_forward, p.camera_right);
    let position = [
        c[0] + r[0] * x + fw[0] * z,
        top,
        c[2] + r[2] * x + fw[2] * z,
    ];
    vec![
        v3(position),
        f(1.0 / density),
        f(width * depth * (1.0 + far) * 0.5 * near_density),
    ]
}
