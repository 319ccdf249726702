//! A plot's SVG rendered to the other formats: a 300 dpi PNG (resvg) and a vector PDF with its
//! text embedded (svg2pdf), both at the SVG's printed size and with the same bundled font.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

pub const DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// PNG pixels per inch.
const PNG_DPI: f32 = 300.0;
/// usvg reads an SVG's inches at CSS's 96 pixels each.
const CSS_DPI: f32 = 96.0;

/// A parsed plot.
pub struct Figure {
    tree: usvg::Tree,
}

impl Figure {
    pub fn parse(svg: &str) -> Result<Figure, usvg::Error> {
        Ok(Figure { tree: usvg::Tree::from_str(svg, &options())? })
    }

    pub fn png(&self) -> Result<Vec<u8>, String> {
        let scale = PNG_DPI / CSS_DPI;
        let size = self.tree.size().to_int_size().scale_by(scale).ok_or("an empty figure")?;
        let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("an empty figure")?;
        pixmap.fill(tiny_skia::Color::WHITE);
        resvg::render(&self.tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
        pixmap.encode_png().map_err(|e| e.to_string())
    }

    pub fn pdf(&self) -> Result<Vec<u8>, String> {
        svg2pdf::to_pdf(&self.tree, svg2pdf::ConversionOptions::default(), svg2pdf::PageOptions { dpi: CSS_DPI }).map_err(|e| e.to_string())
    }

    #[cfg(test)]
    pub fn tree(&self) -> &usvg::Tree {
        &self.tree
    }
}

/// Parsing options with the bundled font as the only one, under the name plotters writes.
fn options() -> usvg::Options<'static> {
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let fonts = FONTS.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(DEJAVU_SANS.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    });
    usvg::Options { fontdb: fonts.clone(), ..usvg::Options::default() }
}
