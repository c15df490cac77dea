//! What a user's law and a user's binary need, in one import (`use cosim::prelude::*;`).

pub use crate::control::gains::Definiteness;
pub use crate::control::laws::{
    BoxedLaw, BoxedSpatialLaw, ControllerSection, Law, LawContext, LawError, LawFactory, LawParam,
    SpatialLawContext, SpatialLawFactory, boxed, boxed_spatial, register,
};
pub use crate::control::{
    ControlError, Controller, Gain, IdealImpedance, ImpedanceTarget, Sensed, SingularityPolicy,
    TargetFactorisation, TaskSpace,
};
pub use crate::cosim::{PlantKind, RunOutput, run, run_with};
pub use crate::model::{ArmModel, Dynamics, Kinematics, MatN, PlanarChain, VecN};
pub use crate::record::{Channel, Recorder};
pub use crate::runner::{RunRequest, RunSet};
pub use crate::scenario::{Resolved, Scenario};
