//! The log a stepping loop writes, shared by the planar and the spatial loop: the row of the
//! current tick (the loop's own channels at consecutive columns, then the controller's,
//! checked against the layout) and the recording stage's one-row lag before the sink. The
//! impedance error w = Md γ̈ + Cd γ̇ + Gd γ − f (13) needs γ̈, taken as the forward difference of
//! the logged task velocity to the next tick (backward at the last row), so each row goes to the
//! sink when the next one exists. Generic over the task dimension M (2 on a planar arm, 3 or 6
//! on a spatial one); the arithmetic is the same for every M.

use nalgebra::{SMatrix, SVector};

use super::stepping::LoopError;
use crate::control::{Controller, ImpedanceTarget};
use crate::record::{Channel, Declare, Fill, Layout, RecordError, RecordSink, Recorder, SinkError};

/// The loop's own channels of one tick: declared and written by one function.
pub(super) trait LoopRow {
    /// Declares or writes the channels, always the same list in the same order for a run.
    fn record<W: Recorder>(&self, w: &mut W);
}

/// Writes the loop's own channels ([`LoopRow::record`]) at consecutive columns from the
/// first: where [`Declare`] put them, since it gives each channel the columns after the
/// previous one's, in call order, and the loop's channels are a fixed list (the planar force
/// sensor's is there or not for the whole run). So the loop's part of the row needs no
/// per-channel check against the layout, unlike a controller's ([`Fill`]);
/// [`HarnessColumns::complete`] checks that the writes ended at the last column.
pub(super) struct HarnessColumns<'a> {
    row: &'a mut [f64],
    at: usize,
}

impl<'a> HarnessColumns<'a> {
    /// Writes `row` from its first column.
    pub(super) fn new(row: &'a mut [f64]) -> Self {
        HarnessColumns { row, at: 0 }
    }

    /// Every column written, none beyond.
    pub(super) fn complete(&self) -> bool {
        self.at == self.row.len()
    }
}

impl Recorder for HarnessColumns<'_> {
    #[inline]
    fn record(&mut self, _channel: &'static Channel, values: &[f64]) {
        let end = self.at + values.len();
        if let Some(columns) = self.row.get_mut(self.at..end) {
            columns.copy_from_slice(values);
        }
        self.at = end;
    }
}

/// The channels the lag reads and writes: task coordinates x, velocity ẋ, the impedance error
/// w and the task force f the impedance responds to (M columns each).
#[derive(Debug, Clone, Copy)]
pub(super) struct LagChannels {
    /// x.
    pub(super) x: &'static Channel,
    /// ẋ.
    pub(super) xd: &'static Channel,
    /// w, written by the lag.
    pub(super) w: &'static Channel,
    /// f.
    pub(super) f: &'static Channel,
}

/// The log being written: its layout, the row of the current tick, and the one-row lag before
/// the sink. The loop's own channels come first ([`LoopRow::record`]), then the controller's.
pub(super) struct Log<const M: usize> {
    /// The columns.
    pub(super) layout: Layout,
    row: Vec<f64>,
    /// The lag before the sink.
    pub(super) lag: ImpedanceError<M>,
    /// The loop's channels: how many, and their columns.
    harness_slots: usize,
    harness_width: usize,
}

impl<const M: usize> Log<M> {
    /// Declares the channels, the loop's (as `first` records them) and then the controller's,
    /// by the functions that write them; the lag measures w against `target` about `x0`.
    pub(super) fn declare<const N: usize, R: LoopRow, C: Controller<N, M>>(
        first: &R,
        controller: &C,
        target: &ImpedanceTarget<M>,
        x0: SVector<f64, M>,
        dtc: f64,
        lag: LagChannels,
    ) -> Result<Self, RecordError> {
        let mut declare = Declare::new();
        first.record(&mut declare);
        let harness_slots = declare.len();
        let harness_width = declare.width();
        controller.record(&mut declare);
        let layout = declare.finish()?;
        let at = Columns {
            x: layout.slot(lag.x)?.offset,
            xd: layout.slot(lag.xd)?.offset,
            w: layout.slot(lag.w)?.offset,
            f: layout.slot(lag.f)?.offset,
        };
        let lag = ImpedanceError::new(target, x0, dtc, at, layout.width());
        Ok(Log {
            row: vec![0.0; layout.width()],
            lag,
            layout,
            harness_slots,
            harness_width,
        })
    }

