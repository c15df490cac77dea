//! A robot folder in MuJoCo Menagerie's layout, as a researcher brings it
//! (models/menagerie-style/franka_panda: `scene.xml` including `panda.xml`, default classes,
//! mesh geoms, a hand whose two fingers slide on their own joints, position servos): once
//! scripts/strip-meshes.py has removed the meshes it runs with the controller's model read from
//! the same file (`from-mjcf`), without any other edit. What is checked: the script removes
//! exactly the meshes and refuses to overwrite; MuJoCo's refusal of the file with meshes names
//! the mesh file; the run's statics against x0 + Gd⁻¹ f derived from the scenario's numbers;
//! the fingers (a jointed branch) merged into link 7 with their mass and listed; the servos'
//! force ranges as the torque limits.

use std::path::Path;
use std::process::Command;

use crate::common::{Case, ROOT};
use serde_json::Value;

const FOLDER: &str = "models/menagerie-style/franka_panda";

/// `python3 scripts/strip-meshes.py FOLDER out`: (exit code, stdout, stderr).
fn strip(out: &str) -> (Option<i32>, String, String) {
    let o = Command::new("python3")
        .arg(Path::new(ROOT).join("scripts/strip-meshes.py"))
        .arg(Path::new(ROOT).join(FOLDER))
        .arg(out)
        .output()
        .expect("python3 runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_menagerie_style_panda_runs_from_mjcf_once_its_meshes_are_stripped() {
    let case = Case::new("menagerie-panda");
    let out = case.path("panda-nomesh");
    let (code, stdout, stderr) = strip(&out);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    // panda.xml declares 19 <mesh> assets (9 collision STL, 10 visual OBJ) and 20 mesh geoms
    // (2 per link 0-7 and the hand, 1 per finger); scene.xml has none.
    assert!(
        stdout.contains("panda.xml: 19 mesh assets, 20 mesh geoms")
            && stdout.contains("scene.xml: nothing to remove"),
        "{stdout}"
    );
    let stripped = std::fs::read_to_string(Path::new(&out).join("panda.xml")).expect("written");
    assert!(
        !stripped.contains("<mesh") && !stripped.contains("mesh=\""),
        "{stripped}"
    );
    assert!(
        stripped.contains("class=\"fingertip_pad\""),
        "the box pads stay"
    );
    // A second run into the same folder overwrites nothing.
    let (code, _, stderr) = strip(&out);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("exists and is not an empty directory"),
        "{stderr}"
    );

    let scenario = format!("{ROOT}/scenarios/menagerie-panda.json");
    // With the meshes, MuJoCo 2.2.2 refuses the file, naming the mesh it cannot open.
    let r = case.cosim(&["run", "--scenario", &scenario, "--out", &case.path("o0")]);
    let e = String::from_utf8_lossy(&r.output.stderr).into_owned();
    assert_eq!(r.output.status.code(), Some(2), "{e}");
    assert!(
        e.contains("plant.model") && e.contains("assets/link0.stl"),
        "{e}"
    );

    let model = format!("{out}/scene.xml");
    let r = case.cosim(&[
        "run",
        "--scenario",
        &scenario,
        "--model",
        &model,
        "--out",
        &case.path("o1"),
        "--no-figures",
        "--json",
    ]);
    let stdout = String::from_utf8_lossy(&r.output.stdout).into_owned();
    assert!(
        r.output.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&r.output.stderr)
    );
    let s: Value = serde_json::from_str(&stdout).expect("summary");
    assert_eq!(s["status"], "completed", "{s}");
    let statics = &s["statics"];
    let num = |v: &Value| v.as_f64().expect("number");
    // Jacobian-transpose impedance with the exact model at rest: Gd (x − x0) = f, so the tip
    // sits at x0 + Gd⁻¹ f = x0 + [10, −6, 8] / 400 m. The controller's model holds the fingers
    // at qpos0 = 0 while MuJoCo lets them slide; measured 1.4e-9 of |Gd⁻¹ f| after 6 s (8.4e-10
    // after 10 s: the rest is the last of the transient), the bound is 1e-6.
    let x0: Vec<f64> = statics["x0"]
        .as_array()
        .expect("x0")
        .iter()
        .map(num)
        .collect();
    let predicted: Vec<f64> = [10.0, -6.0, 8.0]
        .iter()
        .zip(&x0)
        .map(|(f, x)| x + f / 400.0)
        .collect();
    let fin: Vec<f64> = statics["final_x"]
        .as_array()
        .expect("x")
        .iter()
        .map(num)
        .collect();
    let err = predicted
        .iter()
        .zip(&fin)
        .map(|(p, x)| (p - x) * (p - x))
        .sum::<f64>()
        .sqrt();
    let rel = err / ((100.0f64 + 36.0 + 64.0).sqrt() / 400.0);
    println!("menagerie-style panda: |x − (x0 + Gd⁻¹ f)| = {err:.3e} m ({rel:.3e} of |Gd⁻¹ f|)");
    assert!(rel < 1e-6, "{err} m, {rel} relative");
    // Every unknown named: the fingers as a jointed branch, their equality and tendon, the
    // floor's contacts; MuJoCo's actuation is off on purpose and not reported as a fault.
    let unknowns = s["unknowns"].to_string();
    for needle in [
        "jointed branch (finger_joint1)",
        "jointed branch (finger_joint2)",
        "equality constraint",
        "contacts",
    ] {
        assert!(unknowns.contains(needle), "{needle}: {unknowns}");
    }
    assert!(!unknowns.contains("actuation disabled"), "{unknowns}");
    // The torque limits are the servos' forcerange: 87 N m on joints 1-4, 12 N m on 5-7.
    let peak: Vec<f64> = s["peak_tau"]
        .as_array()
        .expect("peak")
        .iter()
        .map(num)
        .collect();
    for (l, p) in peak.iter().enumerate() {
        let limit = if l < 4 { 87.0 } else { 12.0 };
        assert!(*p <= limit + 1e-9, "joint {}: {p} N m over {limit}", l + 1);
    }
}

