//! Records: what the loop logs, declared once and written by the same code.
//!
//! A stage or a controller owns a set of [`Channel`]s (a name, its columns, a unit and what it
//! means) and one function that hands their values to a [`Recorder`]. The loop calls that
//! function twice over: once with a [`Declare`] recorder before the first tick, which builds the
//! [`Layout`] (the columns, in order), and then every tick with a [`Fill`] recorder, which copies
//! the values into the row. Because declaration and writing are the same call, a column and its
//! value cannot fall out of step; a recorder that is handed a different channel than it declared
//! reports [`RecordError::OutOfStep`] instead of writing a wrong column.
//!
//! Rows go to a [`RecordSink`] ([`sinks`]): a streaming CSV writer, a metrics accumulator
//! ([`metrics`]), an in-memory [`TimeSeries`] ([`MemorySink`] (whole or decimated for figures), or several at
//! once. Consumers ask for channels by their constant ([`channels`]) and get
//! [`RecordError::Missing`] when a log lacks one.

pub mod channels;
pub mod metrics;
pub mod series;
pub mod sinks;
pub mod stages;

pub use series::TimeSeries;
pub use sinks::{CsvSink, MemorySink, NullSink, RecordSink, SinkError};
pub use stages::{Profiled, Stage};

use nalgebra::SVector;

/// How a channel's values map to columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Columns {
    /// One value; the column is the channel's key.
    Scalar,
    /// Two values (task-space x and y) with these column names.
    Pair(&'static str, &'static str),
    /// Any number of values (per joint, per null-space coordinate): key1, key2, …
    Indexed,
    /// A fixed number of values with these column names (a spatial task's x, y, z, …).
    Named(&'static [&'static str]),
}

/// One CSV column: its name, SI unit and meaning.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ColumnDoc {
    /// The header in `timeseries.csv`.
    pub name: String,
    /// SI unit (`1` for a pure number).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// A named signal in the log.
#[derive(Debug, Clone, Copy)]
pub struct Channel {
    /// Unique key, also the column name (or prefix) in the CSV.
    pub key: &'static str,
    /// How values map to columns.
    pub columns: Columns,
    /// SI unit of every column.
    pub unit: &'static str,
    /// What the signal is.
    pub doc: &'static str,
}

impl PartialEq for Channel {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}

impl Channel {
    /// A one-column channel.
    pub const fn scalar(key: &'static str, unit: &'static str, doc: &'static str) -> Self {
        Channel {
            key,
            columns: Columns::Scalar,
            unit,
            doc,
        }
    }

    /// A two-column task-space channel.
    pub const fn pair(
        key: &'static str,
        x: &'static str,
        y: &'static str,
        unit: &'static str,
        doc: &'static str,
    ) -> Self {
        Channel {
            key,
            columns: Columns::Pair(x, y),
            unit,
            doc,
        }
    }

    /// A channel with one named column per value (a spatial task: `x`, `y`, `z`, …).
    pub const fn named(
        key: &'static str,
        names: &'static [&'static str],
        unit: &'static str,
        doc: &'static str,
    ) -> Self {
        Channel {
            key,
            columns: Columns::Named(names),
            unit,
            doc,
        }
    }

    /// A channel with one column per index (joints, null-space coordinates).
    pub const fn indexed(key: &'static str, unit: &'static str, doc: &'static str) -> Self {
        Channel {
            key,
            columns: Columns::Indexed,
            unit,
            doc,
        }
    }

    /// Column names for a channel of `width` values.
    pub fn column_names(&self, width: usize) -> Vec<String> {
        match self.columns {
            Columns::Scalar => vec![self.key.to_string()],
            Columns::Pair(x, y) => vec![x.to_string(), y.to_string()],
            Columns::Indexed => (1..=width).map(|i| format!("{}{i}", self.key)).collect(),
            Columns::Named(names) => names.iter().map(|n| (*n).to_string()).collect(),
        }
    }
}

