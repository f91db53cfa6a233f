//! Time-series line charts with their axes, legend and tick labels.

use super::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Smallest and largest finite value, if any.
pub(super) fn finite_range<'a>(values: impl IntoIterator<Item = &'a f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A non-empty axis range around [lo, hi] with `pad` (fraction) on each side.
pub(super) fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > 0.0 {
        (lo - pad * span, hi + pad * span)
    } else {
        let d = if lo.abs() > 0.0 { 0.05 * lo.abs() } else { 1.0 };
        (lo - d, hi + d)
    }
}

/// Runs of consecutive points where both coordinates are finite.
pub(super) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            run.push((a, b));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

pub(super) fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    time: &[f64],
    series: &[(&str, Vec<f64>)],
    marker: Option<(f64, &str)>,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot: {}: {e}", path.display());
    let (t0, t1) = finite_range(time).ok_or_else(|| err(&"no finite time"))?;
    let (t0, t1) = padded(t0, t1, 0.0);
    let (y0, y1) = finite_range(series.iter().flat_map(|(_, v)| v.iter()))
        .ok_or_else(|| err(&"no finite value"))?;
    let (y0, y1) = nice_range(y0, y1);
    // plotters cannot lay out an axis whose span overflows f64.
    for (lo, hi) in [(t0, t1), (y0, y1)] {
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && hi > lo) {
            return Err(err(&format!(
                "values too large to plot (axis range {lo:e} to {hi:e})"
            )));
        }
    }

    let root = BitMapBackend::new(path, CHART_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, bold(22.0))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style(font(17.0))
        .label_style(font(14.0))
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(205, 205, 205))
        .x_label_formatter(&|v| trim_number(*v))
        .y_label_formatter(&|v| trim_number(*v))
        .draw()
        .map_err(|e| err(&e))?;

    for (i, (name, values)) in series.iter().enumerate() {
        let colour = LINE_COLOURS[i % LINE_COLOURS.len()];
        let style = colour.stroke_width(2);
        let mut first = true;
        for run in finite_runs(time, values) {
            let drawn = chart
                .draw_series(LineSeries::new(run, style))
                .map_err(|e| err(&e))?;
            if first && series.len() > 1 {
                drawn.label(*name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                });
            }
            first = false;
        }
    }
    if let Some((t, what)) = marker {
        // The event that ended the run: a dashed vertical line with its name at the top.
        let dashes = (0..40).map(|k| {
            let (a, b) = (k as f64 / 40.0, (k as f64 + 0.5) / 40.0);
            PathElement::new(
                vec![(t, y0 + a * (y1 - y0)), (t, y0 + b * (y1 - y0))],
                BLACK.stroke_width(1),
            )
        });
        chart.draw_series(dashes).map_err(|e| err(&e))?;
        let (x, y) = chart.backend_coord(&(t, y1));
        let (anchor, dx) = if t - t0 > 0.5 * (t1 - t0) {
            (HPos::Right, -6)
        } else {
            (HPos::Left, 6)
        };
        root.draw_text(
            &format!("{what} at {} s", trim_number(t)),
            &text_style(14.0, Pos::new(anchor, VPos::Top)),
            (x + dx, y + 4),
        )
        .map_err(|e| err(&e))?;
    }
    if series.len() > 1 {
        // Put the legend in the corner that covers the fewest data points.
        let label_font = font(15.0);
        let label_style = TextStyle::from(label_font.clone());
        let text_w = series
            .iter()
            .map(|(name, _)| {
                root.estimate_text_size(name, &label_style)
                    .map(|(w, _)| w)
                    .unwrap_or(150)
            })
            .max()
            .unwrap_or(150);
        let box_size = (text_w as f64 + 60.0, series.len() as f64 * 22.0 + 20.0);
        let plot_size = chart.plotting_area().dim_in_pixel();
        let position = legend_position(time, series, (t0, t1), (y0, y1), plot_size, box_size);
        chart
            .configure_series_labels()
            .position(position)
            .label_font(label_font)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

/// Axis range around [lo, hi] with a little room, its ends rounded out to a
/// round step (1, 2, 2.5 or 5 × 10^k): the tightest such range with 4 to 10 steps.
pub(super) fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = padded(lo, hi, 0.005);
    let magnitude = 10f64.powf(((hi - lo) / 10.0).log10().floor());
    let mut best: Option<(f64, f64)> = None;
    for k in 0..3 {
        for m in [1.0, 2.0, 2.5, 5.0] {
            let step = m * magnitude * 10f64.powi(k);
            let (a, b) = ((lo / step).floor() * step, (hi / step).ceil() * step);
            let steps = ((b - a) / step).round();
            if !(a.is_finite() && b.is_finite() && b > a && (4.0..=10.0).contains(&steps)) {
                continue;
            }
            if best.is_none_or(|(c, d)| b - a < d - c) {
                best = Some((a, b));
            }
        }
    }
    best.unwrap_or((lo, hi))
}

/// The legend corner whose box (`box_size` pixels, in a plot of `plot_size`
/// pixels) covers the fewest data points; upper right when tied.
pub(super) fn legend_position(
    time: &[f64],
    series: &[(&str, Vec<f64>)],
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
    plot_size: (u32, u32),
    box_size: (f64, f64),
) -> SeriesLabelPosition {
    use SeriesLabelPosition as P;
    let (w, h) = (plot_size.0 as f64, plot_size.1 as f64);
    let (bw, bh) = (box_size.0 + 10.0, box_size.1 + 10.0);
    // (position, x range, y range) in pixels from the plot's upper left corner
    let candidates = [
        (P::UpperRight, (w - bw, w), (0.0, bh)),
        (P::UpperLeft, (0.0, bw), (0.0, bh)),
        (P::LowerRight, (w - bw, w), (h - bh, h)),
        (P::LowerLeft, (0.0, bw), (h - bh, h)),
        (P::UpperMiddle, (0.5 * (w - bw), 0.5 * (w + bw)), (0.0, bh)),
        (
            P::LowerMiddle,
            (0.5 * (w - bw), 0.5 * (w + bw)),
            (h - bh, h),
        ),
    ];
    let mut best = (P::UpperRight, usize::MAX);
    for (position, (xa, xb), (ya, yb)) in candidates {
        let count = series
            .iter()
            .flat_map(|(_, v)| time.iter().zip(v))
            .filter(|(t, y)| t.is_finite() && y.is_finite())
            .map(|(t, y)| ((t - t0) / (t1 - t0) * w, (y1 - y) / (y1 - y0) * h))
            .filter(|&(px, py)| px >= xa && px <= xb && py >= ya && py <= yb)
            .count();
        if count < best.1 {
            best = (position, count);
        }
    }
    best.0
}

/// Tick label: at most 4 significant decimals, trailing zeros dropped.
pub(super) fn trim_number(v: f64) -> String {
    let a = v.abs();
    let s = if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let decimals = if a >= 100.0 {
            0
        } else if a >= 10.0 {
            1
        } else if a >= 1.0 {
            2
        } else {
            4
        };
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}
