//! The registry of study parameters: one [`StudyParam`] entry per quantity a sweep, a
//! Monte-Carlo draw, a margin search or the leaderboard can vary (its name, unit and meaning,
//! how it is set on a scenario, its nominal value, its domain, its default search range and
//! the leaderboard's reference mismatch), and every law's numeric parameters as
//! `controller.NAME` (read from the law registry, [`crate::control::laws`]). Help, parsing,
//! studies and docs read the entries; nothing else lists the parameters.

use nalgebra::Matrix2;

use crate::control::{Gain, laws};
use crate::forces::ForceProfile;
use crate::invalid::Invalid;
use crate::scenario::Scenario;
use crate::scenario::spatial::SpatialScenario;
pub use crate::study::sweep::sample::Domain;

/// The search range of a parameter when `--range` is not given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultRange {
    /// From `lo` to `hi`.
    Absolute(f64, f64),
    /// From nominal / k to nominal · k.
    Factor(f64),
}

/// Which side of the run a parameter changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The plant (MuJoCo's model): a mismatch the controller does not know.
    Plant,
    /// The controller's own model.
    ControllerModel,
    /// The law's gains or the target impedance.
    Controller,
    /// Forces, timing, sensing, actuation.
    Run,
}

/// One study parameter.
#[derive(Debug, Clone, Copy)]
pub struct StudyParam {
    /// Name on the command line (`--vary NAME=…`, `--param NAME`).
    pub name: &'static str,
    /// SI unit (`""`: a pure number).
    pub unit: &'static str,
    /// What it changes.
    pub meaning: &'static str,
    /// Which side of the run.
    pub side: Side,
    /// The values it may take.
    pub domain: Domain,
    /// `cosim margin`'s search range without `--range` (`None`: not searched, or searched by
    /// its own rule as `control_period`).
    pub range: Option<DefaultRange>,
    /// The leaderboard's reference mismatch (margins are ranked in units of it; the default
    /// Monte-Carlo envelope is nominal ± it); `None`: not compared.
    pub reference: Option<f64>,
    /// Sets it on a scenario.
    pub apply: fn(&mut Scenario, f64),
    /// Its value in a scenario (`Err`: it has none there, and why).
    pub nominal: fn(&Scenario) -> Result<f64, Invalid>,
    /// How it changes a spatial scenario (docs/spatial.md); `None`: it means nothing on a
    /// spatial arm (a planar-only quantity), and a study there refuses it by name.
    pub spatial: Option<SpatialApply>,
}

/// How a study parameter is set on, and read from, a spatial scenario.
#[derive(Debug, Clone, Copy)]
pub struct SpatialApply {
    /// Sets it on a spatial scenario.
    pub apply: fn(&mut SpatialScenario, f64),
    /// Its value in a spatial scenario (`Err`: it has none there, and why).
    pub nominal: fn(&SpatialScenario) -> Result<f64, Invalid>,
}

impl StudyParam {
    /// The same entry, meaningful on spatial arms too.
    const fn spatial(
        self,
        apply: fn(&mut SpatialScenario, f64),
        nominal: fn(&SpatialScenario) -> Result<f64, Invalid>,
    ) -> StudyParam {
        StudyParam {
            spatial: Some(SpatialApply { apply, nominal }),
            ..self
        }
    }
}

