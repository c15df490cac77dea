//! Spatial chains (3-D arms, m-dimensional tasks): the chain read from MuJoCo's compiled model
//! against MuJoCo 2.2.2 and its own identities (`chain`), the analytic and the MuJoCo spatial
//! plants (`analytic_plant`, `mujoco_plant`, `tip`), inverse kinematics (`ik`), the laws in m
//! dimensions (`laws`), the momentum observer (`observer`), sensing and actuation (`sensing`)
//! and 3-D perturbations (`perturb`), the shipped spatial scenarios through `cosim run`
//! (`run`), the figures of a spatial run (`figures`), the studies on a spatial arm (`studies`:
//! `cosim margin`, `cosim sweep`, `cosim compare`) and a MuJoCo Menagerie-style robot folder
//! (`menagerie`). Most run on the shipped 7-DOF `models/panda7.xml`.
//!
//! One test binary, one module per theme; `common` is what every test binary shares. Every
//! comparison prints its measured numbers: `cargo test --release --test spatial -- --nocapture`,
//! or one module, e.g. `cargo test --release --test spatial -- laws:: --nocapture`.

#[path = "../common/mod.rs"]
mod common;

mod analytic_plant;
mod chain;
mod figures;
mod ik;
mod laws;
mod menagerie;
mod mujoco_plant;
mod observer;
mod perturb;
mod run;
mod sensing;
mod studies;
mod tip;

use cosim::mj::Model;
use cosim::mjcf::{SpatialArm, load_spatial_plant, spatial_from_mjcf};
use cosim::model::spatial::SpatialChain;

/// A model of the repository (`file`, relative to it) as MuJoCo compiles it, and the arm read
/// from the world (or `base_body`) to `site`.
fn load_arm(file: &str, site: &str, base_body: Option<&str>) -> (Model, SpatialArm) {
    let path = format!("{}/{file}", common::ROOT);
    let model = Model::from_xml(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let arm = spatial_from_mjcf(&model, file, site, base_body).unwrap_or_else(|e| panic!("{e}"));
    (model, arm)
}

/// [`load_arm`] from the world.
fn load(file: &str, site: &str) -> (Model, SpatialArm) {
    load_arm(file, site, None)
}

/// panda7, the shipped 7-DOF arm with its tip at `flange`: MuJoCo's model, the arm read from
/// it, and the arm's analytic chain.
fn panda() -> (Model, SpatialArm, SpatialChain<7>) {
    let (model, arm) = load("models/panda7.xml", "flange");
    let chain = SpatialChain::<7>::new(&arm.params).expect("valid");
    (model, arm, chain)
}

/// panda7 through the spatial plant loader, which adds the tip body `cosim_tip` with the
/// force-torque site `cosim_ft` (panda7 has no sensor): the plant's model, the arm read from it
/// and its analytic chain.
fn panda_plant() -> (Model, SpatialArm, SpatialChain<7>) {
    let path = std::path::PathBuf::from(format!("{}/models/panda7.xml", common::ROOT));
    let pm = load_spatial_plant(&path, "flange", None).expect("loads");
    let added = pm
        .added
        .expect("panda7 has no sensor: the loader adds the tip body");
    assert_eq!(
        (added.body.as_str(), added.site.as_str()),
        ("cosim_tip", "cosim_ft")
    );
    let arm = spatial_from_mjcf(&pm.model, "panda7.xml", "flange", None).expect("arm");
    let chain = SpatialChain::<7>::new(&arm.params).expect("valid");
    (pm.model, arm, chain)
}
