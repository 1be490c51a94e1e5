//! `rainforge weather --plot FILE.png`: the rain rate, wetness and water
//! level over time, with the state's own time marked.

use super::common::{Failure, io_error};
use plotters::prelude::*;
use rainforge_presets::weather::Weather;
use std::path::Path;

/// The plot's size in pixels.
pub const SIZE: (u32, u32) = (960, 480);
/// Samples along the time axis.
const SAMPLES: usize = 961;

/// The colours of the three curves and of the mark of the current time, as
/// RGB: tests find the curves by them.
pub const RATE: (u8, u8, u8) = (31, 88, 200);
pub const WETNESS: (u8, u8, u8) = (230, 120, 20);
pub const WATER_LEVEL: (u8, u8, u8) = (20, 150, 130);
pub const NOW: (u8, u8, u8) = (200, 30, 30);

fn stroke((r, g, b): (u8, u8, u8)) -> ShapeStyle {
    RGBColor(r, g, b).stroke_width(2)
}

/// Draws the weather over [`Weather::plot_span`] and writes it to `path` as
/// PNG, atomically.
pub fn write(w: &Weather, path: &Path) -> Result<(), Failure> {
    let (width, height) = SIZE;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    draw(w, &mut rgb).map_err(|e| Failure::Usage(format!("drawing the weather plot: {e}")))?;
    let img = image::RgbImage::from_raw(width, height, rgb)
        .ok_or_else(|| Failure::Usage("the weather plot's buffer has the wrong size".into()))?;
    crate::fsutil::write_image_atomic(path, img.into(), image::ImageFormat::Png).map_err(
        |e| match e {
            crate::fsutil::ImageWriteError::Io(e) => io_error("cannot write", path, e),
            other => Failure::Usage(format!("cannot write {}: {other}", path.display())),
        },
    )
}

fn draw(w: &Weather, rgb: &mut [u8]) -> Result<(), Box<dyn std::error::Error>> {
    static FONT: std::sync::Once = std::sync::Once::new();
    FONT.call_once(|| {
        // the editor's own font, so the plot needs none installed
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
    let span = w.plot_span();
    let samples = w.over_time(span, SAMPLES);
    let minutes = |t: f64| t / 60.0;
    let peak = samples.iter().map(|s| s.rain_rate_mm_h).fold(0.0, f64::max);
    let rate_top = if peak > 0.0 { peak * 1.1 } else { 1.0 };
    let x_end = minutes(span as f64);

    let root = BitMapBackend::with_buffer(rgb, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let title = match &w.rain_timeline {
        Some(tl) => format!("storm timeline of {} keys", tl.keys.len()),
        None if w.stopped_after.is_some() => {
            format!("{} mm/h until it stops", w.rain_rate)
        }
        None => format!("{} mm/h", w.rain_rate),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .right_y_label_area_size(64)
        .build_cartesian_2d(0.0..x_end, 0.0..rate_top)?
        .set_secondary_coord(0.0..x_end, 0.0..1.05);
    chart
        .configure_mesh()
        .x_desc("time (min)")
        .y_desc("rain rate (mm/h)")
        .label_style(("sans-serif", 15))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("wetness, water level (0-1)")
        .label_style(("sans-serif", 15))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            samples
                .iter()
                .map(|s| (minutes(s.time_s), s.rain_rate_mm_h)),
            stroke(RATE),
        ))?
        .label("rain rate")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(RATE)));
    for (name, c, value) in [
        (
            "wetness",
            WETNESS,
            (|s| s.wetness) as fn(&rainforge_presets::weather::Sample) -> f64,
        ),
        ("water level", WATER_LEVEL, |s| s.water_level),
    ] {
        chart
            .draw_secondary_series(LineSeries::new(
                samples.iter().map(|s| (minutes(s.time_s), value(s))),
                stroke(c),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(c)));
    }
    let now = minutes(w.time as f64);
    chart
        .draw_secondary_series(LineSeries::new([(now, 0.0), (now, 1.05)], stroke(NOW)))?
        .label(format!("t = {:.0} s", w.time))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(NOW)));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