/// Every study parameter beside the laws' own, in the order help lists them.
pub const PARAMETERS: &[StudyParam] = &[
    plant(
        "payload",
        "kg",
        "unmodelled point mass at the tip (plant)",
        Domain::NonNegative,
        (0.0, 100.0),
        Some(0.5),
        |s, v| s.plant_perturbation.payload = v,
        |s| Ok(s.plant_perturbation.payload),
    )
    .spatial(
        |s, v| s.plant_perturbation.payload = v,
        |s| Ok(s.plant_perturbation.payload),
    ),
    plant(
        "mass_scale",
        "",
        "plant link masses × this",
        Domain::Positive,
        (0.01, 100.0),
        Some(0.1),
        |s, v| s.plant_perturbation.mass_scale = v,
        |s| Ok(s.plant_perturbation.mass_scale),
    )
    .spatial(
        |s, v| s.plant_perturbation.mass_scale = v,
        |s| Ok(s.plant_perturbation.mass_scale),
    ),
    plant(
        "inertia_scale",
        "",
        "plant link inertias × this",
        Domain::Positive,
        (0.01, 100.0),
        Some(0.1),
        |s, v| s.plant_perturbation.inertia_scale = v,
        |s| Ok(s.plant_perturbation.inertia_scale),
    )
    .spatial(
        |s, v| s.plant_perturbation.inertia_scale = v,
        |s| Ok(s.plant_perturbation.inertia_scale),
    ),
    plant(
        "com_shift_x",
        "m",
        "plant COM shift along each link",
        Domain::Real,
        (-1.0, 1.0),
        Some(0.02),
        |s, v| s.plant_perturbation.com_shift[0] = v,
        |s| Ok(s.plant_perturbation.com_shift[0]),
    )
    .spatial(
        |s, v| s.plant_perturbation.com_shift[0] = v,
        |s| Ok(s.plant_perturbation.com_shift[0]),
    ),
    plant(
        "com_shift_y",
        "m",
        "plant COM shift across each link",
        Domain::Real,
        (-1.0, 1.0),
        Some(0.02),
        |s, v| s.plant_perturbation.com_shift[1] = v,
        |s| Ok(s.plant_perturbation.com_shift[1]),
    )
    .spatial(
        |s, v| s.plant_perturbation.com_shift[1] = v,
        |s| Ok(s.plant_perturbation.com_shift[1]),
    ),
    plant(
        "damping",
        "N m s/rad",
        "plant joint damping added",
        Domain::NonNegative,
        (0.0, 1e4),
        Some(1.0),
        |s, v| s.plant_perturbation.damping = v,
        |s| Ok(s.plant_perturbation.damping),
    )
    .spatial(
        |s, v| s.plant_perturbation.damping = v,
        |s| Ok(s.plant_perturbation.damping),
    ),
    plant(
        "friction",
        "N m",
        "plant joint dry friction (frictionloss) added",
        Domain::NonNegative,
        (0.0, 1e4),
        Some(1.0),
        |s, v| s.plant_perturbation.friction = v,
        |s| Ok(s.plant_perturbation.friction),
    )
    .spatial(
        |s, v| s.plant_perturbation.friction = v,
        |s| Ok(s.plant_perturbation.friction),
    ),
    plant(
        "armature",
        "kg m²",
        "plant rotor armature added",
        Domain::NonNegative,
        (0.0, 1e3),
        Some(0.1),
        |s, v| s.plant_perturbation.armature = v,
        |s| Ok(s.plant_perturbation.armature),
    )
    .spatial(
        |s, v| s.plant_perturbation.armature = v,
        |s| Ok(s.plant_perturbation.armature),
    ),
    plant(
        "gravity_scale",
        "",
        "plant gravity × this",
        Domain::Real,
        (-10.0, 10.0),
        None,
        |s, v| s.plant_perturbation.gravity_scale = v,
        |s| Ok(s.plant_perturbation.gravity_scale),
    )
    .spatial(
        |s, v| s.plant_perturbation.gravity_scale = v,
        |s| Ok(s.plant_perturbation.gravity_scale),
    ),
    StudyParam {
        side: Side::ControllerModel,
        ..plant(
            "ctrl_payload",
            "kg",
            "payload the controller's model assumes",
            Domain::NonNegative,
            (0.0, 100.0),
            None,
            |s, v| s.controller_perturbation.payload = v,
            |s| Ok(s.controller_perturbation.payload),
        )
        .spatial(
            |s, v| s.controller_perturbation.payload = v,
            |s| Ok(s.controller_perturbation.payload),
        )
    },
    StudyParam {
        side: Side::ControllerModel,
        ..plant(
            "ctrl_mass_scale",
            "",
            "controller model link masses × this",
            Domain::Positive,
            (0.01, 100.0),
            None,
            |s, v| s.controller_perturbation.mass_scale = v,
            |s| Ok(s.controller_perturbation.mass_scale),
        )
        .spatial(
            |s, v| s.controller_perturbation.mass_scale = v,
            |s| Ok(s.controller_perturbation.mass_scale),
        )
    },
    StudyParam {
        side: Side::ControllerModel,
        ..plant(
            "ctrl_inertia_scale",
            "",
            "controller model link inertias × this",
            Domain::Positive,
            (0.01, 100.0),
            None,
            |s, v| s.controller_perturbation.inertia_scale = v,
            |s| Ok(s.controller_perturbation.inertia_scale),
        )
        .spatial(
            |s, v| s.controller_perturbation.inertia_scale = v,
            |s| Ok(s.controller_perturbation.inertia_scale),
        )
    },
    StudyParam {
        side: Side::Run,
        ..plant(
            "force_scale",
            "",
            "every force profile × this",
            Domain::Real,
            (-100.0, 100.0),
            None,
            scale_forces,
            |_| Ok(1.0),
        )
        .spatial(scale_spatial_forces, |_| Ok(1.0))
    },
    target(
        "gd",
        "N/m",
        "target stiffness Gd (× I)",
        |s, v| s.controller.target.gd = Matrix2::identity() * v,
        |s| scalar_matrix(&s.controller.target.gd),
    )
    .spatial(
        |s, v| set_spatial_target(s, "gd", v),
        |s| spatial_target(s, "gd"),
    ),
    target(
        "cd",
        "N s/m",
        "target damping Cd (× I)",
        |s, v| s.controller.target.cd = Matrix2::identity() * v,
        |s| scalar_matrix(&s.controller.target.cd),
    )
    .spatial(
        |s, v| set_spatial_target(s, "cd", v),
        |s| spatial_target(s, "cd"),
    ),
    target(
        "md",
        "kg",
        "target inertia Md (× I)",
        |s, v| s.controller.target.md = Matrix2::identity() * v,
        |s| scalar_matrix(&s.controller.target.md),
    )
    .spatial(
        |s, v| set_spatial_target(s, "md", v),
        |s| spatial_target(s, "md"),
    ),
    StudyParam {
        name: "control_period",
        unit: "s",
        meaning: "control period (a multiple of the physics step)",
        side: Side::Run,
        domain: Domain::NotSampled(
            "it must be a whole multiple of the physics step; vary it on a grid (--vary control_period=A,B,C)",
        ),
        range: None,
        reference: Some(0.002),
        apply: |s, v| s.control_period = Some(v),
        nominal: |_| {
            Err(Invalid(
                "its nominal value is the resolved scenario's".into(),
            ))
        },
        spatial: Some(SpatialApply {
            apply: |s, v| s.control_period = Some(v),
            nominal: |_| {
                Err(Invalid(
                    "its nominal value is the resolved scenario's".into(),
                ))
            },
        }),
    },
    StudyParam {
        domain: Domain::Whole,
        ..run(
            "delay",
            "ticks",
            "actuation delay (whole number >= 0)",
            (0.0, 1000.0),
            Some(2.0),
            |s, v| s.delay_ticks = v as usize,
            |s| Ok(s.delay_ticks as f64),
        )
        .spatial(
            |s, v| s.delay_ticks = v as usize,
            |s| Ok(s.delay_ticks as f64),
        )
    },
    run(
        "noise_q",
        "rad",
        "joint angle noise std",
        (0.0, 1.0),
        Some(1e-4),
        |s, v| s.noise.q = v,
        |s| Ok(s.noise.q),
    )
    .spatial(|s, v| s.noise.q = v, |s| Ok(s.noise.q)),
    run(
        "noise_qd",
        "rad/s",
        "joint velocity noise std",
        (0.0, 10.0),
        Some(1e-3),
        |s, v| s.noise.qd = v,
        |s| Ok(s.noise.qd),
    )
    .spatial(|s, v| s.noise.qd = v, |s| Ok(s.noise.qd)),
    run(
        "noise_f",
        "N",
        "force measurement noise std",
        (0.0, 1000.0),
        Some(0.5),
        |s, v| s.noise.force = v,
        |s| Ok(s.noise.force),
    )
    .spatial(|s, v| s.noise.force = v, |s| Ok(s.noise.force)),
    plant(
        "torque_gain",
        "",
        "the plant's motors deliver this × the commanded torque",
        Domain::Positive,
        (0.01, 100.0),
        Some(0.1),
        |s, v| s.motor_error.gain = v,
        |s| Ok(s.motor_error.gain),
    ),
    run(
        "torque_noise",
        "N m",
        "motor torque noise std on each joint (plant)",
        (0.0, 1e4),
        Some(0.5),
        |s, v| s.motor_error.noise = v,
        |s| Ok(s.motor_error.noise),
    ),
    StudyParam {
        domain: Domain::Positive,
        ..run(
            "torque_limit",
            "N m",
            "actuator saturation |τ_i| <= this on every joint",
            (0.1, 1e5),
            None,
            |s, v| s.torque_limit = Some(vec![v]),
            |s| match s.torque_limit.as_deref() {
                Some([v]) => Ok(*v),
                Some(_) => Err(Invalid(
                    "the scenario's torque_limit has one value per joint; give --range".into(),
                )),
                None => Err(Invalid(
                    "the scenario has no torque_limit (unlimited); give --range".into(),
                )),
            },
        )
        .spatial(
            |s, v| s.torque_limit = Some(vec![v]),
            |s| single_limit(s.torque_limit.as_deref()),
        )
    },
    StudyParam {
        name: "seed",
        unit: "",
        meaning: "noise seed (whole number)",
        side: Side::Run,
        domain: Domain::Whole,
        range: None,
        reference: None,
        apply: |s, v| s.noise.seed = v as u64,
        nominal: |_| Err(Invalid("a seed is not a continuous quantity".into())),
        spatial: Some(SpatialApply {
            apply: |s, v| s.noise.seed = v as u64,
            nominal: |_| Err(Invalid("a seed is not a continuous quantity".into())),
        }),
    },
    StudyParam {
        name: "controller",
        unit: "",
        meaning: "control law, a list of registered names (cosim run --help lists them)",
        side: Side::Controller,
        domain: Domain::NotSampled(
            "it is a name; fix it with --controller KIND, or compare laws on a grid (--vary controller=a,b)",
        ),
        range: None,
        reference: None,
        apply: |s, v| {
            if let Some(name) = laws::names().get(v as usize) {
                s.controller.kind = (*name).to_owned();
            }
        },
        nominal: |_| Err(Invalid("it is a name".into())),
        spatial: Some(SpatialApply {
            apply: |s, v| {
                if let Some(name) = laws::names().get(v as usize) {
                    s.controller.kind = (*name).to_owned();
                }
            },
            nominal: |_| Err(Invalid("it is a name".into())),
        }),
    },
];

