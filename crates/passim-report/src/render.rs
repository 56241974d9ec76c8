//! Turns a drawing into a figure file: every figure is drawn once as SVG (plotters'
//! SVG backend); a `.svg` file is that text, a `.png` file is it rasterised by `resvg`
//! (anti-aliased). Text is laid out and rasterised with the embedded DejaVu Sans only,
//! loaded from memory, so figures need no system fonts and are byte-identical on every
//! run. Files are written through a temporary name and a rename.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use crate::{OutputError, Result};

/// An [`OutputError::Failed`] with a formatted message.
macro_rules! failed {
    ($($arg:tt)*) => {
        OutputError::Failed(format!($($arg)*))
    };
}
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use resvg::{tiny_skia, usvg};

use crate::output::write_atomic;

/// The font every text uses, registered under [`FAMILY`].
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The font family name used everywhere (the SVG's generic `sans-serif`, which the
/// rasteriser maps to the embedded font).
pub const FAMILY: &str = "sans-serif";
/// The family name inside the embedded font file.
const FONT_NAME: &str = "DejaVu Sans";

/// A drawing surface of a figure.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The file formats of a figure, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// The drawing as SVG text.
    Svg,
    /// The drawing rasterised, anti-aliased.
    Png,
}

/// The format of `path` by its extension (`.svg` or `.png`, any case).
pub fn format_of(path: &Path) -> Result<Format> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(failed!(
            "{}: a figure file must end in .png or .svg (PDF is not written: convert the .svg)",
            path.display()
        )),
    }
}

/// Registers the embedded font with plotters once per process (it measures text with
/// it to lay figures out).
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(failed!("the embedded font DejaVuSans.ttf is not a valid font"))
    }
}

/// Converts a plotters error into an [`OutputError`].
pub fn de<E: std::fmt::Display>(e: E) -> OutputError {
    OutputError::Failed(format!("drawing failed: {e}"))
}

/// Draws a white canvas of `size` with `f` and returns the SVG text.
pub fn draw_svg(size: (u32, u32), f: impl FnOnce(&Area) -> Result<()>) -> Result<String> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        f(&root)?;
        root.present().map_err(de)?;
    }
    // Round joins and caps: data lines turn sharply (a jittering error), and mitred
    // corners would stick out of them as spikes.
    Ok(svg.replace(
        "<polyline fill=\"none\"",
        "<polyline fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
    ))
}

/// The fonts the rasteriser knows: the embedded one, as every generic family.
fn fontdb() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family(FONT_NAME);
        db.set_serif_family(FONT_NAME);
        db.set_monospace_family(FONT_NAME);
        Arc::new(db)
    })
    .clone()
}

/// Rasterises SVG text into PNG bytes (anti-aliased, at the SVG's own size).
pub fn rasterise(svg: &str) -> Result<Vec<u8>> {
    let options = usvg::Options {
        font_family: FONT_NAME.into(),
        fontdb: fontdb(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| failed!("cannot read the drawn SVG: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| failed!("cannot allocate a {}×{} image", size.width(), size.height()))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    encode_rgb_png(&pixmap)
}

/// PNG bytes of an opaque pixmap: RGB without the alpha channel, fast deflate
/// (`tiny-skia`'s own encoder writes RGBA at the default level, several times slower).
fn encode_rgb_png(pixmap: &tiny_skia::Pixmap) -> Result<Vec<u8>> {
    // Every pixel is opaque (drawn on white), so premultiplied colour is the colour.
    let rgb: Vec<u8> = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let mut out = Vec::with_capacity(rgb.len() / 8);
    {
        let mut encoder = png::Encoder::new(&mut out, pixmap.width(), pixmap.height());
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder
            .write_header()
            .map_err(|e| failed!("cannot encode the PNG: {e}"))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| failed!("cannot encode the PNG: {e}"))?;
    }
    Ok(out)
}

/// Draws a figure of `size` with `f` and writes it to `path` (SVG or PNG by extension).
pub fn write_figure(path: &Path, size: (u32, u32), f: impl FnOnce(&Area) -> Result<()>) -> Result<()> {
    write_atomic(path, &figure_bytes(path, size, f)?)
}

/// The bytes of the figure of `size` drawn by `f`, in the format `path`'s extension names
/// (SVG or PNG).
pub fn figure_bytes(path: &Path, size: (u32, u32), f: impl FnOnce(&Area) -> Result<()>) -> Result<Vec<u8>> {
    let format = format_of(path)?;
    let svg = draw_svg(size, f)?;
    Ok(match format {
        Format::Svg => svg.into_bytes(),
        Format::Png => rasterise(&svg)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> String {
        draw_svg((200, 100), |root| {
            root.draw(&PathElement::new(vec![(10, 90), (190, 10)], BLUE.stroke_width(3)))
                .map_err(de)?;
            root.draw(&Text::new("θ_R ω 1.5", (20, 20), (FAMILY, 20).into_font()))
                .map_err(de)
        })
        .expect("draws")
    }

    #[test]
    fn svg_is_svg_text_and_png_is_antialiased_and_repeatable() {
        let svg = sample();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{svg}");
        assert!(svg.contains("<polyline") && svg.contains("<text"));
        let png = rasterise(&svg).expect("rasterises");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
        assert_eq!(
            png,
            rasterise(&sample()).expect("rasterises"),
            "PNG bytes differ between runs"
        );
        // Anti-aliasing: a diagonal line leaves intermediate shades, not only its colour
        // and white.
        let pixmap = tiny_skia::Pixmap::decode_png(&png).expect("decodes");
        let shades: std::collections::BTreeSet<[u8; 4]> = pixmap
            .pixels()
            .iter()
            .map(|p| [p.red(), p.green(), p.blue(), p.alpha()])
            .collect();
        assert!(shades.len() > 20, "only {} shades: not anti-aliased", shades.len());
    }

    #[test]
    fn text_is_rendered_with_the_embedded_font() {
        // Text drawn: the rasterised image has dark pixels where the text is, which it
        // would not if no font were found.
        let svg = draw_svg((200, 60), |root| {
            root.draw(&Text::new("Hello", (10, 30), (FAMILY, 30).into_font()))
                .map_err(de)
        })
        .expect("draws");
        let pixmap = tiny_skia::Pixmap::decode_png(&rasterise(&svg).expect("rasterises")).expect("decodes");
        let dark = pixmap.pixels().iter().filter(|p| p.red() < 100).count();
        assert!(dark > 50, "no text rendered ({dark} dark pixels)");
    }

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(format_of(Path::new("a/b.svg")).ok(), Some(Format::Svg));
        assert_eq!(format_of(Path::new("b.PNG")).ok(), Some(Format::Png));
        let e = format_of(Path::new("b.pdf")).expect_err("refused").to_string();
        assert!(e.contains(".png or .svg"), "{e}");
    }
}
