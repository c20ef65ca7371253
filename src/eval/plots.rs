//! Scatter plots of sub-reward pairs with each method's non-dominated front, in the style of
//! the supplement's Figures 1 and 2, written as PNG and SVG.
//!
//! Geometry (grid, frame, markers, front lines) is drawn with `plotters` on its bitmap and SVG
//! backends. Plotters' own text needs a font file and the project bundles none, so every label
//! is laid out here once (`Label`) and then drawn twice: with the project's bitmap font
//! ([`crate::render::font`]) onto the PNG, and as plain `<text>` elements into the SVG.
//! Series colours are the trajectory palette of the top-down maps; markers cycle through
//! circle, triangle, square and cross, so series differ in shape as well as colour.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::configs::table_objectives;
use super::pareto::non_dominated;
use super::tables::{task_title, Column, Table};
use crate::render::font::{draw_text, text_height, text_width, CAP_HEIGHT};
use crate::render::topdown::trajectory_colour;

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Nothing to plot.
    #[error("plot '{0}' has no points")]
    Empty(String),
    /// A coordinate is NaN or infinite.
    #[error("plot '{title}': series '{series}' has a non-finite point ({x}, {y})")]
    NotFinite {
        /// The plot's title.
        title: String,
        /// The series.
        series: String,
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// One set of points drawn with one colour and marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<[f64; 2]>,
}

/// A scatter plot with one non-dominated front (maximisation) per series.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The series, in legend order.
    pub series: Vec<Series>,
}

/// Smallest image width in pixels (the legend may widen it).
const MIN_WIDTH: u32 = 960;
/// Image height in pixels.
const HEIGHT: u32 = 640;
/// Legend: gap after the plot area, and the text's offset from the legend's left edge.
const LEGEND_GAP: i32 = 24;
const LEGEND_TEXT: i32 = 46;
/// Lines of the note under the legend.
const NOTE: [&str; 3] = [
    "lines: non-dominated",
    "fronts (higher is",
    "better on both axes)",
];
/// Plot area: left, top, right and bottom edges in pixels.
const AREA: (i32, i32, i32, i32) = (120, 56, 680, 560);
/// Font scale of all text (12 px per character, 18 px per line).
const SCALE: u32 = 2;
/// SVG font size matching the bitmap font's cap height at [`SCALE`].
const SVG_FONT_PX: u32 = 18;
/// Ink colour of text and the frame.
const INK: [u8; 3] = [30, 30, 30];
/// Colour of the grid lines.
const GRID: RGBColor = RGBColor(225, 225, 225);

/// Horizontal alignment of a label at its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Anchor {
    Start,
    Middle,
    End,
}

/// A line of text placed in pixels: anchor x, top y (or, rotated, the centre).
#[derive(Debug, Clone, PartialEq)]
struct Label {
    x: i32,
    y: i32,
    text: String,
    anchor: Anchor,
    /// Rotated 90° counter-clockwise (reads bottom to top), centred on (x, y).
    rotated: bool,
}

impl Label {
    fn new(x: i32, y: i32, text: impl Into<String>, anchor: Anchor) -> Label {
        Label {
            x,
            y,
            text: text.into(),
            anchor,
            rotated: false,
        }
    }
}

/// Decimal places that tell ticks `step` apart.
fn tick_decimals(step: f64) -> usize {
    if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        0
    }
}

/// Padded data range of one axis (5 % each side; ±0.5 around a single value).
fn padded(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Draws marker `kind` (0 circle, 1 triangle, 2 square, 3 cross) of series colour `c` at `p`.
fn marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    kind: usize,
    p: (i32, i32),
    c: RGBColor,
    size: i32,
) -> Result<(), PlotError> {
    let fill = c.filled();
    let edge = ShapeStyle::from(&BLACK.mix(0.6)).stroke_width(1);
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(e.to_string());
    match kind % 4 {
        0 => {
            area.draw(&Circle::new(p, size, fill)).map_err(err)?;
            area.draw(&Circle::new(p, size, edge)).map_err(err)
        }
        1 => {
            let s = size + 1;
            let tri = vec![
                (p.0, p.1 - s),
                (p.0 - s, p.1 + s - 1),
                (p.0 + s, p.1 + s - 1),
            ];
            area.draw(&Polygon::new(tri.clone(), fill)).map_err(err)?;
            let mut outline = tri.clone();
            outline.push(tri[0]);
            area.draw(&PathElement::new(outline, edge)).map_err(err)
        }
        2 => {
            let r = [(p.0 - size, p.1 - size), (p.0 + size, p.1 + size)];
            area.draw(&Rectangle::new(r, fill)).map_err(err)?;
            area.draw(&Rectangle::new(r, edge)).map_err(err)
        }
        _ => {
            let stroke = ShapeStyle::from(&c).stroke_width(3);
            area.draw(&Cross::new(p, size, stroke)).map_err(err)
        }
    }
}

