//! Raster primitives shared by the map renderer and the font: clipped pixel writes, rectangles,
//! polygons and thick segments.
//!
//! Coordinates are continuous pixel coordinates (`[x, y]`, x right, y down); pixel `(i, j)`
//! covers `[i, i + 1) × [j, j + 1)` and is painted when its centre `(i + ½, j + ½)` lies inside
//! the shape. So shapes that share an edge tile without gaps or double coverage, and every
//! primitive is clipped to the image (coordinates may be huge, negative or NaN; nothing
//! panics and the work is bounded by the image size).
//!
//! Why our own and not a drawing crate: the coverage rule above is exact and documented (no
//! anti-aliasing), so maps are pixel-for-pixel reproducible and their tests can pin pixels; the
//! primitives are small, and a drawing crate's anti-aliasing would change pixels between versions.

use image::{Rgb, RgbImage};

/// A point in continuous pixel coordinates.
pub(crate) type Px = [f64; 2];

/// Sets pixel (`x`, `y`) when it lies inside the image.
pub(crate) fn put(img: &mut RgbImage, x: i64, y: i64, colour: [u8; 3]) {
    if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) {
        if x < img.width() && y < img.height() {
            img.put_pixel(x, y, Rgb(colour));
        }
    }
}

/// Indices `i` in `0..n` whose pixel centre `i + ½` lies in `[lo, hi)`.
fn centres_in(lo: f64, hi: f64, n: u32) -> std::ops::Range<u32> {
    // NaN clamps to NaN and casts to 0, giving an empty range
    let index = |v: f64| (v - 0.5).ceil().clamp(0.0, f64::from(n)) as u32;
    index(lo)..index(hi)
}

/// Fills the axis-aligned rectangle spanned by two corners (in any order).
pub(crate) fn fill_rect(img: &mut RgbImage, a: Px, b: Px, colour: [u8; 3]) {
    let (w, h) = img.dimensions();
    for y in centres_in(a[1].min(b[1]), a[1].max(b[1]), h) {
        for x in centres_in(a[0].min(b[0]), a[0].max(b[0]), w) {
            img.put_pixel(x, y, Rgb(colour));
        }
    }
}

/// Paints a rectangular frame `thickness` pixels wide just inside the rectangle `a`–`b`.
pub(crate) fn frame_rect(img: &mut RgbImage, a: Px, b: Px, thickness: f64, colour: [u8; 3]) {
    let (x0, x1) = (a[0].min(b[0]), a[0].max(b[0]));
    let (y0, y1) = (a[1].min(b[1]), a[1].max(b[1]));
    let t = thickness.min(0.5 * (x1 - x0)).min(0.5 * (y1 - y0));
    fill_rect(img, [x0, y0], [x1, y0 + t], colour);
    fill_rect(img, [x0, y1 - t], [x1, y1], colour);
    fill_rect(img, [x0, y0 + t], [x0 + t, y1 - t], colour);
    fill_rect(img, [x1 - t, y0 + t], [x1, y1 - t], colour);
}

/// The x coordinates where the horizontal line at `y` crosses the edges of the closed polygon
/// `pts` (each edge counted half-open in y, so a vertex on the line is crossed once).
fn crossings(pts: &[[f64; 2]], y: f64) -> impl Iterator<Item = f64> + '_ {
    pts.iter().enumerate().filter_map(move |(i, p)| {
        let q = pts[(i + 1) % pts.len()];
        ((p[1] <= y) != (q[1] <= y)).then(|| p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]))
    })
}

/// Fills a closed polygon (even–odd rule; the last point joins the first).
pub(crate) fn fill_polygon(img: &mut RgbImage, pts: &[Px], colour: [u8; 3]) {
    let (w, h) = img.dimensions();
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[1]), hi.max(p[1]))
        });
    let mut xs: Vec<f64> = Vec::with_capacity(pts.len());
    for y in centres_in(lo, hi, h) {
        xs.clear();
        xs.extend(crossings(pts, f64::from(y) + 0.5));
        xs.sort_by(f64::total_cmp);
        for span in xs.chunks_exact(2) {
            for x in centres_in(span[0], span[1], w) {
                img.put_pixel(x, y, Rgb(colour));
            }
        }
    }
}