/// The fingers hang off the hand on slide joints: the reader merges them into link 7 at their
/// reference position (qpos0 = 0) with their mass, and lists them; `M` then agrees with
/// MuJoCo's at every state (MuJoCo's composite inertia of the arm's joints counts the fingers
/// where they are, here at 0).
#[test]
fn a_jointed_branch_is_merged_into_its_link_and_listed() {
    let case = Case::new("menagerie-branch");
    let out = case.path("nomesh");
    assert_eq!(strip(&out).0, Some(0));
    let model = cosim::mj::Model::from_xml(format!("{out}/scene.xml")).expect("loads");
    let arm =
        cosim::mjcf::spatial_from_mjcf(&model, "scene.xml", "attachment_site", None).expect("read");
    // link7 0.735522 kg + hand 0.73 + two fingers of 0.015 (panda.xml).
    let m7 = arm.params.links[6].mass;
    assert!((m7 - (0.735522 + 0.73 + 0.03)).abs() < 1e-12, "{m7}");
    let branch: Vec<&str> = arm
        .off_chain
        .iter()
        .filter(|o| o.kind == "branch joint")
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(branch, ["finger_joint1", "finger_joint2"]);
    let r = case.cosim(&[
        "verify",
        "--spatial",
        "--model",
        &format!("{out}/scene.xml"),
        "--tip-site",
        "attachment_site",
        "--json",
    ]);
    let v: Value = serde_json::from_slice(&r.output.stdout).expect("json");
    let check = |name: &str| {
        v["checks"]
            .as_array()
            .expect("checks")
            .iter()
            .find(|c| c["quantity"].as_str().is_some_and(|q| q.starts_with(name)))
            .unwrap_or_else(|| panic!("no {name}: {v}"))
            .clone()
    };
    for name in [
        "mass matrix",
        "gravity",
        "tip site position",
        "6×N tip Jacobian",
    ] {
        assert_eq!(check(name)["pass"], true, "{name}: {}", check(name));
    }
    // The forward dynamics cannot agree: MuJoCo's fingers slide, and at some random states the
    // hand is in the floor; the row says both.
    let fd = check("forward dynamics");
    assert_eq!(fd["pass"], false);
    let note = fd["note"].as_str().expect("note");
    assert!(
        note.contains("jointed branch") && note.contains("constraint forces"),
        "{note}"
    );
}
