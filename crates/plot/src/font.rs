//! The figures' font: DejaVu Sans, whose bytes the `dejavu` crate compiles into the binary, so
//! that a figure renders the same on a server with no fonts installed. (It is the font the
//! reproduction report's figures were first drawn with from the system's files; the glyphs are
//! the same, and so are the figures' pixels.)

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::PlotError;

/// Registers the font plotters draws text with (once per process). plotters' ab_glyph backend
/// has no font of its own, so without this every text would fail to draw.
pub fn init_fonts() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded DejaVu Sans does not parse".to_owned())
    })
    .clone()
    .map_err(PlotError::Font)
}
