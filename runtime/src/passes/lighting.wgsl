// ---- rainforge runtime: deferred lighting ------------------------------------
@group(1) @binding(0) var g_albedo: texture_2d<f32>;
@group(1) @binding(1) var g_normal: texture_2d<f32>;
@group(1) @binding(2) var g_emission: texture_2d<f32>;
@group(1) @binding(3) var g_water: texture_2d<f32>;
@group(1) @binding(4) var g_depth: texture_depth_2d;
@group(1) @binding(5) var reflection: texture_2d<f32>;
@group(1) @binding(6) var linear_clamp: sampler;

// The sun's shadow map (frame group bindings 8, 9): the depth along the
// sunlight of the first surface, over a square around the camera.
struct SunMap {
    view_proj: mat4x4<f32>,
    params: vec4<f32>, // x: texels on a side, y: 1 once drawn, z: depth range m
    dir: vec4<f32>,    // xyz: the sunlight's direction (unit, down)
}
@group(0) @binding(8) var<uniform> sun_map: SunMap;
@group(0) @binding(9) var sun_depth: texture_2d<f32>;

// How much of the sun reaches `p` (normal `n`): 1 lit .. 0 in shadow, the
// four texels around it weighed as a bilinear filter weighs them; lit
// outside the map. Lifted off its surface along the normal by a texel.
fn sun_light(p: vec3<f32>, n: vec3<f32>) -> f32 {
    let texel = 2.0 * 96.0 / max(sun_map.params.x, 1.0);
    let c = sun_map.view_proj * vec4<f32>(p + n * 1.5 * texel, 1.0);
    let uv = vec2<f32>(c.x * 0.5 + 0.5, 0.5 - c.y * 0.5);
    let size = sun_map.params.x;
    let inside = sun_map.params.y > 0.5 && all(uv >= vec2<f32>(0.0)) && all(uv < vec2<f32>(1.0)) && c.z <= 1.0;
    let at = uv * size - 0.5;
    let base = vec2<i32>(floor(at));
    let f = fract(at);
    let bias = 0.02 / max(sun_map.params.z, 1.0);
    let nmax = i32(size) - 1;
    var lit = 0.0;
    for (var k = 0; k < 4; k++) {
        let o = vec2<i32>(k & 1, k >> 1u);
        let t = clamp(base + o, vec2<i32>(0), vec2<i32>(nmax));
        let d = textureLoad(sun_depth, t, 0).x;
        let w = mix(1.0 - f.x, f.x, f32(o.x)) * mix(1.0 - f.y, f.y, f32(o.y));
        lit += select(0.0, w, c.z <= d + bias);
    }
    return select(1.0, lit, inside);
}

// Planar reflection, blurred along the screen's vertical in proportion to
// roughness and more so at grazing angles: glossy wet roads stretch the
// reflections of lamps and headlights towards the viewer.
fn planar_reflection(uv: vec2<f32>, pixel: vec2<f32>, offset: vec2<f32>, roughness: f32, nv: f32) -> vec3<f32> {
    // interleaved gradient noise: each pixel shifts its taps, so a small
    // bright source blurs into a continuous streak rather than a row of dots
    let jitter = fract(52.9829189 * fract(dot(pixel, vec2<f32>(0.06711056, 0.00583715))));
    let spread = min(roughness * roughness * lighting.params.z / max(nv, 0.2), 0.25);
    var sum = vec3<f32>(0.0);
    var wsum = 0.0;
    // as many taps as the blur is texels long (up to seven): a still
    // puddle's mirror needs one. The taps' t spans 7/3 of the spread (2.34:
    // rounded up, so that neighbouring taps lie at most a texel apart)
    let texels = 2.34 * spread * f32(textureDimensions(reflection).y);
    let n = clamp(i32(ceil(texels)), 1, 7);
    let stratum = 7.0 / (3.0 * f32(n));
    for (var i = 0; i < n; i++) {
        let t = (f32(i) + jitter) * stratum - 7.0 / 6.0;
        let w = exp(-3.0 * t * t);
        // the streak reaches further down the screen (towards the viewer)
        let side = (f32((i + 1) & 1) - 0.5) * 0.04 * spread;
        let suv = clamp(uv + offset + vec2<f32>(side, (t + 0.35) * spread), vec2<f32>(0.0), vec2<f32>(1.0));
        sum += textureSampleLevel(reflection, linear_clamp, suv, 0.0).rgb * w;
        wsum += w;
    }
    return sum / wsum;
}

// Linear radiance, and the tone-mapped image (the output target is sRGB:
// the store encodes). Tone mapping here saves a full-screen pass.
struct Lit {
    @location(0) hdr: vec4<f32>,
    @location(1) ldr: vec4<f32>,
}

