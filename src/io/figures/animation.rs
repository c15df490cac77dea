//! The arm animation: an animated GIF of a run's [`Snapshot`]s — the arm, its tip trace, the
//! target x0, the ideal tip x_imp, the applied forces as labelled arrows, and a time stamp.
//!
//! Frames follow the snapshots (even through the run, dense after each force edge). Each frame
//! is shown for its real duration where a GIF can (delays are whole centiseconds, and browsers
//! slow delays under 2 cs down to 10 cs), so the dense frames after a force edge play in slow
//! motion, and the time stamp says so. Each frame stores only the rectangle that changed since
//! the previous one (GIF's "keep" disposal), which keeps the file small: the arm moves, the
//! background does not. Colours are quantised per frame by the `gif` crate (NeuQuant).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Fail, PlotError, font_ready, text};
use crate::sim::Snapshot;

/// Frame size in pixels.
pub const ANIMATION_SIZE: (u32, u32) = (640, 560);
/// Shortest frame delay a browser honours, centiseconds.
const MIN_DELAY_CS: u16 = 2;
/// NeuQuant sampling factor (1 best … 30 fastest); 10 is the crate's recommended balance.
const QUANT_SPEED: i32 = 10;

const ARM: RGBColor = RGBColor(31, 80, 150);
const TRACE: RGBColor = RGBColor(230, 85, 13);
const TARGET: RGBColor = RGBColor(200, 20, 20);
const IDEAL: RGBColor = RGBColor(44, 160, 44);
const FORCE: RGBColor = RGBColor(148, 50, 160);
const GREY: RGBColor = RGBColor(110, 110, 110);

/// What an animation shows besides the snapshots.
#[derive(Debug, Clone, Copy)]
pub struct AnimationScene<'a> {
    /// The title line (scenario name).
    pub title: &'a str,
    /// The task target x0, m.
    pub x0: [f64; 2],
    /// The ideal tip x_imp at each snapshot, m (same length as the snapshots), if known.
    pub ideal: Option<&'a [[f64; 2]]>,
}

/// Side of the zoomed inset around the tip's path, pixels.
const INSET_PX: i32 = 200;

/// The zoomed inset: where it sits on the frame and its own world → pixel map.
#[derive(Debug, Clone, Copy)]
struct Inset {
    left: i32,
    top: i32,
    view: View,
    /// Metres of the scale bar drawn in it.
    bar_m: f64,
}

/// An inset around the tip's path (its trace, x0 and x_imp), in the frame corner the arm
/// crosses least; `None` when the path already fills a good part of the main view.
fn inset(
    snapshots: &[Snapshot],
    scene: &AnimationScene<'_>,
    main: &View,
    (w, h): (u32, u32),
) -> Option<Inset> {
    let pts: Vec<[f64; 2]> = snapshots
        .iter()
        .filter_map(|s| s.points.last().copied())
        .chain(std::iter::once(scene.x0))
        .chain(scene.ideal.into_iter().flatten().copied())
        .filter(finite)
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if !(span.is_finite() && span > 0.0) || span * main.px_per_m > 0.5 * INSET_PX as f64 {
        return None;
    }
    let px_per_m = 0.75 * INSET_PX as f64 / span;
    let (w, h) = (w as i32, h as i32);
    let corners = [
        (w - INSET_PX - 16, h - INSET_PX - 70),
        (16, h - INSET_PX - 70),
        (w - INSET_PX - 16, 60),
        (16, 60),
    ];
    let crossings = |&(l, t): &(i32, i32)| {
        snapshots
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| finite(p))
            .map(|p| main.px(*p))
            .filter(|&(x, y)| x >= l && x <= l + INSET_PX && y >= t && y <= t + INSET_PX)
            .count()
    };
    let &(left, top) = corners.iter().min_by_key(|c| crossings(c))?;
    Some(Inset {
        left,
        top,
        view: View {
            cx: 0.5 * (lo[0] + hi[0]),
            cy: 0.5 * (lo[1] + hi[1]),
            px_per_m,
            ox: (left + INSET_PX / 2) as f64,
            oy: (top + INSET_PX / 2) as f64,
        },
        bar_m: scale_bar_length(0.4 * INSET_PX as f64 / px_per_m),
    })
}

