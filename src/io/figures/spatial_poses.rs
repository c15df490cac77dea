//! `poses.png` of a spatial run: the arm as its chain of joint positions at the chosen moments,
//! in two orthographic views side by side ([`Projection::front`] and [`Projection::top`]), each
//! above a zoom on the tip (the tip moves millimetres while the arm spans a metre): the tip
//! trace, the target x0, the static prediction x0 + Gd⁻¹ f and the applied forces as arrows
//! (their part in the view plane). Both views and both zooms are at equal scale on their axes.

use std::path::Path;

use nalgebra::Vector3;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::poses::{TARGET_RED, TIP_TRACE, pose_color};
use super::views::{ArmFrame, Projection};
use super::{
    Area, Axes, Chart, Entry, Fail, PlotError, Swatch, chart_builder, draw_legend, draw_mesh,
    finite_range, legend_width, padded, plot_pixels, render, si_scale, text, tick_label, titled,
};

/// Size of the figure (px).
pub const SPATIAL_POSES_SIZE: (u32, u32) = (1700, 1300);
/// Share of the height the whole-arm views take (the zooms the rest).
const ARM_SHARE: f64 = 0.55;
/// Length of the largest force arrow (px).
const ARROW_PX: f64 = 90.0;
const PREDICTED: RGBColor = RGBColor(44, 160, 44);
const FORCE: RGBColor = RGBColor(148, 50, 160);

/// What the spatial poses figure shows.
#[derive(Debug, Clone, Copy)]
pub struct SpatialPoses<'a> {
    /// Every snapshot of the run (the tip trace), in time order; the first point of each is
    /// the base.
    pub frames: &'a [ArmFrame],
    /// The snapshots drawn as poses (indices into `frames`).
    pub moments: &'a [usize],
    /// The target x0 (m).
    pub x0: Vector3<f64>,
    /// The static prediction x0 + Gd⁻¹ f (m), when known.
    pub predicted: Option<Vector3<f64>>,
}

impl SpatialPoses<'_> {
    /// The two views: the front view through the base (the first frame's first point) and x0,
    /// and the top view.
    pub fn projections(&self) -> [Projection; 2] {
        let base = self
            .frames
            .first()
            .and_then(|f| f.points.first().copied())
            .unwrap_or_else(Vector3::zeros);
        [Projection::front(&base, &self.x0), Projection::top()]
    }

    /// The drawn poses, their colour fraction (0 earliest, 1 latest).
    fn poses(&self) -> Vec<(&ArmFrame, f64)> {
        let drawn: Vec<&ArmFrame> = self
            .moments
            .iter()
            .filter_map(|&i| self.frames.get(i))
            .collect();
        let tr = finite_range(drawn.iter().map(|f| f.t));
        drawn
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let frac = match tr {
                    Some((lo, hi)) if hi > lo => (f.t - lo) / (hi - lo),
                    _ if drawn.len() > 1 => i as f64 / (drawn.len() - 1) as f64,
                    _ => 1.0,
                };
                (*f, frac)
            })
            .collect()
    }

    /// The pose whose forces are drawn: the one with the largest applied force (the latest
    /// on a tie), if any force acts at a drawn moment.
    fn force_pose(&self) -> Option<&ArmFrame> {
        let size = |f: &ArmFrame| f.forces.iter().map(|(_, v)| v.norm()).fold(0.0, f64::max);
        self.moments
            .iter()
            .filter_map(|&i| self.frames.get(i))
            .filter(|f| size(f) > 1e-9)
            .max_by(|a, b| size(a).total_cmp(&size(b)))
    }
}

