//! Where rows go: [`RecordSink`] and its implementations. A sink is told the layout and the
//! expected number of rows before the first tick (so it can reserve memory once), then gets one
//! row per tick, then `end`. Tuples of sinks fan out to each, monomorphised.
//!
//! Memory: [`CsvSink`] and [`NullSink`] hold nothing per row; [`MemorySink`] holds every row or,
//! when decimated, at most a fixed number of rows whatever the run's length.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::stages::Stage;
use super::{Layout, RecordError, TimeSeries};

/// Why a sink could not take a row.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SinkError {
    /// Writing a file failed.
    #[error("cannot write {}: {error}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The layout lacks a channel the sink needs.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// A consumer of log rows.
pub trait RecordSink {
    /// Called once before the first row with the layout and the number of rows the run will
    /// have if it completes.
    ///
    /// # Errors
    /// A missing channel, or a file that cannot be written.
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError>;

    /// One row, in the layout's column order. Must not allocate.
    ///
    /// # Errors
    /// A write failure.
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError>;

    /// Called once after the last row (also when the run stopped early).
    ///
    /// # Errors
    /// A write failure.
    fn end(&mut self) -> Result<(), SinkError>;

    /// Called by the loop as each stage of a tick ends (a profiler's hook, see
    /// [`super::stages::Profiled`]); nothing by default. Must not allocate.
    #[inline(always)]
    fn lap(&mut self, _stage: Stage) {}
}

impl<S: RecordSink + ?Sized> RecordSink for &mut S {
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
        (**self).begin(layout, rows)
    }
    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        (**self).row(row)
    }
    fn end(&mut self) -> Result<(), SinkError> {
        (**self).end()
    }
    #[inline(always)]
    fn lap(&mut self, stage: Stage) {
        (**self).lap(stage)
    }
}

macro_rules! tuple_sink {
    ($($s:ident . $i:tt),+) => {
        impl<$($s: RecordSink),+> RecordSink for ($($s,)+) {
            fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
                $(self.$i.begin(layout, rows)?;)+
                Ok(())
            }
            #[inline]
            fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
                $(self.$i.row(row)?;)+
                Ok(())
            }
            #[inline(always)]
            fn lap(&mut self, stage: Stage) {
                $(self.$i.lap(stage);)+
            }
            fn end(&mut self) -> Result<(), SinkError> {
                $(self.$i.end()?;)+
                Ok(())
            }
        }
    };
}
tuple_sink!(A.0, B.1);
tuple_sink!(A.0, B.1, C.2);

