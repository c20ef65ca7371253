//! A small bitmap font of our own design for map labels and legends.
//!
//! Glyphs are 5 × 9 pixel cells: rows 0–6 hold capitals, digits and ascenders (the cap height is
//! 7), rows 7–8 hold descenders (`g j p q y , ;`). Each glyph advances 6 pixels, so one pixel of
//! space separates neighbours. Printable ASCII (`' '..='~'`) is covered, lower case included;
//! any other character is drawn as `?`. Text is scaled by whole pixels (`scale` = 2 doubles every
//! pixel) and can carry a 1-pixel halo of another colour so it stays readable on any background.
//!
//! The glyphs live in `SHEET` as a picture (`#` = ink, `.` = paper) that is parsed at compile
//! time, so a malformed sheet fails the build rather than a run.
//!
//! Why our own font and not a font crate: text drawn with a TrueType rasteriser needs a font file the
//! project would have to ship (and license), and its anti-aliased pixels vary with the rasteriser's
//! version; this font gives the same pixels everywhere, which the pinned map and plot tests rely on.

use image::RgbImage;

use super::raster::put;

/// Width of a glyph cell in pixels at scale 1.
pub const GLYPH_WIDTH: u32 = 5;
/// Height of a glyph cell (cap height plus descenders) in pixels at scale 1.
pub const GLYPH_HEIGHT: u32 = 9;
/// Height of capitals and digits in pixels at scale 1 (the baseline lies below this row).
pub const CAP_HEIGHT: u32 = 7;
/// Horizontal distance from one glyph's left edge to the next one's at scale 1.
pub const ADVANCE: u32 = GLYPH_WIDTH + 1;

/// First character in the sheet.
const FIRST: u8 = b' ';
/// Number of glyphs in the sheet (`' '..='~'`).
const COUNT: usize = 95;
/// Glyphs per band of the sheet.
const COLS: usize = 16;

/// The font as a picture: bands of up to 16 glyphs, nine text lines per band, glyphs separated
/// by one space, bands separated by an empty line. Band contents, in order:
/// `` !"#$%&'()*+,-./``, `0123456789:;<=>?`, `@ABCDEFGHIJKLMNO`, `PQRSTUVWXYZ[\]^_`,
/// `` `abcdefghijklmno``, `pqrstuvwxyz{|}~`.
const SHEET: &str = "\
..... ..#.. .#.#. .#.#. ..#.. ##... .##.. ..#.. ...#. .#... ..... ..... ..... ..... ..... ....#
..... ..#.. .#.#. .#.#. .#### ##..# #..#. ..#.. ..#.. ..#.. ..#.. ..#.. ..... ..... ..... ...#.
..... ..#.. ..... ##### #.#.. ...#. #.#.. ..... .#... ...#. #.#.# ..#.. ..... ..... ..... ...#.
..... ..#.. ..... .#.#. .###. ..#.. .#... ..... .#... ...#. .###. ##### ..... .###. ..... ..#..
..... ..#.. ..... ##### ..#.# .#... #.#.# ..... .#... ...#. #.#.# ..#.. ..... ..... ..... .#...
..... ..... ..... .#.#. ####. #..## #..#. ..... ..#.. ..#.. ..#.. ..#.. .##.. ..... .##.. .#...
..... ..#.. ..... .#.#. ..#.. ...## .##.# ..... ...#. .#... ..... ..... .##.. ..... .##.. #....
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..#.. ..... ..... .....
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .#... ..... ..... .....

.###. ..#.. .###. ##### ...#. ##### ..##. ##### .###. .###. ..... ..... ...#. ..... .#... .###.
#...# .##.. #...# ...#. ..##. #.... .#... ....# #...# #...# .##.. .##.. ..#.. ..... ..#.. #...#
#..## ..#.. ....# ..#.. .#.#. ####. #.... ...#. #...# #...# .##.. .##.. .#... ##### ...#. ....#
#.#.# ..#.. ...#. ...#. #..#. ....# ####. ..#.. .###. .#### ..... ..... #.... ..... ....# ...#.
##..# ..#.. ..#.. ....# ##### ....# #...# .#... #...# ....# .##.. .##.. .#... ##### ...#. ..#..
#...# ..#.. .#... #...# ...#. #...# #...# .#... #...# ...#. .##.. .##.. ..#.. ..... ..#.. .....
.###. .###. ##### .###. ...#. .###. .###. .#... .###. .##.. ..... ..#.. ...#. ..... .#... ..#..
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .#... ..... ..... ..... .....
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .....