/// Why a record could not be declared, written or read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// A consumer asked for a channel the log does not have.
    #[error("the log has no channel `{key}` (it has: {available})")]
    Missing {
        /// The channel asked for.
        key: &'static str,
        /// The channels the log has, comma-separated.
        available: String,
    },
    /// Two stages declared the same channel.
    #[error("channel `{key}` is declared twice")]
    Duplicate {
        /// The channel.
        key: &'static str,
    },
    /// A channel was declared with a width its columns cannot have.
    #[error("channel `{key}` has {width} values, its columns need {expected}")]
    Width {
        /// The channel.
        key: &'static str,
        /// Values given.
        width: usize,
        /// Values its column kind needs.
        expected: usize,
    },
    /// A recorder wrote a different channel (or width) than it declared at that place.
    #[error(
        "channel `{got}` ({got_width} values) was written where `{declared}` ({declared_width} values) was declared: a record function must write the same channels every tick"
    )]
    OutOfStep {
        /// Declared channel at that position.
        declared: &'static str,
        /// Its width.
        declared_width: usize,
        /// Written channel.
        got: &'static str,
        /// Its width.
        got_width: usize,
    },
}

/// Where values go: a stage or a controller calls these with its channels.
pub trait Recorder {
    /// The values of one channel (one for a scalar, two for a pair, any number for indexed).
    fn record(&mut self, channel: &'static Channel, values: &[f64]);

    /// A scalar channel.
    fn scalar(&mut self, channel: &'static Channel, value: f64) {
        self.record(channel, &[value]);
    }

    /// A fixed-size vector channel (a pair, joints, null-space coordinates).
    fn vector<const D: usize>(&mut self, channel: &'static Channel, v: &SVector<f64, D>)
    where
        Self: Sized,
    {
        self.record(channel, v.as_slice());
    }
}

/// One channel's place in a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// The channel.
    pub channel: Channel,
    /// First column.
    pub offset: usize,
    /// Number of columns.
    pub width: usize,
}

/// The columns of a log: channels in the order they were declared.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    slots: Vec<Slot>,
    width: usize,
}

impl Layout {
    /// Number of columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The channels, in order.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// Column names, in order.
    pub fn column_names(&self) -> Vec<String> {
        self.slots
            .iter()
            .flat_map(|s| s.channel.column_names(s.width))
            .collect()
    }

    /// Every column with its unit and what it is (for `summary.json`'s `columns`).
    pub fn column_docs(&self) -> Vec<ColumnDoc> {
        self.slots
            .iter()
            .flat_map(|s| {
                s.channel
                    .column_names(s.width)
                    .into_iter()
                    .map(move |name| ColumnDoc {
                        name,
                        unit: s.channel.unit,
                        description: s.channel.doc,
                    })
            })
            .collect()
    }

    /// Column headers with their units, e.g. `x (m)`.
    pub fn headers_with_units(&self) -> Vec<String> {
        self.slots
            .iter()
            .flat_map(|s| {
                s.channel
                    .column_names(s.width)
                    .into_iter()
                    .map(move |c| format!("{c} ({})", s.channel.unit))
            })
            .collect()
    }

    /// The slot of a channel.
    ///
    /// # Errors
    /// [`RecordError::Missing`] naming the channel and the ones there are.
    pub fn slot(&self, channel: &Channel) -> Result<Slot, RecordError> {
        self.find(channel).ok_or_else(|| RecordError::Missing {
            key: channel.key,
            available: self
                .slots
                .iter()
                .map(|s| s.channel.key)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// The slot of a channel a consumer can do without (a controller's own diagnostics).
    pub fn find(&self, channel: &Channel) -> Option<Slot> {
        self.slots.iter().find(|s| s.channel == *channel).copied()
    }

    fn push(&mut self, channel: &'static Channel, width: usize) -> Result<(), RecordError> {
        let expected = match channel.columns {
            Columns::Scalar => Some(1),
            Columns::Pair(..) => Some(2),
            Columns::Indexed => None,
            Columns::Named(names) => Some(names.len()),
        };
        if let Some(expected) = expected.filter(|&e| e != width) {
            return Err(RecordError::Width {
                key: channel.key,
                width,
                expected,
            });
        }
        if self.find(channel).is_some() {
            return Err(RecordError::Duplicate { key: channel.key });
        }
        self.slots.push(Slot {
            channel: *channel,
            offset: self.width,
            width,
        });
        self.width += width;
        Ok(())
    }
}

/// Builds a [`Layout`] from the channels a record function writes.
#[derive(Debug, Default)]
pub struct Declare {
    layout: Layout,
    error: Option<RecordError>,
}

impl Declare {
    /// An empty declaration.
    pub fn new() -> Self {
        Self::default()
    }

    /// Channels declared so far.
    pub fn len(&self) -> usize {
        self.layout.slots.len()
    }

    /// Whether nothing was declared yet.
    pub fn is_empty(&self) -> bool {
        self.layout.slots.is_empty()
    }

    /// Columns declared so far.
    pub fn width(&self) -> usize {
        self.layout.width
    }

    /// The layout, or the first problem met while declaring.
    ///
    /// # Errors
    /// [`RecordError::Duplicate`] or [`RecordError::Width`].
    pub fn finish(self) -> Result<Layout, RecordError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.layout),
        }
    }
}