/// Fills the rectangle `a`–`b` with `fill` inside a 1-pixel `rim`.
pub(crate) fn fill_rect_rimmed(img: &mut RgbImage, a: Px, b: Px, fill: [u8; 3], rim: [u8; 3]) {
    fill_rect(img, a, b, rim);
    let (x0, x1) = (a[0].min(b[0]), a[0].max(b[0]));
    let (y0, y1) = (a[1].min(b[1]), a[1].max(b[1]));
    fill_rect(img, [x0 + 1.0, y0 + 1.0], [x1 - 1.0, y1 - 1.0], fill);
}

/// Paints every pixel whose centre lies within `half_width` of the segment `a`–`b` (a thick
/// line with round caps; with `a == b`, a disc).
pub(crate) fn stroke_segment(img: &mut RgbImage, a: Px, b: Px, half_width: f64, colour: [u8; 3]) {
    let (w, h) = img.dimensions();
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let r2 = half_width * half_width;
    let xs = centres_in(a[0].min(b[0]) - half_width, a[0].max(b[0]) + half_width, w);
    for y in centres_in(a[1].min(b[1]) - half_width, a[1].max(b[1]) + half_width, h) {
        for x in xs.clone() {
            let p = [f64::from(x) + 0.5 - a[0], f64::from(y) + 0.5 - a[1]];
            let t = if len2 > 0.0 {
                ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ex, ey) = (p[0] - t * d[0], p[1] - t * d[1]);
            if ex * ex + ey * ey <= r2 {
                img.put_pixel(x, y, Rgb(colour));
            }
        }
    }
}

/// Strokes consecutive points as joined thick segments (an open polyline).
pub(crate) fn stroke_polyline(img: &mut RgbImage, pts: &[Px], half_width: f64, colour: [u8; 3]) {
    for pair in pts.windows(2) {
        stroke_segment(img, pair[0], pair[1], half_width, colour);
    }
}

/// Points on the arc of radius `r` around `c` from angle `from` to `to` (radians, in pixel
/// coordinates), `steps + 1` of them, both ends included.
pub(crate) fn arc_points(c: Px, r: f64, from: f64, to: f64, steps: usize) -> Vec<Px> {
    (0..=steps)
        .map(|i| {
            let t = from + (to - from) * i as f64 / steps.max(1) as f64;
            [c[0] + r * t.cos(), c[1] + r * t.sin()]
        })
        .collect()
}

/// Fills a triangle pointing along the unit vector `dir` with its tip at `tip`; `size` is its
/// length in pixels (its base is 1.2 × `size` wide).
pub(crate) fn arrowhead(img: &mut RgbImage, tip: Px, dir: Px, size: f64, colour: [u8; 3]) {
    let base = [tip[0] - dir[0] * size, tip[1] - dir[1] * size];
    let side = [-dir[1] * 0.6 * size, dir[0] * 0.6 * size];
    let pts = [
        tip,
        [base[0] + side[0], base[1] + side[1]],
        [base[0] - side[0], base[1] - side[1]],
    ];
    fill_polygon(img, &pts, colour);
}

