//! The one font of every plot, registered with plotters' ab_glyph backend on first use.

use plotters::style::FontStyle;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, `fonts/LICENSE-DejaVu.txt`): it has ϕ, θ, ± and °.
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The family name plots ask for.
pub const FAMILY: &str = "sans-serif";

/// Registers the font once per process; later calls do nothing.
pub fn ensure_registered() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid font, checked by the tests; a failure would only leave
        // text undrawn.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS);
    });
}