/// World → pixel map at equal scale.
#[derive(Debug, Clone, Copy)]
struct View {
    cx: f64,
    cy: f64,
    px_per_m: f64,
    ox: f64,
    oy: f64,
}

impl View {
    fn px(&self, p: [f64; 2]) -> (i32, i32) {
        (
            (self.ox + (p[0] - self.cx) * self.px_per_m).round() as i32,
            (self.oy - (p[1] - self.cy) * self.px_per_m).round() as i32,
        )
    }
}

fn finite(p: &[f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// Writes the animation of `snapshots` to `path` (`.gif`), encoded in memory first so a
/// failure never leaves a partial file.
///
/// # Errors
/// [`PlotError`] naming `path`: no snapshot with finite points, a drawing or encoding failure,
/// or the file cannot be written.
pub fn arm_animation(
    snapshots: &[Snapshot],
    scene: &AnimationScene<'_>,
    path: &Path,
) -> Result<(), PlotError> {
    let bytes = encode(snapshots, scene).map_err(|f| f.at(path))?;
    crate::io::output::write_atomically(path, &bytes).map_err(|e| PlotError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Writes an animation of several views of the same run side by side (each pane
/// [`ANIMATION_SIZE`], drawn as [`arm_animation`] draws its one view; the frames follow the
/// first pane's snapshot times): the orthographic views of a spatial arm.
///
/// # Errors
/// As [`arm_animation`]; the panes must have as many snapshots each.
pub fn arm_animation_views(
    panes: &[(&[Snapshot], AnimationScene<'_>)],
    path: &Path,
) -> Result<(), PlotError> {
    let bytes = encode_panes(panes).map_err(|f| f.at(path))?;
    crate::io::output::write_atomically(path, &bytes).map_err(|e| PlotError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// The GIF bytes.
fn encode(snapshots: &[Snapshot], scene: &AnimationScene<'_>) -> Result<Vec<u8>, Fail> {
    encode_panes(&[(snapshots, *scene)])
}

/// The GIF bytes of `panes` side by side; one pane is drawn straight into the frame.
fn encode_panes(panes: &[(&[Snapshot], AnimationScene<'_>)]) -> Result<Vec<u8>, Fail> {
    if !font_ready() {
        return Err(Fail::Draw(
            "the embedded DejaVu Sans font was rejected".into(),
        ));
    }
    let Some(&(snapshots, _)) = panes.first() else {
        return Err(Fail::NoData);
    };
    for (s, scene) in panes {
        if s.len() != snapshots.len() {
            return Err(Fail::Invalid(format!(
                "panes of {} and {} snapshots",
                s.len(),
                snapshots.len()
            )));
        }
        if let Some(ideal) = scene.ideal
            && ideal.len() != s.len()
        {
            return Err(Fail::Invalid(format!(
                "{} ideal points for {} snapshots",
                ideal.len(),
                s.len()
            )));
        }
    }
    let (pw, h) = ANIMATION_SIZE;
    let w = pw * panes.len() as u32;
    let mut fits = Vec::with_capacity(panes.len());
    for (s, scene) in panes {
        let view = fit(s, scene, (pw, h))?;
        let zoom = inset(s, scene, &view, (pw, h));
        fits.push((view, force_scale(s), zoom));
    }

    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w as u16, h as u16, &[])
            .map_err(|e| Fail::Draw(format!("GIF encoder: {e}")))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| Fail::Draw(format!("GIF encoder: {e}")))?;
        let mut previous: Option<Vec<u8>> = None;
        let mut buf = vec![255u8; w as usize * h as usize * 3];
        let mut pane = vec![
            255u8;
            if panes.len() > 1 {
                pw as usize * h as usize * 3
            } else {
                0
            }
        ];
        for (i, s) in snapshots.iter().enumerate() {
            let gap = snapshots.get(i + 1).map_or(1.0, |n| n.t - s.t);
            let real_cs = (gap * 100.0).round();
            let delay = real_cs.clamp(MIN_DELAY_CS as f64, 500.0) as u16;
            let slow = (delay as f64) > real_cs + 0.5 && gap > 0.0;
            buf.fill(255);
            for (k, ((snaps, scene), (view, force_scale, zoom))) in
                panes.iter().zip(&fits).enumerate()
            {
                let views = Views {
                    main: view,
                    zoom: zoom.as_ref(),
                    force_scale: *force_scale,
                };
                if panes.len() == 1 {
                    draw_frame(&mut buf, (pw, h), snaps, i, scene, &views, slow)?;
                    continue;
                }
                pane.fill(255);
                draw_frame(&mut pane, (pw, h), snaps, i, scene, &views, slow)?;
                let row = pw as usize * 3;
                for y in 0..h as usize {
                    let at = (y * w as usize + k * pw as usize) * 3;
                    buf[at..at + row].copy_from_slice(&pane[y * row..(y + 1) * row]);
                }
            }
            let (left, top, fw, fh) = match &previous {
                None => (0, 0, w, h),
                Some(p) => changed_rect(p, &buf, w, h).unwrap_or((0, 0, 1, 1)),
            };
            let mut rect = Vec::with_capacity(fw as usize * fh as usize * 3);
            for y in top..top + fh {
                let row = (y * w + left) as usize * 3;
                rect.extend_from_slice(&buf[row..row + fw as usize * 3]);
            }
            let mut frame = gif::Frame::from_rgb_speed(fw as u16, fh as u16, &rect, QUANT_SPEED);
            frame.left = left as u16;
            frame.top = top as u16;
            frame.delay = delay;
            frame.dispose = gif::DisposalMethod::Keep;
            enc.write_frame(&frame)
                .map_err(|e| Fail::Draw(format!("GIF encoder: {e}")))?;
            match &mut previous {
                Some(p) => p.copy_from_slice(&buf),
                None => previous = Some(buf.clone()),
            }
        }
    }
    Ok(out)
}

/// The smallest rectangle (left, top, width, height) holding every pixel that differs.
fn changed_rect(a: &[u8], b: &[u8], w: u32, h: u32) -> Option<(u32, u32, u32, u32)> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = (y * w) as usize * 3;
        for x in 0..w {
            let o = row + x as usize * 3;
            if a[o..o + 3] != b[o..o + 3] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    (x0 <= x1).then(|| (x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

/// An equal-scale view holding every arm point, x0 and the ideal points, with room for the
/// title above and the time stamp and scale bar below.
fn fit(
    snapshots: &[Snapshot],
    scene: &AnimationScene<'_>,
    (w, h): (u32, u32),
) -> Result<View, Fail> {
    let pts = snapshots
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(std::iter::once(scene.x0))
        .chain(scene.ideal.into_iter().flatten().copied())
        .filter(finite);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if !(lo[0].is_finite() && hi[0].is_finite()) {
        return Err(Fail::NoData);
    }
    let (top, bottom, margin) = (80.0, 60.0, 80.0);
    let (aw, ah) = (w as f64 - 2.0 * margin, h as f64 - top - bottom);
    let span_x = (hi[0] - lo[0]).max(1e-3);
    let span_y = (hi[1] - lo[1]).max(1e-3);
    let px_per_m = (aw / span_x).min(ah / span_y) / 1.1;
    Ok(View {
        cx: 0.5 * (lo[0] + hi[0]),
        cy: 0.5 * (lo[1] + hi[1]),
        px_per_m,
        ox: margin + 0.5 * aw,
        oy: top + 0.5 * ah,
    })
}

/// Pixels per newton: the largest force is drawn 70 px long.
fn force_scale(snapshots: &[Snapshot]) -> f64 {
    let max = snapshots
        .iter()
        .flat_map(|s| s.forces.iter())
        .map(|(_, f)| f[0].hypot(f[1]))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if max > 0.0 { 70.0 / max } else { 0.0 }
}

/// How a frame maps the world: the main view, the zoomed inset, pixels per newton.
#[derive(Debug, Clone, Copy)]
struct Views<'a> {
    main: &'a View,
    zoom: Option<&'a Inset>,
    force_scale: f64,
}

fn draw_frame(
    buf: &mut [u8],
    (w, h): (u32, u32),
    snapshots: &[Snapshot],
    i: usize,
    scene: &AnimationScene<'_>,
    views: &Views<'_>,
    slow: bool,
) -> Result<(), Fail> {
    let (view, force_scale) = (views.main, views.force_scale);
    let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
    let s = &snapshots[i];
    root.draw_text(
        scene.title,
        &text(18.0).pos(Pos::new(HPos::Left, VPos::Top)),
        (16, 12),
    )?;

    // Tip trace so far.
    let trace: Vec<(i32, i32)> = snapshots[..=i]
        .iter()
        .filter_map(|s| s.points.last().filter(|p| finite(p)).map(|p| view.px(*p)))
        .collect();
    if trace.len() > 1 {
        root.draw(&PathElement::new(trace, TRACE.stroke_width(2)))?;
    }
    // x0 and the ideal tip.
    let (tx, ty) = view.px(scene.x0);
    root.draw(&PathElement::new(
        vec![(tx - 8, ty - 8), (tx + 8, ty + 8)],
        TARGET.stroke_width(3),
    ))?;
    root.draw(&PathElement::new(
        vec![(tx - 8, ty + 8), (tx + 8, ty - 8)],
        TARGET.stroke_width(3),
    ))?;
    if let Some(ideal) = scene.ideal
        && finite(&ideal[i])
    {
        root.draw(&Circle::new(view.px(ideal[i]), 7, IDEAL.stroke_width(2)))?;
    }
    // The arm.
    let arm: Vec<(i32, i32)> = s
        .points
        .iter()
        .filter(|p| finite(p))
        .map(|p| view.px(*p))
        .collect();
    // A thick polyline is joined with mitres: where a projected arm folds back on itself (a
    // top view of a 7-DOF arm) the mitre of the near-180° turn is a spike far beyond the joint,
    // so the line is broken at every turn sharper than 120° (the joint circles below cover
    // the ends). An arm without such a fold is drawn as one polyline, as before.
    for piece in unfolded(&arm) {
        if piece.len() > 1 {
            root.draw(&PathElement::new(piece, ARM.stroke_width(5)))?;
        }
    }
    for (k, p) in arm.iter().enumerate() {
        if k == 0 {
            root.draw(&Rectangle::new(
                [(p.0 - 7, p.1 - 7), (p.0 + 7, p.1 + 7)],
                BLACK.filled(),
            ))?;
        } else {
            root.draw(&Circle::new(*p, 5, WHITE.filled()))?;
            root.draw(&Circle::new(*p, 5, ARM.stroke_width(2)))?;
        }
    }
    // Forces: an arrow along each force, its tail at the point it acts at.
    for (at, f) in &s.forces {
        let n = f[0].hypot(f[1]);
        if !(n.is_finite() && n > 1e-9 && finite(at)) {
            continue;
        }
        let (ax, ay) = view.px(*at);
        let (ux, uy) = (f[0] / n, -f[1] / n);
        let len = n * force_scale;
        let head = (ax as f64 + ux * len, ay as f64 + uy * len);
        let hp = (head.0.round() as i32, head.1.round() as i32);
        root.draw(&PathElement::new(vec![(ax, ay), hp], FORCE.stroke_width(3)))?;
        for side in [1.0, -1.0] {
            let (bx, by) = (
                head.0 - 12.0 * ux + side * 6.0 * uy,
                head.1 - 12.0 * uy - side * 6.0 * ux,
            );
            root.draw(&PathElement::new(
                vec![hp, (bx.round() as i32, by.round() as i32)],
                FORCE.stroke_width(3),
            ))?;
        }
        root.draw_text(
            &format!("{n:.1} N"),
            &text(15.0)
                .color(&FORCE)
                .pos(Pos::new(HPos::Left, VPos::Center)),
            (hp.0 + 8, hp.1),
        )?;
    }
    if let Some(z) = views.zoom {
        draw_inset(&root, snapshots, i, scene, z)?;
    }
    // Time stamp, legend and a scale bar.
    let stamp = if slow {
        format!("t = {:.3} s   (slow motion)", s.t)
    } else {
        format!("t = {:.3} s", s.t)
    };
    let bottom = h as i32 - 30;
    root.draw_text(
        &stamp,
        &text(18.0).pos(Pos::new(HPos::Left, VPos::Center)),
        (16, bottom),
    )?;
    let bar_m = scale_bar_length(w as f64 * 0.2 / view.px_per_m);
    let bar_px = (bar_m * view.px_per_m).round() as i32;
    let bx = w as i32 - 24 - bar_px;
    root.draw(&PathElement::new(
        vec![(bx, bottom), (bx + bar_px, bottom)],
        GREY.stroke_width(3),
    ))?;
    root.draw_text(
        &format!("{bar_m} m"),
        &text(14.0).pos(Pos::new(HPos::Center, VPos::Bottom)),
        (bx + bar_px / 2, bottom - 6),
    )?;
    let legend = [
        ("x0", TARGET),
        ("x_imp", IDEAL),
        ("tip trace", TRACE),
        ("force", FORCE),
    ];
    let mut lx = w as i32 - 330;
    for (label, c) in legend {
        root.draw(&Rectangle::new([(lx, 18), (lx + 12, 30)], c.filled()))?;
        root.draw_text(
            label,
            &text(14.0).pos(Pos::new(HPos::Left, VPos::Center)),
            (lx + 16, 24),
        )?;
        lx += 80;
    }
    root.present()?;
    Ok(())
}

/// The zoomed inset: the tip's path so far, x0, x_imp and the tip now, with a scale bar.
/// `points` (a repeated point dropped: it has no direction) cut into polylines at every turn
/// sharper than 120°.
fn unfolded(points: &[(i32, i32)]) -> Vec<Vec<(i32, i32)>> {
    let mut points = points.to_vec();
    points.dedup();
    let mut pieces: Vec<Vec<(i32, i32)>> = vec![Vec::new()];
    for (k, &p) in points.iter().enumerate() {
        let piece = pieces.last_mut().expect("one piece at least");
        if let (Some(&a), Some(&c)) = (piece.last(), points.get(k + 1)) {
            let (u, v) = ((p.0 - a.0, p.1 - a.1), (c.0 - p.0, c.1 - p.1));
            let (nu, nv) = (
                f64::from(u.0).hypot(f64::from(u.1)),
                f64::from(v.0).hypot(f64::from(v.1)),
            );
            let cos = f64::from(u.0 * v.0 + u.1 * v.1) / (nu * nv);
            piece.push(p);
            if nu == 0.0 || nv == 0.0 || cos < -0.5 {
                pieces.push(vec![p]);
            }
            continue;
        }
        piece.push(p);
    }
    pieces
}

fn draw_inset(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    snapshots: &[Snapshot],
    i: usize,
    scene: &AnimationScene<'_>,
    z: &Inset,
) -> Result<(), Fail> {
    let (l, t) = (z.left, z.top);
    let inside = |(x, y): (i32, i32)| x > l && x < l + INSET_PX && y > t && y < t + INSET_PX;
    root.draw(&Rectangle::new(
        [(l, t), (l + INSET_PX, t + INSET_PX)],
        WHITE.filled(),
    ))?;
    root.draw(&Rectangle::new(
        [(l, t), (l + INSET_PX, t + INSET_PX)],
        GREY.stroke_width(1),
    ))?;
    root.draw_text(
        "tip, zoomed",
        &text(13.0).pos(Pos::new(HPos::Left, VPos::Top)),
        (l + 6, t + 4),
    )?;
    let trace: Vec<(i32, i32)> = snapshots[..=i]
        .iter()
        .filter_map(|s| s.points.last().filter(|p| finite(p)).map(|p| z.view.px(*p)))
        .filter(|p| inside(*p))
        .collect();
    if trace.len() > 1 {
        root.draw(&PathElement::new(trace, TRACE.stroke_width(2)))?;
    }
    let (tx, ty) = z.view.px(scene.x0);
    if inside((tx, ty)) {
        for d in [(-6, -6, 6, 6), (-6, 6, 6, -6)] {
            root.draw(&PathElement::new(
                vec![(tx + d.0, ty + d.1), (tx + d.2, ty + d.3)],
                TARGET.stroke_width(2),
            ))?;
        }
    }
    if let Some(ideal) = scene.ideal
        && finite(&ideal[i])
        && inside(z.view.px(ideal[i]))
    {
        root.draw(&Circle::new(z.view.px(ideal[i]), 6, IDEAL.stroke_width(2)))?;
    }
    if let Some(tip) = snapshots[i].points.last().filter(|p| finite(p)) {
        let p = z.view.px(*tip);
        if inside(p) {
            root.draw(&Circle::new(p, 4, ARM.filled()))?;
        }
    }
    let bar_px = (z.bar_m * z.view.px_per_m).round() as i32;
    let (bx, by) = (l + INSET_PX - 10 - bar_px, t + INSET_PX - 12);
    root.draw(&PathElement::new(
        vec![(bx, by), (bx + bar_px, by)],
        GREY.stroke_width(2),
    ))?;
    root.draw_text(
        &format!("{} m", z.bar_m),
        &text(12.0).pos(Pos::new(HPos::Center, VPos::Bottom)),
        (bx + bar_px / 2, by - 4),
    )?;
    Ok(())
}

/// A round length (1, 2 or 5 × 10^k m) no longer than `max`.
fn scale_bar_length(max: f64) -> f64 {
    if !(max.is_finite() && max > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(max.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v <= max)
        .unwrap_or(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(t: f64, a: f64) -> Snapshot {
        Snapshot {
            t,
            points: vec![[0.0, 0.0], [a.cos(), a.sin()], [a.cos() + 0.5, a.sin()]],
            forces: vec![([a.cos() + 0.5, a.sin()], [10.0, 5.0])],
        }
    }

    #[test]
    fn frames_decode_with_their_delays_and_only_changed_rectangles() {
        let snaps: Vec<Snapshot> = (0..6)
            .map(|k| snap(k as f64 * 0.05, 0.1 * k as f64))
            .collect();
        let scene = AnimationScene {
            title: "test",
            x0: [1.0, 0.2],
            ideal: None,
        };
        let Ok(bytes) = encode(&snaps, &scene) else {
            panic!("the animation does not encode")
        };
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(bytes.as_slice()).expect("a GIF");
        assert_eq!((dec.width(), dec.height()), (640, 560));
        let mut frames = Vec::new();
        while let Some(f) = dec.read_next_frame().expect("frame") {
            frames.push((f.delay, f.width, f.height));
        }
        assert_eq!(frames.len(), 6);
        // 50 ms between snapshots → 5 cs; the first frame is whole, later ones only the
        // changed part (the arm and the stamp), smaller than the frame.
        assert_eq!(frames[1].0, 5);
        assert_eq!((frames[0].1, frames[0].2), (640, 560));
        assert!(u32::from(frames[1].1) * u32::from(frames[1].2) < 640 * 560);
        assert_eq!(scale_bar_length(0.37), 0.2);
        assert_eq!(scale_bar_length(7.0), 5.0);
    }

    #[test]
    fn an_arm_is_cut_only_where_it_folds_back() {
        // A straight-ish arm stays one polyline; a fold of 180° and a repeated point cut it.
        let straight = [(0, 0), (10, 0), (20, 5), (30, 5)];
        assert_eq!(unfolded(&straight), vec![straight.to_vec()]);
        let folded = [(0, 0), (10, 0), (2, 1), (2, 8)];
        assert_eq!(
            unfolded(&folded),
            vec![vec![(0, 0), (10, 0)], vec![(10, 0), (2, 1), (2, 8)]]
        );
        let repeated = [(0, 0), (10, 0), (10, 0), (20, 0)];
        assert_eq!(unfolded(&repeated), vec![vec![(0, 0), (10, 0), (20, 0)]]);
    }

    #[test]
    fn nothing_finite_is_no_data() {
        let scene = AnimationScene {
            title: "t",
            x0: [f64::NAN, 0.0],
            ideal: None,
        };
        let s = Snapshot {
            t: 0.0,
            points: vec![[f64::NAN, 0.0]],
            forces: vec![],
        };
        assert!(matches!(encode(&[s], &scene), Err(Fail::NoData)));
    }
}