#[allow(clippy::too_many_arguments)]
const fn plant(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    domain: Domain,
    range: (f64, f64),
    reference: Option<f64>,
    apply: fn(&mut Scenario, f64),
    nominal: fn(&Scenario) -> Result<f64, Invalid>,
) -> StudyParam {
    StudyParam {
        name,
        unit,
        meaning,
        side: Side::Plant,
        domain,
        range: Some(DefaultRange::Absolute(range.0, range.1)),
        reference,
        apply,
        nominal,
        spatial: None,
    }
}

const fn run(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    range: (f64, f64),
    reference: Option<f64>,
    apply: fn(&mut Scenario, f64),
    nominal: fn(&Scenario) -> Result<f64, Invalid>,
) -> StudyParam {
    StudyParam {
        side: Side::Run,
        ..plant(
            name,
            unit,
            meaning,
            Domain::NonNegative,
            range,
            reference,
            apply,
            nominal,
        )
    }
}

const fn target(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    apply: fn(&mut Scenario, f64),
    nominal: fn(&Scenario) -> Result<f64, Invalid>,
) -> StudyParam {
    StudyParam {
        name,
        unit,
        meaning,
        side: Side::Controller,
        domain: Domain::Positive,
        range: Some(DefaultRange::Factor(1000.0)),
        reference: None,
        apply,
        nominal,
        spatial: None,
    }
}