impl ScatterPlot {
    /// Image width: wide enough for the longest legend label.
    fn width(&self) -> u32 {
        let longest = self
            .series
            .iter()
            .map(|s| text_width(&s.label, SCALE) as i32 + LEGEND_TEXT)
            .chain(NOTE.iter().map(|n| text_width(n, SCALE) as i32))
            .max()
            .unwrap_or(0);
        MIN_WIDTH.max((AREA.2 + LEGEND_GAP + longest + 16) as u32)
    }

    fn check(&self) -> Result<(), PlotError> {
        if self.series.iter().all(|s| s.points.is_empty()) {
            return Err(PlotError::Empty(self.title.clone()));
        }
        for s in &self.series {
            if let Some(p) = s
                .points
                .iter()
                .find(|p| !p[0].is_finite() || !p[1].is_finite())
            {
                return Err(PlotError::NotFinite {
                    title: self.title.clone(),
                    series: s.label.clone(),
                    x: p[0],
                    y: p[1],
                });
            }
        }
        Ok(())
    }

    /// Draws the geometry on `root` and returns the labels to add.
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> Result<Vec<Label>, PlotError> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(e.to_string());
        root.fill(&WHITE).map_err(err)?;
        let all = self.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = padded(all.clone().map(|p| p[0]));
        let (y0, y1) = padded(all.map(|p| p[1]));
        let (left, top, right, bottom) = AREA;
        let chart = ChartBuilder::on(&root)
            .margin_left(left)
            .margin_top(top)
            .margin_right(self.width() as i32 - right)
            .margin_bottom(HEIGHT as i32 - bottom)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        let px = |x: f64, y: f64| chart.backend_coord(&(x, y));
        let x_ticks = RangedCoordf64::from(x0..x1).key_points(8);
        let y_ticks = RangedCoordf64::from(y0..y1).key_points(8);
        let mut labels = Vec::new();
        // grid and tick labels
        let xd = tick_decimals(
            x_ticks
                .windows(2)
                .map(|w| w[1] - w[0])
                .next()
                .unwrap_or(1.0),
        );
        for &x in &x_ticks {
            let (u, _) = px(x, y0);
            root.draw(&PathElement::new(vec![(u, top), (u, bottom)], GRID))
                .map_err(err)?;
            labels.push(Label::new(
                u,
                bottom + 8,
                format!("{x:.xd$}"),
                Anchor::Middle,
            ));
        }
        let yd = tick_decimals(
            y_ticks
                .windows(2)
                .map(|w| w[1] - w[0])
                .next()
                .unwrap_or(1.0),
        );
        for &y in &y_ticks {
            let (_, v) = px(x0, y);
            root.draw(&PathElement::new(vec![(left, v), (right, v)], GRID))
                .map_err(err)?;
            let mid = v - (CAP_HEIGHT * SCALE) as i32 / 2;
            labels.push(Label::new(left - 8, mid, format!("{y:.yd$}"), Anchor::End));
        }
        // fronts, then points on top
        for (i, s) in self.series.iter().enumerate() {
            let c = rgb(trajectory_colour(i));
            let pts: Vec<Vec<f64>> = s.points.iter().map(|p| p.to_vec()).collect();
            let mut f: Vec<[f64; 2]> = non_dominated(&pts)
                .into_iter()
                .map(|k| s.points[k])
                .collect();
            f.sort_by(|a, b| a[0].total_cmp(&b[0]));
            let line: Vec<(i32, i32)> = f.iter().map(|p| px(p[0], p[1])).collect();
            root.draw(&PathElement::new(
                line,
                ShapeStyle::from(&c).stroke_width(2),
            ))
            .map_err(err)?;
        }
        for (i, s) in self.series.iter().enumerate() {
            let c = rgb(trajectory_colour(i));
            for p in &s.points {
                marker(&root, i, px(p[0], p[1]), c, 5)?;
            }
        }
        let frame = ShapeStyle::from(&rgb(INK)).stroke_width(1);
        root.draw(&Rectangle::new([(left, top), (right, bottom)], frame))
            .map_err(err)?;
        // title and axis labels
        let line_h = text_height(SCALE) as i32;
        labels.push(Label::new(
            (left + right) / 2,
            16,
            &self.title,
            Anchor::Middle,
        ));
        labels.push(Label::new(
            (left + right) / 2,
            bottom + 16 + line_h,
            &self.x_label,
            Anchor::Middle,
        ));
        labels.push(Label {
            rotated: true,
            ..Label::new(24, (top + bottom) / 2, &self.y_label, Anchor::Middle)
        });
        // legend
        let lx = right + LEGEND_GAP;
        let mut ly = top + 8;
        for (i, s) in self.series.iter().enumerate() {
            let c = rgb(trajectory_colour(i));
            let mid = ly + (CAP_HEIGHT * SCALE) as i32 / 2;
            root.draw(&PathElement::new(
                vec![(lx, mid), (lx + 36, mid)],
                ShapeStyle::from(&c).stroke_width(2),
            ))
            .map_err(err)?;
            marker(&root, i, (lx + 18, mid), c, 5)?;
            labels.push(Label::new(lx + LEGEND_TEXT, ly, &s.label, Anchor::Start));
            ly += line_h + 14;
        }
        for (k, note) in NOTE.iter().enumerate() {
            labels.push(Label::new(
                lx,
                ly + 6 + k as i32 * (line_h + 4),
                *note,
                Anchor::Start,
            ));
        }
        root.present().map_err(err)?;
        Ok(labels)
    }

    /// Renders the plot as an RGB image.
    ///
    /// # Errors
    /// No points, a non-finite point, or a drawing failure.
    pub fn to_image(&self) -> Result<RgbImage, PlotError> {
        self.check()?;
        let width = self.width();
        let mut buf = vec![255u8; (width * HEIGHT * 3) as usize];
        let labels = {
            let root = BitMapBackend::with_buffer(&mut buf, (width, HEIGHT)).into_drawing_area();
            self.draw(root)?
        };
        let mut img = RgbImage::from_raw(width, HEIGHT, buf)
            .ok_or_else(|| PlotError::Draw("bitmap buffer of the wrong size".into()))?;
        for l in &labels {
            draw_label(&mut img, l);
        }
        Ok(img)
    }

    /// Renders the plot as SVG text.
    ///
    /// # Errors
    /// No points, a non-finite point, or a drawing failure.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        let mut svg = String::new();
        let labels = {
            let root =
                SVGBackend::with_string(&mut svg, (self.width(), HEIGHT)).into_drawing_area();
            self.draw(root)?
        };
        let text: String = labels.iter().map(svg_label).collect();
        let end = svg
            .rfind("</svg>")
            .ok_or_else(|| PlotError::Draw("SVG without a closing tag".into()))?;
        svg.insert_str(end, &text);
        Ok(svg)
    }

    /// Writes `<stem>.png` and `<stem>.svg` (atomically) and returns their paths.
    ///
    /// # Errors
    /// As [`ScatterPlot::to_image`], or a file cannot be written.
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
        let img = self.to_image()?;
        let png = stem.with_extension("png");
        crate::io::write_png(&png, img.as_raw(), img.width(), img.height())?;
        let svg = stem.with_extension("svg");
        crate::io::write_atomic(&svg, self.to_svg()?.as_bytes())?;
        Ok(vec![png, svg])
    }
}

