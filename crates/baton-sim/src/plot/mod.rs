//! Figures of the Fig. 6 experiment, drawn with `plotters`: `fig6` (mean cost against items,
//! ±1 standard deviation shaded, with and without transfers, the lower bound dashed — the paper's
//! Fig. 6) and `transfers` (mean hand-overs per run against items, ±1 standard deviation); when
//! the offline arms ran, also `offline` (every arm's mean cost and the lower bound) and `ratios`
//! (the paired cost ratios between arms, ±the 95% interval). The scale experiment's `scale`
//! figure (latency against fleet size) is drawn by [`draw_scale_svg`] and [`draw_scale_png`].
//!
//! Fonts are loaded at run time, not through fontconfig (CI has no development headers): the
//! first DejaVu Sans found in [`FONT_PATHS`] (or the file named by `BATON_FONT`) is registered
//! with plotters' `ab_glyph` renderer under the family `sans-serif`. SVG text only names that
//! family, so [`draw_svgs`] works without any font file (label sizes are then estimated);
//! rasterising a PNG needs the glyphs, so [`draw_pngs`] fails with [`PlotError::NoFont`] saying
//! where it looked.

use crate::experiment::SizeSummary;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Where DejaVu Sans is looked for, in order, after `$BATON_FONT`.
pub const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
    "/opt/homebrew/share/fonts/DejaVuSans.ttf",
    "/Library/Fonts/DejaVuSans.ttf",
];

/// The family every text is drawn in.
const FAMILY: &str = "sans-serif";

/// Figure size in pixels (SVG user units).
const SIZE: (u32, u32) = (900, 600);

/// Why a figure was not written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No usable font file, so no PNG.
    #[error(
        "no font to draw PNG text with: looked for DejaVu Sans at {searched} (install \
         fonts-dejavu-core, or set BATON_FONT to a .ttf file); the SVG figures do not need it"
    )]
    NoFont {
        /// The paths tried, comma-separated.
        searched: String,
    },
    /// Nothing to draw.
    #[error("no experiment sizes to plot")]
    Empty,
    /// plotters failed while drawing.
    #[error("cannot draw `{path}`: {reason}")]
    Draw {
        /// The figure.
        path: PathBuf,
        /// plotters' message.
        reason: String,
    },
    /// The file could not be written.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The figure.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// Registers the first font found (once per process); true when one is registered.
fn font_ready() -> Result<(), PlotError> {
    static FOUND: OnceLock<bool> = OnceLock::new();
    let found = *FOUND.get_or_init(|| {
        candidates().iter().any(|p| {
            let Ok(bytes) = std::fs::read(p) else {
                return false;
            };
            // plotters keeps fonts for the life of the process: one leak, once.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok()
        })
    });
    if found {
        Ok(())
    } else {
        let searched: Vec<String> = candidates()
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        Err(PlotError::NoFont {
            searched: searched.join(", "),
        })
    }
}

fn candidates() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::env::var_os("BATON_FONT")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    v.extend(FONT_PATHS.iter().map(PathBuf::from));
    v
}

/// Writes `fig6.svg` and `transfers.svg` (and, with offline arms, `offline.svg` and
/// `ratios.svg`) into `dir`; returns their paths.
pub fn draw_svgs(summaries: &[SizeSummary], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if summaries.is_empty() {
        return Err(PlotError::Empty);
    }
    // Real metrics when a font is there; estimates otherwise (the text is the viewer's to draw).
    let _ = font_ready();
    let mut written = Vec::new();
    for name in figures(summaries) {
        let path = dir.join(format!("{name}.svg"));
        svg_figure(&path, SIZE, |root| chart(name)(root, summaries))?;
        written.push(path);
    }
    Ok(written)
}

/// Writes the PNG figures of [`draw_svgs`] into `dir`; returns their paths.
pub fn draw_pngs(summaries: &[SizeSummary], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if summaries.is_empty() {
        return Err(PlotError::Empty);
    }
    font_ready()?;
    let mut written = Vec::new();
    for name in figures(summaries) {
        let path = dir.join(format!("{name}.png"));
        png_figure(&path, SIZE, |root| chart(name)(root, summaries))?;
        written.push(path);
    }
    Ok(written)
}

