//! SVG line charts with plotters, for the figures of the examples.

use std::path::Path;

use plotters::prelude::*;

/// One named series of `(x, y)` points.
pub struct Series<'a> {
    /// The legend label.
    pub name: &'a str,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Draw points as well as the line.
    pub markers: bool,
}

impl<'a> Series<'a> {
    /// A line series.
    pub fn line(name: &'a str, points: Vec<(f64, f64)>) -> Self {
        Series {
            name,
            points,
            markers: false,
        }
    }

    /// A series of points only.
    pub fn points(name: &'a str, points: Vec<(f64, f64)>) -> Self {
        Series {
            name,
            points,
            markers: true,
        }
    }
}

/// An optional shaded band `(x, low, high)` drawn under the series (a confidence band).
pub type Band = Vec<(f64, f64, f64)>;

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Writes an SVG line chart of `series` (and an optional band) to `path`.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    band: Option<&Band>,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (x0, x1) = range(xs);
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(
            band.into_iter()
                .flat_map(|b| b.iter().flat_map(|p| [p.1, p.2])),
        );
    let (y0, y1) = range(ys);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()?;
    if let Some(band) = band {
        let mut poly: Vec<(f64, f64)> = band.iter().map(|p| (p.0, p.2)).collect();
        poly.extend(band.iter().rev().map(|p| (p.0, p.1)));
        chart.draw_series(std::iter::once(Polygon::new(
            poly,
            COLORS[0].mix(0.2).filled(),
        )))?;
    }
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        if s.markers {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))?
                .label(s.name)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(s.name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Writes an SVG picture of a game board, `rows x cols` cells in reading order, each cell
/// shaded by its `share` in [0, 1] and labelled with its text (the MCTS root visit counts
/// on the board). `series` names what the shading shows; it is written as the legend.
pub fn board_heatmap(
    path: &Path,
    title: &str,
    series: &str,
    rows: usize,
    cols: usize,
    cells: &[(String, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    assert_eq!(cells.len(), rows * cols, "one entry per cell");
    let cell = 120i32;
    let (w, h) = (cols as i32 * cell + 40, rows as i32 * cell + 110);
    let root = SVGBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    root.draw(&Text::new(
        title.to_string(),
        (20, 12),
        ("sans-serif", 20).into_font(),
    ))?;
    root.draw(&Text::new(
        series.to_string(),
        (20, h - 30),
        ("sans-serif", 16).into_font(),
    ))?;
    let blue = COLORS[0];
    for (i, (label, share)) in cells.iter().enumerate() {
        let (r, c) = ((i / cols) as i32, (i % cols) as i32);
        let (x0, y0) = (20 + c * cell, 50 + r * cell);
        let t = share.clamp(0.0, 1.0);
        let mix = |v: u8| (255.0 - t * (255.0 - v as f64)).round() as u8;
        let fill = RGBColor(mix(blue.0), mix(blue.1), mix(blue.2));
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + cell, y0 + cell)],
            fill.filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + cell, y0 + cell)],
            BLACK.stroke_width(2),
        ))?;
        root.draw(&Text::new(
            label.clone(),
            (x0 + 12, y0 + cell / 2 - 10),
            ("sans-serif", 22).into_font(),
        ))?;
    }
    root.present()?;
    Ok(())
}
