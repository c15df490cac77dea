//! Studies: runs of one scenario arranged to answer a question.
//!
//! - [`verify`]: the analytic model against MuJoCo, term by term and open-loop.
//! - [`perturb`]: in-memory changes of the plant or of the controller's model (the mismatch).
//! - [`analysis`]: the realized impedance and the null-space audit (extra probe runs).
//! - [`sweep`]: a grid of variations run in parallel, journaled, merged and reported.
//! - [`margin`]: how far one parameter can move before a criterion stops holding.
//! - [`compare`]: the leaderboard of control laws (margins and Monte-Carlo success).

pub mod analysis;
pub mod compare;
pub mod margin;
pub mod perturb;
pub mod sweep;
pub mod verify;