/// Draws one SVG figure of `size` with `draw` (text measured by [`Estimated`] when no font is
/// there) and writes it to `path`.
fn svg_figure(
    path: &Path,
    size: (u32, u32),
    draw: impl for<'b> FnOnce(&DrawingArea<Estimated<SVGBackend<'b>>, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    let mut text = String::new();
    {
        let root = Estimated(SVGBackend::with_string(&mut text, size)).into_drawing_area();
        draw(&root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|reason| PlotError::Draw {
                path: path.to_path_buf(),
                reason,
            })?;
    }
    std::fs::write(path, text).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Draws one PNG figure of `size` with `draw` into `path`. The file is written when the
/// backend presents: a missing directory fails there.
fn png_figure(
    path: &Path,
    size: (u32, u32),
    draw: impl for<'b> FnOnce(&DrawingArea<BitMapBackend<'b>, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    draw(&root).map_err(|reason| PlotError::Draw {
        path: path.to_path_buf(),
        reason,
    })?;
    root.present().map_err(|e| PlotError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// The figures, by file stem: the offline ones only when some size has offline arms.
fn figures(summaries: &[SizeSummary]) -> Vec<&'static str> {
    let mut names = vec!["fig6", "transfers"];
    if summaries.iter().any(|s| s.offline.is_some()) {
        names.extend(["offline", "ratios"]);
    }
    names
}

type Chart<DB> = fn(&DrawingArea<DB, Shift>, &[SizeSummary]) -> Result<(), String>;

fn chart<DB: DrawingBackend>(name: &str) -> Chart<DB> {
    match name {
        "fig6" => cost_chart::<DB>,
        "offline" => offline::cost_chart::<DB>,
        "ratios" => offline::ratio_chart::<DB>,
        _ => transfers_chart::<DB>,
    }
}

/// One curve: x, mean, standard deviation.
struct Curve {
    label: &'static str,
    color: RGBColor,
    points: Vec<(f64, f64, f64)>,
}

const WITH: RGBColor = RGBColor(31, 119, 180);
const WITHOUT: RGBColor = RGBColor(214, 39, 40);
const OFFLINE_WITH: RGBColor = RGBColor(44, 160, 44);
const OFFLINE_WITHOUT: RGBColor = RGBColor(255, 127, 14);
const IMPROVED_WITHOUT: RGBColor = RGBColor(148, 103, 189);
const ONLINE_VS_IMPROVED: RGBColor = RGBColor(23, 190, 207);

fn cost_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &[SizeSummary],
) -> Result<(), String> {
    let curves = [
        Curve {
            label: "with transfers",
            color: WITH,
            points: s
                .iter()
                .map(|s| (s.items as f64, s.cost_with.mean, s.cost_with.std))
                .collect(),
        },
        Curve {
            label: "without transfers",
            color: WITHOUT,
            points: s
                .iter()
                .map(|s| (s.items as f64, s.cost_without.mean, s.cost_without.std))
                .collect(),
        },
    ];
    let bound: Vec<(f64, f64)> = s
        .iter()
        .map(|s| (s.items as f64, s.lower_bound.mean))
        .collect();
    let trials = s.first().map_or(0, |s| s.ratio.n);
    let caption = format!("Mean cost of the executed schedules ({trials} trials per size)");
    let extra = [("lower bound", BLACK, true)];
    band_chart(root, &caption, "cost", &curves, Some(&bound), &extra)
}

fn transfers_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &[SizeSummary],
) -> Result<(), String> {
    let curves = [Curve {
        label: "transfers per run (with transfers)",
        color: WITH,
        points: s
            .iter()
            .map(|s| (s.items as f64, s.transfers.mean, s.transfers.std))
            .collect(),
    }];
    let trials = s.first().map_or(0, |s| s.transfers.n);
    let caption = format!("Mean transfers per run ({trials} trials per size)");
    band_chart(root, &caption, "transfers", &curves, None, &[])
}