fn finite(p: &[f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// Writes `poses.png` of a spatial run (1700 × 1300 px).
///
/// # Errors
/// [`PlotError::NoData`] when no pose has a finite point; drawing or writing failures.
pub fn spatial_poses_figure(
    spec: &SpatialPoses<'_>,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, SPATIAL_POSES_SIZE, |root| {
        let poses = spec.poses();
        if !poses
            .iter()
            .any(|(f, _)| f.points.iter().all(|p| p.iter().all(|v| v.is_finite())))
        {
            return Err(Fail::NoData);
        }
        let legend = legend_entries(&poses, spec.predicted.is_some());
        let area = titled(root, title)?;
        let band = legend_width(&area, &legend)?;
        let (w, h) = area.dim_in_pixel();
        let (views, side) = area.split_horizontally(w.saturating_sub(band));
        let (arms, zooms) = views.split_vertically((f64::from(h) * ARM_SHARE) as u32);
        let (vw, _) = arms.dim_in_pixel();
        let (arm_areas, zoom_areas) = (
            arms.split_horizontally(vw / 2),
            zooms.split_horizontally(vw / 2),
        );
        let projections = spec.projections();
        let mut top = 0;
        for (k, (arm, zoom)) in [(&arm_areas.0, &zoom_areas.0), (&arm_areas.1, &zoom_areas.1)]
            .into_iter()
            .enumerate()
        {
            top = draw_arm_view(root, arm, &projections[k], spec, &poses)?;
            draw_tip_zoom(root, zoom, &projections[k], spec, &poses)?;
        }
        draw_legend(&side, &legend, top - side.get_base_pixel().1)
    })
}

fn legend_entries(poses: &[(&ArmFrame, f64)], predicted: bool) -> Vec<Entry> {
    let mut legend = vec![Entry::new("pose at", Swatch::Heading)];
    let tspan = finite_range(poses.iter().map(|p| p.0.t)).map_or(0.0, |(lo, hi)| hi - lo);
    let samples: Vec<usize> = if poses.len() <= 6 {
        (0..poses.len()).collect()
    } else {
        (0..5).map(|k| k * (poses.len() - 1) / 4).collect()
    };
    for i in samples {
        let (f, frac) = poses[i];
        let label = format!("t = {} s", tick_label(f.t, tspan.max(1e-9)));
        legend.push(Entry::new(label, Swatch::LineDot(pose_color(frac))));
    }
    legend.push(Entry::new("", Swatch::Heading));
    legend.push(Entry::new("base", Swatch::Square(BLACK)));
    legend.push(Entry::new("tip trace", Swatch::Line(TIP_TRACE)));
    legend.push(Entry::new("target x₀", Swatch::Cross(TARGET_RED)));
    if predicted {
        legend.push(Entry::new("x₀ + Gd⁻¹ f (statics)", Swatch::Ring(PREDICTED)));
    }
    legend.push(Entry::new("force (in the view)", Swatch::Line(FORCE)));
    legend
}

