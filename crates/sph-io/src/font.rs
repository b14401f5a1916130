//! The vendored DejaVu Sans, registered once with plotters so text never depends on
//! system fonts (rust-ecosystem §5; licence in assets/fonts/README).

use crate::IoError;
use plotters::style::{FontStyle, register_font};
use std::sync::OnceLock;

/// DejaVu Sans 2.37, embedded at compile time.
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The family name our text styles use. Also registered as `"sans-serif"`, the family
/// plotters uses for axis tick labels by default.
pub(crate) const FAMILY: &str = "sans-serif";

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Register the font (first call only); every drawing entry point calls this.
pub(crate) fn ensure_font() -> Result<(), IoError> {
    REGISTERED
        .get_or_init(|| {
            register_font(FAMILY, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(IoError::Draw)
}
