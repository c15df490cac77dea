//! The tip of a spatial plant: a zero-mass body at the tip site that loads act on exactly and
//! that carries a 6-axis force-torque sensor, added in memory before the model is compiled when
//! the file has no such sensor (the spatial counterpart of [`super::tip_body`], whose
//! reasoning and checks it reuses).
//!
//! Why a body of its own: MuJoCo's `<force>` and `<torque>` sensors report the wrench the
//! parent body exerts on the site's body (in the site frame, the moment about the site).
//! On a massless leaf body that wrench balances exactly what else acts on the body, so the
//! reading is the external wrench at the tip at every state, moving or not, with no gravity or
//! inertia of a link in it: the wrench a flange sensor between the arm and a weightless tool
//! reads. A sensor on the tip site of the last link itself would measure the last link's
//! weight and inertia too. The same body gives tip loads an `xfrc_applied` row whose centre of
//! mass is the tip, which MuJoCo re-evaluates at every RK4 stage as the analytic plant does.
//!
//! What is inserted (on the site's line and on the line of `</mujoco>`, so MuJoCo's line
//! numbers stay the user's):
//! `<body name="cosim_tip" pos="…"><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>`
//! `<site name="cosim_ft" quat="…"/></body>` right after the tip site (the body at the
//! site's position, the sensor site with the site's orientation, so the sensor axes are the tip
//! site's), and `<sensor><force site="cosim_ft"/><torque site="cosim_ft"/></sensor>` before
//! `</mujoco>`. The compiled result is checked as for the planar tip body (every original
//! body unchanged, the new one massless at the site) plus the sensor site's pose and the two
//! sensors.

use std::path::Path;

use super::tip_body::{
    InsertError, TipBodyError, check_faithful_with, hint, insert_text_after_site, unique_body_name,
};
use super::{SpatialArm, spatial_from_mjcf};
use crate::mj::{Model, ObjKind};

/// The name the added force-torque site gets (with a numeric suffix if the model uses it).
pub const FT_SITE_NAME: &str = "cosim_ft";

/// A spatial plant model ready for a run, and what was added to it.
#[derive(Debug)]
pub struct SpatialPlantModel {
    /// The compiled model (the user's file, or the edited copy).
    pub model: Model,
    /// The body and sensor site added at the tip; `None` when the file already has a
    /// force-torque sensor pair the plant can read ([`tip_ft_sensor`]) or is not an arm the
    /// adapter reads (the caller reports that).
    pub added: Option<AddedTip>,
}

/// What [`load_spatial_plant`] added to a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AddedTip {
    /// The zero-mass body at the tip site.
    pub body: String,
    /// The sensor site inside it (the tip site's position and orientation).
    pub site: String,
}

/// A 6-axis force-torque sensor at the tip: a `<force>` and a `<torque>` sensor on one site
/// whose body is massless, jointless, childless and welded to the arm's last link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FtSensor {
    /// Address of the force sensor's 3 values in `sensordata` (site frame, N).
    pub force_adr: usize,
    /// Address of the torque sensor's 3 values in `sensordata` (site frame, N m, about the
    /// site).
    pub torque_adr: usize,
    /// The sensor site.
    pub site: usize,
    /// The sensor site's body.
    pub body: usize,
}

/// The force-torque sensor pair at the tip of `arm`, if the model has one (see [`FtSensor`]).
pub fn tip_ft_sensor(model: &Model, arm: &SpatialArm) -> Option<FtSensor> {
    let last = arm.link_bodies.len().checked_sub(1)?;
    let (ty, obj, adr) = (
        model.sensor_type(),
        model.sensor_objid(),
        model.sensor_adr(),
    );
    let massless_leaf = |b: usize| {
        model.body_jntnum()[b] == 0
            && model.body_mass()[b] == 0.0
            && model.body_inertia()[b] == [0.0; 3]
            && !(1..model.nbody()).any(|c| model.body_parentid()[c] as usize == b)
            && arm.bodies.iter().any(|ab| ab.body == b && ab.link == last)
    };
    (0..model.nsensor()).find_map(|f| {
        if ty[f] != Model::SENSOR_FORCE {
            return None;
        }
        let site = usize::try_from(obj[f]).ok()?;
        let body = *model.site_bodyid().get(site)? as usize;
        if !massless_leaf(body) {
            return None;
        }
        let t =
            (0..model.nsensor()).find(|&t| ty[t] == Model::SENSOR_TORQUE && obj[t] == obj[f])?;
        Some(FtSensor {
            force_adr: adr[f] as usize,
            torque_adr: adr[t] as usize,
            site,
            body,
        })
    })
}