/// The ranges `xr`, `yr` widened so that one unit is as many pixels on both axes of a chart on
/// `area` (the plotting area's size found with a throw-away chart, which draws nothing).
fn equal_aspect(
    area: &Area<'_>,
    caption: &str,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<[(f64, f64); 2], Fail> {
    let probe = chart_builder(area, Some(caption)).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    let (px, py) = plot_pixels(&probe);
    let (pw, ph) = (
        f64::from((px.end - px.start).max(1)),
        f64::from((py.end - py.start).max(1)),
    );
    let per_px = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
    let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
    let (hx, hy) = (per_px * pw / 2.0, per_px * ph / 2.0);
    Ok([(cx - hx, cx + hx), (cy - hy, cy + hy)])
}

/// An arrow from pixel `from` along the pixel vector `d`, labelled at its head.
fn arrow(root: &Area<'_>, from: (i32, i32), d: (f64, f64), label: &str) -> Result<(), Fail> {
    let n = d.0.hypot(d.1);
    if !(n.is_finite() && n > 1.0) {
        return Ok(());
    }
    let (ux, uy) = (d.0 / n, d.1 / n);
    let head = (f64::from(from.0) + d.0, f64::from(from.1) + d.1);
    let hp = (head.0.round() as i32, head.1.round() as i32);
    root.draw(&PathElement::new(vec![from, hp], FORCE.stroke_width(3)))?;
    for side in [1.0, -1.0] {
        let b = (
            head.0 - 12.0 * ux + side * 6.0 * uy,
            head.1 - 12.0 * uy - side * 6.0 * ux,
        );
        root.draw(&PathElement::new(
            vec![hp, (b.0.round() as i32, b.1.round() as i32)],
            FORCE.stroke_width(3),
        ))?;
    }
    let style = text(15.0)
        .color(&FORCE)
        .pos(Pos::new(HPos::Left, VPos::Center));
    root.draw_text(label, &style, (hp.0 + 8, hp.1))?;
    Ok(())
}

/// A force (nearly) along the line of sight at pixel `at`: a ring with its size and whether it
/// points toward the viewer (along the view's normal) or away, instead of an arrow too short
/// to read.
fn across(
    root: &Area<'_>,
    at: (i32, i32),
    f: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> Result<(), Fail> {
    let way = if f.dot(normal) > 0.0 {
        "toward the viewer"
    } else {
        "away from the viewer"
    };
    root.draw(&Circle::new(at, 8, FORCE.stroke_width(2)))?;
    root.draw(&Circle::new(at, 2, FORCE.filled()))?;
    let style = text(15.0)
        .color(&FORCE)
        .pos(Pos::new(HPos::Left, VPos::Center));
    root.draw_text(
        &format!("{:.1} N {way}", f.norm()),
        &style,
        (at.0 + 12, at.1 - 14),
    )?;
    Ok(())
}

/// The largest in-view force over every frame (N), for one arrow scale across the run.
fn largest_force(p: &Projection, frames: &[ArmFrame]) -> f64 {
    frames
        .iter()
        .flat_map(|f| f.forces.iter())
        .map(|(_, v)| {
            let d = p.direction(v);
            d[0].hypot(d[1])
        })
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
}

/// One whole-arm view: the poses, the tip trace, the base, x0, the prediction and the forces
/// of [`SpatialPoses::force_pose`]. Returns the top pixel row of its plotting area.
fn draw_arm_view(
    root: &Area<'_>,
    area: &Area<'_>,
    p: &Projection,
    spec: &SpatialPoses<'_>,
    poses: &[(&ArmFrame, f64)],
) -> Result<i32, Fail> {
    let marks: Vec<[f64; 2]> = std::iter::once(spec.x0)
        .chain(spec.predicted)
        .map(|m| p.point(&m))
        .collect();
    let pts: Vec<[f64; 2]> = poses
        .iter()
        .flat_map(|(f, _)| f.points.iter().map(|q| p.point(q)))
        .chain(marks.iter().copied())
        .filter(finite)
        .collect();
    let (Some(xr), Some(yr)) = (
        finite_range(pts.iter().map(|q| q[0])),
        finite_range(pts.iter().map(|q| q[1])),
    ) else {
        return Err(Fail::NoData);
    };
    let caption = p.name();
    let [xr, yr] = equal_aspect(area, caption, padded(xr, 0.1), padded(yr, 0.1))?;
    let mut chart =
        chart_builder(area, Some(caption)).build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (xs, ys) = (xr.1 - xr.0, yr.1 - yr.0);
    let (xfmt, yfmt) = (
        move |v: &f64| tick_label(*v, xs),
        move |v: &f64| tick_label(*v, ys),
    );
    let (xlabel, ylabel) = p.axis_labels();
    let axes = Axes {
        xlabel,
        ylabel,
        xfmt: &xfmt,
        yfmt: &yfmt,
        grid: true,
    };
    draw_mesh(&mut chart, &axes)?;
    for (f, frac) in poses {
        let c = pose_color(*frac);
        let line: Vec<(f64, f64)> = f
            .points
            .iter()
            .map(|q| p.point(q))
            .filter(finite)
            .map(|q| (q[0], q[1]))
            .collect();
        chart.draw_series(std::iter::once(PathElement::new(
            line.clone(),
            c.stroke_width(2),
        )))?;
        chart.draw_series(line.iter().skip(1).map(|q| Circle::new(*q, 4, c.filled())))?;
    }
    let trace: Vec<(f64, f64)> = spec
        .frames
        .iter()
        .filter_map(ArmFrame::tip)
        .map(|t| p.point(&t))
        .filter(finite)
        .map(|q| (q[0], q[1]))
        .collect();
    chart.draw_series(std::iter::once(PathElement::new(
        trace,
        TIP_TRACE.stroke_width(2),
    )))?;
    if let Some(b) = poses.first().and_then(|(f, _)| f.points.first()) {
        let q = p.point(b);
        let (bx, by) = chart.backend_coord(&(q[0], q[1]));
        root.draw(&Rectangle::new(
            [(bx - 6, by - 6), (bx + 6, by + 6)],
            BLACK.filled(),
        ))?;
    }
    draw_marks(&mut chart, &marks, 9)?;
    if let Some(f) = spec.force_pose() {
        let per_n = ARROW_PX / largest_force(p, spec.frames).max(1e-12);
        for (at, v) in &f.forces {
            let (a, d) = (p.point(at), p.direction(v));
            let from = chart.backend_coord(&(a[0], a[1]));
            let n = d[0].hypot(d[1]);
            if n < 0.2 * v.norm() {
                across(root, from, v, &p.normal())?;
            } else {
                let d = (d[0] * per_n, -d[1] * per_n);
                arrow(root, from, d, &format!("{n:.1} N"))?;
            }
        }
    }
    Ok(plot_pixels(&chart).1.start)
}

/// x0 (a cross) and, if there, the prediction (a ring) at `marks[0]`, `marks[1]`.
fn draw_marks(
    chart: &mut Chart<'_, '_, RangedCoordf64, RangedCoordf64>,
    marks: &[[f64; 2]],
    size: i32,
) -> Result<(), Fail> {
    if let Some(x0) = marks.first().filter(|m| finite(m)) {
        chart.draw_series(std::iter::once(Cross::new(
            (x0[0], x0[1]),
            size,
            TARGET_RED.stroke_width(3),
        )))?;
    }
    if let Some(pr) = marks.get(1).filter(|m| finite(m)) {
        chart.draw_series(std::iter::once(Circle::new(
            (pr[0], pr[1]),
            size,
            PREDICTED.stroke_width(2),
        )))?;
    }
    Ok(())
}

/// The zoom on the tip of one view, in the unit that suits its excursion (mm, µm, nm) from
/// x0: the tip trace, the tips of the poses, x0, the prediction and the tip force from x0.
fn draw_tip_zoom(
    root: &Area<'_>,
    area: &Area<'_>,
    p: &Projection,
    spec: &SpatialPoses<'_>,
    poses: &[(&ArmFrame, f64)],
) -> Result<(), Fail> {
    let o = p.point(&spec.x0);
    let rel = |q: &Vector3<f64>| {
        let v = p.point(q);
        [v[0] - o[0], v[1] - o[1]]
    };
    let tips: Vec<[f64; 2]> = spec
        .frames
        .iter()
        .filter_map(ArmFrame::tip)
        .map(|t| rel(&t))
        .filter(finite)
        .collect();
    let marks: Vec<[f64; 2]> = std::iter::once([0.0, 0.0])
        .chain(spec.predicted.map(|m| rel(&m)))
        .collect();
    let extent = tips
        .iter()
        .chain(&marks)
        .flat_map(|q| q.iter())
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    let (scale, prefix) = match si_scale(extent) {
        (1.0, "") if extent > 0.0 && extent < 0.1 => (1e3, "m"),
        s => s,
    };
    let sc = |q: &[f64; 2]| [q[0] * scale, q[1] * scale];
    let (tips, marks): (Vec<[f64; 2]>, Vec<[f64; 2]>) = (
        tips.iter().map(sc).collect(),
        marks.iter().map(sc).collect(),
    );
    let all = || tips.iter().chain(&marks);
    let (Some(xr), Some(yr)) = (
        finite_range(all().map(|q| q[0])),
        finite_range(all().map(|q| q[1])),
    ) else {
        return Err(Fail::NoData);
    };
    let caption = format!(
        "{}: the tip, zoomed",
        p.name().split(':').next().unwrap_or("")
    );
    let [xr, yr] = equal_aspect(area, &caption, padded(xr, 0.15), padded(yr, 0.15))?;
    let mut chart =
        chart_builder(area, Some(&caption)).build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (xs, ys) = (xr.1 - xr.0, yr.1 - yr.0);
    let (xfmt, yfmt) = (
        move |v: &f64| tick_label(*v, xs),
        move |v: &f64| tick_label(*v, ys),
    );
    let (xl, yl) = p.zoom_labels();
    let unit = format!("{prefix}m");
    let (xlabel, ylabel) = (xl.replace("mm", &unit), yl.replace("mm", &unit));
    let axes = Axes {
        xlabel: &xlabel,
        ylabel: &ylabel,
        xfmt: &xfmt,
        yfmt: &yfmt,
        grid: true,
    };
    draw_mesh(&mut chart, &axes)?;
    chart.draw_series(std::iter::once(PathElement::new(
        tips.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
        TIP_TRACE.stroke_width(2),
    )))?;
    for (f, frac) in poses {
        if let Some(t) = f.tip().map(|t| sc(&rel(&t))).filter(finite) {
            chart.draw_series(std::iter::once(Circle::new(
                (t[0], t[1]),
                5,
                pose_color(*frac).filled(),
            )))?;
        }
    }
    draw_marks(&mut chart, &marks, 10)?;
    // The tip force from x0: with an isotropic Gd the prediction lies along it.
    if let Some(f) = spec.force_pose().and_then(|f| {
        let tip = f.tip()?;
        let sum: Vector3<f64> = f
            .forces
            .iter()
            .filter(|(at, _)| (at - tip).norm() < 1e-9)
            .map(|(_, v)| v)
            .sum();
        (sum.norm() > 1e-9).then_some(sum)
    }) {
        let d = p.direction(&f);
        let n = d[0].hypot(d[1]);
        let per_n = ARROW_PX / largest_force(p, spec.frames).max(1e-12);
        let from = chart.backend_coord(&(0.0, 0.0));
        arrow(
            root,
            from,
            (d[0] * per_n, -d[1] * per_n),
            &format!("tip force {n:.1} N"),
        )?;
    }
    let style = text(14.0).pos(Pos::new(HPos::Left, VPos::Top));
    let (px, py) = plot_pixels(&chart);
    root.draw_text(
        &format!("equal scale; {unit} from x₀"),
        &style,
        (px.start + 8, py.start + 6),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{Scratch, assert_png};
    use super::*;

    #[test]
    fn a_spatial_poses_figure_is_written() {
        let dir = Scratch::new("spatial-poses");
        let path = dir.file("poses.png");
        let frames: Vec<ArmFrame> = (0..40)
            .map(|k| {
                let s = (k as f64 / 10.0).min(1.0);
                let tip = Vector3::new(0.5 + 0.02 * s, -0.01 * s, 0.5 + 0.015 * s);
                ArmFrame {
                    t: k as f64 * 0.1,
                    points: vec![
                        Vector3::zeros(),
                        Vector3::new(0.0, 0.0, 0.33),
                        Vector3::new(0.3, 0.0, 0.6),
                        tip,
                    ],
                    forces: vec![(tip, Vector3::new(8.0, -4.0, 6.0) * s)],
                }
            })
            .collect();
        let spec = SpatialPoses {
            frames: &frames,
            moments: &[0, 5, 10, 39],
            x0: Vector3::new(0.5, 0.0, 0.5),
            predicted: Some(Vector3::new(0.52, -0.01, 0.515)),
        };
        spatial_poses_figure(&spec, "test", &path).unwrap();
        assert_png(&path, SPATIAL_POSES_SIZE);
    }
}
