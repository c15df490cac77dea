//! Writes the figures of a spatial run beside its `timeseries.png`: `poses.png` (the arm at the
//! run's events in the front and top views, each with a zoom on the tip) and `response.png`
//! (each task component against x_imp and x0 + Gd⁻¹ f). Owns the choice of
//! the moments drawn (the planar rule, [`crate::io::figures::pose_moments`], on the front
//! view's snapshots) and the titles; the drawing is in [`crate::io::figures`].

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::io::figures::views::Projection;
use crate::io::output::{OutputError, draw_atomically};
use crate::record::TimeSeries;
use crate::spatial_run::SpatialRun;

/// What the spatial figures need of a run.
#[derive(Debug, Clone)]
pub struct SpatialFigures<'a> {
    /// The log kept for the figures.
    pub log: &'a TimeSeries,
    /// The run (its snapshots as [`crate::io::figures::views::ArmFrame`]s, Gd⁻¹, the posture).
    pub run: &'a SpatialRun,
    /// The task target x0 (its position part, m).
    pub x0: Vector3<f64>,
    /// The static prediction x0 + Gd⁻¹ f (its position part, m).
    pub predicted: Option<Vector3<f64>>,
    /// When the loads act (s), sorted.
    pub windows: Vec<(f64, f64)>,
    /// The start of every title: scenario file and law.
    pub title: String,
    /// `""` or `" (STOPPED)"`.
    pub status: &'a str,
    /// Whether to write `animation.gif`.
    pub animation: bool,
}

/// x_imp (its position part) at each frame's time: the log row at or before it.
fn ideal_at_frames(f: &SpatialFigures<'_>) -> Option<Vec<Vector3<f64>>> {
    let t = f.log.scalar(&crate::record::channels::T).ok()?;
    let c: Vec<Vec<f64>> = ["ximp_x", "ximp_y", "ximp_z"]
        .iter()
        .map(|n| f.log.column(n))
        .collect::<Option<_>>()?;
    Some(
        f.run
            .frames
            .iter()
            .map(|a| {
                let i = t.partition_point(|&ti| ti <= a.t + 1e-9).saturating_sub(1);
                match (c[0].get(i), c[1].get(i), c[2].get(i)) {
                    (Some(&x), Some(&y), Some(&z)) => Vector3::new(x, y, z),
                    _ => Vector3::repeat(f64::NAN),
                }
            })
            .collect(),
    )
}

/// Writes `animation.gif`: the front and the top view side by side, each as the planar
/// animation draws its arm (tip trace, x0, x_imp, the forces' in-view part, a zoom on the tip).
fn write_animation(
    dir: &Path,
    f: &SpatialFigures<'_>,
    files: &mut Vec<PathBuf>,
) -> Result<(), OutputError> {
    let [front, top] = views(f);
    let ideal = ideal_at_frames(f);
    let mut panes = Vec::with_capacity(2);
    for (p, name) in [(front, "front view"), (top, "top view")] {
        let snaps: Vec<crate::sim::Snapshot> = f.run.frames.iter().map(|a| p.snapshot(a)).collect();
        let ideal: Option<Vec<[f64; 2]>> = ideal
            .as_ref()
            .map(|v| v.iter().map(|x| p.point(x)).collect());
        panes.push((snaps, ideal, p.point(&f.x0), name));
    }
    let titles: Vec<String> = panes
        .iter()
        .map(|(_, _, _, name)| format!("{name}{}", f.status))
        .collect();
    let scenes: Vec<(
        &[crate::sim::Snapshot],
        crate::io::figures::AnimationScene<'_>,
    )> = panes
        .iter()
        .zip(&titles)
        .map(|((snaps, ideal, x0, _), title)| {
            (
                snaps.as_slice(),
                crate::io::figures::AnimationScene {
                    title,
                    x0: *x0,
                    ideal: ideal.as_deref(),
                },
            )
        })
        .collect();
    let p = dir.join("animation.gif");
    draw_atomically(&p, |tmp| {
        crate::io::figures::arm_animation_views(&scenes, tmp)
            .map_err(|e| OutputError::Plot(e.to_string()))
    })?;
    files.push(p);
    Ok(())
}

/// The front view (through the base and x0) and the top view.
fn views(f: &SpatialFigures<'_>) -> [Projection; 2] {
    let base = f
        .run
        .frames
        .first()
        .and_then(|a| a.points.first().copied())
        .unwrap_or_else(Vector3::zeros);
    [Projection::front(&base, &f.x0), Projection::top()]
}

/// The first three values of a task vector as a position, if it has them.
pub fn position(v: &[f64]) -> Option<Vector3<f64>> {
    (v.len() >= 3).then(|| Vector3::new(v[0], v[1], v[2]))
}

/// The indices of the frames `poses.png` draws: the planar rule on the front view.
pub fn moments(f: &SpatialFigures<'_>) -> Vec<usize> {
    let [front, _] = views(f);
    let snaps: Vec<crate::sim::Snapshot> = f.run.frames.iter().map(|a| front.snapshot(a)).collect();
    crate::io::figures::pose_moments(&snaps, &f.windows, None)
}

/// Writes `poses.png` into `dir`; the files written are appended to `files`.
///
/// # Errors
/// [`OutputError::Plot`] naming the figure.
pub fn write_spatial_figures(
    dir: &Path,
    f: &SpatialFigures<'_>,
    files: &mut Vec<PathBuf>,
) -> Result<(), OutputError> {
    if f.run.frames.is_empty() {
        return Ok(());
    }
    let plot = |e: crate::io::figures::PlotError| OutputError::Plot(e.to_string());
    let moments = moments(f);
    let spec = crate::io::figures::SpatialPoses {
        frames: &f.run.frames,
        moments: &moments,
        x0: f.x0,
        predicted: f.predicted,
    };
    let p = dir.join("poses.png");
    draw_atomically(&p, |tmp| {
        crate::io::figures::spatial_poses_figure(
            &spec,
            &format!("{}: arm poses{}", f.title, f.status),
            tmp,
        )
        .map_err(plot)
    })?;
    files.push(p);
    let first_edge = f.windows.iter().map(|w| w.0).reduce(f64::min);
    let spec = crate::io::figures::SpatialResponseSpec {
        x0: f.run.statics.x0.clone(),
        gd_inverse: f.run.gd_inverse.clone(),
        posture: f.run.posture.clone(),
        windows: f.windows.clone(),
        zoom: first_edge.map(|t| (t, t + crate::sim::snapshots::DENSE_SPAN)),
    };
    let p = dir.join("response.png");
    draw_atomically(&p, |tmp| {
        crate::io::figures::spatial_response_figure(
            f.log,
            &spec,
            &format!(
                "{}: desired vs actual, loads, null space{}",
                f.title, f.status
            ),
            tmp,
        )
        .map_err(plot)
    })?;
    files.push(p);
    if f.animation {
        write_animation(dir, f, files)?;
    }
    Ok(())
}
