//! The plant side of a run: the shipped Table I arm is Table I exactly (zero-mass markers), a tip
//! force takes one path whatever the MJCF (a zero-mass body is added at the tip site when the
//! file has none), and the analytic plant and `verify` integrate with the scheme the model
//! selects (RK4, MuJoCo's semi-implicit Euler with implicit damping, implicit).

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use serde_json::{Value, json};

use cosim::cosim::{PlantKind, RunOutput, run};
use cosim::mj::{Data, Model, ObjKind};
use cosim::mjcf::{TipBodyError, from_mjcf, load_with_tip_body, tip_marker_body};
use cosim::model::ChainParams;
use cosim::scenario::{Resolved, Scenario};
use cosim::study::verify::{VerifyOptions, VerifyReport, verify};

use crate::common::{self, ROOT, planar3_text};

const ELBOW: &str = r#"      <body name="elbow" pos="1.6 0 0">
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      </body>
"#;
const EE: &str = r#"          <body name="ee" pos="0.7 0 0">
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
          </body>
"#;

/// planar3.xml without its two marker bodies.
fn planar3_without_markers() -> String {
    let t = planar3_text();
    assert!(
        t.contains(ELBOW) && t.contains(EE),
        "planar3.xml markers changed"
    );
    t.replace(ELBOW, "").replace(EE, "")
}

/// A scratch directory for this test process (`common::Case`: removed when the test passes,
/// kept on failure) whose files are paths.
struct Scratch(common::Case);

impl Scratch {
    fn new(name: &str) -> Scratch {
        Scratch(common::Case::new(&format!("plant-{name}")))
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        PathBuf::from(self.0.write(name, text))
    }
}

/// scenarios/paper.json on `model`, with `integrator` if given.
fn paper_on(s: &Scratch, name: &str, model: &Path, integrator: Option<&str>) -> Resolved {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["plant"]["model"] = json!(model.display().to_string());
    if let Some(i) = integrator {
        v["integrator"] = json!(i);
    }
    let p = s.write(name, &serde_json::to_string_pretty(&v).unwrap());
    Scenario::from_file(&p).unwrap().resolve(&p, None).unwrap()
}

fn tip_path(out: &RunOutput) -> Vec<Vector2<f64>> {
    let (x, y) = (out.log.column("x").unwrap(), out.log.column("y").unwrap());
    x.into_iter()
        .zip(y)
        .map(|(a, b)| Vector2::new(a, b))
        .collect()
}