/// `colour` scaled towards black by `factor` (0 = black, 1 = unchanged).
pub(crate) fn shade(colour: [u8; 3], factor: f64) -> [u8; 3] {
    colour.map(|c| (f64::from(c) * factor.clamp(0.0, 1.0)).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::geometry::point_in_polygon;

    const INK: [u8; 3] = [9, 9, 9];

    fn blank(w: u32, h: u32) -> RgbImage {
        RgbImage::new(w, h)
    }

    fn inked(img: &RgbImage) -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0 == INK)
            .map(|(x, y, _)| (x, y))
            .collect()
    }

    #[test]
    fn rect_paints_pixels_whose_centres_are_inside() {
        let mut img = blank(10, 10);
        // centres 2.5, 3.5, 4.5 are in [2.2, 5.0); 1.5 and 5.5 are not
        fill_rect(&mut img, [5.0, 3.0], [2.2, 1.0], INK);
        let expected: Vec<(u32, u32)> = (1..3).flat_map(|y| (2..5).map(move |x| (x, y))).collect();
        assert_eq!(inked(&img), expected);
    }

    #[test]
    fn adjacent_rects_tile_without_overlap() {
        let mut img = blank(10, 4);
        fill_rect(&mut img, [0.0, 0.0], [3.3, 4.0], INK);
        let left = inked(&img).len();
        let mut other = blank(10, 4);
        fill_rect(&mut other, [3.3, 0.0], [10.0, 4.0], INK);
        assert_eq!(left + inked(&other).len(), 40);
        fill_rect(&mut img, [3.3, 0.0], [10.0, 4.0], INK);
        assert_eq!(inked(&img).len(), 40);
    }

    #[test]
    fn polygon_fills_an_l_shape_and_not_its_notch() {
        let mut img = blank(8, 8);
        let l = [
            [0.0, 0.0],
            [8.0, 0.0],
            [8.0, 4.0],
            [4.0, 4.0],
            [4.0, 8.0],
            [0.0, 8.0],
        ];
        fill_polygon(&mut img, &l, INK);
        assert_eq!(inked(&img).len(), 64 - 16);
        assert_eq!(img.get_pixel(6, 6).0, [0, 0, 0]);
        assert_eq!(img.get_pixel(6, 1).0, INK);
        assert_eq!(img.get_pixel(1, 6).0, INK);
    }

    #[test]
    fn containment_agrees_with_filling() {
        let l = [
            [0.0, 0.0],
            [8.0, 0.0],
            [8.0, 4.0],
            [4.0, 4.0],
            [4.0, 8.0],
            [0.0, 8.0],
        ];
        let mut img = blank(8, 8);
        fill_polygon(&mut img, &l, INK);
        for (x, y, px) in img.enumerate_pixels() {
            let centre = [f64::from(x) + 0.5, f64::from(y) + 0.5];
            assert_eq!(
                point_in_polygon(&l, centre[0], centre[1]),
                px.0 == INK,
                "at {centre:?}"
            );
        }
        assert!(!point_in_polygon(&[], 0.0, 0.0));
    }

    #[test]
    fn rimmed_rect_has_a_one_pixel_rim() {
        let mut img = blank(6, 6);
        fill_rect_rimmed(&mut img, [1.0, 1.0], [5.0, 5.0], INK, [1, 1, 1]);
        assert_eq!(inked(&img), [(2, 2), (3, 2), (2, 3), (3, 3)]);
        assert_eq!(img.get_pixel(1, 1).0, [1, 1, 1]);
        assert_eq!(img.get_pixel(4, 3).0, [1, 1, 1]);
        assert_eq!(img.get_pixel(5, 5).0, [0, 0, 0]);
    }

    #[test]
    fn segment_covers_its_neighbourhood_only() {
        let mut img = blank(20, 20);
        stroke_segment(&mut img, [2.0, 10.0], [18.0, 10.0], 1.0, INK);
        for (x, y) in inked(&img) {
            assert!((9..=10).contains(&y) && (1..=18).contains(&x), "{x},{y}");
        }
        assert_eq!(img.get_pixel(10, 9).0, INK);
        assert_eq!(img.get_pixel(10, 10).0, INK);
        assert_eq!(img.get_pixel(10, 11).0, [0, 0, 0]);
    }

    #[test]
    fn primitives_clip_and_survive_wild_coordinates() {
        // a huge rectangle is clipped to the whole image
        let mut img = blank(5, 5);
        fill_rect(&mut img, [-1e300, -1e300], [1e300, 1e300], INK);
        assert_eq!(inked(&img).len(), 25);
        // NaN corners, a NaN vertex, no vertices and pixels outside paint nothing
        let mut img = blank(5, 5);
        fill_rect(&mut img, [-1e300, f64::NAN], [1e300, 1e300], INK);
        stroke_segment(&mut img, [f64::NAN, 0.0], [1e18, -1e18], 3.0, INK);
        fill_polygon(
            &mut img,
            &[[-9.0, -9.0], [99.0, -9.0], [f64::NAN, 99.0]],
            INK,
        );
        fill_polygon(&mut img, &[], INK);
        put(&mut img, -1, i64::MAX, INK);
        assert_eq!(inked(&img), []);
        // a 10⁹-pixel arrowhead keeps only its tip's pixels inside the image
        arrowhead(&mut img, [2.5, 2.5], [1.0, 0.0], 1e9, INK);
        assert_eq!(inked(&img), [(0, 1), (0, 2), (1, 2), (0, 3)]);
    }

    #[test]
    fn shade_darkens() {
        assert_eq!(shade([200, 100, 0], 0.5), [100, 50, 0]);
        assert_eq!(shade([200, 100, 0], 2.0), [200, 100, 0]);
    }
}
