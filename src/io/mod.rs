//! Outputs: what a run or a study writes for a reader, after the loop.
//!
//! - [`report`]: the [`report::Summary`] of a run (`summary.json`): metrics from the
//!   [`crate::record::metrics::MetricsSink`] and everything needed to reproduce the run.
//! - [`output`]: writing a run's directory (summary, figures, and the CSV of a run held in
//!   memory; a streamed run's CSV is written during the loop by [`crate::record::CsvSink`]).
//! - [`figures`]: the PNG figures and the GIF animation: a small plotting toolkit, run figures,
//!   sweep figures, the arm animation.
//! - [`spatial_output`]: the figures of a spatial run (`response.png`; the arm in two
//!   orthographic views in `poses.png` and `animation.gif`); [`spatial_html`]: its
//!   `report.html`.
//! - [`input`]: reading the JSON files a user names (regular files only).
//! - [`files`]: the one way output folders are written and read back (fresh temporaries with
//!   `O_EXCL | O_NOFOLLOW` renamed into place; regular files only, bounded reads).
//! - [`display`]: command lines and names shown losslessly (`$'…'` escapes);
//!   [`markdown`]: the escaping rule and the renderer of study pages.
//! - [`html`]: `report.html`, one self-contained page per run; [`study_report`]: the same for a
//!   sweep, a Monte-Carlo run, a merge or a comparison.

pub mod display;
pub mod figures;
pub mod files;
pub mod html;
pub mod input;
pub mod markdown;
pub mod output;
pub mod report;
pub mod spatial_html;
pub mod spatial_output;
pub mod study_report;
