//! The strip of stick figures of the foot–shank model (Figure 18).

use super::*;
use dropjump_physics::foot_shank::Pose;
use plotters::coord::Shift;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One recorded instant chosen for a stick figure.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    pub(super) time: f64,
    pub(super) theta1: f64,
    pub(super) foot_deg: f64,
    pub(super) ankle_deg: f64,
    pub(super) caption: &'static str,
}

/// The five points of a pose, in the order the stick-figure data lists them.
pub(super) fn points(p: &Pose) -> [(f64, f64); 5] {
    [p.toe, p.ankle, p.knee, p.origin, p.heel]
}

/// Five instants: start, half-way to the lowest foot angle, the lowest, half-way
/// to the end, the end. If the lowest is at an end, five instants evenly spaced in
/// time (which then include it). Rows with a non-finite value are never chosen.
pub(super) fn pick_frames(time: &[f64], t1: &[f64], foot: &[f64], ankle: &[f64]) -> Vec<Frame> {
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

pub(super) fn stick_strip(path: &Path, frames: &[Frame], poses: &[Pose]) -> Result<(), String> {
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

pub(super) const MUSCLE: RGBColor = RGBColor(200, 30, 30);

pub(super) fn draw_pose<DB: DrawingBackend>(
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