/// Draws a label with the bitmap font.
fn draw_label(img: &mut RgbImage, l: &Label) {
    let w = text_width(&l.text, SCALE) as i32;
    if l.rotated {
        let h = text_height(SCALE);
        let mut strip = RgbImage::from_pixel(w.max(1) as u32, h, Rgb([255, 255, 255]));
        draw_text(&mut strip, 0, 0, &l.text, INK, SCALE);
        let turned = image::imageops::rotate270(&strip);
        let (x, y) = (l.x - h as i32 / 2, l.y - w / 2);
        image::imageops::overlay(img, &turned, x.into(), y.into());
        return;
    }
    let x = match l.anchor {
        Anchor::Start => l.x,
        Anchor::Middle => l.x - w / 2,
        Anchor::End => l.x - w,
    };
    draw_text(img, x, l.y, &l.text, INK, SCALE);
}

/// A label as an SVG `<text>` element (baseline at the bitmap font's cap line).
fn svg_label(l: &Label) -> String {
    let anchor = match l.anchor {
        Anchor::Start => "start",
        Anchor::Middle => "middle",
        Anchor::End => "end",
    };
    let text = crate::mjcf::xml::escape(&l.text);
    let fill = format!("#{:02x}{:02x}{:02x}", INK[0], INK[1], INK[2]);
    let style = format!(
        "font-family=\"monospace\" font-size=\"{SVG_FONT_PX}\" fill=\"{fill}\" text-anchor=\"{anchor}\""
    );
    if l.rotated {
        let bx = l.x + (CAP_HEIGHT * SCALE) as i32 / 2;
        format!(
            "<text x=\"{bx}\" y=\"{}\" {style} transform=\"rotate(-90 {bx} {})\">{text}</text>\n",
            l.y, l.y
        )
    } else {
        let baseline = l.y + (CAP_HEIGHT * SCALE) as i32;
        format!(
            "<text x=\"{}\" y=\"{baseline}\" {style}>{text}</text>\n",
            l.x
        )
    }
}

