//! The stroboscopic picture of the arm (`poses.png`) and the choice of the moments it shows:
//! at the events of the run (force windows, the settle time), not at even times.

use std::path::Path;

use plotters::prelude::*;

use super::{
    Axes, Entry, Fail, PlotError, Swatch, chart_builder, draw_legend, draw_mesh, finite_range,
    finite_runs, interpolate, legend_width, padded, plot_pixels, render, tick_label, titled,
};

const POSES_SIZE: (u32, u32) = (1200, 1000);
pub(super) const TIP_TRACE: RGBColor = RGBColor(230, 85, 13);
pub(super) const TARGET_RED: RGBColor = RGBColor(200, 20, 20);

/// Most poses drawn in one stroboscopic picture.
const MAX_POSES: usize = 12;

/// The moments the stroboscopic picture shows, as indices into `snapshots` (sorted by time):
/// the start; for each force window `(on, off)`: just before it switches on, 0.1 s into it
/// (the transient), half-way, when it switches off, 0.1 s and 1 s after; the settle time; the
/// end. Each moment takes the first snapshot at or after it; duplicates are merged.
pub fn pose_moments(
    snapshots: &[crate::sim::Snapshot],
    windows: &[(f64, f64)],
    settle_time: Option<f64>,
) -> Vec<usize> {
    let Some(last) = snapshots.last() else {
        return Vec::new();
    };
    let end = last.t;
    // (time, whether the snapshot just before it is wanted rather than the first at or after).
    let mut moments = vec![(0.0, false)];
    for &(on, off) in windows {
        if on > 0.0 {
            moments.push((on, true));
        }
        moments.push((on + 0.1, false));
        if off.is_finite() {
            moments.push((0.5 * (on + off), false));
            moments.push((off, true));
            moments.extend([(off + 0.1, false), (off + 1.0, false)]);
        }
    }
    moments.extend(settle_time.map(|t| (t, false)));
    moments.push((end, false));
    let mut picked: Vec<usize> = moments
        .iter()
        .filter(|(m, _)| m.is_finite() && *m <= end)
        .filter_map(|&(m, before)| {
            let i = snapshots.partition_point(|s| s.t < m - 1e-9);
            if before {
                i.checked_sub(1)
            } else {
                Some(i.min(snapshots.len() - 1))
            }
        })
        .collect();
    picked.sort_unstable();
    picked.dedup();
    if picked.len() > MAX_POSES {
        let keep: Vec<usize> = (0..MAX_POSES)
            .map(|k| picked[k * (picked.len() - 1) / (MAX_POSES - 1)])
            .collect();
        picked = keep;
    }
    picked
}

/// Light-to-dark blue ramp for pose times: early poses stay visible on white, late ones read as
/// "on top".
pub(super) fn pose_color(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [170.0, 205.0, 235.0]),
        (0.5, [49.0, 130.0, 189.0]),
        (1.0, [8.0, 40.0, 100.0]),
    ];
    interpolate(&STOPS, f)
}

