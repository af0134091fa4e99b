//! A 5×7 pixel font drawn straight into an RGB buffer, for labels on
//! pictures and plots without any system font (plotters without its `ttf`
//! feature cannot draw text). Upper-case letters, digits and a few
//! symbols; lower case is drawn as upper case, anything else as a box.

/// Glyph rows, top first; `#` is a set pixel.
fn glyph(c: char) -> [&'static str; 7] {
    match c.to_ascii_uppercase() {
        ' ' => [
            ".....", ".....", ".....", ".....", ".....", ".....", ".....",
        ],
        '0' => [
            ".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###.",
        ],
        '1' => [
            "..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###.",
        ],
        '2' => [
            ".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####",
        ],
        '3' => [
            "####.", "....#", "....#", ".###.", "....#", "....#", "####.",
        ],
        '4' => [
            "...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#.",
        ],
        '5' => [
            "#####", "#....", "####.", "....#", "....#", "#...#", ".###.",
        ],
        '6' => [
            ".###.", "#....", "#....", "####.", "#...#", "#...#", ".###.",
        ],
        '7' => [
            "#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#...",
        ],
        '8' => [
            ".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###.",
        ],
        '9' => [
            ".###.", "#...#", "#...#", ".####", "....#", "....#", ".###.",
        ],
        'A' => [
            ".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#",
        ],
        'B' => [
            "####.", "#...#", "#...#", "####.", "#...#", "#...#", "####.",
        ],
        'C' => [
            ".###.", "#...#", "#....", "#....", "#....", "#...#", ".###.",
        ],
        'D' => [
            "####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####.",
        ],
        'E' => [
            "#####", "#....", "#....", "####.", "#....", "#....", "#####",
        ],
        'F' => [
            "#####", "#....", "#....", "####.", "#....", "#....", "#....",
        ],
        'G' => [
            ".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####",
        ],
        'H' => [
            "#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#",
        ],
        'I' => [
            ".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###.",
        ],
        'J' => [
            "..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##..",
        ],
        'K' => [
            "#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#",
        ],
        'L' => [
            "#....", "#....", "#....", "#....", "#....", "#....", "#####",
        ],
        'M' => [
            "#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#",
        ],
        'N' => [
            "#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#",
        ],
        'O' => [
            ".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.",
        ],
        'P' => [
            "####.", "#...#", "#...#", "####.", "#....", "#....", "#....",
        ],
        'Q' => [
            ".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#",
        ],
        'R' => [
            "####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#",
        ],
        'S' => [
            ".####", "#....", "#....", ".###.", "....#", "....#", "####.",
        ],
        'T' => [
            "#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..",
        ],
        'U' => [
            "#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###.",
        ],
        'V' => [
            "#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#..",
        ],
        'W' => [
            "#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#.",
        ],
        'X' => [
            "#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#",
        ],
        'Y' => [
            "#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#..",
        ],
        'Z' => [
            "#####", "....#", "...#.", "..#..", ".#...", "#....", "#####",
        ],
        '.' => [
            ".....", ".....", ".....", ".....", ".....", ".##..", ".##..",
        ],
        ',' => [
            ".....", ".....", ".....", ".....", ".##..", "..#..", ".#...",
        ],
        ':' => [
            ".....", ".##..", ".##..", ".....", ".##..", ".##..", ".....",
        ],
        '-' => [
            ".....", ".....", ".....", "#####", ".....", ".....", ".....",
        ],
        '+' => [
            ".....", "..#..", "..#..", "#####", "..#..", "..#..", ".....",
        ],
        '=' => [
            ".....", ".....", "#####", ".....", "#####", ".....", ".....",
        ],
        '/' => [
            "....#", "....#", "...#.", "..#..", ".#...", "#....", "#....",
        ],
        '%' => [
            "##..#", "##..#", "...#.", "..#..", ".#...", "#..##", "#..##",
        ],
        '(' => [
            "...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#.",
        ],
        ')' => [
            ".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#...",
        ],
        '<' => [
            "...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#.",
        ],
        '>' => [
            ".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#...",
        ],
        '_' => [
            ".....", ".....", ".....", ".....", ".....", ".....", "#####",
        ],
        '\'' => [
            "..#..", "..#..", ".#...", ".....", ".....", ".....", ".....",
        ],
        _ => [
            "#####", "#...#", "#...#", "#...#", "#...#", "#...#", "#####",
        ],
    }
}

pub const GLYPH_WIDTH: usize = 5;
pub const GLYPH_HEIGHT: usize = 7;
/// Advance per character in font pixels (one pixel of spacing).
const ADVANCE: usize = GLYPH_WIDTH + 1;

/// Width in image pixels of `text` drawn at `scale`.
pub fn text_width(text: &str, scale: usize) -> usize {
    let n = text.chars().count();
    if n == 0 {
        0
    } else {
        (n * ADVANCE - 1) * scale
    }
}

/// A text to draw on a finished picture: its top-left corner, reading
/// left to right or (vertical) bottom to top.
pub struct Label {
    pub x: i64,
    pub y: i64,
    pub text: String,
    pub vertical: bool,
    pub rgb: [u8; 3],
}

