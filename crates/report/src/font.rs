//! The embedded font: DejaVu Sans from the `dejavu` crate, registered once as `sans-serif`,
//! so that text renders on a bare machine without system fonts or fontconfig.

use std::sync::Once;

/// Registers DejaVu Sans as the `sans-serif` family (idempotent).
pub fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid font shipped by the `dejavu` crate; a failure here would be a
        // broken build of that crate, and text would then be missing rather than wrong.
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Bold,
            dejavu::sans::bold(),
        );
    });
}
