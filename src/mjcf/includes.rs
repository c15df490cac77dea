//! `<include file="…"/>` expanded in the text of an MJCF, so that the harness's in-memory edits
//! (the tip body and sensor of [`super::tip_body`] and [`super::spatial_tip`]) can reach a site
//! written in an included file, as MuJoCo Menagerie's `scene.xml` includes the robot's file.
//!
//! MuJoCo 2.2.2's semantics, reproduced: the included file is a complete MJCF whose root is
//! `<mujoco>`; its children replace the `<include>` element; the file name is relative to the
//! directory of the main model file; includes nest. The expansion is checked, not trusted: the
//! callers compile the expanded, edited text and compare it with MuJoCo's own compile of the
//! file ([`super::tip_body`]'s faithfulness check), so a difference in semantics is an error,
//! not a different model.

use std::path::{Path, PathBuf};

/// How deep includes may nest (MuJoCo has no limit; a cycle would recurse for ever).
const MAX_DEPTH: usize = 16;

/// `text` (the file `path`) with every `<include>` replaced by the included file's root
/// children, recursively. Returns `text` unchanged when it has no include.
///
/// # Errors
/// A message naming the file and the include that cannot be read, parsed or resolved (a cycle,
/// a root other than `<mujoco>`, nesting deeper than 16).
pub(super) fn expand_includes(text: &str, path: &Path) -> Result<String, String> {
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    expand(text, path, &dir, &mut vec![path.to_path_buf()])
}

fn parse(text: &str) -> Result<roxmltree::Document<'_>, roxmltree::Error> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(text, opts)
}

fn expand(text: &str, path: &Path, dir: &Path, stack: &mut Vec<PathBuf>) -> Result<String, String> {
    if !text.contains("<include") {
        return Ok(text.to_owned());
    }
    let doc = parse(text).map_err(|e| format!("{}: XML: {e}", path.display()))?;
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for node in doc.descendants().filter(|n| n.has_tag_name("include")) {
        let file = node
            .attribute("file")
            .ok_or_else(|| format!("{}: an <include> without a file attribute", path.display()))?;
        let inc = dir.join(file);
        if stack.len() > MAX_DEPTH || stack.contains(&inc) {
            return Err(format!(
                "{}: <include file=\"{file}\"> nests too deep or includes itself ({})",
                path.display(),
                stack
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" -> ")
            ));
        }
        let inner_text = std::fs::read_to_string(&inc).map_err(|e| {
            format!(
                "{}: <include file=\"{file}\">: {}: {e}",
                path.display(),
                inc.display()
            )
        })?;
        stack.push(inc.clone());
        let inner_text = expand(&inner_text, &inc, dir, stack)?;
        let body = root_children(&inner_text, &inc)?;
        stack.pop();
        let r = node.range();
        out.push_str(&text[at..r.start]);
        out.push_str(&body);
        at = r.end;
    }
    out.push_str(&text[at..]);
    Ok(out)
}

/// The text between `<mujoco …>` and `</mujoco>` of an included file.
fn root_children(text: &str, path: &Path) -> Result<String, String> {
    let doc = parse(text).map_err(|e| format!("{}: XML: {e}", path.display()))?;
    let root = doc.root_element();
    if !root.has_tag_name("mujoco") {
        return Err(format!(
            "{}: an included file's root must be <mujoco>, not <{}>",
            path.display(),
            root.tag_name().name()
        ));
    }
    let (Some(first), Some(last)) = (root.first_child(), root.last_child()) else {
        return Ok(String::new());
    };
    Ok(text[first.range().start..last.range().end].to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_include_is_replaced_by_the_included_roots_children_and_nests() {
        let dir = std::env::temp_dir().join(format!("cosim-includes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("arm.xml"),
            "<mujoco model=\"arm\"><include file=\"more.xml\"/><worldbody><site name=\"s\"/></worldbody></mujoco>",
        )
        .unwrap();
        std::fs::write(
            dir.join("more.xml"),
            "<mujoco><option timestep=\"0.002\"/></mujoco>",
        )
        .unwrap();
        let main = dir.join("scene.xml");
        let text = "<mujoco>\n  <include file=\"arm.xml\"/>\n</mujoco>";
        let out = expand_includes(text, &main).unwrap();
        assert_eq!(
            out,
            "<mujoco>\n  <option timestep=\"0.002\"/><worldbody><site name=\"s\"/></worldbody>\n</mujoco>"
        );
        std::fs::write(
            dir.join("loop.xml"),
            "<mujoco><include file=\"loop.xml\"/></mujoco>",
        )
        .unwrap();
        let e =
            expand_includes("<mujoco><include file=\"loop.xml\"/></mujoco>", &main).unwrap_err();
        assert!(e.contains("includes itself"), "{e}");
        let e =
            expand_includes("<mujoco><include file=\"none.xml\"/></mujoco>", &main).unwrap_err();
        assert!(e.contains("none.xml") && e.contains("scene.xml"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