fn scale_forces(s: &mut Scenario, k: f64) {
    let scale = |p: &mut ForceProfile| match p {
        ForceProfile::Constant { value, .. }
        | ForceProfile::OnOff { value, .. }
        | ForceProfile::Ramp { value, .. } => *value = value.map(|x| x * k),
        ForceProfile::Sinusoid {
            amplitude, offset, ..
        } => {
            *amplitude = amplitude.map(|x| x * k);
            *offset = offset.map(|x| x * k);
        }
    };
    s.forces.iter_mut().for_each(|f| scale(&mut f.profile));
    for var in &mut s.variants {
        var.forces.iter_mut().for_each(|f| scale(&mut f.profile));
    }
}

/// A torque limit's single value (`torque_limit: [v]`), or why there is none.
fn single_limit(limit: Option<&[f64]>) -> Result<f64, Invalid> {
    match limit {
        Some([v]) => Ok(*v),
        Some(_) => Err(Invalid(
            "the scenario's torque_limit has one value per joint; give --range".into(),
        )),
        None => Err(Invalid(
            "the scenario has no torque_limit (unlimited); give --range".into(),
        )),
    }
}

/// Every spatial load's force and moment × `k` (the profile keeps its shape).
fn scale_spatial_forces(s: &mut SpatialScenario, k: f64) {
    for f in &mut s.forces {
        f.force.iter_mut().for_each(|x| *x *= k);
        if let Some(t) = f.torque.as_mut() {
            t.iter_mut().for_each(|x| *x *= k);
        }
    }
}

