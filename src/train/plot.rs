//! Training curves as PNG: the six-panel figure written at the end of a run (episodic return,
//! success, value loss, policy loss, entropy, explained variance) and the comparison of several
//! runs (`promptnav curves`), against env steps.
//!
//! Each panel shows the raw per-update points as a light line and, over them, their trailing
//! mean in full colour; the window is printed on the figure. Geometry (panel frames, grid, lines)
//! is drawn with `plotters` on its bitmap backend, as the evaluation plots are; plotters' text
//! needs a font file the project does not bundle, so labels are drawn afterwards with the
//! project's bitmap font ([`crate::render::font`]).

use super::metrics::Row;
use crate::io::{write_png, IoError};
use crate::render::font::{draw_text, text_height};
use image::RgbImage;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Why a curve figure could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CurveError {
    /// The drawing backend failed.
    #[error("drawing training curves failed: {0}")]
    Draw(String),
    /// The file could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// The plotted metrics of one run, in panel order (left to right, top to bottom).
pub const PANELS: [&str; 6] = [
    "charts/episodic_return",
    "charts/success",
    "losses/value_loss",
    "losses/policy_loss",
    "losses/entropy",
    "losses/explained_variance",
];

/// The metrics of a run comparison, in panel order.
pub const COMPARISON_PANELS: [&str; 8] = [
    "charts/success",
    "charts/spl",
    "charts/oracle_stop_success",
    "charts/stopped_wrong",
    "charts/episodic_return",
    "charts/episodic_length",
    "charts/SPS",
    "losses/entropy",
];

const PANEL_W: u32 = 420;
const PANEL_H: u32 = 240;
const COLS: u32 = 3;
/// Plot area inside a panel: left, top, right and bottom margins in pixels.
const INSET: (u32, u32, u32, u32) = (64, 22, 14, 24);
const TEXT: [u8; 3] = [30, 30, 30];
const GRID: RGBColor = RGBColor(225, 225, 225);
const FRAME: RGBColor = RGBColor(170, 170, 170);
const LINE: [u8; 3] = [31, 119, 180];

/// Line colours of the runs in a comparison (the first is the single-run colour).
const COLOURS: [[u8; 3]; 8] = [
    LINE,
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

/// How many runs one comparison plot can draw, one colour each.
pub const MAX_CURVES: usize = COLOURS.len();

/// A short label for a number: 4 significant digits, scientific for very large or small.
fn label(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// The light shade of a line colour that its raw points are drawn in.
fn raw_shade(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| 255 - ((255 - u16::from(v)) * 3 / 10) as u8)
}

/// The trailing mean over `window` points (the first points average what there is).
fn moving_mean(pts: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let w = window.max(1);
    let mut sum = 0.0;
    pts.iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            sum += y;
            if i >= w {
                sum -= pts[i - w].1;
            }
            (x, sum / (i + 1).min(w) as f64)
        })
        .collect()
}

/// The smoothing window of a run's own figure: about a thirtieth of its updates (1 to 100).
pub fn default_window(updates: usize) -> usize {
    (updates / 30).clamp(1, 100)
}