/// Mean lines with ±1 std bands, an optional dashed line, and a legend drawn by hand (plotters'
/// own legend measures text through the font directly, which SVG without a font cannot do).
fn band_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    curves: &[Curve],
    dashed: Option<&[(f64, f64)]>,
    extra_legend: &[(&str, RGBColor, bool)],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let xs: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .collect();
    let (x0, x1) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 1.0, x0 + 1.0)
    };
    let top = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1 + p.2))
        .chain(dashed.into_iter().flatten().map(|p| p.1))
        .fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.08 } else { 1.0 };
    // Ratios near 1 need decimals on the axis; costs do not.
    let decimals = if top < 10.0 { 2 } else { 0 };
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FAMILY, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("items")
        .y_desc(y_desc)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .x_labels(curves.first().map_or(10, |c| c.points.len().clamp(2, 13)))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.decimals$}"))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()
        .map_err(e)?;
    for c in curves {
        let mut outline: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1 + p.2)).collect();
        outline.extend(c.points.iter().rev().map(|p| (p.0, (p.1 - p.2).max(0.0))));
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                c.color.mix(0.18).filled(),
            )))
            .map_err(e)?;
    }
    // The first curve last, so it stays on top where the means coincide.
    for c in curves.iter().rev() {
        let line: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1)).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.color.stroke_width(2)))
            .map_err(e)?;
        chart
            .draw_series(line.iter().map(|&p| Circle::new(p, 3, c.color.filled())))
            .map_err(e)?;
    }
    if let Some(points) = dashed {
        chart
            .draw_series(DashedLineSeries::new(
                points.iter().copied(),
                8,
                5,
                BLACK.stroke_width(2),
            ))
            .map_err(e)?;
    }
    // Legend, top left inside the plot; bottom left when every curve keeps to the upper half
    // (ratios near 1), so it covers none.
    let area = chart.plotting_area();
    let (px, py) = area.get_base_pixel();
    let mut entries: Vec<(&str, RGBColor, bool)> =
        curves.iter().map(|c| (c.label, c.color, false)).collect();
    entries.extend_from_slice(extra_legend);
    let low = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1 - p.2))
        .fold(f64::INFINITY, f64::min);
    let first_y = if low > top / 2.0 {
        py + area.dim_in_pixel().1 as i32 - 18 - 24 * (entries.len() as i32 - 1)
    } else {
        py + 18
    };
    let style = TextStyle::from((FAMILY, 15).into_font()).color(&BLACK);
    for (i, (label, color, dash)) in entries.iter().enumerate() {
        let y = first_y + 24 * i as i32;
        let x = px + 18;
        if *dash {
            for k in 0..3 {
                let a = x + 11 * k;
                root.draw(&PathElement::new(
                    vec![(a, y), (a + 7, y)],
                    color.stroke_width(2),
                ))
                .map_err(e)?;
            }
        } else {
            root.draw(&Rectangle::new(
                [(x, y - 7), (x + 30, y + 7)],
                color.mix(0.18).filled(),
            ))
            .map_err(e)?;
            root.draw(&PathElement::new(
                vec![(x, y), (x + 30, y)],
                color.stroke_width(2),
            ))
            .map_err(e)?;
        }
        root.draw_text(
            label,
            &style.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
            (x + 40, y),
        )
        .map_err(e)?;
    }
    Ok(())
}

/// The text-measuring wrapper, in its own scope: the backend traits it implements have
/// methods named like plotters' style helpers.
mod estimated {
    use plotters::prelude::DrawingBackend;
    use plotters_backend::{
        BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
    };

    /// A backend that measures text with the font when it can and estimates it otherwise (0.6 em
    /// per character, 1 em high), so a chart with text can be laid out without font data. Every
    /// drawing call goes to the inner backend unchanged.
    pub(super) struct Estimated<B>(pub(super) B);

