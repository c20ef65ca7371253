//! The training-curve PNG written at the end of a run: six panels (episodic return, success,
//! value loss, policy loss, entropy, explained variance) against env steps, each with its
//! name, its y range and its x range, drawn with the crate's raster primitives and bitmap font.

use super::metrics::Row;
use crate::io::{write_png, IoError};
use crate::render::font::{draw_text, text_height};
use crate::render::raster::{fill_rect, frame_rect, stroke_polyline, Px};
use image::RgbImage;
use std::path::Path;

/// The plotted metrics, in panel order (left to right, top to bottom).
pub const PANELS: [&str; 6] = [
    "charts/episodic_return",
    "charts/success",
    "losses/value_loss",
    "losses/policy_loss",
    "losses/entropy",
    "losses/explained_variance",
];

const PANEL_W: u32 = 420;
const PANEL_H: u32 = 240;
const COLS: u32 = 3;
const MARGIN: f64 = 14.0;
const TEXT: [u8; 3] = [30, 30, 30];
const GRID: [u8; 3] = [200, 200, 200];
const LINE: [u8; 3] = [31, 119, 180];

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

/// One line of a panel: its points and colour.
type Series<'a> = (&'a [(f64, f64)], [u8; 3]);

/// Line colours of the runs in a comparison (the first is the single-run colour).
const COLOURS: [[u8; 3]; 4] = [LINE, [214, 39, 40], [44, 160, 44], [148, 103, 189]];