/// Discards every row (benchmarks; runs whose only output is the abort record).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl RecordSink for NullSink {
    fn begin(&mut self, _: &Layout, _: usize) -> Result<(), SinkError> {
        Ok(())
    }
    #[inline]
    fn row(&mut self, _: &[f64]) -> Result<(), SinkError> {
        Ok(())
    }
    fn end(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Keeps the log in memory: every row, or for long runs a min/max envelope of at most
/// `max_rows` rows (what a figure needs: a plot cannot show more points than it has pixels,
/// and the envelope keeps every peak).
#[derive(Debug, Clone)]
pub struct MemorySink {
    max_rows: Option<usize>,
    series: Option<TimeSeries>,
    /// Rows per bucket when decimating (1: every row kept).
    bucket: usize,
    in_bucket: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    t_first: f64,
}

impl MemorySink {
    /// Keeps every row.
    pub fn full() -> Self {
        Self::with_limit(None)
    }

    /// Keeps at most about `max_rows` rows (at least 4): beyond that, each bucket of consecutive
    /// rows becomes two rows, the per-column minimum (at the bucket's first time) and maximum
    /// (at its last time).
    pub fn decimated(max_rows: usize) -> Self {
        Self::with_limit(Some(max_rows.max(4)))
    }

    fn with_limit(max_rows: Option<usize>) -> Self {
        MemorySink {
            max_rows,
            series: None,
            bucket: 1,
            in_bucket: 0,
            lo: Vec::new(),
            hi: Vec::new(),
            t_first: 0.0,
        }
    }

    /// Rows of the run's whole log are kept one for one (no envelope).
    pub fn is_exact(&self) -> bool {
        self.bucket == 1
    }

    /// The series (empty before `begin`).
    pub fn into_series(self) -> TimeSeries {
        self.series
            .unwrap_or_else(|| TimeSeries::with_capacity(Layout::default(), 0))
    }

    fn flush_bucket(&mut self) {
        if self.in_bucket == 0 {
            return;
        }
        if let Some(s) = self.series.as_mut() {
            // Column 0 is time: the minimum row sits at the bucket's start, the maximum at its end.
            let t_last = self.hi[0];
            self.lo[0] = self.t_first;
            self.hi[0] = t_last;
            s.push(&self.lo);
            s.push(&self.hi);
        }
        self.in_bucket = 0;
    }
}

impl RecordSink for MemorySink {
    fn begin(&mut self, layout: &Layout, rows: usize) -> Result<(), SinkError> {
        let (bucket, reserve) = match self.max_rows {
            Some(m) if rows > m => {
                let buckets = m / 2;
                let b = rows.div_ceil(buckets);
                (b, 2 * rows.div_ceil(b))
            }
            _ => (1, rows),
        };
        self.bucket = bucket;
        self.in_bucket = 0;
        self.lo = vec![0.0; layout.width()];
        self.hi = vec![0.0; layout.width()];
        self.series = Some(TimeSeries::with_capacity(layout.clone(), reserve));
        Ok(())
    }

    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        if self.bucket == 1 {
            if let Some(s) = self.series.as_mut() {
                s.push(row);
            }
            return Ok(());
        }
        if self.in_bucket == 0 {
            self.lo.copy_from_slice(row);
            self.hi.copy_from_slice(row);
            self.t_first = row[0];
        } else {
            for ((l, h), v) in self.lo.iter_mut().zip(self.hi.iter_mut()).zip(row) {
                // f64::min/max skip a NaN; a NaN sample is not a peak worth drawing.
                *l = l.min(*v);
                *h = h.max(*v);
            }
        }
        self.in_bucket += 1;
        if self.in_bucket == self.bucket {
            self.flush_bucket();
        }
        Ok(())
    }

    fn end(&mut self) -> Result<(), SinkError> {
        self.flush_bucket();
        Ok(())
    }
}

/// Streams rows to a CSV file in chunks (a buffered writer), so memory does not depend on the
/// run's length. Rows go to a fresh temporary beside the file (created with `O_EXCL |
/// O_NOFOLLOW`, [`crate::io::files::temporary_beside`]), renamed to the file only at
/// [`RecordSink::end`]: an interrupted run never leaves a file that looks complete, and a
/// previous run's file is removed before the first row.
#[derive(Debug)]
pub struct CsvSink {
    path: PathBuf,
    partial: PathBuf,
    writer: Option<csv::Writer<BufWriter<File>>>,
    buf: row_format::Buffer,
    units: bool,
}

impl CsvSink {
    /// A sink that will write `path`. Nothing is touched before [`RecordSink::begin`].
    pub fn new(path: &Path) -> Self {
        CsvSink {
            path: path.to_path_buf(),
            partial: PathBuf::new(),
            writer: None,
            buf: row_format::Buffer::new(0),
            units: false,
        }
    }

    /// Writes each header as `name (unit)` instead of the bare column name.
    pub fn with_units(mut self, units: bool) -> Self {
        self.units = units;
        self
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn io(&self, error: std::io::Error) -> SinkError {
        SinkError::Io {
            path: self.path.clone(),
            error,
        }
    }

    fn csv(&self, e: csv::Error) -> SinkError {
        match e.into_kind() {
            csv::ErrorKind::Io(error) => self.io(error),
            other => self.io(std::io::Error::other(format!("{other:?}"))),
        }
    }
}

impl RecordSink for CsvSink {
    fn begin(&mut self, layout: &Layout, _rows: usize) -> Result<(), SinkError> {
        match std::fs::remove_file(&self.path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(self.io(e)),
        }
        let (partial, file) =
            crate::io::files::temporary_beside(&self.path).map_err(|e| self.io(e))?;
        self.partial = partial;
        let mut w = csv::Writer::from_writer(BufWriter::with_capacity(1 << 16, file));
        let header = if self.units {
            layout.headers_with_units()
        } else {
            layout.column_names()
        };
        w.write_record(&header).map_err(|e| self.csv(e))?;
        self.buf = row_format::Buffer::new(layout.width());
        self.writer = Some(w);
        Ok(())
    }