impl Recorder for Declare {
    fn record(&mut self, channel: &'static Channel, values: &[f64]) {
        if self.error.is_none()
            && let Err(e) = self.layout.push(channel, values.len())
        {
            self.error = Some(e);
        }
    }
}

/// Writes one row of a [`Layout`], channel after channel in declaration order, starting at a
/// given slot (so the loop can hand a controller the part of the row it declared).
#[derive(Debug)]
pub struct Fill<'a> {
    slots: &'a [Slot],
    row: &'a mut [f64],
    next: usize,
    error: Option<RecordError>,
}

impl<'a> Fill<'a> {
    /// Writes `row` from slot `first` of `layout` on.
    pub fn new(layout: &'a Layout, first: usize, row: &'a mut [f64]) -> Self {
        Fill {
            slots: &layout.slots[first.min(layout.slots.len())..],
            row,
            next: 0,
            error: None,
        }
    }

    /// How many slots were written, or the first out-of-step write.
    ///
    /// # Errors
    /// [`RecordError::OutOfStep`].
    pub fn finish(self) -> Result<usize, RecordError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.next),
        }
    }

    /// As [`Fill::finish`], and every slot from `first` to the end of the layout was written:
    /// a record function that leaves out a channel it declared would otherwise leave that
    /// column with whatever the row held before.
    ///
    /// # Errors
    /// [`RecordError::OutOfStep`], with `(nothing)` written where a channel was declared.
    pub fn finish_all(self) -> Result<(), RecordError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        match self.slots.get(self.next) {
            None => Ok(()),
            Some(s) => Err(RecordError::OutOfStep {
                declared: s.channel.key,
                declared_width: s.width,
                got: "(nothing)",
                got_width: 0,
            }),
        }
    }
}

impl Fill<'_> {
    /// The first write that does not match its declaration: kept out of line, so that the
    /// matching path of [`Recorder::record`] stays small enough to inline into every record
    /// function.
    #[cold]
    #[inline(never)]
    fn out_of_step(&mut self, channel: &'static Channel, width: usize) {
        if self.error.is_some() {
            return;
        }
        match self.slots.get(self.next) {
            Some(s) => {
                self.error = Some(RecordError::OutOfStep {
                    declared: s.channel.key,
                    declared_width: s.width,
                    got: channel.key,
                    got_width: width,
                });
            }
            None => {
                self.error = Some(RecordError::OutOfStep {
                    declared: "(nothing)",
                    declared_width: 0,
                    got: channel.key,
                    got_width: width,
                });
            }
        }
        // No slot matches from here on: every later write comes here and is dropped.
        self.slots = &[];
    }
}

impl Recorder for Fill<'_> {
    /// The matching path: the declared channel and width at this place, copied into the row.
    /// The copy's length is the values' own (the same as the slot's, just checked), which is a
    /// constant where the call is inlined: a few moves instead of a `memcpy` call per channel.
    #[inline]
    fn record(&mut self, channel: &'static Channel, values: &[f64]) {
        if let Some(s) = self.slots.get(self.next)
            && std::ptr::eq(s.channel.key, channel.key)
            && s.width == values.len()
        {
            copy_values(&mut self.row[s.offset..s.offset + values.len()], values);
            self.next += 1;
        } else {
            self.out_of_step(channel, values.len());
        }
    }
}

