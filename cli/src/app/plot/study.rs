//! The studies' charts: the sensitivity tornado and the optimizer's convergence.

use super::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A tornado chart at `path`: one row per (name, change at −, change at +), largest swing on
/// top, bars from 0 to each change (none for a NaN), and `note` under it where not empty;
/// returns the rows in the order drawn (top first).
pub fn tornado(
    path: &Path,
    title: &str,
    x_label: &str,
    note: &str,
    rows: &[(String, f64, f64)],
) -> Result<Vec<(String, f64, f64)>, String> {
    let err = |e: &dyn std::fmt::Display| format!("plot: {}: {e}", path.display());
    // The larger of the two changes drawn (a NaN, a run left out, is not drawn).
    let swing = |r: &(String, f64, f64)| {
        let m = r.1.abs().max(r.2.abs());
        if m.is_nan() {
            0.0
        } else {
            m
        }
    };
    let mut sorted: Vec<(String, f64, f64)> = rows.to_vec();
    sorted.sort_by(|a, b| swing(b).total_cmp(&swing(a)));
    if sorted.is_empty() {
        return Err(err(&"no rows"));
    }
    ensure_font()?;
    let values: Vec<f64> = sorted
        .iter()
        .flat_map(|r| [r.1, r.2, 0.0])
        .filter(|v| v.is_finite())
        .collect();
    let (x0, x1) = finite_range(&values).ok_or_else(|| err(&"no finite value"))?;
    let (x0, x1) = nice_range(x0, x1);
    let n = sorted.len();
    let note_lines = wrap(note, 110);
    let note_height = 20 * note_lines.len() as u32 + if note_lines.is_empty() { 0 } else { 12 };
    let height = (120 + 26 * n as u32).max(300) + note_height;
    let whole = BitMapBackend::new(path, (900, height)).into_drawing_area();
    whole.fill(&WHITE).map_err(|e| err(&e))?;
    let (root, below) = whole.split_vertically(height - note_height);
    for (i, line) in note_lines.iter().enumerate() {
        below
            .draw_text(
                line,
                &text_style(14.0, Pos::new(HPos::Left, VPos::Top)),
                (16, 20 * i as i32),
            )
            .map_err(|e| err(&e))?;
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(title, bold(22.0))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(190)
        .build_cartesian_2d(x0..x1, -0.5..n as f64 - 0.5)
        .map_err(|e| err(&e))?;
    let names: Vec<String> = sorted.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .x_desc(x_label)
        .axis_desc_style(font(17.0))
        .label_style(font(14.0))
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(205, 205, 205))
        .x_label_formatter(&|v| trim_number(*v))
        .y_label_formatter(&|y| {
            let k = y.round();
            if (y - k).abs() > 1e-6 || k < 0.0 {
                return String::new();
            }
            // Row 0 (the largest swing) is drawn at the top.
            names.get(n - 1 - k as usize).cloned().unwrap_or_default()
        })
        .draw()
        .map_err(|e| err(&e))?;
    // Each row: the change at −fraction in the upper half, at +fraction in the lower.
    for (label, colour, offset, pick) in [
        ("parameter −", LINE_COLOURS[0], 0.0, 1usize),
        ("parameter +", LINE_COLOURS[1], -0.36, 2),
    ] {
        let bars = sorted.iter().enumerate().filter_map(|(i, r)| {
            let value = if pick == 1 { r.1 } else { r.2 };
            let y = (n - 1 - i) as f64;
            value.is_finite().then(|| {
                Rectangle::new(
                    [
                        (value.min(0.0), y + 0.36 + offset),
                        (value.max(0.0), y + offset),
                    ],
                    colour.filled(),
                )
            })
        });
        chart
            .draw_series(bars)
            .map_err(|e| err(&e))?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(font(14.0))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, -0.5), (0.0, n as f64 - 0.5)],
            BLACK.stroke_width(1),
        )))
        .map_err(|e| err(&e))?;
    whole.present().map_err(|e| err(&e))?;
    Ok(sorted)
}

/// `text` in lines of at most about `width` characters, broken at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.chars().count() + 1 + word.chars().count() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// The optimizer's convergence at `path`: the best cost so far against the evaluations.
pub fn convergence(path: &Path, evaluations: &[f64], best: &[f64]) -> Result<(), String> {
    ensure_font()?;
    line_chart(
        path,
        "Optimization of the excitation: best so far",
        "Evaluations",
        "Cost (−rebound height [m])",
        evaluations,
        &[("best", best.to_vec())],
        None,
    )
}
