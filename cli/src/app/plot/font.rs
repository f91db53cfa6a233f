//! The figures' text: a TrueType font loaded at run time from the system.

use super::*;
use plotters::style::text_anchor::Pos;
use plotters::style::{register_font, FontStyle};
use std::sync::OnceLock;

pub(super) const FONT_FAMILY: &str = "sans-serif";
pub(super) const FONT_ENV: &str = "DROPJUMP_PLOT_FONT";
pub(super) const FONT_PACKAGE: &str = "fonts-dejavu-core";
pub(super) const REGULAR_FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
];
pub(super) const BOLD_FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    "/usr/local/share/fonts/DejaVuSans-Bold.ttf",
];

/// Registers the system's DejaVu Sans (once per process) as plotters' "sans-serif".
pub(super) fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(load_font).clone()
}

pub(super) fn load_font() -> Result<(), String> {
    let custom = std::env::var_os(FONT_ENV).map(PathBuf::from);
    let regular = match &custom {
        Some(p) => Some(p.clone()).filter(|p| p.is_file()).ok_or_else(|| {
            format!(
                "plot: the font file {} (from {FONT_ENV}) does not exist",
                p.display()
            )
        })?,
        None => REGULAR_FONTS
            .iter()
            .map(PathBuf::from)
            .find(|p| p.is_file())
            .ok_or_else(|| {
                format!(
                "plot: no font found (looked for {}); install the Debian package `{FONT_PACKAGE}` \
                 (apt-get install {FONT_PACKAGE}) or set {FONT_ENV} to a .ttf file",
                REGULAR_FONTS[0]
            )
            })?,
    };
    register(&regular, FontStyle::Normal)?;
    // Bold for titles; without it plotters falls back to the regular face.
    if custom.is_none() {
        if let Some(bold) = BOLD_FONTS.iter().map(PathBuf::from).find(|p| p.is_file()) {
            register(&bold, FontStyle::Bold)?;
        }
    }
    Ok(())
}

pub(super) fn register(path: &Path, style: FontStyle) -> Result<(), String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("plot: cannot read font {}: {e}", path.display()))?;
    // plotters keeps fonts for the rest of the process and wants 'static bytes;
    // this runs at most once per style per process.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font(FONT_FAMILY, style, bytes)
        .map_err(|_| format!("plot: {} is not a usable TrueType font", path.display()))
}

pub(super) fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Normal)
}

pub(super) fn text_style(size: f64, pos: Pos) -> TextStyle<'static> {
    TextStyle::from(font(size)).pos(pos)
}

pub(super) fn bold(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Bold)
}