/// Stroboscopic picture of the arm (1200 × 1000 px): each `(time s, points base → joints →
/// tip)` pose as a polyline with joint dots, coloured light (early) to dark (late), with the tip
/// trace and, if given, the target `x0` as a cross. Both axes are in metres at equal scale.
pub fn poses_figure(
    poses: &[(f64, Vec<[f64; 2]>)],
    target: Option<[f64; 2]>,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(path, POSES_SIZE, |root| {
        let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
        let target = target.filter(finite);
        let pts = || {
            poses
                .iter()
                .flat_map(|(_, pose)| pose.iter())
                .chain(target.iter())
                .filter(|p| finite(p))
        };
        let (Some(xr), Some(yr)) = (
            finite_range(pts().map(|p| p[0])),
            finite_range(pts().map(|p| p[1])),
        ) else {
            return Err(Fail::NoData);
        };

        // Colour by time where times are usable, else by order.
        let tr = finite_range(poses.iter().map(|p| p.0));
        let frac = |i: usize, t: f64| match tr {
            Some((lo, hi)) if hi > lo && t.is_finite() => (t - lo) / (hi - lo),
            _ if poses.len() > 1 => i as f64 / (poses.len() - 1) as f64,
            _ => 1.0,
        };
        let mut order: Vec<usize> = (0..poses.len()).collect();
        order.sort_by(|&a, &b| frac(a, poses[a].0).total_cmp(&frac(b, poses[b].0)));

        let mut legend = vec![Entry::new("pose at", Swatch::Heading)];
        let tspan = tr.map_or(0.0, |(lo, hi)| hi - lo);
        let samples: Vec<usize> = if poses.len() <= 6 {
            order.clone()
        } else {
            (0..5).map(|k| order[k * (order.len() - 1) / 4]).collect()
        };
        for &i in &samples {
            let t = poses[i].0;
            let label = if t.is_finite() {
                format!("t = {} s", tick_label(t, tspan.max(1e-9)))
            } else {
                format!("pose {}", i + 1)
            };
            legend.push(Entry::new(label, Swatch::LineDot(pose_color(frac(i, t)))));
        }
        legend.push(Entry::new("", Swatch::Heading));
        legend.push(Entry::new("base", Swatch::Square(BLACK)));
        legend.push(Entry::new("tip trace", Swatch::Line(TIP_TRACE)));
        if target.is_some() {
            legend.push(Entry::new("target x₀", Swatch::Cross(TARGET_RED)));
        }

        let area = titled(root, title)?;
        let band = legend_width(&area, &legend)?;
        let (w, _) = area.dim_in_pixel();
        let (plot, side) = area.split_horizontally(w.saturating_sub(band));

        // Equal aspect: find the plotting area's pixel size with a throw-away chart (building
        // one draws nothing without a caption), then widen the shorter data span to match.
        let (pw, ph) = {
            let probe = chart_builder(&plot, None).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            let (px, py) = plot_pixels(&probe);
            (
                (px.end - px.start).max(1) as f64,
                (py.end - py.start).max(1) as f64,
            )
        };
        let (xr, yr) = (padded(xr, 0.08), padded(yr, 0.08));
        let m_per_px = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        let (hx, hy) = (m_per_px * pw / 2.0, m_per_px * ph / 2.0);
        let (x0, x1, y0, y1) = (cx - hx, cx + hx, cy - hy, cy + hy);

        let mut chart = chart_builder(&plot, None).build_cartesian_2d(x0..x1, y0..y1)?;
        let (xspan, yspan) = (x1 - x0, y1 - y0);
        let xfmt = move |v: &f64| tick_label(*v, xspan);
        let yfmt = move |v: &f64| tick_label(*v, yspan);
        let axes = Axes {
            xlabel: "x (m)",
            ylabel: "y (m)",
            xfmt: &xfmt,
            yfmt: &yfmt,
            grid: true,
        };
        draw_mesh(&mut chart, &axes)?;

        for &i in &order {
            let (t, pose) = &poses[i];
            let color = pose_color(frac(i, *t));
            let line: Vec<(f64, f64)> = pose.iter().map(|p| (p[0], p[1])).collect();
            for seg in finite_runs(&line) {
                chart.draw_series(std::iter::once(PathElement::new(
                    seg,
                    color.stroke_width(2),
                )))?;
            }
            let dots = pose
                .iter()
                .skip(1)
                .filter(|p| finite(p))
                .map(|p| Circle::new((p[0], p[1]), 4, color.filled()));
            chart.draw_series(dots)?;
        }
        let tips: Vec<(f64, f64)> = order
            .iter()
            .filter_map(|&i| poses[i].1.last())
            .map(|p| (p[0], p[1]))
            .collect();
        for seg in finite_runs(&tips) {
            chart.draw_series(std::iter::once(PathElement::new(
                seg,
                TIP_TRACE.stroke_width(2),
            )))?;
        }
        if let Some(base) = order
            .iter()
            .filter_map(|&i| poses[i].1.first())
            .find(|p| finite(p))
        {
            let (bx, by) = chart.backend_coord(&(base[0], base[1]));
            root.draw(&Rectangle::new(
                [(bx - 6, by - 6), (bx + 6, by + 6)],
                BLACK.filled(),
            ))?;
        }
        if let Some(x0) = target {
            chart.draw_series(std::iter::once(Cross::new(
                (x0[0], x0[1]),
                9,
                TARGET_RED.stroke_width(3),
            )))?;
        }
        let top = plot_pixels(&chart).1.start;
        draw_legend(&side, &legend, top - side.get_base_pixel().1)
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{Scratch, assert_png};
    use super::*;
    use crate::sim::Snapshot;

    #[test]
    fn poses_figure_writes_a_png() {
        let dir = Scratch::new("poses");
        let path = dir.file("poses.png");
        let poses: Vec<(f64, Vec<[f64; 2]>)> = (0..8)
            .map(|k| {
                let t = k as f64 * 0.25;
                let a = [0.6 + 0.1 * t, -0.9 + 0.05 * t, 0.7 - 0.08 * t];
                let mut p = vec![[0.0, 0.0]];
                let mut ang = 0.0;
                for (j, ai) in a.iter().enumerate() {
                    ang += ai;
                    let last = p[j];
                    p.push([last[0] + 0.4 * f64::cos(ang), last[1] + 0.4 * f64::sin(ang)]);
                }
                if k == 3 {
                    p[2] = [f64::NAN, 0.0];
                }
                (t, p)
            })
            .collect();
        poses_figure(&poses, Some([0.8, 0.5]), "Arm poses", &path).unwrap();
        assert_png(&path, POSES_SIZE);
    }

    #[test]
    fn poses_are_taken_at_the_events() {
        // Snapshots every 10 ms over 6 s; a push from 1 s to 3 s, settled at 3.4 s.
        let snaps: Vec<Snapshot> = (0..=600)
            .map(|k| Snapshot {
                t: k as f64 * 0.01,
                points: vec![[0.0, 0.0], [1.0, 0.0]],
                forces: vec![],
            })
            .collect();
        let times: Vec<f64> = pose_moments(&snaps, &[(1.0, 3.0)], Some(3.4))
            .into_iter()
            .map(|i| (snaps[i].t * 100.0).round() / 100.0)
            .collect();
        // Start; just before the push; 0.1 s in; half-way; just before release; 0.1 s and
        // 1 s after; the settle time; the end.
        assert_eq!(times, [0.0, 0.99, 1.1, 2.0, 2.99, 3.1, 3.4, 4.0, 6.0]);
        assert!(pose_moments(&[], &[], None).is_empty());
    }
}
