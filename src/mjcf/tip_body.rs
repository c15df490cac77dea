//! One tip-force path for every model: a plant MJCF without a body whose centre of mass is the
//! tip gets a zero-mass body added at the tip site, in memory, before it is compiled.
//!
//! Why: MuJoCo applies `xfrc_applied` at a body's centre of mass and re-evaluates it at every
//! RK4 stage, which is what the analytic plant does with a tip force. The alternative for a
//! model without such a body, `mj_applyFT` into `qfrc_applied`, holds the generalized force of
//! the state at the start of the step over the whole step: a different discretisation
//! (1.5e-7 m on the paper scenario, 6.3e-8 m analytic-vs-MuJoCo on a marker-less 4-link model,
//! issue 10). With the body added, every model takes the `xfrc_applied` path.
//!
//! How: the user's file is parsed with `roxmltree` (read-only, keeps byte positions) only to
//! find the `<site name=...>` element; the text
//! `<body name="cosim_tip" pos="…"><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/></body>`
//! is inserted right after it (same line, so MuJoCo's line numbers in messages stay the
//! user's), and the edited text is compiled as if it were the file
//! ([`Model::from_xml_str_as`]), so includes and mesh paths resolve as before. The file on disk
//! is never touched. The position is the compiled site position in its body's frame, written
//! with Rust's shortest round-trip formatting, so the body sits exactly (bit for bit) at the
//! site.
//!
//! The edit is then checked rather than trusted: compiler options can rewrite a body
//! (`fusestatic` removes it, `boundmass`/`boundinertia` give it mass, `coordinate="global"`
//! moves it). Every count except `nbody` must be unchanged, every original body must keep its
//! mass, inertia, frames and parent, and the new body must have zero mass and inertia and sit
//! at the site; otherwise loading fails with [`TipBodyError::NotFaithful`] saying what changed
//! and how to add the body by hand. Body ids after the new body shift by one (MuJoCo numbers
//! bodies depth-first); everything in the harness refers to bodies by name, and actuator,
//! sensor, joint and site ids do not change.

use std::path::Path;

use crate::mj::{MjError, Model, ObjKind};

use super::{from_mjcf, tip_marker_body};

/// Why the tip body could not be added.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TipBodyError {
    /// MuJoCo refused the file (or the edited copy).
    #[error(transparent)]
    Mj(#[from] MjError),
    /// The file could not be read or parsed as text XML (MuJoCo read it, so this is an
    /// encoding or DTD feature the editor does not handle).
    #[error("{path}: cannot add the tip force body: {message}")]
    Xml {
        /// Model file.
        path: String,
        /// Why.
        message: String,
    },
    /// The tip site is not written in the model file or in the files it includes.
    #[error(
        "{path}: cannot add the tip force body: no <site name=\"{site}\"> in this file or the files it includes; {hint}"
    )]
    SiteNotInFile {
        /// Model file.
        path: String,
        /// Site name.
        site: String,
        /// What to add by hand.
        hint: String,
    },
    /// Compiling the edited copy changed the model beyond adding the body.
    #[error("{path}: adding the tip force body changed the model: {what}; {hint}")]
    NotFaithful {
        /// Model file.
        path: String,
        /// What changed.
        what: String,
        /// What to add by hand.
        hint: String,
    },
}

/// The name the added body gets (with a numeric suffix if the model already uses it).
pub const TIP_BODY_NAME: &str = "cosim_tip";

/// A plant model ready for a run, and the body added at the tip, if one was.
#[derive(Debug)]
pub struct PlantModel {
    /// The compiled model (the user's file, or the edited copy with the tip body).
    pub model: Model,
    /// Name of the body added at the tip site; `None` when the file already has a body whose
    /// centre of mass is the tip (or is not a chain the adapter reads: the caller reports that).
    pub added_tip_body: Option<String>,
}

pub(super) fn hint(site: &str, body_pos: [f64; 3]) -> String {
    format!(
        "add it to the file yourself, next to the site: <body name=\"{TIP_BODY_NAME}\" pos=\"{:?} {:?} {:?}\"><inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"0 0 0\"/></body> (a welded zero-mass body whose centre of mass is the site '{site}')",
        body_pos[0], body_pos[1], body_pos[2]
    )
}

