//! Studies: model mismatch (perturbations, swappable plants, the observer, sweeps), the
//! classification criteria, Monte-Carlo sampling, margins, the leaderboard, the robustness
//! benchmark, and a user's law (`examples/computed_torque/`) through the registry and every
//! study. Each study's numbers are held to the static theory they estimate or to another
//! study that must give the same answer.
//!
//! One test binary, one module per theme; `common` is what every test binary shares, the few
//! helpers below what only the studies share. `computed_torque` and `benchmark` register the
//! example law in the process-wide registry ([`registered`]); no module here enumerates the
//! registry, so that registration cannot change what another test checks (the modules that do,
//! `control::baselines` and `cli::cli_help`, live in other binaries). Run one module with
//! `cargo test --release --test studies -- margin::`.

#[path = "../common/mod.rs"]
mod common;

/// The example law of `examples/computed_torque/`, compiled into this binary as a user's crate
/// would compile it.
#[path = "../../examples/computed_torque/law.rs"]
#[allow(dead_code)]
mod law;

mod benchmark;
mod compare;
mod computed_torque;
mod criteria;
mod margin;
mod mismatch;
mod montecarlo;

/// paper.json with MuJoCo's Euler integrator, written to `dir/paper-euler.json`; the returned
/// scenario keeps the absolute model path, so it resolves against that file. The margin is a
/// static balance, which the integrator does not change: with the durations in `margin` Euler
/// and RK4 gave the same brackets to 1e-4 (payload margin of the paper's law at 2, 4, 6 and
/// 12 s, precision 1e-4), and Euler runs 3.3× faster.
fn euler_paper(dir: &std::path::Path) -> (std::path::PathBuf, cosim::scenario::Scenario) {
    let (mut s, _) = common::paper_json();
    s.integrator = Some(cosim::mj::Integrator::Euler);
    let p = common::write_scenario(dir, "paper-euler.json", &mut s);
    (p, s)
}

/// A sweep of `scenario` over `vary` (each `NAME=...` as `--vary` takes it) into `out`, on 2
/// threads, with the 1e-3 m steady-state tolerance, and nothing else set (no sampling,
/// criteria, shard, resume, controller or probe choice): the base the modules' requests
/// change with `..`.
fn sweep_request(
    scenario: std::path::PathBuf,
    vary: &[&str],
    out: std::path::PathBuf,
) -> cosim::study::sweep::SweepRequest {
    cosim::study::sweep::SweepRequest {
        scenario,
        vary: vary.iter().map(|v| v.parse().unwrap()).collect(),
        sampling: None,
        criteria: None,
        threads: Some(2),
        shard: None,
        out,
        resume: false,
        tolerance: Some(1e-3),
        controller: None,
        probes: None,
    }
}

/// Registers the example law `computed-torque` once per process: tests share the process, the
/// first one registers, the others find it there.
fn registered() {
    if cosim::control::laws::find("computed-torque").is_err() {
        let _ = cosim::control::register(law::law());
    }
}