.###. .###. ####. .###. ###.. ##### ##### .###. #...# .###. ..### #...# #.... #...# #...# .###.
#...# #...# #...# #...# #..#. #.... #.... #...# #...# ..#.. ...#. #..#. #.... ##.## #...# #...#
#.### #...# #...# #.... #...# #.... #.... #.... #...# ..#.. ...#. #.#.. #.... #.#.# ##..# #...#
#.#.# ##### ####. #.... #...# ####. ####. #.### ##### ..#.. ...#. ##... #.... #.#.# #.#.# #...#
#.### #...# #...# #.... #...# #.... #.... #...# #...# ..#.. ...#. #.#.. #.... #...# #..## #...#
#.... #...# #...# #...# #..#. #.... #.... #...# #...# ..#.. #..#. #..#. #.... #...# #...# #...#
.###. #...# ####. .###. ###.. ##### #.... .#### #...# .###. .##.. #...# ##### #...# #...# .###.
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .....
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .....

####. .###. ####. .#### ##### #...# #...# #...# #...# #...# ##### .###. #.... .###. ..#.. .....
#...# #...# #...# #.... ..#.. #...# #...# #...# #...# #...# ....# .#... .#... ...#. .#.#. .....
#...# #...# #...# #.... ..#.. #...# #...# #...# .#.#. .#.#. ...#. .#... .#... ...#. #...# .....
####. #...# ####. .###. ..#.. #...# #...# #.#.# ..#.. ..#.. ..#.. .#... ..#.. ...#. ..... .....
#.... #.#.# #.#.. ....# ..#.. #...# #...# #.#.# .#.#. ..#.. .#... .#... ...#. ...#. ..... .....
#.... #..#. #..#. ....# ..#.. #...# .#.#. #.#.# #...# ..#.. #.... .#... ...#. ...#. ..... .....
#.... .##.# #...# ####. ..#.. .###. ..#.. .#.#. #...# ..#.. ##### .###. ....# .###. ..... .....
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... #####
..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... ..... .....

.#... ..... #.... ..... ....# ..... ..##. ..... #.... ..#.. ...#. #.... .##.. ..... ..... .....
..#.. ..... #.... ..... ....# ..... .#..# ..... #.... ..... ..... #.... ..#.. ..... ..... .....
..... .###. ####. .#### .#### .###. .#... .#### ####. .##.. ..##. #..#. ..#.. ##.#. ####. .###.
..... ....# #...# #.... #...# #...# ###.. #...# #...# ..#.. ...#. #.#.. ..#.. #.#.# #...# #...#
..... .#### #...# #.... #...# ##### .#... #...# #...# ..#.. ...#. ##... ..#.. #.#.# #...# #...#
..... #...# #...# #.... #...# #.... .#... #...# #...# ..#.. ...#. #.#.. ..#.. #.#.# #...# #...#
..... .#### ####. .#### .#### .###. .#... .#### #...# .###. ...#. #..#. .###. #.#.# #...# .###.
..... ..... ..... ..... ..... ..... ..... ....# ..... ..... #..#. ..... ..... ..... ..... .....
..... ..... ..... ..... ..... ..... ..... .###. ..... ..... .##.. ..... ..... ..... ..... .....

..... ..... ..... ..... .#... ..... ..... ..... ..... ..... ..... ...## ..#.. ##... .....
..... ..... ..... ..... .#... ..... ..... ..... ..... ..... ..... ..#.. ..#.. ..#.. .....
####. .#### #.##. .#### ###.. #...# #...# #...# #...# #...# ##### ..#.. ..#.. ..#.. .#...
#...# #...# ##..# #.... .#... #...# #...# #...# .#.#. #...# ...#. .#... ..#.. ...#. #.#.#
#...# #...# #.... .###. .#... #...# #...# #.#.# ..#.. #...# ..#.. ..#.. ..#.. ..#.. ...#.
#...# #...# #.... ....# .#..# #...# .#.#. #.#.# .#.#. #...# .#... ..#.. ..#.. ..#.. .....
####. .#### #.... ####. ..##. .#### ..#.. .#.#. #...# .#### ##### ...## ..#.. ##... .....
#.... ....# ..... ..... ..... ..... ..... ..... ..... ....# ..... ..... ..#.. ..... .....
#.... ....# ..... ..... ..... ..... ..... ..... ..... .###. ..... ..... ..#.. ..... .....";

/// One bit mask (5 low bits, leftmost pixel highest) per glyph row.
static GLYPHS: [[u8; GLYPH_HEIGHT as usize]; COUNT] = parse_sheet(SHEET);