    /// Writes the tick's row (the loop's channels, then the controller's) and pushes it through
    /// the lag.
    #[inline(always)]
    pub(super) fn write<const N: usize, R: LoopRow, C: Controller<N, M>, S: RecordSink>(
        &mut self,
        values: &R,
        controller: &C,
        sink: &mut S,
    ) -> Result<(), LoopError<C::Error>> {
        let mut columns = HarnessColumns::new(&mut self.row[..self.harness_width]);
        values.record(&mut columns);
        if !columns.complete() {
            // Not reached (the loop's channels are a fixed list): the checked fill says what
            // changed.
            let mut fill = Fill::new(&self.layout, 0, &mut self.row);
            values.record(&mut fill);
            fill.finish_all()?;
        }
        let mut fill = Fill::new(&self.layout, self.harness_slots, &mut self.row);
        controller.record(&mut fill);
        fill.finish_all()?;
        self.lag.push(&mut self.row, sink)?;
        Ok(())
    }
}

/// Where the lag reads and writes in a row: the first column of x, ẋ, w and f (M columns each).
#[derive(Debug, Clone, Copy)]
struct Columns {
    /// Task coordinates x.
    x: usize,
    /// Task velocity ẋ.
    xd: usize,
    /// The impedance error w, written here.
    w: usize,
    /// The task force f the impedance responds to.
    f: usize,
}

/// The held row and what its w needs.
#[derive(Debug)]
pub(super) struct ImpedanceError<const M: usize> {
    md: SMatrix<f64, M, M>,
    cd: SMatrix<f64, M, M>,
    gd: SMatrix<f64, M, M>,
    x0: SVector<f64, M>,
    dtc: f64,
    at: Columns,
    held: Vec<f64>,
    has_held: bool,
    /// ẋ of the row before the held one.
    xd_before: Option<SVector<f64, M>>,
}

impl<const M: usize> ImpedanceError<M> {
    /// The lag of the target `target` about `x0`, rows `width` wide, ticks `dtc` apart.
    fn new(
        target: &ImpedanceTarget<M>,
        x0: SVector<f64, M>,
        dtc: f64,
        at: Columns,
        width: usize,
    ) -> Self {
        ImpedanceError {
            md: target.md,
            cd: target.cd,
            gd: target.gd,
            x0,
            dtc,
            at,
            held: vec![0.0; width],
            has_held: false,
            xd_before: None,
        }
    }

    /// The M values at column `o` (an array built element by element: nalgebra's
    /// `from_column_slice` goes through an iterator that costs about 20 instructions more per
    /// call here, callgrind).
    #[inline(always)]
    fn get(row: &[f64], o: usize) -> SVector<f64, M> {
        let s = &row[o..o + M];
        SVector::<f64, M>::from(std::array::from_fn::<f64, M, _>(|i| s[i]))
    }

    fn fill_held(&mut self, xdd: SVector<f64, M>) {
        let r = &self.held;
        let xd = Self::get(r, self.at.xd);
        let gamma = Self::get(r, self.at.x) - self.x0;
        let f = Self::get(r, self.at.f);
        let w = self.md * xdd + self.cd * xd + self.gd * gamma - f;
        let out = &mut self.held[self.at.w..self.at.w + M];
        for (o, v) in out.iter_mut().zip(w.iter()) {
            *o = *v;
        }
    }

    /// Sends the held row (its w from `row`'s ẋ) and holds `row` in its place. The buffers are
    /// swapped, not copied: the loops write every slot of the row before each push (their own
    /// channels, and the controller's, checked by [`crate::record::Fill::finish_all`]).
    #[inline]
    pub(super) fn push<S: RecordSink>(
        &mut self,
        row: &mut Vec<f64>,
        sink: &mut S,
    ) -> Result<(), SinkError> {
        if self.has_held {
            let xd = Self::get(&self.held, self.at.xd);
            let xdd = (Self::get(row, self.at.xd) - xd) / self.dtc;
            self.fill_held(xdd);
            sink.row(&self.held)?;
            self.xd_before = Some(xd);
        }
        std::mem::swap(&mut self.held, row);
        self.has_held = true;
        Ok(())
    }

    /// Sends the last held row, its γ̈ the backward difference (zero for a one-row log).
    pub(super) fn finish<S: RecordSink>(&mut self, sink: &mut S) -> Result<(), SinkError> {
        if self.has_held {
            let xd = Self::get(&self.held, self.at.xd);
            let xdd = match self.xd_before {
                Some(prev) => (xd - prev) / self.dtc,
                None => SVector::zeros(),
            };
            self.fill_held(xdd);
            sink.row(&self.held)?;
            self.has_held = false;
        }
        Ok(())
    }
}
