//! PNG figures of a recorded drop-jump simulation, after Stålbom (2008) §5.2,
//! Figures 16–24: time series of the joint angles, the moment arm, the MT and CE
//! lengths, the tendon/SE strains, the force and the CE velocity, plus a strip of
//! five stick figures of the foot–shank model (Figure 18).
//!
//! Text is rendered with a TrueType font loaded at run time from the system
//! (Debian package `fonts-dejavu-core`); set `DROPJUMP_PLOT_FONT` to the path of
//! another `.ttf` file to use that instead. No font is embedded in the binary.

use super::table::Table;
use dropjump_physics::foot_shank::{Leg, Pose};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Slack length of the series-elastic element, in optimal fibre lengths (Eq. 10).
fn se_slack() -> f64 {
    dropjump_physics::curves::SeriesElastic::slack_length()
}

const FONT_FAMILY: &str = "sans-serif";
const FONT_ENV: &str = "DROPJUMP_PLOT_FONT";
const FONT_PACKAGE: &str = "fonts-dejavu-core";
const REGULAR_FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
];
const BOLD_FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    "/usr/local/share/fonts/DejaVuSans-Bold.ttf",
];

const CHART_SIZE: (u32, u32) = (800, 500);
const STRIP_SIZE: (u32, u32) = (1200, 560);

const LINE_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

/// Writes the figures into `dir` (created if missing), returns the paths written
/// (sorted by file name, i.e. by figure number).
///
/// A figure whose columns are missing from `table` is skipped. Fails if the table
/// has no rows or no `time` column, if no font can be loaded, or if a file cannot
/// be written.
pub fn write_figures(dir: &Path, table: &Table, leg: &Leg) -> Result<Vec<PathBuf>, String> {
    if table.rows.is_empty() {
        return Err("plot: the table has no rows".to_string());
    }
    let time =
        column(table, "time").ok_or_else(|| "plot: the table has no `time` column".to_string())?;
    if !time.iter().any(|t| t.is_finite()) {
        return Err("plot: the `time` column has no finite value".to_string());
    }
    ensure_font()?;
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("plot: cannot create {}: {e}", dir.display()))?;

    let deg = |v: Vec<f64>| v.into_iter().map(f64::to_degrees).collect::<Vec<_>>();
    let scaled = |v: Vec<f64>, k: f64| v.into_iter().map(|x| x * k).collect::<Vec<_>>();

    let theta1 = column(table, "theta1");
    let foot = column(table, "footAngle").map(deg);
    let ankle = column(table, "ankleAngle").map(deg);

    let figures: Vec<Figure> = vec![
        Figure {
            file: "fig16_angles.png",
            title: "Figure 16: Foot and ankle angles",
            y_label: "Angle [°]",
            series: vec![
                foot.clone().map(|v| ("Foot angle θ_foot", v)),
                ankle.clone().map(|v| ("Ankle angle θ_ankle", v)),
            ],
        },
        Figure {
            file: "fig17_moment_arm.png",
            title: "Figure 17: Moment arm of the MT-unit",
            y_label: "Moment arm r_MT [cm]",
            series: vec![column(table, "r_MT").map(|v| ("r_MT", scaled(v, 100.0)))],
        },
        Figure {
            file: "fig19_mt_length.png",
            title: "Figure 19: Length of the MT-unit",
            y_label: "Length l_MT [m]",
            series: vec![column(table, "l_MT").map(|v| ("l_MT", v))],
        },
        Figure {
            file: "fig20_ce_length.png",
            title: "Figure 20: Length of the CE",
            y_label: "Length l_CE [m]",
            series: vec![column(table, "l_CE").map(|v| ("l_CE", v))],
        },
        Figure {
            file: "fig21_22_strains.png",
            title: "Figures 21–22: Tendon and SE strain",
            y_label: "Strain [% of slack length]",
            series: vec![
                column(table, "epsilon_T").map(|v| ("Tendon strain ε_T", scaled(v, 100.0))),
                column(table, "lambda_SE").map(|v| {
                    let strain = v
                        .into_iter()
                        .map(|l| (l - se_slack()) / se_slack() * 100.0)
                        .collect();
                    ("SE strain", strain)
                }),
            ],
        },
        Figure {
            file: "fig23_force.png",
            title: "Figure 23: Force",
            y_label: "Force [N]",
            series: vec![
                column(table, "F_MT").map(|v| ("MT-unit force F_MT", v)),
                column(table, "GRF").map(|v| ("Ground reaction force", v)),
            ],
        },
        Figure {
            file: "fig24_ce_velocity.png",
            title: "Figure 24: Velocity of the CE",
            y_label: "CE velocity v_CE [dimensionless]",
            series: vec![column(table, "v_CE").map(|v| ("v_CE", v))],
        },
        Figure {
            file: "work.png",
            title: "Where the unit's positive work came from",
            y_label: "Work of one unit since contact [J]",
            series: match super::summary::WorkHistory::of(table) {
                Ok(w) => vec![
                    Some(("positive work on the leg", w.positive)),
                    Some(("returned by tendon, SE and PE", w.returned)),
                    column(table, "W_CE").map(|v| ("done by the CE (W_CE)", v)),
                ],
                Err(_) => Vec::new(),
            },
        },
    ];

    let mut written = Vec::new();
    for fig in figures {
        let series: Vec<(&str, Vec<f64>)> = fig.series.into_iter().flatten().collect();
        if series.iter().all(|(_, v)| !v.iter().any(|x| x.is_finite())) {
            continue;
        }
        let path = dir.join(fig.file);
        guarded(fig.file, || {
            line_chart(&path, fig.title, "Time [s]", fig.y_label, &time, &series)
        })?;
        // What is drawn, beside the figure: time, then each series as plotted.
        let mut data = Table::new(
            std::iter::once("time")
                .chain(series.iter().map(|(name, _)| *name))
                .map(String::from)
                .collect(),
        );
        data.rows = (0..time.len())
            .map(|i| {
                std::iter::once(time[i])
                    .chain(series.iter().map(|(_, v)| v[i]))
                    .collect()
            })
            .collect();
        write_data(&path, &data)?;
        written.push(path);
    }

    // The stick figures need the angles as the leg computed them (Eq. 19–20).
    if let (Some(t1), Some(foot), Some(ankle)) = (theta1, foot, ankle) {
        let frames = pick_frames(&time, &t1, &foot, &ankle);
        if !frames.is_empty() {
            let file = "fig18_stick_figures.png";
            let path = dir.join(file);
            // The leg model's own pose at each recorded θ1 (its θ2 from Eq. 21, as the FMU).
            let poses: Vec<Pose> = frames
                .iter()
                .map(|f| {
                    leg.kinematics(f.theta1).map(|k| leg.pose(&k)).map_err(|e| {
                        format!(
                            "plot: θ1 = {} rad at t = {} s is out of the leg's reach",
                            e.theta1, f.time
                        )
                    })
                })
                .collect::<Result<_, _>>()?;
            guarded(file, || stick_strip(&path, &frames, &poses))?;
            let mut data = Table::new(
                [
                    "time", "toe_x", "toe_y", "ankle_x", "ankle_y", "knee_x", "knee_y", "origin_x",
                    "origin_y", "heel_x", "heel_y",
                ]
                .map(String::from)
                .to_vec(),
            );
            data.rows = frames
                .iter()
                .zip(&poses)
                .map(|(f, p)| {
                    std::iter::once(f.time)
                        .chain(points(p).iter().flat_map(|&(x, y)| [x, y]))
                        .collect()
                })
                .collect();
            write_data(&path, &data)?;
            written.push(path);
        }
    }
    written.sort();
    Ok(written)
}