/// `(global_step, metric)` of every row that has a finite value of it.
fn points(rows: &[Row], name: &str) -> Vec<(f64, f64)> {
    rows.iter()
        .filter_map(|r| Some((*r.get("global_step")?, *r.get(name)?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

/// One run's curve in a panel: raw points and their trailing mean, in one colour.
struct Curve {
    raw: Vec<(f64, f64)>,
    smooth: Vec<(f64, f64)>,
    colour: [u8; 3],
}

/// A text label in image pixels (top-left corner), drawn once plotters is done.
type Text = (i32, i32, String);

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> CurveError {
    CurveError::Draw(e.to_string())
}

/// Draws one panel on `area` (the whole figure, `size` pixels) with its top-left corner at
/// `origin`, returning its labels: the metric's name, the y range and the x range.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    size: (u32, u32),
    origin: (i32, i32),
    name: &str,
    curves: &[Curve],
) -> Result<Vec<Text>, CurveError> {
    let (l, t, r, b) = INSET;
    let (ox, oy) = origin;
    let mut texts = vec![(ox + 4, oy + 4, name.to_string())];
    let frame = [
        (ox + l as i32, oy + t as i32),
        (ox + (PANEL_W - r) as i32, oy + (PANEL_H - b) as i32),
    ];
    let all = curves.iter().flat_map(|c| c.raw.iter());
    if all.clone().next().is_none() {
        area.draw(&Rectangle::new(frame, FRAME.stroke_width(1)))
            .map_err(draw_err)?;
        texts.push((frame[0].0 + 8, frame[0].1 + 8, "no data".into()));
        return Ok(texts);
    }
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        xmin = xmin.min(x);
        xmax = xmax.max(x);
        ymin = ymin.min(y);
        ymax = ymax.max(y);
    }
    if ymax - ymin < 1e-12 {
        ymin -= 0.5;
        ymax += 0.5;
    }
    if xmax - xmin < 1e-12 {
        xmax = xmin + 1.0;
    }
    let chart = ChartBuilder::on(area)
        .margin_left(frame[0].0)
        .margin_top(frame[0].1)
        .margin_right(size.0 as i32 - frame[1].0)
        .margin_bottom(size.1 as i32 - frame[1].1)
        .build_cartesian_2d(xmin..xmax, ymin..ymax)
        .map_err(draw_err)?;
    let px = |x: f64, y: f64| chart.backend_coord(&(x, y));
    for y in RangedCoordf64::from(ymin..ymax).key_points(5) {
        let (_, v) = px(xmin, y);
        area.draw(&PathElement::new(
            vec![(frame[0].0, v), (frame[1].0, v)],
            GRID,
        ))
        .map_err(draw_err)?;
    }
    for x in RangedCoordf64::from(xmin..xmax).key_points(6) {
        let (u, _) = px(x, ymin);
        area.draw(&PathElement::new(
            vec![(u, frame[0].1), (u, frame[1].1)],
            GRID,
        ))
        .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new(frame, FRAME.stroke_width(1)))
        .map_err(draw_err)?;
    let line = |pts: &[(f64, f64)], c: [u8; 3]| -> Result<(), CurveError> {
        let colour = RGBColor(c[0], c[1], c[2]);
        if let [p] = pts {
            let (u, v) = px(p.0, p.1);
            area.draw(&Rectangle::new(
                [(u - 2, v - 2), (u + 2, v + 2)],
                colour.filled(),
            ))
            .map_err(draw_err)?;
        }
        let path: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| px(x, y)).collect();
        area.draw(&PathElement::new(path, colour.stroke_width(1)))
            .map_err(draw_err)
    };
    // every run's raw points first, so no smoothed line is hidden under another run's noise
    for c in curves {
        line(&c.raw, raw_shade(c.colour))?;
    }
    for c in curves {
        line(&c.smooth, c.colour)?;
    }
    let th = text_height(1) as i32;
    texts.push((ox + 4, frame[0].1, label(ymax)));
    texts.push((ox + 4, frame[1].1 - th, label(ymin)));
    texts.push((
        frame[0].0,
        frame[1].1 + 4,
        format!("steps {} .. {}", label(xmin), label(xmax)),
    ));
    Ok(texts)
}

/// Draws `panels` (each a name and its curves) on a grid of [`COLS`] columns below a header of
/// `header_h` pixels, then the header lines and every label; writes the PNG to `path`.
fn figure(
    panels: &[(&str, Vec<Curve>)],
    header: &[(i32, i32, String, Option<[u8; 3]>)],
    header_h: u32,
    path: &Path,
) -> Result<(), CurveError> {
    let rows_n = (panels.len() as u32).div_ceil(COLS);
    let (w, h) = (PANEL_W * COLS, PANEL_H * rows_n + header_h);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let mut texts: Vec<Text> = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        for (i, (name, curves)) in panels.iter().enumerate() {
            let (cx, cy) = (i as u32 % COLS, i as u32 / COLS);
            let origin = ((cx * PANEL_W) as i32, (header_h + cy * PANEL_H) as i32);
            texts.extend(panel(&root, (w, h), origin, name, curves)?);
        }
        for &(x, y, _, swatch) in header {
            if let Some(c) = swatch {
                let th = text_height(1) as i32;
                root.draw(&Rectangle::new(
                    [(x, y), (x + 14, y + th)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(draw_err)?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    let mut img = RgbImage::from_raw(w, h, buf).expect("the buffer has the figure's size");
    for (x, y, s) in texts {
        draw_text(&mut img, x, y, &s, TEXT, 1);
    }
    for (x, y, s, swatch) in header {
        let dx = if swatch.is_some() { 18 } else { 0 };
        draw_text(&mut img, x + dx, *y, s, TEXT, 1);
    }
    Ok(write_png(path, img.as_raw(), w, h)?)
}

/// Draws the training curves of `rows` (x = `global_step`), each metric raw and as a trailing
/// mean over [`default_window`] updates, and writes them to `path`.
///
/// # Errors
/// The file cannot be written.
pub fn training_curves(rows: &[Row], path: &Path) -> Result<(), CurveError> {
    let window = default_window(rows.len());
    let panels: Vec<(&str, Vec<Curve>)> = PANELS
        .iter()
        .map(|name| {
            let raw = points(rows, name);
            let smooth = moving_mean(&raw, window);
            (
                *name,
                vec![Curve {
                    raw,
                    smooth,
                    colour: LINE,
                }],
            )
        })
        .collect();
    let header_h = text_height(1) + 8;
    let note = format!("light: each update; dark: trailing mean over {window} updates");
    figure(&panels, &[(6, 4, note, None)], header_h, path)
}

/// Several runs' curves on shared axes (one colour per run, named in a legend at the top),
/// each metric raw and as a trailing mean over `window` updates; written to `path`.
///
/// # Errors
/// The file cannot be written.
///
/// # Panics
/// With more runs than colours (4).
pub fn comparison_curves(
    runs: &[(String, Vec<Row>)],
    window: usize,
    path: &Path,
) -> Result<(), CurveError> {
    assert!(
        runs.len() <= COLOURS.len(),
        "at most {} runs",
        COLOURS.len()
    );
    let mut header = Vec::new();
    let mut x = 6;
    for ((name, _), colour) in runs.iter().zip(COLOURS) {
        header.push((x, 6, name.clone(), Some(colour)));
        x += 18 + 8 * name.len() as i32 + 24;
    }
    let note = format!(
        "light: each update; dark: trailing mean over {} updates; x = env steps",
        window.max(1)
    );
    header.push((6, 8 + text_height(1) as i32, note, None));
    let panels: Vec<(&str, Vec<Curve>)> = COMPARISON_PANELS
        .iter()
        .map(|name| {
            let curves = runs
                .iter()
                .zip(COLOURS)
                .map(|((_, rows), colour)| {
                    let raw = points(rows, name);
                    let smooth = moving_mean(&raw, window);
                    Curve {
                        raw,
                        smooth,
                        colour,
                    }
                })
                .collect();
            (*name, curves)
        })
        .collect();
    figure(&panels, &header, 2 * text_height(1) + 12, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_short() {
        assert_eq!(label(0.0), "0");
        assert_eq!(label(1.5), "1.5");
        assert_eq!(label(-0.25), "-0.25");
        assert_eq!(label(1234567.0), "1.23e6");
        assert_eq!(label(0.00001234), "1.23e-5");
        assert_eq!(label(2.0 / 3.0), "0.6667");
    }

    #[test]
    fn the_moving_mean_averages_what_there_is() {
        let pts = [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 7.0)];
        let m = moving_mean(&pts, 2);
        assert_eq!(m, vec![(0.0, 1.0), (1.0, 2.0), (2.0, 4.0), (3.0, 6.0)]);
    }

    #[test]
    fn the_window_grows_with_the_run_within_bounds() {
        assert_eq!(default_window(10), 1);
        assert_eq!(default_window(300), 10);
        assert_eq!(default_window(100_000), 100);
    }

    fn pixels(path: &Path) -> RgbImage {
        image::open(path).unwrap().to_rgb8()
    }

    fn count(
        img: &RgbImage,
        c: [u8; 3],
        xs: std::ops::Range<u32>,
        ys: std::ops::Range<u32>,
    ) -> usize {
        xs.flat_map(|x| ys.clone().map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == c)
            .count()
    }

    #[test]
    fn a_comparison_draws_each_run_in_its_colour() {
        let dir = tempfile::tempdir().unwrap();
        let run = |level: f64, n: usize| -> Vec<Row> {
            (0..n)
                .map(|i| {
                    let mut r = Row::new();
                    r.insert("global_step".into(), 100.0 * i as f64);
                    r.insert("charts/success".into(), level);
                    r
                })
                .collect()
        };
        let p = dir.path().join("cmp.png");
        let runs = vec![
            ("a".to_string(), run(0.2, 30)),
            ("b".to_string(), run(0.8, 30)),
        ];
        comparison_curves(&runs, 5, &p).unwrap();
        let img = pixels(&p);
        let (w, h) = img.dimensions();
        // each run has its line (and legend swatch); only the success panel has data
        assert!(count(&img, COLOURS[0], 0..w, 0..h) > 200);
        assert!(count(&img, COLOURS[1], 0..w, 0..h) > 200);
        assert_eq!(count(&img, COLOURS[2], 0..w, 0..h), 0);
    }

    #[test]
    fn noisy_points_are_drawn_light_and_their_mean_dark_and_flatter() {
        let dir = tempfile::tempdir().unwrap();
        // success alternates 0 and 1: the raw line spans the panel, the mean stays near 0.5
        let rows: Vec<Row> = (0..300)
            .map(|i| {
                let mut r = Row::new();
                r.insert("global_step".into(), 100.0 * i as f64);
                r.insert("charts/success".into(), f64::from(i % 2));
                r.insert("charts/episodic_return".into(), (i as f64 / 5.0).sin());
                r
            })
            .collect();
        let p = dir.path().join("curves.png");
        training_curves(&rows, &p).unwrap();
        let img = pixels(&p);
        let header = text_height(1) + 8;
        assert_eq!(img.dimensions(), (PANEL_W * 3, PANEL_H * 2 + header));
        let (top, bottom) = (header + INSET.1, header + PANEL_H - INSET.3);
        let success = PANEL_W..2 * PANEL_W;
        let rows_with = |is: &dyn Fn([u8; 3]) -> bool| {
            (top..bottom)
                .filter(|&y| success.clone().any(|x| is(img.get_pixel(x, y).0)))
                .count()
        };
        // the light shade, as the backend blends it: bluish, but light
        let light = |c: [u8; 3]| c[2] > c[0] + 20 && c[0] > 150;
        let (raw, mean) = (rows_with(&light), rows_with(&|c| c == LINE));
        assert!(raw > 150, "the raw line covers the panel's height: {raw}");
        assert!(mean > 0 && mean < 40, "the mean hugs 0.5: {mean} rows");
        // the return panel has a curve; the value-loss panel has no data
        assert!(count(&img, LINE, 0..PANEL_W, header..header + PANEL_H) > 100);
        let value_loss = 2 * PANEL_W..3 * PANEL_W;
        assert_eq!(count(&img, LINE, value_loss, header..header + PANEL_H), 0);
    }
}
