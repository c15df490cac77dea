//! The benchmark's figure: one row per row of the leaderboard (ranked), one column per
//! category and a last one for the overall score. A cell gives the success fraction, its 95 %
//! Wilson interval and the cases counted; its colour is the fraction on a stated linear scale
//! from red (0) through yellow (0.5) to green (1). Laws judged on stability alone say so.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Area, Fail, PlotError, draw_glyphs, interpolate, render, text, titled};
use crate::study::benchmark::score::Leaderboard;

const LABEL_W: i32 = 230;
const HEAD_H: i32 = 40;
const ROW_H: i32 = 64;
const FOOT_H: i32 = 60;
const WIDTH: u32 = 1400;
const MISSING: RGBColor = RGBColor(225, 225, 225);

fn fraction_colour(f: f64) -> RGBColor {
    interpolate(
        &[
            (0.0, [230.0, 90.0, 80.0]),
            (0.5, [250.0, 225.0, 120.0]),
            (1.0, [150.0, 210.0, 140.0]),
        ],
        f.clamp(0.0, 1.0),
    )
}

fn put(area: &Area<'_>, s: &str, (x, y): (i32, i32), size: f64, h: HPos) -> Result<(), Fail> {
    draw_glyphs(area, s, &text(size).pos(Pos::new(h, VPos::Top)), (x, y))
}

fn cell(
    area: &Area<'_>,
    (x0, y0, w): (i32, i32, i32),
    value: Option<f64>,
    lines: &[String],
) -> Result<(), Fail> {
    area.draw(&Rectangle::new(
        [(x0 + 2, y0 + 2), (x0 + w - 2, y0 + ROW_H - 2)],
        value.map_or(MISSING, fraction_colour).filled(),
    ))?;
    let mut y = y0 + 10;
    for (i, l) in lines.iter().enumerate() {
        put(
            area,
            l,
            (x0 + w / 2, y),
            if i == 0 { 17.0 } else { 12.0 },
            HPos::Center,
        )?;
        y += if i == 0 { 24 } else { 15 };
    }
    Ok(())
}

/// Draws the benchmark's leaderboard into `path` (PNG).
///
/// # Errors
/// No row or no category, or drawing/writing fails.
pub fn benchmark_figure(l: &Leaderboard, path: &Path) -> Result<(), PlotError> {
    let rows = l.entries.len() as i32;
    let h = 52 + HEAD_H + rows * ROW_H + FOOT_H;
    render(path, (WIDTH, h.max(200) as u32), |root| {
        if l.entries.is_empty() || l.categories.is_empty() {
            return Err(Fail::NoData);
        }
        let area = titled(
            root,
            &format!(
                "Benchmark {} v{}: success fraction per category (95 % Wilson interval, cases)",
                l.meta.suite, l.meta.version
            ),
        )?;
        let n = l.categories.len() as i32 + 1;
        let col_w = (WIDTH as i32 - LABEL_W) / n;
        for (j, c) in l.categories.iter().enumerate() {
            put(
                &area,
                &c.id,
                (LABEL_W + j as i32 * col_w + col_w / 2, 12),
                15.0,
                HPos::Center,
            )?;
        }
        put(
            &area,
            "overall",
            (LABEL_W + (n - 1) * col_w + col_w / 2, 12),
            15.0,
            HPos::Center,
        )?;
        for (i, e) in l.entries.iter().enumerate() {
            let y0 = HEAD_H + i as i32 * ROW_H;
            put(
                &area,
                &format!("{}. {}", e.rank, e.row),
                (8, y0 + 14),
                16.0,
                HPos::Left,
            )?;
            let note = if e.oracle {
                "the plant's true model"
            } else if !e.realises_target {
                "stability only"
            } else {
                ""
            };
            put(&area, note, (8, y0 + 38), 12.0, HPos::Left)?;
            for (j, s) in e.scores.iter().enumerate() {
                let lines = match s.success {
                    Some(f) => vec![
                        format!("{:.0} %", 100.0 * f.value),
                        format!("[{:.0}, {:.0}] % of {}", 100.0 * f.low, 100.0 * f.high, f.n),
                    ],
                    None => vec!["no cases".into()],
                };
                cell(
                    &area,
                    (LABEL_W + j as i32 * col_w, y0, col_w),
                    s.success.map(|f| f.value),
                    &lines,
                )?;
            }
            cell(
                &area,
                (LABEL_W + (n - 1) * col_w, y0, col_w),
                Some(e.overall),
                &[
                    format!("{:.1} %", 100.0 * e.overall),
                    "mean of the categories".into(),
                ],
            )?;
        }
        let y = HEAD_H + rows * ROW_H + 12;
        put(
            &area,
            &format!(
                "Colour: the fraction, red 0 → yellow 0.5 → green 1. A case succeeds when it is stable and its steady-state error is ≤ {} m (each category's criteria in leaderboard.md).",
                crate::study::compare::report::num(l.steady_state_tolerance)
            ),
            (8, y),
            12.0,
            HPos::Left,
        )?;
        Ok(())
    })
}