/// One time-series figure: a file name, a title, the y label and up to a few
/// named series (None where the column is missing).
struct Figure {
    file: &'static str,
    title: &'static str,
    y_label: &'static str,
    series: Vec<Option<(&'static str, Vec<f64>)>>,
}

/// Values of column `name`; a row too short for it yields NaN (never panics).
fn column(table: &Table, name: &str) -> Option<Vec<f64>> {
    let k = table.columns.iter().position(|c| c == name)?;
    Some(
        table
            .rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect(),
    )
}

/// The data drawn in the figure at `png`, as `png` with the extension `.csv`.
fn write_data(png: &Path, data: &Table) -> Result<(), String> {
    let csv = png.with_extension("csv");
    data.write_csv(&csv)
        .map_err(|e| format!("plot: {}: {e}", csv.display()))
}

/// Runs one figure's drawing, turning a panic inside the plotting library into an error.
fn guarded(file: &str, draw: impl FnOnce() -> Result<(), String>) -> Result<(), String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(draw)) {
        Ok(result) => result,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(format!("plot: drawing {file} failed: {msg}"))
        }
    }
}

// ---------------------------------------------------------------------------
// Font

/// Registers the system's DejaVu Sans (once per process) as plotters' "sans-serif".
fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(load_font).clone()
}