/// Parses [`SHEET`] into row masks; panics (at compile time) on any malformed line.
const fn parse_sheet(sheet: &str) -> [[u8; GLYPH_HEIGHT as usize]; COUNT] {
    let b = sheet.as_bytes();
    let (w, h) = (GLYPH_WIDTH as usize, GLYPH_HEIGHT as usize);
    let mut out = [[0u8; GLYPH_HEIGHT as usize]; COUNT];
    let mut i = 0;
    let mut line = 0;
    while i < b.len() {
        // one text line: [start, end)
        let start = i;
        while i < b.len() && b[i] != b'\n' {
            i += 1;
        }
        let end = i;
        i += 1;
        if end == start {
            continue;
        }
        let (band, row) = (line / h, line % h);
        let first = band * COLS;
        let expected = if COUNT - first < COLS {
            COUNT - first
        } else {
            COLS
        };
        assert!(first < COUNT, "font sheet: too many bands");
        // cells of this line
        let mut col = 0;
        let mut p = start;
        while p < end {
            assert!(col < expected, "font sheet: too many cells in a line");
            assert!(p + w <= end, "font sheet: short cell");
            let mut bits = 0u8;
            let mut k = 0;
            while k < w {
                bits <<= 1;
                match b[p + k] {
                    b'#' => bits |= 1,
                    b'.' => {}
                    _ => panic!("font sheet: cells hold only '#' and '.'"),
                }
                k += 1;
            }
            out[first + col][row] = bits;
            p += w;
            if p < end {
                assert!(b[p] == b' ', "font sheet: cells are separated by one space");
                p += 1;
            }
            col += 1;
        }
        assert!(col == expected, "font sheet: too few cells in a line");
        line += 1;
    }
    assert!(
        line == h * COUNT.div_ceil(COLS),
        "font sheet: wrong number of lines"
    );
    out
}

/// Row masks of the glyph drawn for `c` (`?` for characters outside printable ASCII).
fn glyph(c: char) -> &'static [u8; GLYPH_HEIGHT as usize] {
    let index = u32::from(c)
        .checked_sub(u32::from(FIRST))
        .filter(|&i| (i as usize) < COUNT)
        .unwrap_or(u32::from(b'?' - FIRST));
    &GLYPHS[index as usize]
}

/// Width in pixels of `text` drawn at `scale` (no halo): `chars × 6 × scale − scale`, 0 for
/// empty text or scale 0.
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = u32::try_from(text.chars().count()).unwrap_or(u32::MAX);
    (n.saturating_mul(ADVANCE).saturating_sub(1)).saturating_mul(scale)
}

/// Height in pixels of a line of text at `scale`, descenders included (no halo).
pub fn text_height(scale: u32) -> u32 {
    GLYPH_HEIGHT.saturating_mul(scale)
}

/// Calls `ink(x, y)` for every inked pixel of `text` with its top-left corner at (`x`, `y`).
fn for_each_ink(text: &str, x: i64, y: i64, scale: u32, mut ink: impl FnMut(i64, i64)) {
    let s = i64::from(scale);
    let mut left = x;
    for c in text.chars() {
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..GLYPH_WIDTH {
                if bits & (1 << (GLYPH_WIDTH - 1 - col)) == 0 {
                    continue;
                }
                let (px, py) = (left + i64::from(col) * s, y + row as i64 * s);
                for dy in 0..s {
                    for dx in 0..s {
                        ink(px + dx, py + dy);
                    }
                }
            }
        }
        left += i64::from(ADVANCE) * s;
    }
}

/// Draws `text` with its top-left corner at pixel (`x`, `y`), one line, clipped to the image.
/// The ink covers at most [`text_width`] × [`text_height`] pixels from that corner.
pub fn draw_text(img: &mut RgbImage, x: i32, y: i32, text: &str, colour: [u8; 3], scale: u32) {
    for_each_ink(text, x.into(), y.into(), scale, |px, py| {
        put(img, px, py, colour)
    });
}

/// Like [`draw_text`], with a 1-pixel `halo` of another colour around every inked pixel (its 8
/// neighbours), so the text reads on any background. The halo reaches one pixel beyond the box
/// of [`draw_text`] on every side.
pub fn draw_text_with_halo(
    img: &mut RgbImage,
    x: i32,
    y: i32,
    text: &str,
    colour: [u8; 3],
    halo: [u8; 3],
    scale: u32,
) {
    let (x, y) = (i64::from(x), i64::from(y));
    for_each_ink(text, x, y, scale, |px, py| {
        for dy in -1..=1 {
            for dx in -1..=1 {
                put(img, px + dx, py + dy, halo);
            }
        }
    });
    for_each_ink(text, x, y, scale, |px, py| put(img, px, py, colour));
}

#[cfg(test)]
mod tests {
    use super::*;

    const INK: [u8; 3] = [200, 10, 30];
    const HALO: [u8; 3] = [1, 2, 3];
    const PAPER: [u8; 3] = [255, 255, 255];

    fn paper(w: u32, h: u32) -> RgbImage {
        RgbImage::from_pixel(w, h, image::Rgb(PAPER))
    }