    #[inline]
    fn row(&mut self, row: &[f64]) -> Result<(), SinkError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        if let Err(e) = w.write_record(self.buf.format(row)) {
            return Err(self.csv(e));
        }
        Ok(())
    }

    fn end(&mut self) -> Result<(), SinkError> {
        let Some(w) = self.writer.take() else {
            return Ok(());
        };
        let inner = w
            .into_inner()
            .map_err(|e| self.io(std::io::Error::other(e.to_string())))?;
        let file = inner
            .into_inner()
            .map_err(|e| self.io(std::io::Error::other(e.to_string())))?;
        file.sync_all().map_err(|e| self.io(e))?;
        drop(file);
        std::fs::rename(&self.partial, &self.path).map_err(|e| self.io(e))?;
        crate::io::output::record_written(&self.path);
        Ok(())
    }
}

impl Drop for CsvSink {
    fn drop(&mut self) {
        // Ended without `end` (an error upstream): the partial file is not a result.
        if let Some(mut w) = self.writer.take() {
            let _ = w.flush();
            drop(w);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a whole in-memory series through a [`CsvSink`] (the same format as a streamed run).
///
/// # Errors
/// [`SinkError`] naming the file.
pub fn write_series_csv(path: &Path, series: &TimeSeries) -> Result<(), SinkError> {
    let mut sink = CsvSink::new(path);
    sink.begin(series.layout(), series.len())?;
    for row in series.rows() {
        sink.row(row)?;
    }
    sink.end()
}

mod row_format {
    //! Shortest round-trip formatting of f64 (Rust's float formatting is shortest-exact), in
    //! scientific notation for very small or large magnitudes, with the strings reused so that
    //! formatting a row allocates nothing.
    use std::fmt::Write;

    #[derive(Debug)]
    pub(super) struct Buffer(Vec<String>);

    impl Buffer {
        pub(super) fn new(width: usize) -> Self {
            Buffer(vec![String::with_capacity(32); width])
        }
        pub(super) fn format(&mut self, row: &[f64]) -> &[String] {
            for (s, v) in self.0.iter_mut().zip(row) {
                s.clear();
                let a = v.abs();
                let _ = if a != 0.0 && !(1e-4..1e15).contains(&a) {
                    write!(s, "{v:e}")
                } else {
                    write!(s, "{v}")
                };
            }
            &self.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::channels::{Q, T};
    use crate::record::{Declare, Recorder};

    fn layout() -> Layout {
        let mut d = Declare::new();
        d.scalar(&T, 0.0);
        d.record(&Q, &[0.0]);
        d.finish().unwrap()
    }

    #[test]
    fn the_envelope_keeps_every_peak_in_bounded_rows() {
        let mut s = MemorySink::decimated(100);
        let rows = 10_000;
        s.begin(&layout(), rows).unwrap();
        for k in 0..rows {
            let v = if k == 4321 { 1e3 } else { (k as f64).sin() };
            s.row(&[k as f64 * 1e-3, v]).unwrap();
        }
        s.end().unwrap();
        assert!(!s.is_exact());
        let ts = s.into_series();
        assert!(ts.len() <= 100, "{} rows", ts.len());
        let q = ts.component(&Q, 0).unwrap();
        assert_eq!(q.iter().copied().fold(f64::MIN, f64::max), 1e3);
        let t = ts.scalar(&T).unwrap();
        assert_eq!((t[0], *t.last().unwrap()), (0.0, 9.999));
    }

    #[test]
    fn csv_appears_only_when_ended() {
        let dir = std::env::temp_dir().join(format!("cosim-csvsink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.csv");
        std::fs::write(&path, "stale").unwrap();
        let mut s = CsvSink::new(&path).with_units(true);
        s.begin(&layout(), 2).unwrap();
        assert!(
            !path.exists(),
            "the stale file is gone before the first row"
        );
        s.row(&[0.0, 1.5]).unwrap();
        s.row(&[1e-3, 2e-7]).unwrap();
        s.end().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "t (s),q1 (rad)\n0,1.5\n0.001,2e-7\n");
        let mut s = CsvSink::new(&path);
        s.begin(&layout(), 2).unwrap();
        s.row(&[0.0, 1.5]).unwrap();
        drop(s);
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert!(!path.exists() && left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
