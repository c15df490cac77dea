//! Shared fixtures for tests and benchmarks (the crate's own and `tests/`, `benches/`): the
//! Section IV start, the arms the checks run on, and a controller built the paper's way.
//! Not part of the harness's behaviour; kept public so that integration tests and benchmarks
//! use the same arms as the unit tests.

use crate::control::{ControlError, ControllerConfig, ImpedanceController};
use crate::model::{ChainParams, LinkParams, PlanarChain, VecN};

/// The Section IV start on Table I: at rest, link 3 along +x, tip at ≈ [0.4, 2.0] m (rad).
pub const SECTION_IV_Q0: [f64; 3] = [1.022148, 1.609267, -2.631415];

/// A bent posture of [`planar4_params`] (rad), regular for the paper's controller.
pub const PLANAR4_Q0: [f64; 4] = [0.9, 1.2, -1.0, -0.8];

/// Table I as a chain.
///
/// # Panics
/// Never: Table I is valid.
pub fn table1() -> PlanarChain<3> {
    PlanarChain::new(&ChainParams::table1()).expect("Table I is valid")
}

/// The 4-link arm of `models/planar4.xml`: links of 1.2, 1.0, 0.8, 0.6 m with centred COMs.
pub fn planar4_params() -> ChainParams {
    let link = |mass, inertia, l: f64| LinkParams {
        mass,
        inertia,
        com: [l / 2.0, 0.0],
        next: [l, 0.0],
        offset: 0.0,
        armature: 0.0,
        damping: 0.0,
    };
    ChainParams {
        gravity: [0.0, -9.81],
        base: [0.0, 0.0],
        links: vec![
            link(8.0, 0.96, 1.2),
            link(6.0, 0.5, 1.0),
            link(4.0, 0.21, 0.8),
            link(2.0, 0.06, 0.6),
        ],
    }
}

/// Four links with COMs off the link axes, joint offsets, armature, damping, a base off the
/// origin and a tilted gravity, so that no Table I simplification hides an error in an identity.
pub fn irregular4_params() -> ChainParams {
    let link =
        |mass, inertia, com: [f64; 2], next: [f64; 2], offset, armature, damping| LinkParams {
            mass,
            inertia,
            com,
            next,
            offset,
            armature,
            damping,
        };
    ChainParams {
        gravity: [0.8, -9.81],
        links: vec![
            link(5.0, 0.6, [0.45, 0.06], [1.0, 0.04], 0.2, 0.03, 0.4),
            link(3.5, 0.3, [0.35, -0.05], [0.8, -0.06], -0.4, 0.0, 0.2),
            link(2.0, 0.12, [0.3, 0.04], [0.6, 0.1], 0.6, 0.01, 0.0),
            link(1.0, 0.04, [0.2, -0.02], [0.45, 0.0], 0.0, 0.01, 0.3),
        ],
        base: [0.15, -0.1],
    }
}

/// [`irregular4_params`] as a chain.
///
/// # Panics
/// Never: the parameters are valid.
pub fn irregular4() -> PlanarChain<4> {
    PlanarChain::new(&irregular4_params()).expect("the irregular 4-link chain is valid")
}

/// The paper's controller for the `N`-link chain `params` at rest at `q0`, with the Section IV
/// gains and its target at the initial tip position.
///
/// # Errors
/// The controller's own (a singular start, invalid parameters).
pub fn section_iv_controller<const N: usize, const R: usize>(
    params: &ChainParams,
    q0: &VecN<N>,
) -> Result<ImpedanceController<N, R>, ControlError> {
    let chain = PlanarChain::<N>::new(params).map_err(|e| ControlError::Config {
        field: "controller_model".into(),
        message: e.to_string(),
    })?;
    let x0 = chain.tip_position(q0);
    ImpedanceController::<N, R>::new(chain, ControllerConfig::section_iv(x0), q0, &VecN::zeros())
}