/// Loads the plant MJCF at `path` for a spatial arm from `base_body` (the world: `None`) to
/// `tip_site` so that the arm has a force-torque sensor and a load body at the tip: unchanged
/// when [`tip_ft_sensor`] finds one, otherwise with the body, site and sensors of the module
/// docs added. A model whose arm cannot be read is returned unchanged, for the caller to
/// report in its own terms.
///
/// # Errors
/// [`TipBodyError`]: MuJoCo refuses the file, the site is in an included file, or the compiler
/// changed the edited model beyond what was added.
pub fn load_spatial_plant(
    path: &Path,
    tip_site: &str,
    base_body: Option<&str>,
) -> Result<SpatialPlantModel, TipBodyError> {
    let model = Model::from_xml(path)?;
    add_spatial_tip(model, path, tip_site, base_body)
}

/// [`load_spatial_plant`] on a model already compiled from `path`.
///
/// # Errors
/// As [`load_spatial_plant`].
pub fn add_spatial_tip(
    model: Model,
    path: &Path,
    tip_site: &str,
    base_body: Option<&str>,
) -> Result<SpatialPlantModel, TipBodyError> {
    let shown = path.display().to_string();
    let Ok(arm) = spatial_from_mjcf(&model, &shown, tip_site, base_body) else {
        return Ok(SpatialPlantModel { model, added: None });
    };
    if tip_ft_sensor(&model, &arm).is_some() {
        return Ok(SpatialPlantModel { model, added: None });
    }
    let site = arm.tip_site;
    let (pos, quat) = (model.site_pos()[site], model.site_quat()[site]);
    let text = std::fs::read_to_string(path).map_err(|e| TipBodyError::Xml {
        path: shown.clone(),
        message: format!("cannot read it as UTF-8 text: {e}"),
    })?;
    // A site in an included file (a scene including the robot's file) is edited in the
    // expanded text; the faithfulness check below compares its compile with MuJoCo's.
    let text =
        super::includes::expand_includes(&text, path).map_err(|message| TipBodyError::Xml {
            path: shown.clone(),
            message,
        })?;
    let body = unique_body_name(&model);
    let ft = unique_site_name(&model);
    // {:?} is Rust's shortest representation that parses back to the same f64.
    let insert = format!(
        r#"<body name="{body}" pos="{:?} {:?} {:?}"><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/><site name="{ft}" quat="{:?} {:?} {:?} {:?}"/></body>"#,
        pos[0], pos[1], pos[2], quat[0], quat[1], quat[2], quat[3]
    );
    let xml = insert_text_after_site(&text, tip_site, &insert)
        .and_then(|t| insert_before_root_end(&t, &sensor_section(&ft)))
        .map_err(|e| match e {
            InsertError::Parse(message) => TipBodyError::Xml {
                path: shown.clone(),
                message,
            },
            InsertError::NoSite => TipBodyError::SiteNotInFile {
                path: shown.clone(),
                site: tip_site.to_string(),
                hint: spatial_hint(tip_site, pos),
            },
        })?;
    let edited = Model::from_xml_str_as(&xml, path)?;
    let not_faithful = |what: String| TipBodyError::NotFaithful {
        path: shown.clone(),
        what,
        hint: spatial_hint(tip_site, pos),
    };
    check_faithful_with(&model, &edited, &body, site, [1, 2, 6]).map_err(|w| not_faithful(w.0))?;
    check_sensor(&model, &edited, &body, &ft, site).map_err(not_faithful)?;
    Ok(SpatialPlantModel {
        model: edited,
        added: Some(AddedTip { body, site: ft }),
    })
}

