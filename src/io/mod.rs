//! Outputs: what a run or a study writes for a reader.

pub mod figures;