/// Axis label of an objective: `Time efficiency (TE)`.
fn axis_label(o: crate::task::Objective) -> String {
    let name = o.name().replace('_', " ");
    let mut chars = name.chars();
    let first = chars
        .next()
        .map(|c| c.to_ascii_uppercase())
        .unwrap_or_default();
    format!("{first}{} ({})", chars.as_str(), o.short())
}

/// One plot per pair of the task's table objectives (ObjectNav 10, FleeNav 3): per-
/// configuration mean sub-rewards, one series per method, with fronts. Files are
/// `<dir>/pareto_<X>_<Y>.png` and `.svg`; returns their paths.
///
/// # Errors
/// As [`ScatterPlot::write`].
pub fn pareto_pair_plots(table: &Table, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let objectives = table_objectives(table.task);
    let mut methods: Vec<&str> = table.rows.iter().map(|r| r.method.as_str()).collect();
    methods.sort_unstable();
    methods.dedup();
    let task_name = task_title(table.task);
    let mut out = Vec::new();
    for (i, &x) in objectives.iter().enumerate() {
        for &y in &objectives[i + 1..] {
            let series = methods
                .iter()
                .map(|&m| Series {
                    label: m.to_string(),
                    points: table
                        .rows
                        .iter()
                        .filter(|r| r.method == m)
                        .filter_map(|r| {
                            let cx = r.cell(Column::SubReward(x))?.raw.mean;
                            let cy = r.cell(Column::SubReward(y))?.raw.mean;
                            Some([cx, cy])
                        })
                        .collect(),
                })
                .collect();
            let plot = ScatterPlot {
                title: format!(
                    "{task_name}: {} vs {} (configuration means)",
                    x.short(),
                    y.short()
                ),
                x_label: axis_label(x),
                y_label: axis_label(y),
                series,
            };
            let stem = dir.join(format!("pareto_{}_{}", x.short(), y.short()));
            out.extend(plot.write(&stem)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::fixtures::objectnav;
    use crate::eval::tables::{aggregate, MethodMap, TableOptions};
    use crate::task::{Objective, Weights};

    fn demo() -> ScatterPlot {
        ScatterPlot {
            title: "TE vs HE".into(),
            x_label: "Time efficiency (TE)".into(),
            y_label: "House exploration (HE)".into(),
            series: vec![
                Series {
                    label: "Promptable Behaviors".into(),
                    points: vec![
                        [-1.8, 3.4],
                        [-1.6, 3.1],
                        [-2.0, 3.5],
                        [-1.9, 3.2],
                        [-1.7, 2.9],
                    ],
                },
                Series {
                    label: "Prioritized EmbCLIP".into(),
                    points: vec![[-1.75, 3.0], [-1.95, 3.3], [-1.6, 2.8]],
                },
            ],
        }
    }

    fn count(img: &RgbImage, c: [u8; 3]) -> usize {
        img.pixels().filter(|p| p.0 == c).count()
    }

    #[test]
    fn png_shows_both_series_text_and_frame() {
        let img = demo().to_image().unwrap();
        // wide enough for "Promptable Behaviors" in the legend
        let want = (AREA.2 + LEGEND_GAP + LEGEND_TEXT) as u32
            + text_width("Promptable Behaviors", SCALE)
            + 16;
        assert_eq!(img.dimensions(), (want, HEIGHT));
        // both series' colours are present (markers, fronts, legend)
        assert!(count(&img, trajectory_colour(0)) > 200);
        assert!(count(&img, trajectory_colour(1)) > 200);
        // the frame's corners and text ink exist; the legend column has ink where labels are
        assert_eq!(img.get_pixel(AREA.0 as u32, AREA.1 as u32).0, INK);
        let legend_ink = (AREA.2 as u32 + 60..img.width())
            .flat_map(|x| (AREA.1 as u32..AREA.1 as u32 + 30).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == INK)
            .count();
        assert!(legend_ink > 50, "{legend_ink}");
        // the rotated y label is in the left margin
        let left_ink = (10..40)
            .flat_map(|x| (AREA.1 as u32..AREA.3 as u32).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == INK)
            .count();
        assert!(left_ink > 100, "{left_ink}");
    }

    #[test]
    fn svg_has_text_elements_and_is_deterministic() {
        let svg = demo().to_svg().unwrap();
        assert!(svg.contains(">Promptable Behaviors</text>"));
        assert!(svg.contains("rotate(-90"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg, demo().to_svg().unwrap());
        let mut odd = demo();
        odd.title = "a < b & c".into();
        assert!(odd.to_svg().unwrap().contains(">a &lt; b &amp; c</text>"));
    }

    #[test]
    fn bad_plots_are_errors() {
        let mut p = demo();
        p.series[1].points.push([f64::NAN, 1.0]);
        assert!(matches!(p.to_image(), Err(PlotError::NotFinite { .. })));
        p.series.iter_mut().for_each(|s| s.points.clear());
        assert!(matches!(p.to_svg(), Err(PlotError::Empty(_))));
        // one point only: the range is padded, nothing panics
        p.series[0].points.push([1.0, 1.0]);
        assert!(p.to_image().is_ok());
    }

    #[test]
    fn helpers() {
        assert_eq!(tick_decimals(0.5), 1);
        assert_eq!(tick_decimals(0.05), 2);
        assert_eq!(tick_decimals(20.0), 0);
        assert_eq!(
            axis_label(Objective::HouseExploration),
            "House exploration (HE)"
        );
        assert_eq!(padded([1.0, 3.0].into_iter()), (0.9, 3.1));
    }

    #[test]
    fn pair_plots_are_written_for_every_pair() {
        let dir = tempfile::tempdir().unwrap();
        let mut recs = Vec::new();
        for (k, config) in ["uniform", "TE x10", "HE x10"].iter().enumerate() {
            for e in 0..2 {
                let x = (k + e) as f64;
                let mut r = objectnav(
                    "pb",
                    config,
                    &format!("e{e}"),
                    1.0,
                    [-x, x, 3.0 - x, -1.0, 0.5 * x],
                );
                if k > 0 {
                    let o = [Objective::TimeEfficiency, Objective::HouseExploration][k - 1];
                    r.weights = Weights::prioritized(r.task, o, 10.0).as_slice().to_vec();
                }
                recs.push(r);
            }
        }
        let t = aggregate(
            &recs,
            &MethodMap::new(),
            &TableOptions {
                resamples: 10,
                ..Default::default()
            },
        )
        .unwrap();
        let files = pareto_pair_plots(&t, dir.path()).unwrap();
        assert_eq!(files.len(), 20);
        assert!(files[0].ends_with("pareto_TE_PE.png") && files[1].ends_with("pareto_TE_PE.svg"));
        let png = image::open(&files[0]).unwrap();
        assert_eq!((png.width(), png.height()), (MIN_WIDTH, HEIGHT));
    }

    /// Writes a sample plot to `target/eval-plot-sample.png` for looking at.
    #[test]
    #[ignore = "writes target/eval-plot-sample.png for a person to look at"]
    fn sample_plot() {
        demo().write(Path::new("target/eval-plot-sample")).unwrap();
    }
}