fn load_font() -> Result<(), String> {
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

fn register(path: &Path, style: FontStyle) -> Result<(), String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("plot: cannot read font {}: {e}", path.display()))?;
    // plotters keeps fonts for the rest of the process and wants 'static bytes;
    // this runs at most once per style per process.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font(FONT_FAMILY, style, bytes)
        .map_err(|_| format!("plot: {} is not a usable TrueType font", path.display()))
}

fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Normal)
}

fn text_style(size: f64, pos: Pos) -> TextStyle<'static> {
    TextStyle::from(font(size)).pos(pos)
}

fn bold(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Bold)
}

// ---------------------------------------------------------------------------
// Time-series charts

/// Smallest and largest finite value, if any.
fn finite_range<'a>(values: impl IntoIterator<Item = &'a f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A non-empty axis range around [lo, hi] with `pad` (fraction) on each side.
fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > 0.0 {
        (lo - pad * span, hi + pad * span)
    } else {
        let d = if lo.abs() > 0.0 { 0.05 * lo.abs() } else { 1.0 };
        (lo - d, hi + d)
    }
}

/// Runs of consecutive points where both coordinates are finite.
fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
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

fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    time: &[f64],
    series: &[(&str, Vec<f64>)],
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
fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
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
fn legend_position(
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
fn trim_number(v: f64) -> String {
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

// ---------------------------------------------------------------------------
// Stick figures (Figure 18)

/// One recorded instant chosen for a stick figure.
#[derive(Debug, Clone, Copy)]
struct Frame {
    time: f64,
    theta1: f64,
    foot_deg: f64,
    ankle_deg: f64,
    caption: &'static str,
}

/// The five points of a pose, in the order the stick-figure data lists them.
fn points(p: &Pose) -> [(f64, f64); 5] {
    [p.toe, p.ankle, p.knee, p.origin, p.heel]
}

/// Five instants: start, half-way to the lowest foot angle, the lowest, half-way
/// to the end, the end. If the lowest is at an end, five instants evenly spaced in
/// time (which then include it). Rows with a non-finite value are never chosen.
fn pick_frames(time: &[f64], t1: &[f64], foot: &[f64], ankle: &[f64]) -> Vec<Frame> {
    let ok: Vec<usize> = (0..time.len())
        .filter(|&i| {
            [time.get(i), t1.get(i), foot.get(i), ankle.get(i)]
                .iter()
                .all(|v| v.is_some_and(|v| v.is_finite()))
        })
        .collect();
    let (Some(&first), Some(&last)) = (ok.first(), ok.last()) else {
        return Vec::new();
    };
    let lowest = ok
        .iter()
        .copied()
        .fold(first, |m, i| if foot[i] < foot[m] { i } else { m });
    // Valid row whose time is closest to `t`.
    let nearest = |t: f64| {
        ok.iter().copied().fold(first, |m, i| {
            if (time[i] - t).abs() < (time[m] - t).abs() {
                i
            } else {
                m
            }
        })
    };
    let picks: Vec<(usize, &'static str)> = if lowest != first && lowest != last {
        vec![
            (first, "start"),
            (nearest(0.5 * (time[first] + time[lowest])), ""),
            (lowest, "lowest"),
            (nearest(0.5 * (time[lowest] + time[last])), ""),
            (last, "end"),
        ]
    } else {
        (0..5)
            .map(|k| {
                let i = nearest(time[first] + (time[last] - time[first]) * k as f64 / 4.0);
                let caption = if k == 0 {
                    "start"
                } else if k == 4 {
                    "end"
                } else {
                    ""
                };
                (i, caption)
            })
            .collect()
    };
    let mut frames: Vec<Frame> = Vec::new();
    let mut used: Vec<usize> = Vec::new();
    for (i, caption) in picks {
        if used.contains(&i) {
            continue;
        }
        used.push(i);
        let caption = if i == lowest && caption.is_empty() {
            "lowest"
        } else {
            caption
        };
        frames.push(Frame {
            time: time[i],
            theta1: t1[i],
            foot_deg: foot[i],
            ankle_deg: ankle[i],
            caption,
        });
    }
    frames
}

fn stick_strip(path: &Path, frames: &[Frame], poses: &[Pose]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot: {}: {e}", path.display());
    let root = BitMapBackend::new(path, STRIP_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.margin(12, 8, 8, 8);
    let root = root
        .titled("Figure 18: Stick figures of the ground contact", bold(22.0))
        .map_err(|e| err(&e))?;

    // One common scale for all frames, equal in x and y.
    let points: Vec<(f64, f64)> = poses.iter().flat_map(points).collect();
    let (x0, x1) =
        finite_range(points.iter().map(|p| &p.0)).ok_or_else(|| err(&"no finite point"))?;
    let (y0, y1) =
        finite_range(points.iter().map(|p| &p.1)).ok_or_else(|| err(&"no finite point"))?;
    let (x0, x1, y0, y1) = (x0.min(0.0), x1.max(0.0), y0.min(0.0), y1.max(0.0));
    let ground_extra = 0.03; // the ground line reaches this far [m] beyond the figure
    let world_w = (x1 - x0) + 2.0 * ground_extra;
    let world_h = (y1 - y0).max(1e-9);

    let (area_w, area_h) = root.dim_in_pixel();
    let column_w = area_w as f64 / frames.len().max(1) as f64;
    let top = 44.0; // room for the frame captions
    let below = 62.0; // room for the angle labels under the ground
    let footer = 30.0; // scale bar and key
    let avail_h = (area_h as f64 - top - below - footer).max(10.0);
    let scale = (avail_h / world_h).min(0.85 * column_w / world_w.max(1e-9));
    if !scale.is_finite() || scale <= 0.0 {
        return Err(err(&"degenerate geometry"));
    }
    // Ground line: the figures (height world_h·scale) sit centred in the room left.
    let ground_y = top + 0.5 * (avail_h - world_h * scale) + y1 * scale;
    let gy = ground_y.round() as i32;
    let centre = Pos::new(HPos::Center, VPos::Top);

    for (k, (frame, pose)) in frames.iter().zip(poses).enumerate() {
        let cx = column_w * (k as f64 + 0.5);
        // Toe position in pixels: the common x-range is centred in the column.
        let toe_px = cx - 0.5 * (x0 + x1) * scale;
        let to_px = |p: (f64, f64)| {
            (
                (toe_px + p.0 * scale).round() as i32,
                (ground_y - p.1 * scale).round() as i32,
            )
        };
        let ground_x = (
            toe_px + (x0 - ground_extra) * scale,
            toe_px + (x1 + ground_extra) * scale,
        );
        draw_pose(&root, pose, &to_px, ground_x, ground_y).map_err(|e| err(&e))?;

        let caption = match frame.caption {
            "" => format!("t = {:.3} s", frame.time),
            c => format!("{c}: t = {:.3} s", frame.time),
        };
        let cx_i = cx.round() as i32;
        root.draw(&Text::new(caption, (cx_i, 10), text_style(16.0, centre)))
            .map_err(|e| err(&e))?;
        root.draw(&Text::new(
            format!("θ_foot = {:.1}°", frame.foot_deg),
            (cx_i, gy + 16),
            text_style(15.0, centre),
        ))
        .map_err(|e| err(&e))?;
        root.draw(&Text::new(
            format!("θ_ankle = {:.1}°", frame.ankle_deg),
            (cx_i, gy + 38),
            text_style(15.0, centre),
        ))
        .map_err(|e| err(&e))?;
    }

    // Scale bar (10 cm) and key, bottom left.
    let bar = (0.1 * scale).round() as i32;
    let (bx, by) = (12, area_h as i32 - 12);
    root.draw(&PathElement::new(
        vec![(bx, by), (bx + bar, by)],
        BLACK.stroke_width(2),
    ))
    .map_err(|e| err(&e))?;
    for x in [bx, bx + bar] {
        root.draw(&PathElement::new(
            vec![(x, by - 5), (x, by + 5)],
            BLACK.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
    }
    let left_mid = Pos::new(HPos::Left, VPos::Center);
    root.draw(&Text::new(
        "10 cm",
        (bx + bar + 8, by),
        text_style(14.0, left_mid),
    ))
    .map_err(|e| err(&e))?;
    let kx = bx + bar + 90;
    root.draw(&PathElement::new(
        vec![(kx, by), (kx + 24, by)],
        MUSCLE.stroke_width(2),
    ))
    .map_err(|e| err(&e))?;
    root.draw(&Text::new(
        "MT-unit (m. soleus), origin on the shank to insertion at the heel",
        (kx + 32, by),
        text_style(14.0, left_mid),
    ))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

const MUSCLE: RGBColor = RGBColor(200, 30, 30);

fn draw_pose<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pose: &Pose,
    to_px: &dyn Fn((f64, f64)) -> (i32, i32),
    ground_x: (f64, f64),
    ground_y: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let gy = ground_y.round() as i32;
    let (gx0, gx1) = (ground_x.0.round() as i32, ground_x.1.round() as i32);
    let ground = RGBColor(90, 90, 90);
    area.draw(&PathElement::new(
        vec![(gx0, gy), (gx1, gy)],
        ground.stroke_width(2),
    ))?;
    // Hatching under the ground line.
    let mut x = gx0 + 4;
    while x <= gx1 {
        area.draw(&PathElement::new(
            vec![(x, gy + 1), (x - 6, gy + 7)],
            ground.stroke_width(1),
        ))?;
        x += 8;
    }
    let (toe, ankle, knee, origin, heel) = (
        to_px(pose.toe),
        to_px(pose.ankle),
        to_px(pose.knee),
        to_px(pose.origin),
        to_px(pose.heel),
    );
    // Foot outline (toe–heel–ankle), thin, then the two segments, then the muscle.
    let outline = RGBColor(150, 150, 150);
    area.draw(&PathElement::new(
        vec![toe, heel, ankle],
        outline.stroke_width(1),
    ))?;
    area.draw(&PathElement::new(
        vec![toe, ankle, knee],
        BLACK.stroke_width(4),
    ))?;
    area.draw(&PathElement::new(
        vec![origin, heel],
        MUSCLE.stroke_width(2),
    ))?;
    for p in [ankle, knee] {
        area.draw(&Circle::new(p, 5, WHITE.filled()))?;
        area.draw(&Circle::new(p, 5, BLACK.stroke_width(2)))?;
    }
    for p in [origin, heel] {
        area.draw(&Circle::new(p, 3, MUSCLE.filled()))?;
    }
    area.draw(&Circle::new(toe, 3, BLACK.filled()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dropjump_physics::foot_shank::TorqueModel;

    fn synthetic_table(n: usize) -> Table {
        let names = [
            "time",
            "theta1",
            "theta2",
            "footAngle",
            "ankleAngle",
            "r_MT",
            "l_MT",
            "l_CE",
            "epsilon_T",
            "lambda_SE",
            "F_MT",
            "v_CE",
            "GRF",
            "kneeHeight",
        ];
        let mut table = Table::new(names.iter().map(|s| s.to_string()).collect());
        let leg = Leg::thesis(TorqueModel::Thesis);
        for i in 0..n {
            let t = 0.22 * i as f64 / (n - 1) as f64;
            let s = (std::f64::consts::PI * t / 0.22).sin();
            let theta1 = (54.0 - 12.0 * s).to_radians();
            let k = leg.kinematics(theta1).unwrap();
            let (foot, ankle) = Leg::joint_angles(&k);
            table.rows.push(vec![
                t,
                theta1,
                k.theta2,
                foot,
                ankle,
                0.0414 + 0.002 * s,
                0.3 - 0.02 * s,
                0.08 - 0.01 * s,
                0.04 * s,
                se_slack() * (1.0 + 0.05 * s),
                5000.0 * s,
                -s,
                4000.0 * s,
                leg.knee_height(&k),
            ]);
        }
        table
    }

    #[test]
    fn writes_valid_pngs() {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir =
            std::env::temp_dir().join(format!("dropjump-plot-test-{}-{nanos}", std::process::id()));
        let written = write_figures(&dir, &synthetic_table(41), &Leg::thesis(TorqueModel::Thesis))
            .expect("figures written");
        let expected = [
            "fig16_angles.png",
            "fig17_moment_arm.png",
            "fig18_stick_figures.png",
            "fig19_mt_length.png",
            "fig20_ce_length.png",
            "fig21_22_strains.png",
            "fig23_force.png",
            "fig24_ce_velocity.png",
        ];
        assert_eq!(written.len(), expected.len(), "written: {written:?}");
        for name in expected {
            let path = dir.join(name);
            assert!(written.contains(&path), "{name} not reported");
            let bytes = std::fs::read(&path).expect("figure readable");
            assert!(
                bytes.len() > 8 && bytes[..8] == [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A],
                "{name} is not a PNG"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A tornado chart at `path`: one row per (name, change at −, change at +), largest swing on
/// top, bars from 0 to each change; returns the rows in the order drawn (top first).
pub fn tornado(
    path: &Path,
    title: &str,
    x_label: &str,
    rows: &[(String, f64, f64)],
) -> Result<Vec<(String, f64, f64)>, String> {
    let err = |e: &dyn std::fmt::Display| format!("plot: {}: {e}", path.display());
    let swing = |r: &(String, f64, f64)| {
        let (a, b) = (r.1.abs(), r.2.abs());
        if a.is_finite() && b.is_finite() {
            a.max(b)
        } else {
            f64::INFINITY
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
    let height = (120 + 26 * n as u32).max(300);
    let root = BitMapBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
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
    root.present().map_err(|e| err(&e))?;
    Ok(sorted)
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
    )
}