/// Draws one panel with its top-left corner at (`x0`, `y0`): one line per series, on shared
/// axes.
fn panel(img: &mut RgbImage, x0: f64, y0: f64, name: &str, series: &[Series<'_>]) {
    let scale = 1;
    let th = f64::from(text_height(scale));
    draw_text(img, x0 as i32 + 4, y0 as i32 + 4, name, TEXT, scale);
    let (l, r) = (x0 + MARGIN + 50.0, x0 + f64::from(PANEL_W) - MARGIN);
    let (t, b) = (y0 + MARGIN + th, y0 + f64::from(PANEL_H) - MARGIN - th);
    frame_rect(img, [l, t], [r, b], 1.0, GRID);
    if series.iter().all(|(p, _)| p.is_empty()) {
        draw_text(img, l as i32 + 8, t as i32 + 8, "no data", TEXT, scale);
        return;
    }
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in series.iter().flat_map(|(p, _)| p.iter()) {
        xmin = xmin.min(x);
        xmax = xmax.max(x);
        ymin = ymin.min(y);
        ymax = ymax.max(y);
    }
    if ymax - ymin < 1e-12 {
        ymin -= 0.5;
        ymax += 0.5;
    }
    let xspan = (xmax - xmin).max(1e-12);
    let to_px = |(x, y): (f64, f64)| -> Px {
        [
            l + 2.0 + (x - xmin) / xspan * (r - l - 4.0),
            b - 2.0 - (y - ymin) / (ymax - ymin) * (b - t - 4.0),
        ]
    };
    for (pts, colour) in series {
        let line: Vec<Px> = pts.iter().copied().map(to_px).collect();
        if line.len() == 1 {
            fill_rect(
                img,
                [line[0][0] - 2.0, line[0][1] - 2.0],
                [line[0][0] + 2.0, line[0][1] + 2.0],
                *colour,
            );
        }
        stroke_polyline(img, &line, 1.0, *colour);
    }
    draw_text(img, x0 as i32 + 4, t as i32, &label(ymax), TEXT, scale);
    draw_text(
        img,
        x0 as i32 + 4,
        (b - th) as i32,
        &label(ymin),
        TEXT,
        scale,
    );
    let xl = format!("steps {} .. {}", label(xmin), label(xmax));
    draw_text(img, l as i32, b as i32 + 3, &xl, TEXT, scale);
}

/// Draws the training curves of `rows` (x = `global_step`) and writes them to `path`.
///
/// # Errors
/// The file cannot be written.
pub fn training_curves(rows: &[Row], path: &Path) -> Result<(), IoError> {
    let rows_n = (PANELS.len() as u32).div_ceil(COLS);
    let mut img = RgbImage::from_pixel(PANEL_W * COLS, PANEL_H * rows_n, image::Rgb([255; 3]));
    for (i, name) in PANELS.iter().enumerate() {
        let pts = points(rows, name);
        let (cx, cy) = (i as u32 % COLS, i as u32 / COLS);
        panel(
            &mut img,
            f64::from(cx * PANEL_W),
            f64::from(cy * PANEL_H),
            name,
            &[(&pts, LINE)],
        );
    }
    write_png(path, img.as_raw(), img.width(), img.height())
}

/// `(global_step, metric)` of every row that has a finite value of it.
fn points(rows: &[Row], name: &str) -> Vec<(f64, f64)> {
    rows.iter()
        .filter_map(|r| Some((*r.get("global_step")?, *r.get(name)?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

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

/// Several runs' curves on shared axes (one colour per run, named in a legend at the top),
/// each metric a trailing mean over `window` updates; written to `path`.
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
) -> Result<(), IoError> {
    assert!(
        runs.len() <= COLOURS.len(),
        "at most {} runs",
        COLOURS.len()
    );
    let legend_h = 2 * text_height(1) + 8;
    let rows_n = (COMPARISON_PANELS.len() as u32).div_ceil(COLS);
    let mut img = RgbImage::from_pixel(
        PANEL_W * COLS,
        PANEL_H * rows_n + legend_h,
        image::Rgb([255; 3]),
    );
    let mut x = 6;
    for ((label, _), colour) in runs.iter().zip(COLOURS) {
        fill_rect(
            &mut img,
            [f64::from(x), 6.0],
            [f64::from(x + 14), 6.0 + f64::from(text_height(1))],
            colour,
        );
        draw_text(&mut img, x as i32 + 18, 6, label, TEXT, 1);
        x += 18 + 8 * label.len() as u32 + 24;
    }
    let note = format!("trailing mean over {window} updates; x = env steps");
    draw_text(&mut img, 6, 6 + text_height(1) as i32 + 2, &note, TEXT, 1);
    for (i, name) in COMPARISON_PANELS.iter().enumerate() {
        let smoothed: Vec<Vec<(f64, f64)>> = runs
            .iter()
            .map(|(_, rows)| moving_mean(&points(rows, name), window))
            .collect();
        let series: Vec<Series<'_>> = smoothed
            .iter()
            .zip(COLOURS)
            .map(|(p, c)| (p.as_slice(), c))
            .collect();
        let (cx, cy) = (i as u32 % COLS, i as u32 / COLS);
        panel(
            &mut img,
            f64::from(cx * PANEL_W),
            f64::from(cy * PANEL_H + legend_h),
            name,
            &series,
        );
    }
    write_png(path, img.as_raw(), img.width(), img.height())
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
        let img = image::open(&p).unwrap().to_rgb8();
        let count = |c: [u8; 3]| img.pixels().filter(|px| px.0 == c).count();
        // each run has its line (and legend swatch); only the success panel has data
        assert!(count(COLOURS[0]) > 200, "{}", count(COLOURS[0]));
        assert!(count(COLOURS[1]) > 200, "{}", count(COLOURS[1]));
        assert_eq!(count(COLOURS[2]), 0);
    }

    #[test]
    fn curves_are_drawn_where_the_data_is() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<Row> = (0..50)
            .map(|i| {
                let mut r = Row::new();
                r.insert("global_step".into(), 100.0 * i as f64);
                r.insert("charts/episodic_return".into(), (i as f64 / 5.0).sin());
                r
            })
            .collect();
        let p = dir.path().join("curves.png");
        training_curves(&rows, &p).unwrap();
        let img = image::open(&p).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (PANEL_W * 3, PANEL_H * 2));
        let blue = |x0: u32, x1: u32, y0: u32, y1: u32| {
            (x0..x1)
                .flat_map(|x| (y0..y1).map(move |y| (x, y)))
                .filter(|&(x, y)| img.get_pixel(x, y).0 == LINE)
                .count()
        };
        assert!(
            blue(0, PANEL_W, 0, PANEL_H) > 100,
            "the return panel has a curve"
        );
        assert_eq!(
            blue(PANEL_W, 2 * PANEL_W, 0, PANEL_H),
            0,
            "success has no data"
        );
    }
}