    /// Pixels of `colour` as (x, y), in scan order.
    fn pixels_of(img: &RgbImage, colour: [u8; 3]) -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0 == colour)
            .map(|(x, y, _)| (x, y))
            .collect()
    }

    #[test]
    fn width_and_height_follow_advance_and_scale() {
        assert_eq!(text_width("", 1), 0);
        assert_eq!(text_width("A", 1), 5);
        assert_eq!(text_width("AB", 1), 11);
        assert_eq!(text_width("Mug", 2), 34);
        assert_eq!(text_width("Mug", 0), 0);
        assert_eq!(text_height(3), 27);
    }

    #[test]
    fn text_ink_stays_inside_its_box() {
        let mut img = paper(60, 40);
        let (x, y, scale) = (7, 5, 2);
        draw_text(&mut img, x, y, "Hg|", INK, scale);
        let ink = pixels_of(&img, INK);
        assert!(!ink.is_empty());
        let (w, h) = (text_width("Hg|", scale), text_height(scale));
        for &(px, py) in &ink {
            assert!(
                px >= 7 && px < 7 + w && py >= 5 && py < 5 + h,
                "ink at {px},{py}"
            );
        }
        // 'H' reaches the left edge and the cap line; 'g' and '|' reach the descender row
        assert!(ink.iter().any(|&(px, _)| px == 7));
        assert!(ink.iter().any(|&(_, py)| py == 5));
        assert!(ink.iter().any(|&(_, py)| py == 5 + h - 1));
        // everything else is untouched
        assert_eq!(ink.len() + pixels_of(&img, PAPER).len(), 60 * 40);
    }

    #[test]
    fn letter_l_is_a_column_and_a_foot() {
        let mut img = paper(5, 9);
        draw_text(&mut img, 0, 0, "L", INK, 1);
        let ink = pixels_of(&img, INK);
        let mut expected: Vec<(u32, u32)> = (0..7).map(|y| (0, y)).collect();
        expected.extend((1..5).map(|x| (x, 6)));
        expected.sort_by_key(|&(x, y)| (y, x));
        assert_eq!(ink, expected);
    }

    #[test]
    fn every_printable_glyph_but_space_has_ink_and_space_has_none() {
        for c in ' '..='~' {
            let inked = glyph(c).iter().any(|&row| row != 0);
            assert_eq!(inked, c != ' ', "glyph {c:?}");
        }
        // distinct characters look distinct
        for a in '!'..='~' {
            for b in '!'..a {
                assert_ne!(glyph(a), glyph(b), "{a:?} and {b:?} share a glyph");
            }
        }
    }

    #[test]
    fn unknown_characters_draw_a_question_mark() {
        assert_eq!(glyph('é'), glyph('?'));
        assert_eq!(glyph('\n'), glyph('?'));
        assert_eq!(text_width("é", 1), 5);
    }

    #[test]
    fn halo_surrounds_ink_one_pixel_out() {
        let mut img = paper(30, 20);
        draw_text_with_halo(&mut img, 4, 3, "I", INK, HALO, 1);
        let ink = pixels_of(&img, INK);
        let halo = pixels_of(&img, HALO);
        assert!(!ink.is_empty() && !halo.is_empty());
        for &(px, py) in &halo {
            let near_ink = ink
                .iter()
                .any(|&(ix, iy)| ix.abs_diff(px) <= 1 && iy.abs_diff(py) <= 1);
            assert!(near_ink, "halo pixel {px},{py} touches no ink");
            assert!((4..=8).contains(&px) && (2..=10).contains(&py));
        }
        // ink is not overwritten by the halo of its neighbours
        assert_eq!(ink.len(), 11);
    }

    #[test]
    fn text_is_clipped_at_the_image_border() {
        let mut img = paper(8, 8);
        draw_text_with_halo(&mut img, -3, -4, "W", INK, HALO, 2);
        draw_text(&mut img, i32::MAX - 2, i32::MIN, "W", INK, 1);
        assert!(!pixels_of(&img, INK).is_empty());
    }

    #[test]
    #[ignore = "writes /tmp/font_specimen.png for a person to look at"]
    fn font_specimen_png() {
        let lines = [
            " !\"#$%&'()*+,-./0123456789:;<=>?",
            "@ABCDEFGHIJKLMNOPQRSTUVWXYZ[\\]^_",
            "`abcdefghijklmnopqrstuvwxyz{|}~",
            "DiningTable AlarmClock Refrigerator",
            "w = [0.10, 0.60, 0.30] (safe)",
        ];
        let mut img = paper(text_width(lines[3], 3) + 8, 5 * 32 + 8);
        for (i, line) in lines.iter().enumerate() {
            let y = 4 + 32 * i as i32;
            draw_text_with_halo(&mut img, 4, y, line, [30, 30, 30], [255, 200, 0], 3);
        }
        let path = std::path::Path::new("/tmp/font_specimen.png");
        crate::io::write_png(path, img.as_raw(), img.width(), img.height()).unwrap();
    }
}
