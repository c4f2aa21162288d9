//! The scale experiment's figure (`scale.svg` / `scale.png`): per-request latency against the
//! fleet size, both axes logarithmic, one colour per map and arm, the mean solid and the 99th
//! percentile dashed.

use super::*;
use crate::experiment::scale::{ArmLatency, ScaleMap, ScalePoint};

/// File stem of the figure.
const STEM: &str = "scale";

/// One line of the figure: its label, colour, and (robots, µs) points.
struct Line {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

/// An arm: its label, its colours at constant density and on the fixed grid, its latencies.
type Arm = (
    &'static str,
    RGBColor,
    RGBColor,
    fn(&ScalePoint) -> Option<ArmLatency>,
);

/// The lines: for each map and arm present, the mean and the p99.
fn lines(points: &[ScalePoint]) -> Vec<Line> {
    let arms: [Arm; 2] = [
        ("with transfers", WITH, OFFLINE_WITH, |p| p.with),
        ("without", WITHOUT, OFFLINE_WITHOUT, |p| p.without),
    ];
    let mut out = Vec::new();
    for map in [ScaleMap::Density, ScaleMap::Fixed] {
        for (arm, dense_color, fixed_color, get) in arms {
            let pts: Vec<(f64, ArmLatency)> = points
                .iter()
                .filter(|p| p.map == map)
                .filter_map(|p| Some((p.robots as f64, get(p)?)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let color = if map == ScaleMap::Density {
                dense_color
            } else {
                fixed_color
            };
            for (what, dashed) in [("mean", false), ("p99", true)] {
                out.push(Line {
                    label: format!("{}, {arm}, {what}", map.name()),
                    color,
                    dashed,
                    points: pts
                        .iter()
                        .map(|&(x, a)| (x, if dashed { a.p99_us } else { a.mean_us }.max(1.0)))
                        .collect(),
                });
            }
        }
    }
    out
}

/// Writes `scale.svg` into `dir`; returns its path.
pub fn draw_scale_svg(points: &[ScalePoint], dir: &Path) -> Result<PathBuf, PlotError> {
    if points.is_empty() {
        return Err(PlotError::Empty);
    }
    let _ = font_ready();
    let path = dir.join(format!("{STEM}.svg"));
    svg_figure(&path, SIZE, |root| latency_chart(root, points))?;
    Ok(path)
}

/// Writes `scale.png` into `dir` (needs a font, see the module docs); returns its path.
pub fn draw_scale_png(points: &[ScalePoint], dir: &Path) -> Result<PathBuf, PlotError> {
    if points.is_empty() {
        return Err(PlotError::Empty);
    }
    font_ready()?;
    let path = dir.join(format!("{STEM}.png"));
    png_figure(&path, SIZE, |root| latency_chart(root, points))?;
    Ok(path)
}

/// Latency (µs, log scale) against robots, with a legend drawn by hand as `band_chart` does.
fn latency_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[ScalePoint],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let lines = lines(points);
    let all = || lines.iter().flat_map(|l| l.points.iter().copied());
    let (x0, x1) = all().fold((f64::INFINITY, 0.0_f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 1.0, x0 + 1.0)
    };
    let (y0, y1) = all().fold((f64::INFINITY, 0.0_f64), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let (y0, y1) = if y1 > y0 {
        (y0 / 1.5, y1 * 1.5)
    } else {
        (1.0, 10.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Latency per request against fleet size (3 items per robot)",
            (FAMILY, 22),
        )
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("robots (log)")
        .y_desc("latency per request (µs, log)")
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()
        .map_err(e)?;
    for l in &lines {
        let style = l.color.stroke_width(2);
        if l.dashed {
            let series = DashedLineSeries::new(l.points.iter().copied(), 8, 5, style);
            chart.draw_series(series).map_err(e)?;
        } else {
            chart
                .draw_series(LineSeries::new(l.points.iter().copied(), style))
                .map_err(e)?;
        }
        chart
            .draw_series(
                l.points
                    .iter()
                    .map(|&p| Circle::new(p, 3, l.color.filled())),
            )
            .map_err(e)?;
    }
    legend(root, &chart.plotting_area().get_base_pixel(), &lines).map_err(e)
}

/// The legend, top left inside the plot.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    &(px, py): &(i32, i32),
    lines: &[Line],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = TextStyle::from((FAMILY, 14).into_font()).color(&BLACK);
    for (i, l) in lines.iter().enumerate() {
        let (x, y) = (px + 18, py + 16 + 20 * i as i32);
        let segments: Vec<(i32, i32)> = if l.dashed {
            vec![(x, x + 8), (x + 12, x + 20), (x + 24, x + 30)]
        } else {
            vec![(x, x + 30)]
        };
        for (a, b) in segments {
            root.draw(&PathElement::new(
                vec![(a, y), (b, y)],
                l.color.stroke_width(2),
            ))?;
        }
        root.draw_text(
            &l.label,
            &style.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
            (x + 40, y),
        )?;
    }
    Ok(())
}
