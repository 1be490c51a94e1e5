//! Files that change on disk: `render --watch` renders again into the same
//! folder after each change, and a broken file keeps the last frames.

use std::path::Path;
use std::time::{Duration, Instant};

/// The weather's rain rate a frame's JSON records (none before one).
fn rain_rate(out: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(out.join("frame_0000.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["weather"]["rain_rate"].as_f64()
}

fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn render_watch_renders_again_for_each_change_and_keeps_the_last_good_frames() {
    let _ = crate::render::gpu();
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("mine.ron");
    let original =
        std::fs::read_to_string(crate::root().join("presets/library/wet-asphalt.ron")).unwrap();
    assert!(original.contains("        rain_rate: 5.0,"));
    std::fs::write(&preset, &original).unwrap();
    let out = dir.path().join("out");
    let (p, o) = (preset.clone(), out.clone());
    let watcher = std::thread::spawn(move || {
        crate::cli::run(&[
            "render",
            p.to_str().unwrap(),
            "--size",
            "32x18",
            "--no-effects",
            "--out",
            o.to_str().unwrap(),
            "--watch",
            "--watch-renders",
            "3",
        ])
    });
    wait_for("the first render", || rain_rate(&out) == Some(5.0));
    let png = std::fs::read(out.join("frame_0000.png")).unwrap();
    // a change renders again
    std::fs::write(
        &preset,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 9.0,"),
    )
    .unwrap();
    wait_for("the render after the first change", || {
        rain_rate(&out) == Some(9.0)
    });
    // a broken file keeps the frames it rendered last
    std::fs::write(
        &preset,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 9.0,,,"),
    )
    .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    assert_eq!(rain_rate(&out), Some(9.0));
    assert!(out.join("frame_0000.png").is_file());
    // and the next good one renders again
    std::fs::write(
        &preset,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 12.0,"),
    )
    .unwrap();
    let r = watcher.join().unwrap();
    assert_eq!(r.code, 0, "{}", r.err);
    assert_eq!(rain_rate(&out), Some(12.0));
    assert!(
        r.err.contains("render 1:") && r.err.contains("render 3:"),
        "{}",
        r.err
    );
    assert!(
        r.err.contains("after a change to") && r.err.contains("mine.ron"),
        "{}",
        r.err
    );
    // the broken file's error names it and its line
    assert!(r.err.contains("mine.ron:9:"), "{}", r.err);
    assert!(
        r.err.contains("what the last render wrote stays"),
        "{}",
        r.err
    );
    assert_ne!(
        std::fs::read(out.join("frame_0000.png")).unwrap(),
        png,
        "a wetter road"
    );
}

#[test]
fn render_watch_of_a_built_in_preset_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = crate::cli::run(&[
        "render",
        "heavy-rain",
        "--out",
        dir.path().to_str().unwrap(),
        "--watch",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.err.contains("built-in"), "{}", r.err);
}

#[test]
fn bake_watch_bakes_again_when_the_graph_changes() {
    let _ = crate::render::gpu();
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("a.ron");
    let original =
        std::fs::read_to_string(crate::root().join("examples/fields/asphalt.ron")).unwrap();
    let from = r#""scale": F32(96.0), "gain": F32(0.55)"#;
    assert!(original.contains(from));
    std::fs::write(&graph, &original).unwrap();
    let out = dir.path().join("out");
    let (g, o) = (graph.clone(), out.clone());
    let watcher = std::thread::spawn(move || {
        crate::cli::run(&[
            "bake",
            g.to_str().unwrap(),
            "--size",
            "16",
            "--out",
            o.to_str().unwrap(),
            "--watch",
            "--watch-bakes",
            "2",
        ])
    });
    let hash = || -> Option<String> {
        let text = std::fs::read_to_string(out.join("bake.json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        v["graph_hash"].as_str().map(String::from)
    };
    wait_for("the first bake", || hash().is_some());
    let first = hash().unwrap();
    let height = std::fs::read(out.join("height.png")).unwrap();
    std::fs::write(
        &graph,
        original.replace(from, r#""scale": F32(40.0), "gain": F32(0.55)"#),
    )
    .unwrap();
    let r = watcher.join().unwrap();
    assert_eq!(r.code, 0, "{}", r.err);
    assert_ne!(hash().unwrap(), first);
    assert_ne!(
        std::fs::read(out.join("height.png")).unwrap(),
        height,
        "another height field"
    );
    assert!(
        r.err.contains("bake 2:") && r.err.contains("a.ron"),
        "{}",
        r.err
    );
}
