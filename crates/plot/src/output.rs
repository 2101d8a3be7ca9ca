//! The output file: PNG or SVG by its extension, written through a partial file and renamed
//! only when complete, so a failed plot never leaves a picture that looks good.

use crate::PlotError;
use crate::font;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Picture formats by extension.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Png,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(PlotError::Input(format!(
            "{}: the output must end in .png or .svg",
            path.display()
        ))),
    }
}

/// Checks the output name before any work is done.
pub fn check_output(path: &Path) -> Result<(), PlotError> {
    format_of(path).map(|_| ())
}

/// `<stem>.partial.<ext>` beside the destination (plotters picks the encoder by extension).
fn partial(path: &Path) -> PathBuf {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("png");
    path.with_extension(format!("partial.{ext}"))
}

/// Writes a PNG or SVG of `size` pixels to `path`: `png` and `svg` draw the same picture on
/// the two backends (both call one generic drawing function).
pub fn write<P, S>(path: &Path, size: (u32, u32), png: P, svg: S) -> Result<(), PlotError>
where
    P: FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
    S: FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
{
    font::ensure_registered();
    let format = format_of(path)?;
    let tmp = partial(path);
    let fail = |m: String| {
        let _ = std::fs::remove_file(&tmp);
        PlotError::Write(format!("{}: cannot draw the plot: {m}", path.display()))
    };
    match format {
        Format::Png => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            png(root).map_err(fail)?;
        }
        Format::Svg => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            svg(root).map_err(fail)?;
        }
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        PlotError::Write(format!("{}: cannot write: {e}", path.display()))
    })
}
