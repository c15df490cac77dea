//! [`TimeSeries`]: a log held in memory, row-major in one buffer reserved up front, read by
//! channel.

use nalgebra::Vector2;

use super::{Channel, Layout, RecordError, Slot};

/// Rows of a [`Layout`], one per control tick (or per decimated bucket, see
/// [`super::MemorySink`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    layout: Layout,
    columns: Vec<String>,
    data: Vec<f64>,
}

impl TimeSeries {
    /// An empty series with room for `rows` rows reserved up front.
    pub fn with_capacity(layout: Layout, rows: usize) -> TimeSeries {
        let data = Vec::with_capacity(layout.width() * rows);
        let columns = layout.column_names();
        TimeSeries {
            layout,
            columns,
            data,
        }
    }

    /// The channels.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Column names, in order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.layout.width()
    }

    /// Number of complete rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width()).unwrap_or(0)
    }

    /// Whether the series has no rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends one row.
    ///
    /// # Panics
    /// If `row.len()` is not the layout's width (a programmer error: rows come from the same
    /// layout).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.width(), "row width must match the layout");
        self.data.extend_from_slice(row);
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.data[i * w..(i + 1) * w]
    }

    /// All rows.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.width().max(1))
    }

    /// Index of a column by its name (for tools that read a CSV header; code asks by channel).
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of one column by name, if it exists (see [`Self::index`]).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows().map(|r| r[i]).collect())
    }

    /// The slot of a channel.
    ///
    /// # Errors
    /// [`RecordError::Missing`].
    pub fn slot(&self, channel: &Channel) -> Result<Slot, RecordError> {
        self.layout.slot(channel)
    }

    /// Number of values of a channel (joints for a per-joint channel).
    ///
    /// # Errors
    /// [`RecordError::Missing`].
    pub fn count(&self, channel: &Channel) -> Result<usize, RecordError> {
        Ok(self.slot(channel)?.width)
    }

    /// Component `i` (0-based) of a channel over the rows.
    ///
    /// # Errors
    /// [`RecordError::Missing`] (also for `i` beyond the channel's width).
    pub fn component(&self, channel: &Channel, i: usize) -> Result<Vec<f64>, RecordError> {
        let s = self.slot(channel)?;
        if i >= s.width {
            return Err(RecordError::Missing {
                key: channel.key,
                available: format!("{} has {} components", channel.key, s.width),
            });
        }
        Ok(self.rows().map(|r| r[s.offset + i]).collect())
    }

    /// A scalar channel over the rows.
    ///
    /// # Errors
    /// [`RecordError::Missing`].
    pub fn scalar(&self, channel: &Channel) -> Result<Vec<f64>, RecordError> {
        self.component(channel, 0)
    }

    /// A task-space pair channel over the rows.
    ///
    /// # Errors
    /// [`RecordError::Missing`].
    pub fn pair(&self, channel: &Channel) -> Result<Vec<Vector2<f64>>, RecordError> {
        let s = self.slot(channel)?;
        let o = s.offset;
        Ok(self
            .rows()
            .map(|r| Vector2::new(r[o], r.get(o + 1).copied().unwrap_or(f64::NAN)))
            .collect())
    }

    /// Every component of an indexed channel, one vector per component.
    ///
    /// # Errors
    /// [`RecordError::Missing`].
    pub fn components(&self, channel: &Channel) -> Result<Vec<Vec<f64>>, RecordError> {
        let s = self.slot(channel)?;
        Ok((0..s.width)
            .map(|i| self.rows().map(|r| r[s.offset + i]).collect())
            .collect())
    }

    /// Remaining reserved capacity in rows (the loop checks it never reallocates).
    pub fn spare_rows(&self) -> usize {
        (self.data.capacity() - self.data.len()) / self.width().max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::channels::{Q, T, TIP};
    use crate::record::{Declare, Recorder};

    #[test]
    fn channels_read_back_by_constant_and_missing_ones_are_errors() {
        let mut d = Declare::new();
        d.scalar(&T, 0.0);
        d.record(&Q, &[0.0, 0.0]);
        let mut t = TimeSeries::with_capacity(d.finish().unwrap(), 3);
        t.push(&[0.0, 1.0, 2.0]);
        t.push(&[0.1, 3.0, 4.0]);
        assert_eq!(t.len(), 2);
        assert_eq!(t.scalar(&T).unwrap(), vec![0.0, 0.1]);
        assert_eq!(t.component(&Q, 1).unwrap(), vec![2.0, 4.0]);
        assert_eq!(t.count(&Q).unwrap(), 2);
        assert_eq!(t.columns(), ["t", "q1", "q2"]);
        assert_eq!(t.spare_rows(), 1);
        assert!(t.component(&Q, 2).is_err());
        let e = t.pair(&TIP).unwrap_err();
        assert_eq!(e.to_string(), "the log has no channel `x` (it has: t, q)");
    }
}