/// `dst.copy_from_slice(src)` (equal lengths) for a channel's values: most channels are one to
/// three values, which a few moves copy faster than a `memcpy` call where the length is not a
/// constant (a record function behind `dyn Recorder`, as a boxed law's is).
#[inline(always)]
fn copy_values(dst: &mut [f64], src: &[f64]) {
    match (dst, src) {
        ([d0], [s0]) => *d0 = *s0,
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        ([d0, d1, d2], [s0, s1, s2]) => (*d0, *d1, *d2) = (*s0, *s1, *s2),
        (dst, src) => dst.copy_from_slice(src),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static A: Channel = Channel::scalar("a", "s", "a scalar");
    static B: Channel = Channel::pair("b", "b_x", "b_y", "m", "a pair");
    static C: Channel = Channel::indexed("c", "rad", "per joint");

    fn write(r: &mut impl Recorder, swap: bool) {
        r.scalar(&A, 1.0);
        if swap {
            r.record(&C, &[4.0, 5.0, 6.0]);
            r.record(&B, &[2.0, 3.0]);
        } else {
            r.record(&B, &[2.0, 3.0]);
            r.record(&C, &[4.0, 5.0, 6.0]);
        }
    }

    #[test]
    fn declaration_and_row_come_from_the_same_call() {
        let mut d = Declare::new();
        write(&mut d, false);
        let layout = d.finish().unwrap();
        assert_eq!(layout.column_names(), ["a", "b_x", "b_y", "c1", "c2", "c3"]);
        assert_eq!(layout.headers_with_units()[1], "b_x (m)");
        let mut row = vec![0.0; layout.width()];
        let mut f = Fill::new(&layout, 0, &mut row);
        write(&mut f, false);
        assert_eq!(f.finish().unwrap(), 3);
        assert_eq!(row, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn a_record_function_that_changes_its_channels_is_caught() {
        let mut d = Declare::new();
        write(&mut d, false);
        let layout = d.finish().unwrap();
        let mut row = vec![0.0; layout.width()];
        let mut f = Fill::new(&layout, 0, &mut row);
        write(&mut f, true);
        let e = f.finish().unwrap_err();
        assert!(
            matches!(
                e,
                RecordError::OutOfStep {
                    declared: "b",
                    got: "c",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn a_record_function_that_leaves_out_a_channel_is_caught_by_finish_all() {
        let mut d = Declare::new();
        write(&mut d, false);
        let layout = d.finish().unwrap();
        let mut row = vec![0.0; layout.width()];
        let mut f = Fill::new(&layout, 0, &mut row);
        write(&mut f, false);
        assert_eq!(f.finish_all(), Ok(()));
        // From slot 1 on: b and c declared, only b written.
        let mut f = Fill::new(&layout, 1, &mut row);
        f.record(&B, &[7.0, 8.0]);
        let e = f.finish_all().unwrap_err();
        assert_eq!(
            e,
            RecordError::OutOfStep {
                declared: "c",
                declared_width: 3,
                got: "(nothing)",
                got_width: 0
            }
        );
        assert_eq!(row, [1.0, 7.0, 8.0, 4.0, 5.0, 6.0]);
        // A wrong write is reported as such, and nothing after it is written.
        let mut f = Fill::new(&layout, 1, &mut row);
        f.record(&C, &[0.0; 3]);
        f.record(&B, &[0.0; 2]);
        assert!(matches!(
            f.finish_all(),
            Err(RecordError::OutOfStep {
                declared: "b",
                got: "c",
                ..
            })
        ));
        assert_eq!(row, [1.0, 7.0, 8.0, 4.0, 5.0, 6.0]);
        // Values of every width land in their columns.
        let mut d = Declare::new();
        d.record(&C, &[0.0; 5]);
        d.scalar(&A, 0.0);
        let layout = d.finish().unwrap();
        let mut row = vec![0.0; layout.width()];
        let mut f = Fill::new(&layout, 0, &mut row);
        f.record(&C, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        f.scalar(&A, 6.0);
        assert_eq!(f.finish_all(), Ok(()));
        assert_eq!(row, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn duplicates_widths_and_missing_channels_are_errors() {
        let mut d = Declare::new();
        d.scalar(&A, 1.0);
        d.scalar(&A, 1.0);
        assert_eq!(d.finish().unwrap_err(), RecordError::Duplicate { key: "a" });
        let mut d = Declare::new();
        d.record(&B, &[1.0]);
        assert!(matches!(
            d.finish(),
            Err(RecordError::Width { expected: 2, .. })
        ));
        let mut d = Declare::new();
        d.scalar(&A, 1.0);
        let layout = d.finish().unwrap();
        let e = layout.slot(&B).unwrap_err();
        assert_eq!(e.to_string(), "the log has no channel `b` (it has: a)");
    }
}
