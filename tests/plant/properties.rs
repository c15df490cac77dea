//! Randomised robustness (proptest): random parameter sets and states through the analytic
//! model and the controller, random invalid parameters through validation, and random
//! mutations of `scenarios/paper.json` through the scenario parser and resolver.
//!
//! - valid parameters → every dynamics term finite, M symmetric positive definite, and
//!   Ṁ = C + Cᵀ (the Christoffel property the passivity arguments need);
//! - one invalid field → `validate` names that field and says what was expected;
//! - over-damped targets and positive gains on random states → finite torques or a clear
//!   singularity error, never a non-finite one;
//! - mutated scenario JSON → `Scenario::from_json` + `resolve` never panic, and every error is a
//!   non-empty message naming the file.
//!
//! Case counts are set so the whole file runs in a few seconds in release.

use std::f64::consts::PI;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use nalgebra::{Cholesky, Matrix2, Vector2};
use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::{Value, json};

use cosim::control::{
    ControlError, ControllerConfig, Discretisation, Gain, ImpedanceController, ImpedanceTarget,
    SingularityPolicy,
};
use cosim::model::{ChainParams, LinkParams, MatN, PlanarChain, VecN};
use cosim::scenario::Scenario;

// ---------------------------------------------------------------------------------------------
// Strategies.

prop_compose! {
    /// A physically sane link: positive mass and inertia, 0.1-3 m long in any direction, COM
    /// anywhere near the link, any angle offset, non-negative armature and damping.
    fn link()(
        mass in 0.1f64..50.0,
        inertia in 1e-3f64..100.0,
        length in 0.1f64..3.0,
        direction in -PI..PI,
        com in prop::array::uniform2(-2.0f64..2.0),
        offset in -PI..PI,
        armature in 0.0f64..1.0,
        damping in 0.0f64..10.0,
    ) -> LinkParams {
        LinkParams {
            mass,
            inertia,
            com,
            next: [length * direction.cos(), length * direction.sin()],
            offset,
            armature,
            damping,
        }
    }
}

prop_compose! {
    fn chain(n: usize)(
        gravity in prop::array::uniform2(-20.0f64..20.0),
        base in prop::array::uniform2(-1.0f64..1.0),
        links in prop::collection::vec(link(), n),
    ) -> ChainParams {
        ChainParams { gravity, base, links }
    }
}

fn state(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-PI..PI, n),
        prop::collection::vec(-3.0f64..3.0, n),
    )
}

// ---------------------------------------------------------------------------------------------
// The analytic model on valid parameters.