fn sensor_section(site: &str) -> String {
    format!(r#"<sensor><force site="{site}"/><torque site="{site}"/></sensor>"#)
}

fn spatial_hint(site: &str, pos: [f64; 3]) -> String {
    format!(
        "{}, with a site inside it and <sensor><force site=.../><torque site=.../></sensor> on that site",
        hint(site, pos)
    )
}

fn unique_site_name(model: &Model) -> String {
    let taken = |n: &str| model.id(ObjKind::Site, n).is_ok();
    if !taken(FT_SITE_NAME) {
        return FT_SITE_NAME.to_string();
    }
    (2..)
        .map(|k| format!("{FT_SITE_NAME}_{k}"))
        .find(|n| !taken(n))
        .expect("finitely many sites")
}

/// `text` with `insert` right before the root element's closing tag.
fn insert_before_root_end(text: &str, insert: &str) -> Result<String, InsertError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts)
        .map_err(|e| InsertError::Parse(format!("XML: {e}")))?;
    let root = doc.root_element();
    let end = root.range().end;
    // A root written `<mujoco/>` has no closing tag (and no site either: unreachable here).
    let at = text[..end]
        .rfind("</")
        .filter(|&i| i > root.range().start)
        .ok_or_else(|| InsertError::Parse("the root element has no closing tag".to_string()))?;
    let mut out = String::with_capacity(text.len() + insert.len());
    out.push_str(&text[..at]);
    out.push_str(insert);
    out.push_str(&text[at..]);
    Ok(out)
}

/// The sensor site sits at the tip site with its orientation, and the two new sensors are a
/// force and a torque sensor on it.
fn check_sensor(
    orig: &Model,
    edited: &Model,
    body: &str,
    ft: &str,
    site: usize,
) -> Result<(), String> {
    let s = edited
        .id(ObjKind::Site, ft)
        .map_err(|e| format!("the sensor site is missing: {e}"))?;
    let b = edited.id(ObjKind::Body, body).map_err(|e| e.to_string())?;
    // Tolerance: the compiler re-normalises the written unit quaternion, which may move it by
    // an ulp.
    let quat_ok = edited.site_quat()[s]
        .iter()
        .zip(orig.site_quat()[site])
        .all(|(a, b)| (a - b).abs() < 1e-15);
    if edited.site_bodyid()[s] as usize != b || edited.site_pos()[s] != [0.0; 3] || !quat_ok {
        return Err(format!(
            "the sensor site '{ft}' compiled on body {} at {:?} with quat {:?}, not at the origin of '{body}' with the tip site's quat {:?}",
            edited.site_bodyid()[s],
            edited.site_pos()[s],
            edited.site_quat()[s],
            orig.site_quat()[site]
        ));
    }
    let n = orig.nsensor();
    let types = [Model::SENSOR_FORCE, Model::SENSOR_TORQUE];
    for (k, ty) in types.into_iter().enumerate() {
        if edited.sensor_type()[n + k] != ty || edited.sensor_objid()[n + k] as usize != s {
            return Err(format!(
                "sensor {} is not the expected {} sensor on site '{ft}'",
                n + k,
                ["force", "torque"][k]
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensor_section_goes_before_the_closing_tag_on_its_line() {
        let text = "<mujoco>\n<worldbody/>\n</mujoco>\n";
        let out = insert_before_root_end(text, "<sensor/>").unwrap();
        assert_eq!(out, "<mujoco>\n<worldbody/>\n<sensor/></mujoco>\n");
        assert!(insert_before_root_end("<mujoco/>", "<sensor/>").is_err());
    }
}
