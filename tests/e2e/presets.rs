//! Presets, migrations, the weather command, CARLA mapping and bundles, end
//! to end through the CLI; and a corpus of bad presets and bundles, each with
//! its own message, exit code 1, and nothing written.

use crate::cli::{files_in, run};
use rainforge_presets::{Preset, bundle};
use std::path::{Path, PathBuf};

fn root(rel: &str) -> String {
    crate::root().join(rel).display().to_string()
}

/// A small PNG.
fn png(path: &Path, w: u32, h: u32) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    image::RgbaImage::from_fn(w, h, |x, y| {
        image::Rgba([(x * 40) as u8, (y * 40) as u8, 90, 255])
    })
    .save(path)
    .unwrap();
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG whose header claims `w` x `h` pixels (no image data follows).
fn png_header_only(path: &Path, w: u32, h: u32) {
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend(13u32.to_be_bytes());
    bytes.extend(&ihdr);
    bytes.extend(crc32(&ihdr).to_be_bytes());
    for chunk in [&b"IDAT"[..], &b"IEND"[..]] {
        bytes.extend(0u32.to_be_bytes());
        bytes.extend(chunk);
        bytes.extend(crc32(chunk).to_be_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

/// A textured preset in `dir` with its two textures.
pub fn textured_preset(dir: &Path) -> PathBuf {
    let graph = rainforge_graph::Graph::from_ron(
        &std::fs::read_to_string(crate::root().join("tests/data/textured.ron")).unwrap(),
    )
    .unwrap();
    let mut p = Preset::new(
        "textured",
        graph,
        rainforge_presets::Weather::raining(5.0, 600.0),
    );
    p.textures.insert("albedo".into(), "tex/asphalt.png".into());
    p.textures
        .insert("roughness".into(), "tex/rough.png".into());
    p.parameters
        .insert("gain".into(), rainforge_graph::Value::F32(1.5));
    png(&dir.join("tex/asphalt.png"), 8, 8);
    png(&dir.join("tex/rough.png"), 4, 2);
    let path = dir.join("textured.preset.ron");
    std::fs::write(&path, p.to_ron()).unwrap();
    path
}

#[test]
fn presets_list_show_export() {
    let r = run(&["presets", "list"]);
    assert_eq!(r.code, 0);
    let names = rainforge_presets::library::names();
    for n in &names {
        assert!(r.stdout().contains(n), "{n}");
    }
    for n in &names {
        let r = run(&["presets", "show", n]);
        assert_eq!(r.code, 0, "{n}");
        let p = Preset::from_ron(&r.stdout()).unwrap().preset;
        assert_eq!(&p.name, n);
    }
    assert_eq!(run(&["presets", "show", "no-such-preset"]).code, 2);

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("heavy");
    let r = run(&[
        "presets",
        "export",
        "heavy-rain",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let b = bundle::load(&out).unwrap();
    assert_eq!(b.preset.name, "heavy-rain");
    assert!(b.wgsl.contains("fn material"));
    // a second export refuses to overwrite, unless forced
    let r = run(&[
        "presets",
        "export",
        "heavy-rain",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(r.err.contains("already exists"), "{}", r.err);
    let r = run(&[
        "presets",
        "export",
        "cloudburst",
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert_eq!(bundle::load(&out).unwrap().preset.name, "cloudburst");
    assert_eq!(
        files_in(dir.path()).len(),
        1,
        "no temporaries: {:?}",
        files_in(dir.path())
    );
    // missing folders above --out are made (a bundle, a compiled shader)
    let deep = dir.path().join("a/b/bundle");
    let r = run(&[
        "presets",
        "export",
        "wet-asphalt",
        "--out",
        deep.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(bundle::load(&deep).is_ok());
    let wgsl = dir.path().join("x/y/shader.wgsl");
    let r = run(&[
        "compile",
        &root("examples/wet_asphalt.ron"),
        "-o",
        wgsl.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        std::fs::read_to_string(&wgsl)
            .unwrap()
            .contains("fn material")
    );
}

#[test]
fn export_a_textured_preset_file_and_load_it() {
    let dir = tempfile::tempdir().unwrap();
    let preset = textured_preset(dir.path());
    let out = dir.path().join("bundle");
    let r = export(&preset, &out);
    assert_eq!(r.code, 0, "{}", r.err);
    let b = bundle::load(&out).unwrap();
    assert_eq!(b.textures.len(), 2);
    assert!(b.textures["albedo"].ends_with("textures/albedo.png"));
    assert_eq!(b.interface.textures.len(), 2);
    // the parameter value is the compiled default
    let gain = b
        .interface
        .uniforms
        .as_ref()
        .unwrap()
        .fields
        .iter()
        .find(|f| f.name == "gain")
        .unwrap()
        .default;
    assert_eq!(gain, rainforge_graph::Value::F32(1.5));
    let listed: Vec<String> = b.manifest.files.iter().map(|f| f.path.clone()).collect();
    assert_eq!(
        listed,
        [
            "effects/rain.interface.ron",
            "effects/rain.ron",
            "effects/rain.wgsl",
            "interface.ron",
            "preset.ron",
            "shader.wgsl",
            "textures/albedo.png",
            "textures/roughness.png"
        ]
    );
    // validate accepts the bundle folder
    let r = run(&["validate", out.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.err);
    // and a bare graph exports with the default weather
    let out2 = dir.path().join("graph-bundle");
    let r = export(Path::new(&root("examples/puddles.ron")), &out2);
    assert_eq!(r.code, 0, "{}", r.err);
    assert_eq!(bundle::load(&out2).unwrap().preset.name, "puddles");
}

#[test]
fn historical_presets_load_and_upgrade() {
    let mut seen = 0;
    for e in std::fs::read_dir(crate::root().join("presets/history")).unwrap() {
        let path = e.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let loaded = Preset::from_ron(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        if file.starts_with("v4_") {
            // schema 4 -> 5: no field changes; the instance still reads its
            // parent's graph, and saves as schema 5 without a copy of it
            assert_eq!(loaded.migrations.len(), 1, "{:?}", loaded.migrations);
            assert!(
                loaded.migrations[0].starts_with("schema 4 -> 5"),
                "{:?}",
                loaded.migrations
            );
            assert_eq!(loaded.preset.parent.as_deref(), Some("puddles"));
            assert_eq!(
                loaded.preset.graph,
                rainforge_presets::library::base_graph("puddles").unwrap()
            );
            let now = rainforge_presets::library::get("heavy-rain").unwrap();
            assert_eq!(loaded.preset.weather, now.weather);
            let saved = loaded.preset.to_ron();
            assert!(
                saved.contains("schema_version: 5") && !saved.contains("nodes:"),
                "{saved}"
            );
            let r = run(&["validate", path.to_str().unwrap()]);
            assert_eq!(r.code, 0, "{}", r.err);
            assert!(r.err.contains("upgraded: schema 4 -> 5"), "{}", r.err);
            seen += 1;
            continue;
        }
        if file.starts_with("v3_") {
            // schema 3 -> 4: a preset on a built-in base graph becomes an
            // instance of it, saved without a copy of the graph
            assert_eq!(loaded.migrations.len(), 2, "{:?}", loaded.migrations);
            assert!(
                loaded.migrations[0].starts_with("schema 3 -> 4")
                    && loaded.migrations[1].starts_with("schema 4 -> 5"),
                "{:?}",
                loaded.migrations
            );
            assert_eq!(loaded.preset.parent.as_deref(), Some("puddles"));
            let saved = loaded.preset.to_ron();
            assert!(
                !saved.contains("nodes:") && saved.len() < text.len() / 3,
                "{saved}"
            );
            let again = Preset::from_ron(&saved).unwrap();
            assert!(
                again.migrations.is_empty() && again.notes.is_empty(),
                "{:?}",
                again.notes
            );
            assert_eq!(
                again.preset.graph, loaded.preset.graph,
                "the parent's graph, read again"
            );
            assert_eq!(again.preset, loaded.preset);
            let r = run(&["validate", path.to_str().unwrap()]);
            assert_eq!(r.code, 0, "{}", r.err);
            assert!(r.err.contains("upgraded: schema 3 -> 4"), "{}", r.err);
            seen += 1;
            continue;
        }
        assert_eq!(loaded.migrations.len(), 4, "{}", path.display());
        assert!(
            loaded.migrations[0].starts_with("schema 1 -> 2")
                && loaded.migrations[1].starts_with("schema 2 -> 3")
                && loaded.migrations[2].starts_with("schema 3 -> 4")
                && loaded.migrations[3].starts_with("schema 4 -> 5"),
            "{:?}",
            loaded.migrations
        );
        // schema 2 had no effects; the upgrade brings the rain
        assert_eq!(loaded.preset.effects.len(), 1);
        assert_eq!(loaded.preset.effects[0].effect, "rain");
        assert_eq!(
            loaded.preset.schema_version,
            rainforge_presets::preset::SCHEMA_VERSION
        );
        assert!(loaded.preset.weather.rain_rate > 0.0);
        assert!(loaded.preset.weather.time > 0.0);
        // save -> load is lossless, and stays the current version
        let saved = loaded.preset.to_ron();
        let again = Preset::from_ron(&saved).unwrap();
        assert!(again.migrations.is_empty() && again.notes.is_empty());
        assert_eq!(again.preset, loaded.preset);
        // the CLI reports the upgrade
        let r = run(&["validate", path.to_str().unwrap()]);
        assert_eq!(r.code, 0, "{}", r.err);
        assert!(r.err.contains("upgraded: schema 1 -> 2"), "{}", r.err);
        seen += 1;
    }
    assert!(seen >= 4);
    let v1 = Preset::from_ron(
        &std::fs::read_to_string(crate::root().join("presets/history/v1_moderate_rain.ron"))
            .unwrap(),
    )
    .unwrap();
    assert_eq!(v1.preset.weather.rain_rate, 5.0);
    assert_eq!(v1.preset.weather.time, 1200.0);
    assert_eq!(v1.preset.weather.wind.speed, 4.5);
    assert_eq!(v1.preset.seed, 42);
}

#[test]
fn weather_follows_a_storm_timeline_given_on_the_command_line_or_in_a_preset() {
    let at = |args: &[&str]| {
        let mut all = vec!["weather", "--json"];
        all.extend_from_slice(args);
        let r = run(&all);
        assert_eq!(r.code, 0, "{}", r.err);
        let v: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
        v["derived"].clone()
    };
    let storm = "0:0.5,600:50,1200:0";
    let d = at(&["--rain-timeline", storm, "--at", "300"]);
    assert!(
        (d["rain_rate_mm_h"].as_f64().unwrap() - 25.25).abs() < 1e-4,
        "{d}"
    );
    assert_eq!(d["raining"], true);
    let d = at(&["--rain-timeline", storm, "--at", "1500"]);
    assert_eq!(
        (d["raining"].clone(), d["stopped_after_s"].as_f64()),
        (false.into(), Some(1200.0))
    );
    assert!(d["wetness"]["value"].as_f64().unwrap() > 0.99, "{d}");
    let d = at(&["--rain-timeline", &format!("step:{storm}"), "--at", "599"]);
    assert_eq!(d["rain_rate_mm_h"].as_f64(), Some(0.5));
    // CARLA takes one WeatherParameters per time
    let carla_at = |t: &str| {
        let r = run(&[
            "weather",
            "--rain-timeline",
            "0:0,600:10,1200:0",
            "--at",
            t,
            "--to-carla",
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        let c: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
        (
            c["precipitation"].as_f64().unwrap(),
            c["wetness"].as_f64().unwrap(),
        )
    };
    let (p300, p600, p1500) = (carla_at("300"), carla_at("600"), carla_at("1500"));
    // 5 and 10 mm/h are CARLA's 60 and 80
    assert!(
        (p300.0 - 60.0).abs() < 1e-3 && (p600.0 - 80.0).abs() < 1e-3,
        "{p300:?} {p600:?}"
    );
    assert!(
        p1500.0 == 0.0 && p1500.1 > 90.0,
        "{p1500:?}: stopped, the road still wet"
    );
    // the text report says where on the timeline it is
    let r = run(&["weather", "--rain-timeline", storm, "--at", "1500"]);
    assert!(
        r.stdout()
            .contains("the rain stopped 300 s ago, on a storm timeline of 3 keys"),
        "{}",
        r.stdout()
    );

    // bad keys: exit 1 naming the key
    for (keys, want) in [
        ("0:5,600:2,300:3", "key 3 (300 s, 3 mm/h): before key 2"),
        (
            "0:5,600:2,600:3",
            "key 3 (600 s, 3 mm/h): the same time as key 2",
        ),
        (
            "0:5,60:-1",
            "key 2 (60 s, -1 mm/h): the rate is outside 0..=200",
        ),
        (
            "0:5,60:250",
            "key 2 (60 s, 250 mm/h): the rate is outside 0..=200",
        ),
        ("", "has no key"),
    ] {
        let r = run(&["weather", "--rain-timeline", keys]);
        assert_eq!(r.code, 1, "{keys}: {}", r.err);
        assert!(r.err.contains(want), "{keys}: {}", r.err);
    }
    let r = run(&["weather", "--rain-timeline", "0:5;60:2"]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(r.err.contains("key 1"), "{}", r.err);
    let r = run(&["weather", "--rain-timeline", storm, "--rain-rate", "5"]);
    assert_eq!(r.code, 2, "{}", r.err);

    // a preset holds one; it loads, saves and loads the same
    let path = crate::root().join("examples/presets/storm.ron");
    let loaded = Preset::from_ron_in(
        &std::fs::read_to_string(&path).unwrap(),
        Some(&crate::root().join("examples/presets")),
    )
    .unwrap();
    assert!(loaded.migrations.is_empty(), "{:?}", loaded.migrations);
    let tl = loaded
        .preset
        .weather
        .rain_timeline
        .clone()
        .expect("a timeline");
    assert_eq!(tl.keys.len(), 4);
    let again = Preset::from_ron(&loaded.preset.to_ron()).unwrap().preset;
    assert_eq!(again.weather, loaded.preset.weather);
    let d = at(&["--preset", path.to_str().unwrap(), "--at", "750"]);
    assert_eq!(d["rain_rate_mm_h"].as_f64(), Some(50.0));
    // a rate on the command line replaces the storm
    let d = at(&["--preset", path.to_str().unwrap(), "--rain-rate", "2"]);
    assert_eq!(d["rain_rate_mm_h"].as_f64(), Some(2.0));
    // and the preset may not give both
    let saved = loaded.preset.to_ron();
    assert!(saved.contains("rain_rate: 0.0,"), "{saved}");
    let both = saved.replace("rain_rate: 0.0,", "rain_rate: 3.0,");
    let e = Preset::from_ron(&both).unwrap_err().to_string();
    assert!(e.contains("both give the rain"), "{e}");
}

/// `weather --plot` draws the storm: the mark of the time sits where
/// `--at` puts it, and the rate's curve is highest between the keys of its
/// peak (600 to 900 s), with wetness and water level beside it.
#[test]
fn weather_plot_draws_the_storm_where_its_keys_are() {
    use rainforge::cli::plot;
    let dir = tempfile::tempdir().unwrap();
    let storm = "0:0.5,600:50,900:50,1200:0";
    let draw = |at: &str| {
        let path = dir.path().join(format!("at_{at}.png"));
        let r = run(&[
            "weather",
            "--rain-timeline",
            storm,
            "--at",
            at,
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), plot::SIZE);
        img
    };
    // the columns and rows of the pixels of one colour
    let pixels = |img: &image::RgbImage, (r, g, b): (u8, u8, u8)| -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0 == [r, g, b])
            .map(|(x, y, _)| (x, y))
            .collect()
    };
    let mark = |img: &image::RgbImage| {
        // the legend's sample of the mark is short: the line is the column
        // with the most of its pixels
        let mut count = std::collections::BTreeMap::new();
        for (x, _) in pixels(img, plot::NOW) {
            *count.entry(x).or_insert(0) += 1;
        }
        let (&x, &n) = count
            .iter()
            .max_by_key(|(_, n)| **n)
            .expect("the mark of the time");
        assert!(n > 200, "the mark spans the plot ({n} pixels)");
        x
    };
    let (a, b) = (draw("600"), draw("900"));
    let (x600, x900) = (mark(&a), mark(&b));
    assert!(
        x900 > x600 + 30,
        "the mark moves with --at: {x600} -> {x900}"
    );
    // the legend's samples sit in the right third, above the curves
    let plot_width = plot::SIZE.0 * 2 / 3;
    let rate: Vec<(u32, u32)> = pixels(&a, plot::RATE)
        .into_iter()
        .filter(|p| p.0 < plot_width)
        .collect();
    let top = rate.iter().map(|p| p.1).min().expect("the rate's curve");
    let at_top: Vec<u32> = rate
        .iter()
        .filter(|p| p.1 <= top + 1)
        .map(|p| p.0)
        .collect();
    for x in &at_top {
        assert!(
            (x600 - 2..=x900 + 2).contains(x),
            "the rate peaks at column {x}, outside {x600}..{x900}"
        );
    }
    assert!(at_top.len() > 20, "{at_top:?}");
    for c in [plot::WETNESS, plot::WATER_LEVEL] {
        assert!(pixels(&a, c).len() > 300, "{c:?}");
    }
}

/// CARLA -> rainforge -> CARLA gives every field back within float
/// precision, read from files as CARLA's Python API writes them (every
/// field of `WeatherParameters`); the fields rainforge does not model ride
/// along in `weather.carla`.
#[test]
fn carla_weather_survives_a_round_trip() {
    // `default` is CARLA's Default preset: -1 in its knobs, "the map's own
    // value", comes back as -1
    for name in ["hard_rain_sunset", "mid_rain_night", "default"] {
        let path = crate::root().join(format!("tests/data/carla/{name}.json"));
        let given: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let r = run(&[
            "weather",
            "--from-carla",
            path.to_str().unwrap(),
            "--to-carla",
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        assert!(r.err.contains("kept in weather.carla"), "{}", r.err);
        let back: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
        let fields = given.as_object().unwrap();
        assert_eq!(fields.len(), 14, "every field of WeatherParameters");
        assert_eq!(back.as_object().unwrap().len(), 14, "{back}");
        for (k, v) in fields {
            let (a, b) = (v.as_f64().unwrap(), back[k].as_f64().unwrap_or(f64::NAN));
            assert!(
                (a - b).abs() <= 1e-4 * a.abs().max(1.0),
                "{name}: {k} {a} came back as {b}"
            );
        }
        if name == "default" {
            assert!(
                r.err.contains("CARLA cloudiness = -1 is outside 0 to 100")
                    && r.err.contains("wind_intensity = -1"),
                "{}",
                r.err
            );
        }
        // the weather holds them
        let r = run(&["weather", "--from-carla", path.to_str().unwrap(), "--json"]);
        let v: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
        assert_eq!(
            v["weather"]["carla"]["fog_distance"], given["fog_distance"],
            "{}",
            v["weather"]
        );
    }
}

#[test]
fn weather_command_text_json_and_carla() {
    let r = run(&["weather", "--rain-rate", "10", "--time", "900"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let text = r.stdout();
    for needle in [
        "mm/h",
        "visibility",
        "g/m^3",
        "1/(m^2 s)",
        "drop-size histogram",
        "wetness",
    ] {
        assert!(text.contains(needle), "{needle} missing:\n{text}");
    }
    let r = run(&["weather", "--intensity", "heavy", "--time", "900", "--json"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let v: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
    assert_eq!(v["weather"]["rain_rate"], 10.0);
    assert!(v["derived"]["visibility_m"]["value"].as_f64().unwrap() > 1000.0);
    assert_eq!(v["derived"]["size_histogram"].as_array().unwrap().len(), 6);
    // the rain-control model, not a hand-set number: longer rain is wetter
    let wet = |t: &str| {
        let r = run(&["weather", "--rain-rate", "5", "--time", t, "--json"]);
        let v: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
        (
            v["derived"]["wetness"]["value"].as_f64().unwrap(),
            v["derived"]["water_level"]["value"].as_f64().unwrap(),
        )
    };
    let (a, b) = (wet("60"), wet("1800"));
    assert!(a.0 < b.0 && a.1 <= b.1, "{a:?} {b:?}");

    let dir = tempfile::tempdir().unwrap();
    let carla = dir.path().join("carla.json");
    std::fs::write(
        &carla,
        r#"{"cloudiness": 90, "precipitation": 60, "precipitation_deposits": 40, "wetness": 70, "wind_intensity": 50,
            "sun_azimuth_angle": 45, "sun_altitude_angle": 20, "fog_density": 10, "fog_distance": 5}"#,
    )
    .unwrap();
    let r = run(&["weather", "--from-carla", carla.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let v: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
    assert_eq!(v["weather"]["rain_rate"], 5.0);
    assert_eq!(v["derived"]["wetness"]["overridden"], true);
    assert!((v["derived"]["water_level"]["value"].as_f64().unwrap() - 0.4).abs() < 1e-6);
    assert!(
        r.err
            .contains("fog_distance = 5 has no counterpart: kept in weather.carla"),
        "kept fields are reported: {}",
        r.err
    );
    let r = run(&[
        "weather",
        "--from-carla",
        carla.to_str().unwrap(),
        "--to-carla",
    ]);
    let back: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
    assert!((back["precipitation"].as_f64().unwrap() - 60.0).abs() < 1e-3);
    assert!((back["wetness"].as_f64().unwrap() - 70.0).abs() < 1e-3);
    assert!((back["precipitation_deposits"].as_f64().unwrap() - 40.0).abs() < 1e-3);

    // export couples what CARLA keeps apart: wetness follows the rain
    let r = run(&["weather", "--preset", "heavy-rain", "--to-carla"]);
    let c: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
    assert!(
        c["wetness"].as_f64().unwrap() > 90.0
            && c["precipitation_deposits"].as_f64().unwrap() > 50.0,
        "{c}"
    );
    let r = run(&["weather", "--preset", "dry-asphalt", "--to-carla"]);
    let c: serde_json::Value = serde_json::from_str(&r.stdout()).unwrap();
    assert_eq!(c["wetness"], 0.0);

    assert_eq!(run(&["weather", "--rain-rate", "500"]).code, 1);
    assert_eq!(run(&["weather", "--rain-rate", "NaN"]).code, 1);
    assert_eq!(run(&["weather", "--intensity", "biblical"]).code, 2);
    std::fs::write(&carla, "{\"precipitation\": ").unwrap();
    let r = run(&["weather", "--from-carla", carla.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.err.contains("carla.json:1:"), "{}", r.err);
}

/// Writes `text` as a preset file and tries to export it: exit 1, the
/// message, and no output folder.
fn refuse_preset(name: &str, text: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    png(&dir.path().join("tex/asphalt.png"), 4, 4);
    let path = dir.path().join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("out");
    let before = files_in(dir.path());
    let r = export(&path, &out);
    assert_eq!(r.code, 1, "{name}: {}", r.err);
    assert!(
        r.err.contains(needle),
        "{name}: {needle:?} not in {}",
        r.err
    );
    assert!(
        r.err.contains(&format!("{name}.ron")),
        "{name}: the message names the file: {}",
        r.err
    );
    assert!(
        !r.err.contains("in `Graph`"),
        "{name}: a broken preset is reported as a preset: {}",
        r.err
    );
    assert_eq!(
        files_in(dir.path()),
        before,
        "{name}: something was written"
    );
}

#[test]
fn bad_presets_are_refused_with_their_own_message() {
    let good = rainforge_presets::library::get("shallow-puddles")
        .unwrap()
        .to_ron();
    let truncated = &good[..good.len() / 2];
    refuse_preset("truncated", truncated, "truncated.ron:");
    refuse_preset(
        "wrong_version",
        &good.replace("schema_version: 5", "schema_version: 9"),
        "schema version 9 is not supported",
    );
    // a pin only of what the weather model lets be pinned, named
    assert!(good.contains("fog_extinction: 0.0,"));
    refuse_preset(
        "unknown_pin",
        &good.replace(
            "fog_extinction: 0.0,",
            "fog_extinction: 0.0,\n        overrides: (drop_count: Some(5.0)),",
        ),
        "`drop_count` in `Overrides`, expected one of `wetness`, `water_level`, `visibility_m`, `streak_density_m3`, `ripple_rate_m2_s`, `splash_probability`, or `film_depth_mm`",
    );
    refuse_preset(
        "unknown_field",
        &good.replace("    seed: 1,", "    seed: 1,\n    colour: 3,"),
        "colour",
    );
    refuse_preset(
        "nan_values",
        &good.replace("rain_rate: 5.0", "rain_rate: NaN"),
        "weather.rain_rate is not a finite number",
    );
    refuse_preset(
        "out_of_range",
        &good.replace("rain_rate: 5.0", "rain_rate: 250.0"),
        "outside 0..=200",
    );

    let dir = tempfile::tempdir().unwrap();
    let textured = std::fs::read_to_string(textured_preset(dir.path())).unwrap();
    refuse_preset(
        "path_traversal",
        &textured.replace("tex/asphalt.png", "../../etc/passwd"),
        "must be a relative path inside the preset's folder",
    );
    refuse_preset(
        "absolute_path",
        &textured.replace("tex/asphalt.png", "/etc/passwd"),
        "must be a relative path",
    );
    refuse_preset("missing_texture", &textured, "rough.png: missing");
    refuse_preset(
        "unbound_texture",
        &textured.replace("        \"roughness\": \"tex/rough.png\",\n", ""),
        "samples texture \"roughness\" but the preset gives no file",
    );
}

#[test]
fn bad_textures_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let preset = textured_preset(dir.path());
    png_header_only(&dir.path().join("tex/rough.png"), 100_000, 100_000);
    let out = dir.path().join("out");
    let r = export(&preset, &out);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("100000x100000"), "{}", r.err);
    assert!(!out.exists());
    std::fs::write(dir.path().join("tex/rough.png"), b"GIF89a not a png").unwrap();
    let r = export(&preset, &out);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("not a PNG"), "{}", r.err);
    assert!(!out.exists());
}

/// `rainforge export FILE --out OUT`.
fn export(file: &Path, out: &Path) -> crate::cli::Run {
    run(&[
        "export",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

/// Corrupts a good bundle with `f`; loading must refuse with `needle`.
fn refuse_bundle(name: &str, needle: &str, f: impl FnOnce(&Path)) {
    let dir = tempfile::tempdir().unwrap();
    let preset = textured_preset(dir.path());
    let out = dir.path().join("b");
    assert_eq!(export(&preset, &out).code, 0);
    f(&out);
    let before = files_in(&out);
    let r = run(&["validate", out.to_str().unwrap()]);
    assert_eq!(r.code, 1, "{name}: {}", r.err);
    assert!(
        r.err.contains(needle),
        "{name}: {needle:?} not in {}",
        r.err
    );
    assert!(
        !r.err.contains("could not be written or read"),
        "{name}: {}",
        r.err
    );
    assert_eq!(files_in(&out), before, "{name}: loading wrote something");
    assert!(bundle::load(&out).is_err(), "{name}");
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} lacks {from:?}", path.display());
    std::fs::write(path, text.replace(from, to)).unwrap();
}

/// Rewrites a file and its manifest entry, so only the content is wrong.
fn rewrite_listed(dir: &Path, rel: &str, bytes: &[u8]) {
    use sha2::Digest as _;
    let old = std::fs::read(dir.join(rel)).unwrap();
    std::fs::write(dir.join(rel), bytes).unwrap();
    let hex = |b: &[u8]| {
        sha2::Sha256::digest(b)
            .iter()
            .map(|x| format!("{x:02x}"))
            .collect::<String>()
    };
    let manifest = dir.join("manifest.ron");
    edit(&manifest, &hex(&old), &hex(bytes));
    edit(
        &manifest,
        &format!("size: {},", old.len()),
        &format!("size: {},", bytes.len()),
    );
}

#[test]
fn bad_bundles_are_refused_with_their_own_message() {
    refuse_bundle("truncated manifest", "manifest.ron", |b| {
        let p = b.join("manifest.ron");
        let t = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, &t[..t.len() / 3]).unwrap();
    });
    refuse_bundle("wrong version", "bundle version 7 is not supported", |b| {
        edit(
            &b.join("manifest.ron"),
            "bundle_version: 1",
            "bundle_version: 7",
        )
    });
    refuse_bundle("unknown field", "colour", |b| {
        edit(
            &b.join("manifest.ron"),
            "bundle_version: 1,",
            "bundle_version: 1,\n    colour: 3,",
        )
    });
    refuse_bundle(
        "path traversal",
        "is not a relative path inside the bundle",
        |b| {
            edit(
                &b.join("manifest.ron"),
                "path: \"shader.wgsl\"",
                "path: \"../shader.wgsl\"",
            )
        },
    );
    refuse_bundle(
        "absolute path",
        "is not a relative path inside the bundle",
        |b| {
            edit(
                &b.join("manifest.ron"),
                "path: \"shader.wgsl\"",
                "path: \"/etc/passwd\"",
            )
        },
    );
    refuse_bundle("missing texture", "albedo.png: missing", |b| {
        std::fs::remove_file(b.join("textures/albedo.png")).unwrap()
    });
    refuse_bundle("hash mismatch", "does not match its SHA-256", |b| {
        let p = b.join("shader.wgsl");
        let mut t = std::fs::read(&p).unwrap();
        let last = t.len() - 2;
        t[last] ^= 1;
        std::fs::write(&p, t).unwrap();
    });
    refuse_bundle("size mismatch", "the manifest says", |b| {
        let p = b.join("shader.wgsl");
        let mut t = std::fs::read(&p).unwrap();
        t.push(b'\n');
        std::fs::write(&p, t).unwrap();
    });
    refuse_bundle(
        "huge dimensions",
        "each side must be 1 to 8192 pixels",
        |b| {
            let tmp = b.join("../huge.png");
            png_header_only(&tmp, 9000, 16);
            let bytes = std::fs::read(&tmp).unwrap();
            rewrite_listed(b, "textures/albedo.png", &bytes);
        },
    );
    refuse_bundle(
        "NaN values",
        "weather.rain_rate is not a finite number",
        |b| {
            let text = std::fs::read_to_string(b.join("preset.ron"))
                .unwrap()
                .replace("rain_rate: 5.0", "rain_rate: NaN");
            rewrite_listed(b, "preset.ron", text.as_bytes());
        },
    );
    refuse_bundle("invalid shader", "invalid shader", |b| {
        let text = std::fs::read_to_string(b.join("shader.wgsl"))
            .unwrap()
            .replace("fn material(", "fn material(x: f32, ");
        rewrite_listed(b, "shader.wgsl", text.as_bytes());
    });
    // a damaged byte in the manifest is damaged content (exit 1, naming
    // the file), not a disk that cannot be read
    refuse_bundle("damaged manifest", "manifest.ron: not UTF-8 text", |b| {
        let p = b.join("manifest.ron");
        let mut t = std::fs::read(&p).unwrap();
        t[10] = 0xff;
        std::fs::write(&p, t).unwrap();
    });
    refuse_bundle("link", "link", |b| {
        let target = b.join("../outside.wgsl");
        std::fs::copy(b.join("shader.wgsl"), &target).unwrap();
        std::fs::remove_file(b.join("shader.wgsl")).unwrap();
        std::os::unix::fs::symlink(&target, b.join("shader.wgsl")).unwrap();
    });
}

#[test]
fn built_in_presets_are_instances_of_three_base_graphs() {
    let mut parents = std::collections::BTreeSet::new();
    for name in rainforge_presets::library::names() {
        let path = crate::root().join(format!("presets/library/{name}.ron"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(!text.contains("nodes:"), "{name}: no copy of the graph");
        let p = Preset::from_ron(&text).unwrap().preset;
        let parent = p.parent.clone().expect("an instance");
        assert_eq!(
            p.graph,
            rainforge_presets::library::base_graph(&parent).unwrap(),
            "{name}"
        );
        parents.insert(parent);
    }
    assert_eq!(
        parents.into_iter().collect::<Vec<_>>(),
        ["dry_asphalt", "puddles", "wet_asphalt"]
    );
    // `presets show` prints the instance as saved
    let r = run(&["presets", "show", "deep-puddles"]);
    assert_eq!(r.code, 0);
    assert!(
        r.stdout().contains("parent: Some(\"puddles\")"),
        "{}",
        r.stdout()
    );
}

#[test]
fn bad_parents_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let instance = |parent: &str| {
        let mut p = rainforge_presets::library::get("light-rain").unwrap();
        p.parent = Some(parent.into());
        p.to_ron()
    };
    let write = |name: &str, parent: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, instance(parent)).unwrap();
        path
    };
    let unknown = write("unknown.ron", "granite");
    let r = run(&["validate", unknown.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(
        r.err
            .contains("parent: \"granite\" is no built-in base graph"),
        "{}",
        r.err
    );
    let missing = write("missing.ron", "nowhere.ron");
    let r = run(&["validate", missing.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.err.contains("nowhere.ron"), "{}", r.err);
    write("x.ron", "y.ron");
    let y = write("y.ron", "x.ron");
    let r = run(&["validate", y.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("in a loop") && r.err.contains("x.ron -> y.ron"),
        "{}",
        r.err
    );
    // an override of a parameter the parent does not have
    let mut p = rainforge_presets::library::get("light-rain").unwrap();
    p.parameters
        .insert("gloss".into(), rainforge_graph::Value::F32(0.5));
    let path = dir.path().join("gloss.ron");
    std::fs::write(&path, p.to_ron()).unwrap();
    let r = run(&["validate", path.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.err.contains("parameters.gloss"), "{}", r.err);
}