/// Sets the spatial target's `name` (`md`, `cd`, `gd`) to `v` × I.
fn set_spatial_target(s: &mut SpatialScenario, name: &str, v: f64) {
    if let Some(t) = s.controller.target.as_object_mut() {
        t.insert(name.to_owned(), serde_json::json!(v));
    }
}

/// The spatial target's `name` as one number: written as a number, or as equal diagonal
/// values.
fn spatial_target(s: &SpatialScenario, name: &str) -> Result<f64, Invalid> {
    let v = s
        .controller
        .target
        .get(name)
        .ok_or_else(|| Invalid(format!("the scenario has no controller.target.{name}")))?;
    let g: Gain = serde_json::from_value(v.clone())
        .map_err(|e| Invalid(format!("controller.target.{name}: {e}")))?;
    scalar_gain(&g)
}

fn scalar_matrix(m: &Matrix2<f64>) -> Result<f64, Invalid> {
    if m[(0, 1)] == 0.0 && m[(1, 0)] == 0.0 && m[(0, 0)] == m[(1, 1)] {
        Ok(m[(0, 0)])
    } else {
        Err(Invalid(
            "it is not a multiple of the identity, so it has no single nominal value".into(),
        ))
    }
}

fn scalar_gain(g: &Gain) -> Result<f64, Invalid> {
    match g {
        Gain::Scalar(k) => Ok(*k),
        Gain::Diagonal(d) if !d.is_empty() && d.windows(2).all(|w| w[0] == w[1]) => Ok(d[0]),
        _ => Err(Invalid(
            "it is not a multiple of the identity, so it has no single nominal value".into(),
        )),
    }
}

/// A study parameter as a name resolves: an entry of [`PARAMETERS`], or a law's numeric
/// parameter `controller.NAME` (the paper's gains also by their short names `kp_ctrl`, `kv`,
/// `kq`).
#[derive(Debug, Clone, Copy)]
pub enum Param {
    /// An entry.
    Entry(&'static StudyParam),
    /// A law parameter: the `controller` field it sets and its unit.
    Law {
        /// The field of the `controller` section.
        field: &'static str,
        /// Its unit.
        unit: &'static str,
    },
}

/// The parameter `name` means, if any.
pub fn find(name: &str) -> Option<Param> {
    if let Some(p) = PARAMETERS.iter().find(|p| p.name == name) {
        return Some(Param::Entry(p));
    }
    let field = match name {
        "kp_ctrl" | "kv" | "kq" => name,
        _ => name.strip_prefix("controller.")?,
    };
    laws::all().iter().find_map(|l| {
        l.param(field).filter(|p| p.numeric()).map(|p| Param::Law {
            field: p.name,
            unit: p.unit,
        })
    })
}

impl Param {
    /// SI unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Param::Entry(p) => p.unit,
            Param::Law { unit, .. } => unit,
        }
    }

    /// The values it may take.
    pub fn domain(&self) -> Domain {
        match self {
            Param::Entry(p) => p.domain,
            // Gains and rates of a law: positive.
            Param::Law { .. } => Domain::Positive,
        }
    }

    /// `cosim margin`'s default range.
    pub fn range(&self) -> Option<DefaultRange> {
        match self {
            Param::Entry(p) => p.range,
            Param::Law { .. } => Some(DefaultRange::Factor(1000.0)),
        }
    }

    /// The leaderboard's reference mismatch.
    pub fn reference(&self) -> Option<f64> {
        match self {
            Param::Entry(p) => p.reference,
            Param::Law { .. } => None,
        }
    }

    /// The law field it sets, for a law parameter.
    pub fn law_field(&self) -> Option<&'static str> {
        match self {
            Param::Entry(_) => None,
            Param::Law { field, .. } => Some(field),
        }
    }

    /// Sets it on `s` (a law parameter as a number, × I for a gain).
    pub fn apply(&self, s: &mut Scenario, v: f64) {
        match self {
            Param::Entry(p) => (p.apply)(s, v),
            Param::Law { field, .. } => s.controller.set_number(field, v),
        }
    }

    /// Its value in `s`: for a law parameter the section's (a gain must be a multiple of the
    /// identity) or the law's default.
    ///
    /// # Errors
    /// Why it has no single value there.
    pub fn nominal(&self, s: &Scenario) -> Result<f64, Invalid> {
        match self {
            Param::Entry(p) => (p.nominal)(s),
            Param::Law { field, .. } => {
                law_nominal(&s.controller.params, &s.controller.kind, field)
            }
        }
    }
}