/// Loads the plant MJCF at `path` so that a force at the tip site `tip_site` can act through
/// `xfrc_applied`: unchanged when the model already has a jointless body on the last link with
/// its centre of mass at the tip ([`tip_marker_body`]), otherwise with a zero-mass body added
/// there (see the module docs). A model whose site is missing or that is not a planar chain is
/// returned unchanged, for the caller to report in its own terms.
///
/// # Errors
/// [`TipBodyError`]: MuJoCo refuses the file, the site is in an included file, or the compiler
/// changed the edited model beyond the added body.
pub fn load_with_tip_body(path: &Path, tip_site: &str) -> Result<PlantModel, TipBodyError> {
    let model = Model::from_xml(path)?;
    add_tip_body(model, path, tip_site)
}

/// [`load_with_tip_body`] on a model already compiled from `path`.
///
/// # Errors
/// As [`load_with_tip_body`].
pub fn add_tip_body(model: Model, path: &Path, tip_site: &str) -> Result<PlantModel, TipBodyError> {
    let unchanged = |model| {
        Ok(PlantModel {
            model,
            added_tip_body: None,
        })
    };
    let Ok(chain) = from_mjcf(&model, tip_site) else {
        return unchanged(model);
    };
    if tip_marker_body(&model, &chain).is_some() {
        return unchanged(model);
    }
    let shown = path.display().to_string();
    let site = chain.tip_site;
    let pos = model.site_pos()[site];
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
    let name = unique_body_name(&model);
    let xml = insert_after_site(&text, tip_site, &name, pos).map_err(|e| match e {
        InsertError::Parse(message) => TipBodyError::Xml {
            path: shown.clone(),
            message,
        },
        InsertError::NoSite => TipBodyError::SiteNotInFile {
            path: shown.clone(),
            site: tip_site.to_string(),
            hint: hint(tip_site, pos),
        },
    })?;
    let edited = Model::from_xml_str_as(&xml, path)?;
    check_faithful(&model, &edited, &name, site).map_err(|what| TipBodyError::NotFaithful {
        path: shown,
        what: what.0,
        hint: hint(tip_site, pos),
    })?;
    Ok(PlantModel {
        model: edited,
        added_tip_body: Some(name),
    })
}

pub(super) fn unique_body_name(model: &Model) -> String {
    let taken = |n: &str| model.id(ObjKind::Body, n).is_ok();
    if !taken(TIP_BODY_NAME) {
        return TIP_BODY_NAME.to_string();
    }
    (2..)
        .map(|k| format!("{TIP_BODY_NAME}_{k}"))
        .find(|n| !taken(n))
        .expect("finitely many bodies")
}

#[derive(Debug)]
pub(super) enum InsertError {
    Parse(String),
    NoSite,
}

/// `text` with the zero-mass body inserted right after the `<site name="site">` element.
fn insert_after_site(
    text: &str,
    site: &str,
    body: &str,
    pos: [f64; 3],
) -> Result<String, InsertError> {
    // {:?} is Rust's shortest representation that parses back to the same f64.
    let insert = format!(
        r#"<body name="{body}" pos="{:?} {:?} {:?}"><inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/></body>"#,
        pos[0], pos[1], pos[2]
    );
    insert_text_after_site(text, site, &insert)
}

/// `text` with `insert` right after the `<site name="site">` element (on the same line).
pub(super) fn insert_text_after_site(
    text: &str,
    site: &str,
    insert: &str,
) -> Result<String, InsertError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts)
        .map_err(|e| InsertError::Parse(format!("XML: {e}")))?;
    // MuJoCo matches names exactly, and a site's parent is a body (2.2.2 has no <frame>).
    let mut found = doc.descendants().filter(|n| {
        n.has_tag_name("site")
            && n.attribute("name") == Some(site)
            && n.parent_element().is_some_and(|p| p.has_tag_name("body"))
    });
    let node = found.next().ok_or(InsertError::NoSite)?;
    let at = node.range().end;
    let mut out = String::with_capacity(text.len() + insert.len());
    out.push_str(&text[..at]);
    out.push_str(insert);
    out.push_str(&text[at..]);
    Ok(out)
}

/// Every difference between `orig` and `edited` other than the added body `name`, or `Ok`.
fn check_faithful(
    orig: &Model,
    edited: &Model,
    name: &str,
    site: usize,
) -> Result<(), crate::invalid::Invalid> {
    check_faithful_with(orig, edited, name, site, [0; 3])
}

