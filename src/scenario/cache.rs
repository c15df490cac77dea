//! [`PlantCache`]: plant models loaded once and shared read-only between the cases of a sweep,
//! keyed by everything that changes a model.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use super::Scenario;
use crate::mj::{MjError, Model, ObjKind};
use crate::mjcf::{MjcfChain, MjcfError, TipBodyError, from_mjcf, load_with_tip_body};

/// Why the plant could not be loaded.
#[derive(Debug, thiserror::Error)]
pub(super) enum LoadError {
    /// MuJoCo refused the file.
    #[error(transparent)]
    Model(MjError),
    /// The scenario's `plant.tip_site` is not in the model.
    #[error(transparent)]
    TipSite(MjError),
    /// The model is not a planar chain the adapter can read.
    #[error(transparent)]
    Chain(MjcfError),
    /// The model has no body at the tip and one could not be added (see
    /// [`crate::mjcf::load_with_tip_body`]).
    #[error(transparent)]
    TipBody(TipBodyError),
}

/// Plant models shared between the cases of a sweep, keyed by everything that changes a model
/// (file, time step, gravity, integrator, plant perturbation). Models are read-only once built.
#[derive(Debug, Default)]
pub struct PlantCache {
    models: Mutex<HashMap<String, PlantEntry>>,
}

/// A cached plant: the perturbed model, the nominal chain and the perturbed plant chain.
pub(super) type PlantEntry = (Arc<Model>, MjcfChain, MjcfChain);

impl PlantCache {
    fn get(&self, key: &str) -> Option<PlantEntry> {
        self.models.lock().ok()?.get(key).cloned()
    }

    fn insert(&self, key: String, v: PlantEntry) {
        if let Ok(mut m) = self.models.lock() {
            m.insert(key, v);
        }
    }

    /// Number of distinct plant models built.
    pub fn len(&self) -> usize {
        self.models.lock().map_or(0, |m| m.len())
    }

    /// Whether no model was built yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Scenario {
    /// Loads the plant model with the scenario's overrides (time step, gravity, integrator) and
    /// its plant perturbation applied, through `cache` when given. Returns the model, the
    /// nominal chain (as the MJCF file describes it) and the perturbed plant chain.
    pub(super) fn load_plant(
        &self,
        model_path: &Path,
        cache: Option<&PlantCache>,
    ) -> Result<PlantEntry, LoadError> {
        let key = serde_json::json!({
            "model": model_path,
            "physics_dt": self.physics_dt,
            "gravity": self.gravity,
            "integrator": self.integrator,
            "perturbation": self.plant_perturbation,
            "tip_site": self.plant.tip_site,
        })
        .to_string();
        if let Some(hit) = cache.and_then(|c| c.get(&key)) {
            return Ok(hit);
        }
        // A model without a body at the tip gets a zero-mass one, so that the tip force takes
        // MuJoCo's `xfrc_applied` path (re-evaluated at every RK4 stage) whatever the file.
        let mut model = load_with_tip_body(model_path, &self.plant.tip_site)
            .map_err(|e| match e {
                TipBodyError::Mj(e) => LoadError::Model(e),
                e => LoadError::TipBody(e),
            })?
            .model;
        if let Some(dt) = self.physics_dt {
            model.set_timestep(dt);
        }
        if !self.gravity {
            model.set_gravity([0.0; 3]);
        }
        if let Some(i) = self.integrator {
            model.set_integrator(i);
        }
        // A missing end-effector site is the scenario's `plant.tip_site`, not the model's fault.
        model
            .id(ObjKind::Site, &self.plant.tip_site)
            .map_err(LoadError::TipSite)?;
        let nominal = from_mjcf(&model, &self.plant.tip_site).map_err(LoadError::Chain)?;
        self.plant_perturbation.apply_to_model(&mut model, &nominal);
        let plant = from_mjcf(&model, &self.plant.tip_site).map_err(LoadError::Chain)?;
        let entry = (Arc::new(model), nominal, plant);
        if let Some(c) = cache {
            c.insert(key, entry.clone());
        }
        Ok(entry)
    }
}