fn max_gap(a: &RunOutput, b: &RunOutput) -> f64 {
    let (pa, pb) = (tip_path(a), tip_path(b));
    assert_eq!(pa.len(), pb.len());
    pa.iter()
        .zip(&pb)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

#[test]
fn planar3_is_table1_exactly() {
    let model = Model::from_xml(Path::new(ROOT).join("models/planar3.xml")).unwrap();
    let chain = from_mjcf(&model, "tip").unwrap();
    // Zero-mass markers fold in as nothing: the parameters read back are Table I bit for bit.
    assert_eq!(chain.params, ChainParams::table1());
    let table1 = cosim::fixtures::table1();
    let mut d = Data::new(&model).unwrap();
    let (mut dm, mut dx, mut dj) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut mm = vec![0.0; 9];
    let mut jac = vec![0.0; 9];
    for k in 0..50 {
        let q = nalgebra::Vector3::new(
            (0.37 * k as f64).sin() * 3.0,
            (0.71 * k as f64).cos() * 3.0,
            (1.3 * k as f64).sin() * 3.0,
        );
        d.qpos_mut().copy_from_slice(q.as_slice());
        d.forward().unwrap();
        d.mass_matrix_into(&mut mm).unwrap();
        let m = table1.mass_matrix(&q);
        for r in 0..3 {
            for c in 0..3 {
                dm = dm.max((mm[r * 3 + c] - m[(r, c)]).abs());
            }
        }
        let x = table1.tip_position(&q);
        let xm = d.site_xpos()[chain.tip_site];
        dx = dx.max((xm[0] - x.x).abs()).max((xm[1] - x.y).abs());
        d.jac_site_into(chain.tip_site, &mut jac).unwrap();
        let j = table1.jacobian(&q);
        for r in 0..2 {
            for c in 0..3 {
                dj = dj.max((jac[r * 3 + c] - j[(r, c)]).abs());
            }
        }
    }
    println!("planar3 vs exact Table I over 50 states: M {dm:.2e}, x {dx:.2e}, J {dj:.2e}");
    // The required bar is 1e-12. Measured M 1.4e-13 kg m² (entries up to ~300), x and J 8.9e-16
    // m; with the former 1e-6 kg markers M differed by 1.5e-5.
    assert!(dm <= 1e-12 && dx <= 1e-12 && dj <= 1e-12, "{dm} {dx} {dj}");
}

#[test]
fn a_model_without_a_tip_body_gets_a_zero_mass_one_that_changes_nothing_else() {
    let s = Scratch::new("inject");
    let bare = s.write("bare.xml", &planar3_without_markers());
    let orig = Model::from_xml(&bare).unwrap();
    let chain0 = from_mjcf(&orig, "tip").unwrap();
    assert_eq!(tip_marker_body(&orig, &chain0), None);
    let loaded = load_with_tip_body(&bare, "tip").unwrap();
    assert_eq!(loaded.added_tip_body.as_deref(), Some("cosim_tip"));
    let m = &loaded.model;
    assert_eq!(m.nbody(), orig.nbody() + 1);
    assert_eq!(
        (m.nu(), m.njnt(), m.nsite()),
        (orig.nu(), orig.njnt(), orig.nsite())
    );
    let chain = from_mjcf(m, "tip").unwrap();
    assert_eq!(chain.params, chain0.params);
    let b = m.id(ObjKind::Body, "cosim_tip").unwrap();
    assert_eq!(tip_marker_body(m, &chain), Some(b));
    assert_eq!((m.body_mass()[b], m.body_inertia()[b]), (0.0, [0.0; 3]));
    // Its centre of mass is the tip site, bit for bit, wherever the arm is.
    let mut d = Data::new(m).unwrap();
    d.qpos_mut().copy_from_slice(&[0.4, -1.3, 2.2]);
    d.forward().unwrap();
    assert_eq!(d.xipos()[b], d.site_xpos()[chain.tip_site]);
    // The file on disk is untouched.
    assert_eq!(
        std::fs::read_to_string(&bare).unwrap(),
        planar3_without_markers()
    );
    // A model that has a marker is loaded as it is.
    let marked =
        load_with_tip_body(Path::new(ROOT).join("models/planar3.xml").as_path(), "tip").unwrap();
    assert_eq!(marked.added_tip_body, None);
}

#[test]
fn the_added_body_keeps_includes_resolving_and_takes_a_free_name() {
    let s = Scratch::new("include");
    // The actuators in an included file, relative to the model's directory; a body already
    // named cosim_tip elsewhere (so the added one must be renamed).
    let text = planar3_without_markers()
        .replace(
            r#"<actuator>
    <motor name="motor1" joint="joint1"/>
    <motor name="motor2" joint="joint2"/>
    <motor name="motor3" joint="joint3"/>
  </actuator>"#,
            r#"<include file="parts/motors.xml"/>"#,
        )
        .replace(
            "  </worldbody>",
            r#"    <body name="cosim_tip" pos="3 3 0"><geom type="sphere" size="0.1"/></body>
  </worldbody>"#,
        );
    std::fs::create_dir_all(s.0.dir.join("parts")).unwrap();
    s.write(
        "parts/motors.xml",
        r#"<mujoco><actuator><motor name="motor1" joint="joint1"/><motor name="motor2" joint="joint2"/><motor name="motor3" joint="joint3"/></actuator></mujoco>"#,
    );
    let p = s.write("with_include.xml", &text);
    let loaded = load_with_tip_body(&p, "tip").unwrap();
    assert_eq!(loaded.added_tip_body.as_deref(), Some("cosim_tip_2"));
    assert_eq!(loaded.model.nu(), 3);
}

#[test]
fn compiler_options_that_would_change_the_added_body_are_refused_clearly() {
    let s = Scratch::new("refuse");
    let bare = planar3_without_markers();
    // 2.2.2's fusestatic keeps named bodies (the added one is named), so the edit stays
    // faithful; the check after compiling is what guarantees that.
    let p = s.write(
        "fuse.xml",
        &bare.replace(
            r#"<compiler angle="radian" autolimits="false"/>"#,
            r#"<compiler angle="radian" autolimits="false" fusestatic="true"/>"#,
        ),
    );
    let fused = load_with_tip_body(&p, "tip").unwrap();
    let b = fused.model.id(ObjKind::Body, "cosim_tip").unwrap();
    assert_eq!(fused.model.body_mass()[b], 0.0);
    // boundmass gives the added body mass, boundinertia inertia.
    for (name, compiler, expect) in [
        (
            "bound.xml",
            r#"<compiler angle="radian" autolimits="false" boundmass="0.001"/>"#,
            "boundmass",
        ),
        (
            "boundinertia.xml",
            r#"<compiler angle="radian" autolimits="false" boundinertia="0.001"/>"#,
            "boundinertia",
        ),
    ] {
        let p = s.write(
            name,
            &bare.replace(r#"<compiler angle="radian" autolimits="false"/>"#, compiler),
        );
        let e = match load_with_tip_body(&p, "tip") {
            Err(e) => e,
            Ok(m) => panic!("{name}: accepted, added {:?}", m.added_tip_body),
        };
        let msg = e.to_string();
        println!("{msg}");
        assert!(matches!(e, TipBodyError::NotFaithful { .. }), "{e:?}");
        assert!(msg.contains(name) && msg.contains(expect), "{msg}");
        assert!(msg.contains(r#"mass="0" diaginertia="0 0 0""#), "{msg}");
    }
    // The tip site in an included file: the include is expanded in memory and the body added
    // after the site, checked against MuJoCo's own compile of the file like any edit.
    let site_line = r#"<site name="tip" pos="0.7 0 0" size="0.05"/>"#;
    assert!(bare.contains(site_line));
    s.write("tip_site.xml", &format!("<mujoco>{site_line}</mujoco>"));
    let p = s.write(
        "site_included.xml",
        &bare.replace(site_line, r#"<include file="tip_site.xml"/>"#),
    );
    let m = load_with_tip_body(&p, "tip").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.added_tip_body.as_deref(), Some("cosim_tip"));
    // A site the file and its includes do not write (here: none of that name) is still named.
    let e = load_with_tip_body(&p, "nowhere").map(|m| m.added_tip_body);
    assert!(matches!(e, Ok(None) | Err(_)), "{e:?}");
}

#[test]
fn a_marker_less_model_and_its_marker_twin_run_the_same_and_match_the_analytic_plant() {
    let s = Scratch::new("twin");
    let bare = s.write("bare.xml", &planar3_without_markers());
    let marked = Path::new(ROOT).join("models/planar3.xml");
    for integrator in ["rk4", "euler", "implicit"] {
        let rm = paper_on(
            &s,
            &format!("m-{integrator}.json"),
            &marked,
            Some(integrator),
        );
        let rb = paper_on(&s, &format!("b-{integrator}.json"), &bare, Some(integrator));
        let mj_marked = run(&rm, PlantKind::Mujoco).unwrap();
        let mj_bare = run(&rb, PlantKind::Mujoco).unwrap();
        let an_marked = run(&rm, PlantKind::Analytic).unwrap();
        let an_bare = run(&rb, PlantKind::Analytic).unwrap();
        for o in [&mj_marked, &mj_bare, &an_marked, &an_bare] {
            assert!(o.abort.is_none(), "{:?}", o.abort);
        }
        let twin = max_gap(&mj_marked, &mj_bare);
        let gap_marked = max_gap(&mj_marked, &an_marked);
        let gap_bare = max_gap(&mj_bare, &an_bare);
        println!(
            "{integrator}, 12 s paper scenario: MuJoCo marker vs marker-less {twin:.2e} m; MuJoCo vs analytic: with markers {gap_marked:.2e} m, without {gap_bare:.2e} m"
        );
        // Measured with RK4, Euler and implicit alike: the twins are bit for bit identical (0 m:
        // the added body sits where `ee` is, and zero-mass bodies add no arithmetic), and MuJoCo
        // vs the analytic plant is 1.1e-15 m (implicit 1.05e-15 m) with or without markers,
        // round-off through 12 000 closed-loop ticks. Formerly the marker-less model took mj_applyFT (1.5e-7 m
        // from its twin) and the analytic plant always RK4 (6e-4 m from MuJoCo under Euler).
        // The bar for both is 1e-9 m.
        assert!(twin <= 1e-9, "{twin}");
        assert!(gap_marked <= 1e-9, "{gap_marked}");
        assert!(gap_bare <= 1e-9, "{gap_bare}");
    }
}

fn print(r: &VerifyReport) {
    for c in &r.checks {
        println!(
            "{:<34} {:.3e} (tol {:.0e})",
            c.quantity, c.max_abs, c.tolerance
        );
    }
}

fn open_loop_gaps(r: &VerifyReport) -> Vec<(String, f64)> {
    r.checks
        .iter()
        .filter(|c| c.quantity.starts_with("open-loop"))
        .map(|c| (c.quantity.clone(), c.max_abs))
        .collect()
}

#[test]
fn verify_checks_the_integrator_the_model_selects() {
    let s = Scratch::new("verify");
    let text = planar3_text();
    let opts = VerifyOptions {
        states: 10,
        ..VerifyOptions::default()
    };
    // Euler; Euler with joint damping and armature (MuJoCo then treats the damping
    // implicitly); Euler without markers; implicit.
    let euler = text.replace(r#"integrator="RK4""#, r#"integrator="Euler""#);
    let damped = euler.replace(
        r#"damping="0" armature="0""#,
        r#"damping="2" armature="0.5""#,
    );
    let bare = planar3_without_markers().replace(r#"integrator="RK4""#, r#"integrator="Euler""#);
    let implicit = text.replace(r#"integrator="RK4""#, r#"integrator="implicit""#);
    for (name, xml, selected) in [
        ("euler.xml", &euler, "Euler"),
        ("euler_damped.xml", &damped, "Euler"),
        ("euler_bare.xml", &bare, "Euler"),
        ("implicit.xml", &implicit, "implicit"),
    ] {
        let p = s.write(name, xml);
        let r = verify(&p, &opts).unwrap();
        println!("{name}: checked {:?}", r.integrators_checked);
        print(&r);
        assert_eq!(r.integrator, selected);
        assert_eq!(r.integrators_checked, [selected, "RK4"]);
        for (q, gap) in open_loop_gaps(&r) {
            // Measured over verify's 2 s open loop (q / tip x) with the model-sized excitation:
            // Euler 6.7e-16 rad / 2.6e-15 m, Euler with damping 9.4e-16 / 1.3e-15,
            // Euler without markers as Euler, implicit 7.8e-16 / 1.7e-15, RK4 on each
            // 8.9e-16 / 3.9e-15 (2.2e-15 on the damped copy). What 1e-12 rules out, measured
            // (with the earlier fixed 20/k N m excitation) by changing the analytic step: explicit Euler (q advanced with the old q̇)
            // 4.4e-3 rad; Euler with explicit damping 1.2e-4 rad on the damped copy; implicit
            // without the Coriolis derivative (M + h·diag(b) only) 7.5e-4 rad.
            assert!(gap <= 1e-12, "{name}: {q} {gap}");
        }
        assert!(r.pass, "{name}");
        assert_eq!(
            r.tip_body_added.is_some(),
            name == "euler_bare.xml",
            "{name}"
        );
    }
}

#[test]
fn a_push_on_a_link_body_acts_at_every_stage_on_both_plants() {
    // scenarios/elbow-push.json: 30 N on the `elbow` marker (joint 2) for 2 s. MuJoCo applies
    // xfrc_applied at the marker at every RK4 stage; the analytic plant now does the same
    // (it used to hold Jᵀ(q_k) f over the step).
    let p = Path::new(ROOT).join("scenarios/elbow-push.json");
    let r = Scenario::from_file(&p).unwrap().resolve(&p, None).unwrap();
    let a = run(&r, PlantKind::Mujoco).unwrap();
    let b = run(&r, PlantKind::Analytic).unwrap();
    assert!(a.abort.is_none() && b.abort.is_none());
    let gap = max_gap(&a, &b);
    println!("elbow push, 14 s: MuJoCo vs analytic tip gap {gap:.2e} m");
    // Measured 1.1e-15 m (round-off). The required bar for the tip force, 1e-9 m, applies here.
    assert!(gap <= 1e-9, "{gap}");
}