/// [`check_faithful`] for an edit that also added `extra` = [sites, sensors, sensordata]
/// (all inside or about the added body; the spatial loader's force-torque sensor).
pub(super) fn check_faithful_with(
    orig: &Model,
    edited: &Model,
    name: &str,
    site: usize,
    extra: [usize; 3],
) -> Result<(), crate::invalid::Invalid> {
    let counts = |m: &Model| {
        [
            ("nq", m.nq()),
            ("nv", m.nv()),
            ("nu", m.nu()),
            ("njnt", m.njnt()),
            ("nsite", m.nsite()),
            ("ngeom", m.ngeom()),
            ("nsensor", m.nsensor()),
            ("nsensordata", m.nsensordata()),
        ]
    };
    let added = |what: &str| match what {
        "nsite" => extra[0],
        "nsensor" => extra[1],
        "nsensordata" => extra[2],
        _ => 0,
    };
    for ((what, a), (_, b)) in counts(orig).into_iter().zip(counts(edited)) {
        if a + added(what) != b {
            return Err(crate::invalid::Invalid(format!(
                "{what} went from {a} to {b}"
            )));
        }
    }
    let Ok(added) = edited.id(ObjKind::Body, name) else {
        return Err(crate::invalid::Invalid(format!(
            "the compiled model has no body '{name}' (a <compiler fusestatic=\"true\"> merges welded bodies into their parent)"
        )));
    };
    if edited.nbody() != orig.nbody() + 1 {
        return Err(crate::invalid::Invalid(format!(
            "nbody went from {} to {}, expected one more",
            orig.nbody(),
            edited.nbody()
        )));
    }
    // Original body b is edited body map(b): the new body is inserted at `added`.
    let map = |b: usize| if b < added { b } else { b + 1 };
    for b in 0..orig.nbody() {
        let e = map(b);
        let same = orig.body_mass()[b] == edited.body_mass()[e]
            && orig.body_inertia()[b] == edited.body_inertia()[e]
            && orig.body_ipos()[b] == edited.body_ipos()[e]
            && orig.body_iquat()[b] == edited.body_iquat()[e]
            && orig.body_pos()[b] == edited.body_pos()[e]
            && orig.body_quat()[b] == edited.body_quat()[e]
            && map(orig.body_parentid()[b] as usize) == edited.body_parentid()[e] as usize
            && orig.name(ObjKind::Body, b) == edited.name(ObjKind::Body, e);
        if !same {
            return Err(crate::invalid::Invalid(format!(
                "body '{}' (id {b}) compiled differently",
                orig.name(ObjKind::Body, b)
                    .unwrap_or_else(|| format!("#{b}"))
            )));
        }
    }
    if edited.body_mass()[added] != 0.0 || edited.body_inertia()[added] != [0.0; 3] {
        return Err(crate::invalid::Invalid(format!(
            "the added body got mass {} and inertia {:?} instead of zero (a <compiler boundmass/boundinertia> raises every body to the bound, and the harness adds no mass to an arm on its own: if a body of that mass at the tip is acceptable)",
            edited.body_mass()[added],
            edited.body_inertia()[added]
        )));
    }
    let site_body = map(orig.site_bodyid()[site] as usize);
    if edited.site_bodyid()[site] as usize != site_body
        || edited.body_parentid()[added] as usize != site_body
    {
        return Err(crate::invalid::Invalid(
            "the added body does not hang from the site's body".to_string(),
        ));
    }
    if edited.body_pos()[added] != orig.site_pos()[site]
        || edited.body_quat()[added] != [1.0, 0.0, 0.0, 0.0]
        || edited.body_ipos()[added] != [0.0; 3]
    {
        return Err(crate::invalid::Invalid(format!(
            "the added body compiled at {:?} in its parent's frame (centre of mass offset {:?}), not at the site's {:?} (a <compiler coordinate=\"global\">?)",
            edited.body_pos()[added],
            edited.body_ipos()[added],
            orig.site_pos()[site]
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inserts_after_the_site_on_the_same_line() {
        let text = "<mujoco>\n<worldbody><body name=\"b\"><site name=\"tip\" pos=\"1 0 0\"/>\n</body></worldbody></mujoco>";
        let out = insert_after_site(text, "tip", "cosim_tip", [1.0, 0.1, 0.0]).unwrap();
        assert_eq!(
            out,
            "<mujoco>\n<worldbody><body name=\"b\"><site name=\"tip\" pos=\"1 0 0\"/><body name=\"cosim_tip\" pos=\"1.0 0.1 0.0\"><inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"0 0 0\"/></body>\n</body></worldbody></mujoco>"
        );
        assert_eq!(out.lines().count(), text.lines().count());
    }

    #[test]
    fn a_site_in_a_comment_or_under_another_name_is_not_the_site() {
        let text = "<mujoco><!-- <site name=\"tip\"/> --><worldbody><body><site name=\"tipp\"/></body></worldbody></mujoco>";
        assert!(matches!(
            insert_after_site(text, "tip", "x", [0.0; 3]),
            Err(InsertError::NoSite)
        ));
    }
}