impl Param {
    /// Sets it on a spatial scenario `s` (a law parameter as a number, × I for a gain).
    ///
    /// # Errors
    /// It does not apply to spatial arms (the message names it and lists those that do).
    pub fn apply_spatial(&self, s: &mut SpatialScenario, v: f64) -> Result<(), Invalid> {
        match self {
            Param::Entry(p) => (p.spatial.ok_or_else(|| not_spatial(p))?.apply)(s, v),
            Param::Law { field, .. } => {
                s.controller
                    .params
                    .insert((*field).to_owned(), serde_json::json!(v));
            }
        }
        Ok(())
    }

    /// Whether it applies to spatial arms (a law parameter does: its law checks it).
    ///
    /// # Errors
    /// It does not (the message names it and lists those that do).
    pub fn applies_spatially(&self) -> Result<(), Invalid> {
        match self {
            Param::Entry(p) if p.spatial.is_none() => Err(not_spatial(p)),
            _ => Ok(()),
        }
    }

    /// Its value in a spatial scenario `s` (for a law parameter the section's, else the law's
    /// default).
    ///
    /// # Errors
    /// It does not apply to spatial arms, or has no single value there, and why.
    pub fn nominal_spatial(&self, s: &SpatialScenario) -> Result<f64, Invalid> {
        match self {
            Param::Entry(p) => (p.spatial.ok_or_else(|| not_spatial(p))?.nominal)(s),
            Param::Law { field, .. } => {
                law_nominal(&s.controller.params, &s.controller.kind, field)
            }
        }
    }
}

/// `p` means nothing on a spatial arm: say so, naming it and those that apply.
fn not_spatial(p: &StudyParam) -> Invalid {
    Invalid(format!(
        "{} ({}) does not apply to spatial arms; the parameters that do: {}, controller.NAME",
        p.name,
        p.meaning,
        spatial_names().join(", ")
    ))
}

/// The entries that apply to spatial arms, in registry order.
pub fn spatial_names() -> Vec<&'static str> {
    PARAMETERS
        .iter()
        .filter(|p| p.spatial.is_some())
        .map(|p| p.name)
        .collect()
}

/// A law parameter's value in a `controller` section's fields (a gain must be a multiple of
/// the identity), else law `kind`'s default.
fn law_nominal(
    params: &serde_json::Map<String, serde_json::Value>,
    kind: &str,
    field: &str,
) -> Result<f64, Invalid> {
    match params.get(field) {
        Some(v) => {
            let g: Gain = serde_json::from_value(v.clone())
                .map_err(|e| Invalid(format!("controller.{field}: {e}")))?;
            scalar_gain(&g)
        }
        None => laws::find(kind)
            .ok()
            .and_then(|l| l.param(field).and_then(|p| p.default))
            .ok_or_else(|| {
                Invalid(format!(
                    "the scenario has no controller.{field} and {kind} has no default for it"
                ))
            }),
    }
}

/// Each searchable parameter's default range, for help.
pub fn ranges_text() -> String {
    let mut lines: Vec<String> = PARAMETERS
        .iter()
        .filter_map(|p| {
            let r = match p.range? {
                DefaultRange::Absolute(lo, hi) => format!("{lo}:{hi} {}", p.unit),
                DefaultRange::Factor(k) => format!("nominal/{k} to nominal*{k}"),
            };
            Some(format!("  {:<20} {r}", p.name))
        })
        .collect();
    lines.push(format!(
        "  {:<20} one physics step to 0.1 s (whole multiples of the step)",
        "control_period"
    ));
    lines.push(format!(
        "  {:<20} nominal/1000 to nominal*1000",
        "controller.NAME"
    ));
    lines.join("\n")
}

/// Each parameter the leaderboard compares on, with its reference mismatch, for help.
pub fn references_text() -> String {
    PARAMETERS
        .iter()
        .filter_map(|p| Some(format!("  {:<20} {} {}", p.name, p.reference?, p.unit)))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every name a study takes, for help: the entries, then each law's numeric parameters.
pub fn help_text() -> String {
    let mut lines: Vec<String> = PARAMETERS
        .iter()
        .map(|p| format!("  {:<20} {:<10} {}", p.name, p.unit, p.meaning))
        .collect();
    for law in laws::all() {
        for p in law.params.iter().filter(|p| p.numeric()) {
            lines.push(format!(
                "  {:<20} {:<10} {} ({})",
                format!("controller.{}", p.name),
                p.unit,
                p.meaning,
                law.name
            ));
        }
    }
    lines.join("\n")
}