fn check_dynamics<const N: usize>(
    p: &ChainParams,
    q: &[f64],
    qd: &[f64],
) -> Result<(), TestCaseError> {
    let chain = PlanarChain::<N>::new(p).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let q = VecN::<N>::from_column_slice(q);
    let qd = VecN::<N>::from_column_slice(qd);
    let d = chain.dynamics(&q, &qd);
    let finite = |name: &str, v: &[f64]| {
        prop_assert!(v.iter().all(|x| x.is_finite()), "{name} not finite: {v:?}");
        Ok(())
    };
    finite("M", d.mass_matrix.as_slice())?;
    finite("C", d.coriolis.as_slice())?;
    finite("g", d.gravity.as_slice())?;
    finite("x", d.kin.x.as_slice())?;
    finite("J", d.kin.jacobian.as_slice())?;
    finite("J̇", d.kin.jacobian_dot.as_slice())?;
    let m = d.mass_matrix;
    prop_assert_eq!(m, m.transpose(), "M is built symmetric");
    prop_assert!(Cholesky::new(m).is_some(), "M not positive definite: {}", m);
    // Ṁ = C + Cᵀ with Ṁ by a central difference along q̇. Error of the difference: round-off
    // ~ ε·|M|/h ≈ 2e-10·|M| and truncation ~ h²·|M|·|q̇|³ ≈ 3e-11·|M| (h = 1e-6, |q̇| ≤ 3,
    // M's entries are trigonometric in q). A wrong C is off by O(|M|·|q̇|), so 1e-6·|M|·(1+|q̇|)
    // separates the two by four orders of magnitude either way.
    let h = 1e-6;
    let m_dot: MatN<N> =
        (chain.mass_matrix(&(q + qd * h)) - chain.mass_matrix(&(q - qd * h))) / (2.0 * h);
    let scale = m.amax() * (1.0 + qd.amax());
    let gap = (m_dot - d.coriolis - d.coriolis.transpose()).amax();
    prop_assert!(
        gap <= 1e-6 * scale,
        "Ṁ − C − Cᵀ = {gap:e} (scale {scale:e})"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn three_link_dynamics_are_finite_and_m_is_spd(p in chain(3), (q, qd) in state(3)) {
        check_dynamics::<3>(&p, &q, &qd)?;
    }

    #[test]
    fn four_link_dynamics_are_finite_and_m_is_spd(p in chain(4), (q, qd) in state(4)) {
        check_dynamics::<4>(&p, &q, &qd)?;
    }
}

// ---------------------------------------------------------------------------------------------
// Invalid parameters.

/// Values no field accepts (NaN, ±∞), and values a positive field rejects.
fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

fn not_positive() -> impl Strategy<Value = f64> {
    prop_oneof![non_finite(), Just(0.0), Just(-0.0), -1e6f64..-1e-300]
}

fn negative() -> impl Strategy<Value = f64> {
    prop_oneof![non_finite(), -1e6f64..-1e-300]
}

/// One corruption: which field, the value shown in the message, and how to apply it.
#[derive(Debug, Clone)]
enum Corruption {
    Scalar(&'static str, f64),
    Point(&'static str, usize, f64),
    ZeroNext,
    Gravity(usize, f64),
    Base(usize, f64),
}

fn corruption() -> impl Strategy<Value = Corruption> {
    prop_oneof![
        not_positive().prop_map(|v| Corruption::Scalar("mass", v)),
        not_positive().prop_map(|v| Corruption::Scalar("inertia", v)),
        negative().prop_map(|v| Corruption::Scalar("armature", v)),
        negative().prop_map(|v| Corruption::Scalar("damping", v)),
        non_finite().prop_map(|v| Corruption::Scalar("offset", v)),
        (0..2usize, non_finite()).prop_map(|(i, v)| Corruption::Point("com", i, v)),
        (0..2usize, non_finite()).prop_map(|(i, v)| Corruption::Point("next", i, v)),
        Just(Corruption::ZeroNext),
        (0..2usize, non_finite()).prop_map(|(i, v)| Corruption::Gravity(i, v)),
        (0..2usize, non_finite()).prop_map(|(i, v)| Corruption::Base(i, v)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn one_invalid_field_is_named_by_validate(
        mut p in chain(3),
        link in 0..3usize,
        c in corruption(),
    ) {
        let expected = match &c {
            Corruption::Scalar(name, v) => {
                let l = &mut p.links[link];
                match *name {
                    "mass" => l.mass = *v,
                    "inertia" => l.inertia = *v,
                    "armature" => l.armature = *v,
                    "damping" => l.damping = *v,
                    _ => l.offset = *v,
                }
                format!("links[{link}].{name} = {v}: expected a finite ")
            }
            Corruption::Point(name, i, v) => {
                let pt = if *name == "com" { &mut p.links[link].com } else { &mut p.links[link].next };
                pt[*i] = *v;
                format!("links[{link}].{name} = [{}, {}]: expected a finite point", pt[0], pt[1])
            }
            Corruption::ZeroNext => {
                p.links[link].next = [0.0, 0.0];
                format!("links[{link}].next = [0, 0]: expected the next joint")
            }
            Corruption::Gravity(i, v) => {
                p.gravity[*i] = *v;
                format!("gravity = [{}, {}]: expected a finite vector", p.gravity[0], p.gravity[1])
            }
            Corruption::Base(i, v) => {
                p.base[*i] = *v;
                format!("base = [{}, {}]: expected a finite position", p.base[0], p.base[1])
            }
        };
        let msg = p.validate().expect_err("corrupted").to_string();
        prop_assert!(msg.contains(&expected), "{msg:?} lacks {expected:?}");
        // The chain constructor validates the same way, and the JSON path names the file too.
        let e = PlanarChain::<3>::new(&p).expect_err("corrupted").to_string();
        prop_assert_eq!(&e, &msg);
        if let Ok(text) = serde_json::to_string(&p) {
            // NaN and ±∞ serialise as null (a parse error naming the field); the rest as
            // numbers (a validation error naming it).
            let e = ChainParams::from_json_str(&text, "arm.json").expect_err("corrupted");
            let e = e.to_string();
            prop_assert!(e.starts_with("arm.json: "), "{e}");
        }
    }

    #[test]
    fn fewer_than_two_links_are_rejected(p in chain(1)) {
        let msg = p.validate().expect_err("one link").to_string();
        prop_assert!(msg.contains("links: expected at least 2 links, got 1"), "{msg}");
    }
}

// ---------------------------------------------------------------------------------------------
// The controller on random configurations and states.

prop_compose! {
    /// Over-damped (or critically damped within 1 %) targets, positive gains, x0 inside the
    /// reach, and either singularity policy.
    fn controller_config(n: usize, reach: f64)(
        md in prop::array::uniform2(0.01f64..10.0),
        gd in prop::array::uniform2(1.0f64..1e4),
        overdamping in prop::array::uniform2(1.01f64..10.0),
        kp in prop::array::uniform2(1.0f64..1e4),
        kv in prop::collection::vec(1.0f64..1e4, n - 2),
        kq in prop::collection::vec(0.0f64..1e3, n),
        radius in 0.05f64..0.9,
        angle in -PI..PI,
        damp in prop::option::of(0.01f64..0.5),
        step_average in any::<bool>(),
    ) -> ControllerConfig {
        let cd = [0, 1].map(|i| 2.0 * (gd[i] * md[i]).sqrt() * overdamping[i]);
        ControllerConfig {
            target: ImpedanceTarget::diagonal(md, cd, gd),
            kp_ctrl: Gain::diagonal(&kp),
            kv: Gain::diagonal(&kv),
            kq: Gain::diagonal(&kq),
            x0: [radius * reach * angle.cos(), radius * reach * angle.sin()],
            posture: None,
            singularity: damp.map_or_else(SingularityPolicy::default, |lambda| {
                SingularityPolicy::Damp { lambda }
            }),
            discretisation: if step_average {
                Discretisation::StepAverage
            } else {
                Discretisation::Sampled
            },
        }
    }
}

fn is_singular(e: &ControlError) -> bool {
    matches!(e, ControlError::Singular { .. })
}

#[allow(clippy::too_many_arguments)]
fn check_controller<const N: usize, const R: usize>(
    p: &ChainParams,
    cfg: ControllerConfig,
    q: &[f64],
    qd: &[f64],
    q2: &[f64],
    qd2: &[f64],
    f: [f64; 2],
    dt: f64,
) -> Result<(), TestCaseError> {
    let chain = PlanarChain::<N>::new(p).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let q = VecN::<N>::from_column_slice(q);
    let qd = VecN::<N>::from_column_slice(qd);
    let mut ctrl = match ImpedanceController::<N, R>::new(chain, cfg, &q, &qd) {
        Ok(c) => c,
        // The Stop policy refuses a (near-)singular start: a clear error, the expected outcome.
        Err(e) if is_singular(&e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains("singular") || msg.contains("degenerate"),
                "{msg}"
            );
            return Ok(());
        }
        Err(e) => return Err(TestCaseError::fail(format!("new: {e}"))),
    };
    let f = Vector2::from(f);
    let tau_e = -chain_tip_jacobian::<N>(p, &q).transpose() * f;
    // Two ticks: at the initial state, then at a second random state (the filter has moved).
    for (q, qd) in [
        (q, qd),
        (
            VecN::<N>::from_column_slice(q2),
            VecN::<N>::from_column_slice(qd2),
        ),
    ] {
        match ctrl.tick(&q, &qd, &f, &tau_e, dt) {
            Ok(out) => {
                for (name, v) in [
                    ("τ", out.tau.as_slice()),
                    ("τx", out.tau_x.as_slice()),
                    ("τn", out.tau_n.as_slice()),
                    ("z", out.z.as_slice()),
                    ("ξ", out.xi.as_slice()),
                ] {
                    prop_assert!(v.iter().all(|x| x.is_finite()), "{name} = {v:?}");
                }
                prop_assert!(out.condition.is_finite() && out.condition >= 1.0 - 1e-9);
            }
            Err(e) if is_singular(&e) => {}
            Err(e) => return Err(TestCaseError::fail(format!("tick: {e}"))),
        }
    }
    Ok(())
}

fn chain_tip_jacobian<const N: usize>(
    p: &ChainParams,
    q: &VecN<N>,
) -> nalgebra::SMatrix<f64, 2, N> {
    PlanarChain::<N>::new(p).expect("valid").jacobian(q)
}

fn reach(p: &ChainParams) -> f64 {
    p.links.iter().map(|l| Vector2::from(l.next).norm()).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn controller_on_three_links_gives_finite_torques_or_a_singularity(
        (p, cfg) in chain(3).prop_flat_map(|p| {
            let r = reach(&p);
            (Just(p), controller_config(3, r))
        }),
        (q, qd) in state(3),
        (q2, qd2) in state(3),
        f in prop::array::uniform2(-100.0f64..100.0),
        dt in 1e-4f64..1e-2,
    ) {
        // x0 is relative to the base.
        let mut cfg = cfg;
        cfg.x0 = [cfg.x0[0] + p.base[0], cfg.x0[1] + p.base[1]];
        check_controller::<3, 1>(&p, cfg, &q, &qd, &q2, &qd2, f, dt)?;
    }

    #[test]
    fn controller_on_four_links_gives_finite_torques_or_a_singularity(
        (p, cfg) in chain(4).prop_flat_map(|p| {
            let r = reach(&p);
            (Just(p), controller_config(4, r))
        }),
        (q, qd) in state(4),
        (q2, qd2) in state(4),
        f in prop::array::uniform2(-100.0f64..100.0),
        dt in 1e-4f64..1e-2,
    ) {
        let mut cfg = cfg;
        cfg.x0 = [cfg.x0[0] + p.base[0], cfg.x0[1] + p.base[1]];
        check_controller::<4, 2>(&p, cfg, &q, &qd, &q2, &qd2, f, dt)?;
    }

    #[test]
    fn under_damped_targets_are_refused_at_parse_time(
        md in 0.01f64..10.0,
        gd in 1.0f64..1e4,
        underdamping in 0.01f64..0.99,
    ) {
        let cd = 2.0 * (gd * md).sqrt() * underdamping;
        let text = json!({"md": md, "cd": cd, "gd": gd}).to_string();
        let e = serde_json::from_str::<ImpedanceTarget>(&text).expect_err("under-damped");
        prop_assert!(e.to_string().contains("under-damped"), "{e}");
        // The same numbers as a full matrix pass the symmetric checks and fail the same way.
        let m = |v: f64| Matrix2::identity() * v;
        prop_assert!(ImpedanceTarget::new(m(md), m(cd), m(gd)).factorise().is_err());
    }
}

// ---------------------------------------------------------------------------------------------
// Mutations of scenarios/paper.json.

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.json");

#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every path to a value in `v` (the root is the empty path).
fn paths(v: &Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                prefix.push(Seg::Key(k.clone()));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(Seg::Index(i));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match s {
            Seg::Key(k) => cur.get_mut(k.as_str())?,
            Seg::Index(i) => cur.get_mut(*i)?,
        };
    }
    Some(cur)
}

/// A stand-in replaced by a raw token in the text (JSON has no NaN, so serde_json cannot hold
/// one in a `Value`).
const RAW: &str = "__raw_token__";

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        prop_oneof![
            Just(0.0),
            Just(-1.0),
            Just(-0.001),
            Just(1e308),
            Just(-1e308),
            Just(5e-324),
            Just(1e15),
            Just(1e300),
            -1e3f64..1e3,
        ]
        .prop_map(|x| json!(x)),
        prop_oneof![Just(json!(u64::MAX)), Just(json!(i64::MIN)), Just(json!(3))],
        prop_oneof![
            Just("NaN"),
            Just("Infinity"),
            Just("-inf"),
            Just(""),
            Just("tip"),
            Just("from-mjcf"),
            Just("table1"),
            Just("damp"),
            Just("../models/planar3.xml"),
        ]
        .prop_map(|s| json!(s)),
        "[a-z_]{0,8}".prop_map(Value::String),
        Just(json!(RAW)),
    ]
}

fn any_value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{1,8}", inner, 0..3)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(Index),
    Replace(Index, Value),
    InsertUnknown(Index, String, Value),
    Scale(Index, f64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<Index>().prop_map(Mutation::Delete),
        (any::<Index>(), any_value()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        (any::<Index>(), "[a-z]{1,6}", any_value()).prop_map(|(i, k, v)| Mutation::InsertUnknown(
            i,
            format!("zz_{k}"),
            v
        )),
        (
            any::<Index>(),
            prop_oneof![
                Just(-1.0),
                Just(0.0),
                Just(1e-12),
                Just(1e12),
                Just(1e300),
                -10.0f64..10.0
            ]
        )
            .prop_map(|(i, k)| Mutation::Scale(i, k)),
    ]
}

fn apply(v: &mut Value, m: &Mutation) {
    let mut all = Vec::new();
    paths(v, &mut Vec::new(), &mut all);
    match m {
        Mutation::Delete(i) => {
            let p = i.get(&all).clone();
            if let Some((last, parent)) = p.split_last()
                && let Some(parent) = at(v, parent)
            {
                match (parent, last) {
                    (Value::Object(o), Seg::Key(k)) => {
                        o.remove(k);
                    }
                    (Value::Array(a), Seg::Index(i)) if *i < a.len() => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
        }
        Mutation::Replace(i, new) => {
            let p = i.get(&all).clone();
            if let Some(t) = at(v, &p) {
                *t = new.clone();
            }
        }
        Mutation::InsertUnknown(i, key, new) => {
            let p = i.get(&all).clone();
            if let Some(Value::Object(o)) = at(v, &p) {
                o.insert(key.clone(), new.clone());
            }
        }
        Mutation::Scale(i, k) => {
            let p = i.get(&all).clone();
            if let Some(t) = at(v, &p)
                && let Some(x) = t.as_f64()
            {
                *t = json!(x * k);
            }
        }
    }
}

/// Text-level damage: truncation or one character replaced.
#[derive(Debug, Clone)]
enum TextDamage {
    None,
    Truncate(Index),
    Replace(Index, char),
}

fn text_damage() -> impl Strategy<Value = TextDamage> {
    prop_oneof![
        6 => Just(TextDamage::None),
        1 => any::<Index>().prop_map(TextDamage::Truncate),
        1 => (any::<Index>(), prop::sample::select(vec!['{', '}', '[', ']', ',', ':', '"', '0', '-', 'e', '.', ' ', 'N', '\u{e9}']))
            .prop_map(|(i, c)| TextDamage::Replace(i, c)),
    ]
}

fn damage(text: &str, d: &TextDamage) -> String {
    let chars: Vec<char> = text.chars().collect();
    match d {
        TextDamage::None => text.to_string(),
        TextDamage::Truncate(i) => chars[..i.index(chars.len())].iter().collect(),
        TextDamage::Replace(i, c) => {
            let mut chars = chars;
            let k = i.index(chars.len());
            chars[k] = *c;
            chars.into_iter().collect()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn mutated_scenarios_never_panic_and_errors_name_the_file(
        mutations in prop::collection::vec(mutation(), 1..4),
        raw in prop::sample::select(vec!["NaN", "Infinity", "-Infinity", "nan", "1e999", "-1e999", "0x10", "+1", ".5", "01"]),
        d in text_damage(),
    ) {
        let base = crate::common::read_json(PAPER);
        let mut v = base;
        for m in &mutations {
            apply(&mut v, m);
        }
        let text = serde_json::to_string_pretty(&v).unwrap().replace(&format!("\"{RAW}\""), raw);
        let text = damage(&text, &d);
        let path = Path::new(PAPER);
        let result = catch_unwind(AssertUnwindSafe(|| {
            Scenario::from_json(&text, path)
                .and_then(|s| s.resolve(path, None))
                .map(|_| ())
                .map_err(|e| e.to_string())
        }));
        let result = match result {
            Ok(r) => r,
            Err(_) => return Err(TestCaseError::fail(format!("panicked on:\n{text}"))),
        };
        if let Err(msg) = result {
            prop_assert!(msg.contains("paper.json"), "{msg}");
            let rest = msg.split_once("paper.json: ").map_or("", |(_, r)| r);
            prop_assert!(rest.trim().len() > 5, "no explanation: {msg:?}");
            prop_assert!(!msg.contains('\n'), "one line: {msg:?}");
        }
    }
}
