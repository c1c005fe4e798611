//! Text on the final image: Noto Sans Mono glyphs, pre-rasterised and anti-aliased
//! (`noto-sans-mono-bitmap`, 16 px, basic Latin), blended with their coverage.

use crate::colour::Colour;
use image::RgbImage;
use noto_sans_mono_bitmap::{FontWeight, RasterHeight, get_raster, get_raster_width};

/// Height of a text line \[pixels\].
pub const LINE_HEIGHT: u32 = 16;

/// Advance of one character \[pixels\].
pub fn char_width() -> u32 {
    get_raster_width(FontWeight::Regular, RasterHeight::Size16) as u32
}

/// Width of `text` \[pixels\].
pub fn text_width(text: &str) -> u32 {
    text.chars().count() as u32 * char_width()
}

/// Draw `text` with its top-left corner at `(x, y)`; characters outside basic Latin are drawn
/// as `?`, pixels outside the image are skipped.
pub fn draw_text(img: &mut RgbImage, x: i64, y: i64, text: &str, colour: Colour) {
    let cw = char_width() as i64;
    for (k, ch) in text.chars().enumerate() {
        let Some(glyph) = get_raster(ch, FontWeight::Regular, RasterHeight::Size16)
            .or_else(|| get_raster('?', FontWeight::Regular, RasterHeight::Size16))
        else {
            continue;
        };
        for (gy, row) in glyph.rows().enumerate() {
            for (gx, &a) in row.iter().enumerate() {
                let (px, py) = (x + k as i64 * cw + gx as i64, y + gy as i64);
                if a == 0
                    || px < 0
                    || py < 0
                    || px >= img.width() as i64
                    || py >= img.height() as i64
                {
                    continue;
                }
                let p = img.get_pixel_mut(px as u32, py as u32);
                let t = a as f32 / 255.0;
                for c in 0..3 {
                    p.0[c] = (p.0[c] as f32 * (1.0 - t) + colour.0[c] as f32 * t).round() as u8;
                }
            }
        }
    }
}