    impl<B: DrawingBackend> DrawingBackend for Estimated<B> {
        type ErrorType = B::ErrorType;

        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }
        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.ensure_prepared()
        }
        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.present()
        }
        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_pixel(point, color)
        }
        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_line(from, to, style)
        }
        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }
        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_path(path, style)
        }
        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_circle(center, radius, style, fill)
        }
        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.fill_polygon(vert, style)
        }
        fn draw_text<S: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &S,
            pos: BackendCoord,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_text(text, style, pos)
        }
        fn estimate_text_size<S: BackendTextStyle>(
            &self,
            text: &str,
            style: &S,
        ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
            self.0.estimate_text_size(text, style).or_else(|_| {
                let em = style.size().max(1.0);
                let chars = text.chars().count() as f64;
                Ok(((0.6 * em * chars).ceil() as u32, em.ceil() as u32))
            })
        }
    }
}
use estimated::Estimated;

mod building;
mod offline;
mod scale;
pub use scale::{draw_scale_png, draw_scale_svg};

pub use building::{draw_building_pngs, draw_building_svgs};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{ArmSummary, Estimate, Latency, OfflineSummary};

    fn size(items: usize, with: f64, without: f64) -> SizeSummary {
        let est = |mean: f64| Estimate {
            n: 5,
            mean,
            std: mean / 10.0,
            ci95: mean / 20.0,
        };
        SizeSummary {
            items,
            cost_with: est(with),
            cost_without: est(without),
            ratio: est(with / without),
            transfers: est(items as f64 / 10.0),
            lower_bound: est(with / 2.0),
            bound_with: est(2.0),
            bound_without: est(2.0 * without / with),
            latency_with: Latency::default(),
            latency_without: Latency::default(),
            offline: None,
            invalid: 0,
            timed_out: 0,
        }
    }

    fn offline(s: &SizeSummary, improved: bool) -> OfflineSummary {
        let arm = |k: f64| ArmSummary {
            cost: Estimate {
                mean: k * s.cost_without.mean,
                ..s.cost_without
            },
            ..ArmSummary::default()
        };
        let r = |mean: f64| Estimate { mean, ..s.ratio };
        OfflineSummary {
            with: arm(0.9),
            without: arm(1.2),
            improved_without: improved.then(|| arm(0.9)),
            with_vs_without: r(0.75),
            without_vs_online: r(1.2),
            with_vs_improved_without: improved.then(|| r(1.0)),
            online_with_vs_improved_without: improved.then(|| r(1.05)),
        }
    }

    #[test]
    fn figures_are_written() {
        let dir = std::env::temp_dir().join(format!("baton-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = [size(10, 500.0, 600.0), size(20, 900.0, 1200.0)];
        let svgs = draw_svgs(&s, &dir).unwrap();
        assert_eq!(svgs.len(), 2);
        let svg = std::fs::read_to_string(dir.join("fig6.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("without transfers"));
        assert!(svg.contains("lower bound"));
        match draw_pngs(&s, &dir) {
            Ok(pngs) => {
                for p in pngs {
                    let bytes = std::fs::read(p).unwrap();
                    assert_eq!(&bytes[1..4], b"PNG");
                }
            }
            // A machine without DejaVu: the error says so and where it looked.
            Err(e @ PlotError::NoFont { .. }) => assert!(e.to_string().contains("DejaVu")),
            Err(e) => panic!("{e}"),
        }
        assert!(matches!(draw_svgs(&[], &dir), Err(PlotError::Empty)));
        assert!(!dir.join("offline.svg").exists());
        // With offline arms (only some improved), two more figures.
        let mut s = s.to_vec();
        s[0].offline = Some(offline(&s[0], true));
        s[1].offline = Some(offline(&s[1], false));
        let svgs = draw_svgs(&s, &dir).unwrap();
        assert_eq!(svgs.len(), 4);
        let svg = std::fs::read_to_string(dir.join("offline.svg")).unwrap();
        assert!(svg.contains("improved without transfers") && svg.contains("lower bound"));
        let svg = std::fs::read_to_string(dir.join("ratios.svg")).unwrap();
        assert!(svg.contains("offline with / improved without"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn text_is_estimated_without_a_font() {
        let mut text = String::new();
        let b = Estimated(SVGBackend::with_string(&mut text, (100, 100)));
        let style = TextStyle::from(("no-such-family-for-baton", 20).into_font());
        let (w, h) = b.estimate_text_size("abcde", &style).unwrap();
        assert_eq!((w, h), (60, 20));
    }
}