fn lit(col: vec3<f32>) -> Lit {
    return Lit(vec4<f32>(col, 1.0), vec4<f32>(aces(col * lighting.sky.y), 1.0));
}

@fragment
fn fs_lighting(s: Screen) -> Lit {
    return lit(radiance(s));
}

// The lit radiance at the fragment: the surface there, or the sky.
fn radiance(s: Screen) -> vec3<f32> {
    let px = vec2<i32>(s.position.xy);
    let depth = textureLoad(g_depth, px, 0);
    let near = view_ray(s.uv, 0.0);
    let far_p = view_ray(s.uv, 1.0);
    let ray = normalize(far_p - near);
    // nothing was drawn where the depth is 1: the sky (one return: see
    // `sky_radiance`)
    var col: vec3<f32>;
    if depth >= 1.0 {
        col = sky_with_fog(ray);
    } else {
        col = shade_surface(s, px, depth);
    }
    return col;
}

// The linear radiance alone, for a frame tone mapped after its effects.
@fragment
fn fs_lighting_radiance(s: Screen) -> @location(0) vec4<f32> {
    return vec4<f32>(radiance(s), 1.0);
}

// The lit radiance of the surface the G-buffer holds at `px`.
fn shade_surface(s: Screen, px: vec2<i32>, depth: f32) -> vec3<f32> {
    let p = view_ray(s.uv, depth);
    let water = textureLoad(g_water, px, 0);
    let a = textureLoad(g_albedo, px, 0);
    let nr = textureLoad(g_normal, px, 0);
    let em = textureLoad(g_emission, px, 0);
    let albedo = a.rgb;
    let metallic = a.a;
    let roughness = clamp(nr.a, 0.02, 1.0);
    let n = normalize(nr.xyz * 2.0 - 1.0);
    let cam = frame.camera_time.xyz;
    let v = normalize(cam - p);

    // standing water reflects as water (f0 0.02); its normal and roughness,
    // with the ripples and waves the material gave it, are the G-buffer's
    let puddle = saturate(water.x * 25.0);
    let f0 = mix(mix(vec3<f32>(0.04), albedo, metallic), vec3<f32>(0.02), puddle);
    let nv = max(dot(n, v), 1e-3);
    let diffuse_color = albedo * (1.0 - metallic);

    var col = vec3<f32>(0.0);
    // sun
    let l = normalize(lighting.sun_dir.xyz);
    let sun_rad = lighting.sun_color.rgb * lighting.sun_dir.w * (1.0 - 0.85 * lighting.sky.x) * PI;
    col += brdf(n, v, l, nv, roughness, f0, diffuse_color) * sun_rad * sun_light(p, n);
    // lamps and headlights
    // a loop of a fixed count (one bounded by the uniform count makes
    // llvmpipe compile the shader again at every draw, keeping the code);
    // the lights past the count are skipped by a uniform branch, so that a
    // frame pays for the lights it has only
    let count = u32(lighting.params.x);
    for (var i = 0u; i < MAX_LIGHTS; i++) {
        if i < count {
            let li = light_at(i, p);
            if li.w > 0.0 {
                col += brdf(n, v, li.xyz, nv, roughness, f0, diffuse_color) * lighting.lights_color[i].rgb * li.w;
            }
        }
    }
    // ambient: sky light, and the mirrored scene where the road reflects
    // standing water reflects as water does (Fresnel at n = 1.33; Schlick's
    // fit is 14 % low at 60 degrees)
    let fr = mix(f_schlick_rough(f0, nv, roughness), vec3<f32>(fresnel_dielectric(nv, 1.33)), puddle);
    col += diffuse_color * (1.0 - fr) * sky_ambient(n);
    var env: vec3<f32>;
    // the flat surfaces facing up near the road's plane (the road, the
    // pavements and kerbs' tops): the mirrored scene, displaced by the normal
    let mirror_y = lighting.fog_color.w;
    if lighting.params.y > 0.5 && abs(p.y - mirror_y) < 0.4 && n.y > 0.8 {
        let offset = n.xz * vec2<f32>(0.08, -0.08);
        env = planar_reflection(s.uv, s.position.xy, offset, roughness, nv);
    } else {
        env = sky_with_fog(reflect(-v, n));
    }
    // rough surfaces see a blurred, dimmer environment
    let spec_occlusion = mix(1.0, 0.35, roughness);
    col += env * fr * spec_occlusion;
    col += em.rgb;
    col = fog(col, length(p - cam));
    return col;
}
