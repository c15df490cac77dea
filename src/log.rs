//! The run log: a column-named time series stored row-major in one buffer reserved before the
//! run, so the stepping loop only copies numbers into memory it already owns.

use serde::Serialize;

/// A time series with named columns, one row per control tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeSeries {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl TimeSeries {
    /// An empty series with these columns, with room for `rows` rows reserved up front.
    pub fn with_capacity(columns: Vec<String>, rows: usize) -> TimeSeries {
        let data = Vec::with_capacity(columns.len() * rows);
        TimeSeries { columns, data }
    }

    /// Column names, in order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.columns.len()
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
    /// If `row.len()` is not the number of columns (a programmer error: rows are built by the
    /// loop from the same layout as the header).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.width(), "row width must match the header");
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

    /// Index of a column by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of one column, if it exists.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows().map(|r| r[i]).collect())
    }

    /// Overwrites columns `first` and `first + 1` with the pairs in `values` (one per row).
    ///
    /// # Panics
    /// If `values.len() != len()` or the columns do not exist (programmer errors).
    pub fn set_column_pair(&mut self, first: usize, values: &[nalgebra::Vector2<f64>]) {
        assert_eq!(values.len(), self.len(), "one value per row");
        assert!(first + 1 < self.width(), "columns exist");
        let w = self.width();
        for (row, v) in self.data.chunks_exact_mut(w).zip(values) {
            row[first] = v.x;
            row[first + 1] = v.y;
        }
    }

    /// Remaining reserved capacity in rows (the loop checks it never reallocates).
    pub fn spare_rows(&self) -> usize {
        (self.data.capacity() - self.data.len()) / self.width().max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_columns_round_trip() {
        let mut t = TimeSeries::with_capacity(vec!["t".into(), "x".into()], 3);
        t.push(&[0.0, 1.0]);
        t.push(&[0.1, 2.0]);
        assert_eq!(t.len(), 2);
        assert_eq!(t.column("x").unwrap(), vec![1.0, 2.0]);
        assert_eq!(t.row(1), &[0.1, 2.0]);
        assert_eq!(t.spare_rows(), 1);
        assert!(t.column("y").is_none());
    }
}