/// Draw `labels` at `scale` into the RGB8 `pixels` of a `width` × `height`
/// picture and encode it as PNG (the plots draw lines with plotters and
/// every text with this font).
pub fn labelled_png(
    mut pixels: Vec<u8>,
    width: usize,
    height: usize,
    labels: &[Label],
    scale: usize,
) -> Result<Vec<u8>, String> {
    let mut canvas = Canvas {
        pixels: &mut pixels,
        width,
        height,
    };
    for l in labels {
        if l.vertical {
            canvas.text_vertical(l.x, l.y, &l.text, l.rgb, scale);
        } else {
            canvas.text(l.x, l.y, &l.text, l.rgb, scale);
        }
    }
    let image = image::RgbImage::from_raw(width as u32, height as u32, pixels)
        .ok_or_else(|| "plot: buffer size".to_string())?;
    crate::render::encode_png(&image).map_err(|e| e.to_string())
}

/// An RGB8 image buffer, row-major, to draw text into.
pub struct Canvas<'a> {
    pub pixels: &'a mut [u8],
    pub width: usize,
    pub height: usize,
}

impl Canvas<'_> {
    fn set(&mut self, x: i64, y: i64, rgb: [u8; 3]) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let k = 3 * (y as usize * self.width + x as usize);
        self.pixels[k..k + 3].copy_from_slice(&rgb);
    }

    /// Draw `text` with its top-left corner at (x, y); each font pixel is
    /// `scale` × `scale` image pixels. Pixels outside the image are skipped.
    pub fn text(&mut self, x: i64, y: i64, text: &str, rgb: [u8; 3], scale: usize) {
        for (u, v) in text_pixels(text, scale) {
            self.set(x + u, y + v, rgb);
        }
    }

    /// `text` rotated a quarter turn counter-clockwise (reading bottom to
    /// top), its bounding box's top-left corner at (x, y).
    pub fn text_vertical(&mut self, x: i64, y: i64, text: &str, rgb: [u8; 3], scale: usize) {
        let length = text_width(text, scale) as i64;
        for (u, v) in text_pixels(text, scale) {
            // Font (u, v) → image (v, length - 1 - u).
            self.set(x + v, y + length - 1 - u, rgb);
        }
    }
}

/// The set image pixels of `text` at `scale`, as offsets (along the text,
/// down) from its top-left corner.
fn text_pixels(text: &str, scale: usize) -> impl Iterator<Item = (i64, i64)> + '_ {
    let s = scale.max(1) as i64;
    text.chars().enumerate().flat_map(move |(i, c)| {
        let left = (i * ADVANCE) as i64 * s;
        glyph(c)
            .into_iter()
            .enumerate()
            .flat_map(move |(row, bits)| {
                bits.bytes()
                    .enumerate()
                    .filter(|&(_, b)| b == b'#')
                    .flat_map(move |(col, _)| {
                        (0..s * s)
                            .map(move |k| (left + col as i64 * s + k % s, row as i64 * s + k / s))
                    })
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_glyph_is_five_by_seven() {
        let chars = " 0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.,:-+=/%()<>_?'";
        for c in chars.chars() {
            for row in glyph(c) {
                assert_eq!(row.len(), GLYPH_WIDTH, "{c:?}");
                assert!(row.bytes().all(|b| b == b'#' || b == b'.'), "{c:?}");
            }
        }
        // Distinct glyphs for the characters a plot needs.
        let mut seen = std::collections::HashSet::new();
        for c in "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.-+%()/='".chars() {
            assert!(seen.insert(glyph(c)), "{c:?} duplicates another glyph");
        }
    }

    #[test]
    fn text_sets_exactly_the_glyph_pixels() {
        let (w, h) = (20, 10);
        let mut px = vec![0u8; 3 * w * h];
        let mut canvas = Canvas {
            pixels: &mut px,
            width: w,
            height: h,
        };
        canvas.text(1, 2, "1", [255, 0, 0], 1);
        let set: usize = px.chunks(3).filter(|p| p[0] == 255).count();
        let expected: usize = glyph('1')
            .iter()
            .map(|r| r.bytes().filter(|&b| b == b'#').count())
            .sum();
        assert_eq!(set, expected);
        // The top of the 1 (row 0, column 2) lands at (1 + 2, 2).
        assert_eq!(px[3 * (2 * w + 3)], 255);
        assert_eq!(text_width("10", 2), 22);
    }

    #[test]
    fn vertical_text_is_the_transpose_and_clipping_is_safe() {
        let (w, h) = (10, 10);
        let mut px = vec![0u8; 3 * w * h];
        let mut canvas = Canvas {
            pixels: &mut px,
            width: w,
            height: h,
        };
        canvas.text_vertical(0, 0, "L", [9, 9, 9], 1);
        // The L's bottom bar (row 6) becomes the column x = 6, full height 5.
        let column: usize = (0..5).filter(|y| px[3 * (y * w + 6)] == 9).count();
        assert_eq!(column, 5);
        let mut canvas = Canvas {
            pixels: &mut px,
            width: w,
            height: h,
        };
        canvas.text(-3, 8, "WWW", [1, 1, 1], 3);
    }
}
