//! The documentation stays true: every shell command it shows still runs and still prints what
//! the page says it prints, and every link between its pages (and to an anchor in one) resolves.
//!
//! The pages are README.md, ARCHITECTURE.md, benchmarks/README.md and everything under docs/.
//! Each line of a ```sh block (continuations joined, a trailing `# comment` dropped) must have an
//! entry in [`PLANS`]: either the exit code it is run to, or the reason it is not run here (a
//! build or test command, a run of minutes that another test covers in a shorter form, a cluster
//! script). A command without an entry, or an entry no page shows any more, fails
//! `every_documented_command_has_a_plan`, so a page cannot gain a command nobody checks.
//!
//! `documented_commands_run_and_print_what_the_pages_show` runs each command with the real
//! `cosim` binary (or the `computed_torque` example's, which `cargo test` builds beside it) in a
//! fresh working directory whose `scenarios/`, `models/`, `benchmarks/` and `tests/` are links
//! to the repository's, so every relative path in the command means what it means from the
//! repository root and the outputs (`out/...`) land in the temporary directory. When a page
//! follows a command's ```sh block directly with a ```text block, that block is what the last
//! command of the sh block prints: each of its lines must appear in the command's output, in
//! order (a line ending in `...` or `…` as a prefix), so a number quoted on a page that the
//! program no longer prints fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::common::ROOT;

/// How a documented command is checked.
#[derive(Debug, Clone, Copy)]
enum Plan {
    /// Run it; it must exit with this code.
    Run(i32),
    /// Not run here, for this reason.
    Skip(&'static str),
}
use Plan::{Run, Skip};

const BUILD: &str = "the build or test command itself: CI runs it (.ci/run)";
const COMPARE: &str = "a leaderboard of minutes (1131 runs on paper.json): tests/compare.rs runs the same \
    study shorter through the library and asserts its margins against cosim margin and the theory";
const BENCHMARK: &str = "the whole suite (1350 units, about 5 minutes): tests/benchmark.rs runs `benchmark \
    check` on a subset of every category of both arms bit for bit, with shards, merges and resumes";
const SLURM: &str = "needs a Slurm cluster (the shard and merge commands themselves are tested by \
    tests/mismatch.rs and tests/montecarlo.rs)";
const TIMING: &str = "a timing run of about a minute, not a correctness check; the short form \
    `bench --steps 1000 --reps 3 --sweep-steps 100` runs here";

/// Every command the pages show, exactly as written (whitespace collapsed), and its plan.
/// The two steps of the Menagerie-style arm share a folder, and each command here runs in a
/// directory of its own.
const MENAGERIE: &str =
    "tests/spatial/menagerie.rs runs both steps in one directory and checks what they print";

const PLANS: &[(&str, Plan)] = &[
    // Set-up, build and tests.
    (
        "bash scripts/install-deps.sh && cargo run --release --bin cosim",
        Skip(BUILD),
    ),
    (
        "cargo test --release && bash scripts/test-python.sh",
        Skip(BUILD),
    ),
    ("cargo build --release", Skip(BUILD)),
    (
        "cargo bench --bench analytic --bench controller",
        Skip(BUILD),
    ),
    ("cargo test --release --test alloc", Skip(BUILD)),
    (
        "bash scripts/leak-check.sh",
        Skip(
            "installs valgrind and runs the binary under it for minutes; its output is quoted as measured",
        ),
    ),
    // The paper's scenarios.
    ("cargo run --release --bin cosim", Run(0)),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/force-levels.json",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/elbow-push.json",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/paper-literal.json",
        Run(1),
    ),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/wall.json",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/planar4-elbow-push.json",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --model models/planar3_payload.xml --out out/paper-payload",
        Run(0),
    ),
    // The laws.
    (
        "cargo run --release --bin cosim -- run --controller osc-impedance --out out/paper-osc",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --controller paper,osc-impedance,jt-impedance,pd-gravity --out out/controllers",
        Run(0),
    ),
    (
        "cargo run --release --example computed_torque -- run --controller computed-torque --out out/ct",
        Run(0),
    ),
    (
        "cargo run --release --example computed_torque -- compare --controllers computed-torque,paper,osc-impedance --samples 20",
        Skip(COMPARE),
    ),
    (
        "cargo run --release --example computed_torque -- sweep --vary controller=computed-torque,paper --vary payload=0:1:3 --out out/ct-sweep",
        Run(0),
    ),
    (
        "cargo run --release --example computed_torque -- margin --controller computed-torque --param payload --criterion steady-state",
        Run(0),
    ),
    (
        "cargo run --release --example computed_torque -- sweep --controller computed-torque --vary controller.kp=100:800:8 --out out/ct-kp",
        Run(0),
    ),
    // The models.
    (
        "cargo run --release --bin cosim -- verify --model models/planar3.xml",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- verify --model models/planar4.xml",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- verify --spatial --model models/panda7.xml --tip-site flange",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- inspect --spatial --model models/panda7.xml --tip-site flange --q 0,-0.785,0,-2.356,0,1.571,0.785 --qd 0.1,-0.2,0.3,0.1,0.2,-0.1,0.4",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- inspect --spatial --model tests/models/oblique6.xml --base-body pedestal --q 0.2,0.1,-0.3,0.4,0.2,-0.1 --qd 0,0,0,0,0,0 --strict",
        Run(2),
    ),
    (
        "cargo run --release --bin cosim -- bench --steps 1000 --reps 3 --sweep-steps 100",
        Run(0),
    ),
    ("cargo run --release --bin cosim -- bench", Skip(TIMING)),
    // Spatial scenarios.
    (
        "cosim run --scenario scenarios/panda7-paper.json --out out/panda7-paper",
        Run(0),
    ),
    (
        "cosim run --scenario scenarios/panda7-paper.json --controller osc-impedance --out out/panda7-osc",
        Run(0),
    ),
    (
        "cosim run --scenario scenarios/panda7-elbow-push.json",
        Run(0),
    ),
    ("cosim run --scenario scenarios/panda7-payload.json", Run(0)),
    ("cosim run --scenario scenarios/panda7-wall.json", Run(0)),
    (
        "python3 scripts/strip-meshes.py models/menagerie-style/franka_panda out/panda-nomesh",
        Skip(MENAGERIE),
    ),
    (
        "cosim run --scenario scenarios/menagerie-panda.json --model out/panda-nomesh/scene.xml",
        Skip(MENAGERIE),
    ),
    (
        "cosim run --scenario scenarios/panda7-paper.json --plant analytic",
        Run(0),
    ),
    (
        "cosim margin --scenario scenarios/panda7-payload.json --param payload --criterion steady-state --tolerance 0.05 --duration 4",
        Run(0),
    ),
    (
        "cosim sweep --scenario scenarios/panda7-payload.json --vary payload=0:2:5 --out out/panda7-sweep-payload",
        Run(0),
    ),
    (
        "cosim sweep --scenario scenarios/panda7-payload.json --samples 24 --seed 7 --dist payload=uniform:0:0.08 --out out/panda7-mc",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- run --scenario scenarios/panda7-paper.json",
        Run(0),
    ),
    // Studies.
    (
        "cargo run --release --bin cosim -- sweep --scenario scenarios/paper.json --vary payload=0:2:9 --vary friction=0:2:5 --out out/sweep-payload-friction",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- sweep --vary payload=0:1.5:3 --vary mass_scale=0.8:1.2:3 --vary delay=0,10,20,30 --out out/sweep-facets",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- sweep --vary controller=paper,jt-impedance --vary payload=0:1:2 --out out/sweep-controllers",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- sweep --samples 200 --seed 1 --dist mass_scale=lognormal:0:0.1 --dist com_shift_x=normal:0:0.02 --dist delay=uniform-int:0:30 --out out/mc",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- sweep --vary delay=0:25:6 --criteria scenarios/criteria-transient.json --out out/sweep-delay",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- margin --scenario scenarios/paper.json --param payload --criterion steady-state --tolerance 1e-3",
        Run(0),
    ),
    (
        "cargo run --release --bin cosim -- margin --scenario scenarios/paper.json --param payload --criterion steady-state --tolerance 1e-3 --controller jt-impedance",
        Run(0),
    ),
    ("cargo run --release --bin cosim -- compare", Skip(COMPARE)),
    // The benchmark.
    (
        "./target/release/cosim benchmark run benchmarks/v1 --out out/benchmark",
        Skip(BENCHMARK),
    ),
    (
        "./target/release/cosim benchmark check benchmarks/v1",
        Skip(BENCHMARK),
    ),
    (
        "cosim benchmark run benchmarks/v1 --out out/benchmark",
        Skip(BENCHMARK),
    ),
    ("cosim benchmark check benchmarks/v1", Skip(BENCHMARK)),
    (
        "cosim benchmark run benchmarks/v1 --threads 2 --out out/benchmark",
        Skip(BENCHMARK),
    ),
    (
        "cosim benchmark run benchmarks/v1 --shard 1/4 --out out/b1",
        Skip(BENCHMARK),
    ),
    (
        "cosim benchmark merge benchmarks/v1 out/b1 out/b2 out/b3 out/b4 --out out/merged",
        Skip("merges the four shards of the suite, each a quarter of it (see above)"),
    ),
    (
        "cosim benchmark run benchmarks/v1 --out out/benchmark --resume",
        Skip(BENCHMARK),
    ),
    (
        "cosim benchmark run benchmarks/v1 --only planar3/plant/payload",
        Run(0),
    ),
    (
        "cargo run --release --example computed_torque -- benchmark run benchmarks/v1 --controllers computed-torque --out out/mine",
        Skip(BENCHMARK),
    ),
    (
        "cosim benchmark merge benchmarks/v1 benchmarks/v1/results out/mine --out out/with-mine",
        Skip(
            "needs out/mine, the whole suite for a user's law (see above); tests/benchmark.rs merges a user's law into the table",
        ),
    ),
    // A cluster.
    (
        "./target/release/cosim sweep --scenario scenarios/paper.json --vary payload=0:2:9 --vary friction=0:2:5 --threads \"$SLURM_CPUS_PER_TASK\" --shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\" --out \"out/sweep/shard-$SLURM_ARRAY_TASK_ID\"",
        Skip(SLURM),
    ),
    ("sbatch sweep.sbatch", Skip(SLURM)),
    (
        "sbatch --dependency=afterok:<jobid> --wrap \"./target/release/cosim merge out/sweep/shard-* --out out/sweep/merged\"",
        Skip(SLURM),
    ),
];

/// One documented command: where it is shown and what the page says it prints.
#[derive(Debug, Clone)]
struct Shown {
    page: String,
    command: String,
    /// The ```text block after its sh block, when this is the block's last command.
    prints: Option<Vec<String>>,
}

/// The pages whose commands are checked.
fn pages() -> Vec<PathBuf> {
    let root = Path::new(ROOT);
    let mut pages = vec![
        root.join("README.md"),
        root.join("ARCHITECTURE.md"),
        root.join("benchmarks/README.md"),
    ];
    let mut dirs = vec![root.join("docs")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                pages.push(p);
            }
        }
    }
    pages.sort();
    pages
}

/// The commands of a page, in order.
fn commands_of(page: &Path) -> Vec<Shown> {
    let text = std::fs::read_to_string(page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
    let name = page
        .strip_prefix(ROOT)
        .unwrap_or(page)
        .display()
        .to_string();
    // Fenced blocks: (language, body lines).
    let mut blocks: Vec<(String, Vec<String>)> = Vec::new();
    let mut open: Option<(String, Vec<String>)> = None;
    for line in text.lines() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut open, fence) {
            (None, Some(lang)) => open = Some((lang.trim().to_owned(), Vec::new())),
            (Some(_), Some(_)) => blocks.extend(open.take()),
            (Some((_, body)), None) => body.push(line.to_owned()),
            (None, None) => {}
        }
    }
    let mut shown = Vec::new();
    for (i, (lang, body)) in blocks.iter().enumerate() {
        if lang != "sh" && lang != "bash" {
            continue;
        }
        let mut commands = Vec::new();
        let mut joined = String::new();
        for line in body {
            let (part, continued) = match line.trim_end().strip_suffix('\\') {
                Some(p) => (p, true),
                None => (line.as_str(), false),
            };
            joined.push_str(part);
            joined.push(' ');
            if continued {
                continue;
            }
            let command = strip_comment(&joined);
            joined.clear();
            if !command.is_empty() {
                commands.push(command);
            }
        }
        // The block's output, if the next fenced block on the page is one.
        let prints = blocks
            .get(i + 1)
            .filter(|(l, _)| l == "text")
            .map(|(_, b)| b.clone());
        let last = commands.len().saturating_sub(1);
        for (k, command) in commands.into_iter().enumerate() {
            shown.push(Shown {
                page: name.clone(),
                command,
                prints: if k == last { prints.clone() } else { None },
            });
        }
    }
    shown
}

/// The command without a trailing comment (`  # ...`), whitespace collapsed; a line that is
/// only a comment (`#!/bin/bash`, `#SBATCH`) is empty.
fn strip_comment(line: &str) -> String {
    let words: Vec<&str> = line.split_whitespace().collect();
    let end = words
        .iter()
        .position(|w| w.starts_with('#'))
        .unwrap_or(words.len());
    words[..end].join(" ")
}

fn all_shown() -> Vec<Shown> {
    pages().iter().flat_map(|p| commands_of(p)).collect()
}

fn plan_of(command: &str) -> Option<Plan> {
    PLANS.iter().find(|(c, _)| *c == command).map(|&(_, p)| p)
}

#[test]
fn every_documented_command_has_a_plan() {
    let shown = all_shown();
    assert!(
        shown.len() > 30,
        "found only {} commands: is the parser broken?",
        shown.len()
    );
    let missing: Vec<String> = shown
        .iter()
        .filter(|s| plan_of(&s.command).is_none())
        .map(|s| format!("{}: {}", s.page, s.command))
        .collect();
    assert!(
        missing.is_empty(),
        "commands shown in the docs without an entry in PLANS (add one: run it, or say why not):\n{}",
        missing.join("\n")
    );
    let documented: BTreeSet<&str> = shown.iter().map(|s| s.command.as_str()).collect();
    let stale: Vec<&str> = PLANS
        .iter()
        .map(|(c, _)| *c)
        .filter(|c| !documented.contains(c))
        .collect();
    assert!(
        stale.is_empty(),
        "entries in PLANS that no page shows any more (remove them):\n{}",
        stale.join("\n")
    );
}

/// The program and arguments of a command the test runs.
fn program(command: &str) -> (PathBuf, Vec<String>) {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_cosim"));
    // `cargo test` builds the examples beside the test binaries' `deps/` directory.
    let example = exe
        .parent()
        .expect("target dir")
        .join("examples/computed_torque");
    let prefixes = [
        ("cargo run --release --bin cosim --", &exe),
        ("cargo run --release --bin cosim", &exe),
        ("cargo run --release --example computed_torque --", &example),
        ("./target/release/cosim", &exe),
        ("cosim", &exe),
    ];
    for (prefix, exe) in prefixes {
        if let Some(rest) = command.strip_prefix(prefix)
            && (rest.is_empty() || rest.starts_with(' '))
        {
            assert!(
                !rest.contains(['"', '\'', '$', '*', '|', '>', '<', '&', ';']),
                "`{command}`: the runner splits on spaces only; give it a Skip plan or simplify it"
            );
            return (
                exe.clone(),
                rest.split_whitespace().map(str::to_owned).collect(),
            );
        }
    }
    panic!("`{command}` is planned to run but is no cosim command the test knows how to run");
}

/// A fresh working directory that sees the repository's inputs at their relative paths.
fn workdir(index: usize) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cosim-docs-{}-{index}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for input in ["scenarios", "models", "benchmarks", "tests"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(input), dir.join(input)).unwrap();
    }
    dir
}

/// Whether every line of `expected` appears in `output`, in order; a line ending in `...` or
/// `…` matches as a prefix. Returns the first line that does not.
fn missing_line<'a>(expected: &'a [String], output: &str) -> Option<&'a str> {
    let mut lines = output.lines().map(str::trim_end);
    for want in expected {
        let want_t = want.trim_end();
        if want_t.trim().is_empty() {
            continue;
        }
        let (body, prefix) = match want_t
            .strip_suffix("...")
            .or_else(|| want_t.strip_suffix('…'))
        {
            Some(b) => (b.trim_end(), true),
            None => (want_t, false),
        };
        let hit = lines.by_ref().any(|got| {
            if prefix {
                got.trim_start().starts_with(body.trim_start())
            } else {
                got.trim() == body.trim()
            }
        });
        if !hit {
            return Some(want_t);
        }
    }
    None
}

/// A command to run: its text, its exit code, and each page's quote of what it prints.
type ToRun = (String, i32, Vec<(String, Vec<String>)>);

#[test]
fn documented_commands_run_and_print_what_the_pages_show() {
    // Each distinct command once, with every output a page quotes for it.
    let mut runs: Vec<ToRun> = Vec::new();
    for s in all_shown() {
        let code = match plan_of(&s.command) {
            Some(Run(code)) => code,
            Some(Skip(why)) => {
                assert!(
                    !why.trim().is_empty(),
                    "`{}`: a skip needs its reason",
                    s.command
                );
                eprintln!("not run: `{}` ({}): {why}", s.command, s.page);
                continue;
            }
            None => continue,
        };
        let at = match runs.iter().position(|(c, _, _)| *c == s.command) {
            Some(i) => i,
            None => {
                runs.push((s.command.clone(), code, Vec::new()));
                runs.len() - 1
            }
        };
        if let Some(p) = s.prints {
            runs[at].2.push((s.page.clone(), p));
        }
    }
    let failures = Mutex::new(Vec::new());
    let next = AtomicUsize::new(0);
    // Two at a time: the sweeps use every core themselves.
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((command, code, prints)) = runs.get(i) else {
                        break;
                    };
                    let (exe, args) = program(command);
                    let dir = workdir(i);
                    let out = Command::new(&exe)
                        .args(&args)
                        .current_dir(&dir)
                        .output()
                        .unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
                    let text = format!(
                        "{}{}",
                        String::from_utf8_lossy(&out.stdout),
                        String::from_utf8_lossy(&out.stderr)
                    );
                    let mut bad = Vec::new();
                    if out.status.code() != Some(*code) {
                        bad.push(format!(
                            "exit {:?}, the plan says {code}",
                            out.status.code()
                        ));
                    }
                    for (page, expected) in prints {
                        if let Some(line) = missing_line(expected, &text) {
                            bad.push(format!("{page} shows a line it does not print: {line:?}"));
                        }
                    }
                    if bad.is_empty() {
                        let _ = std::fs::remove_dir_all(&dir);
                    } else {
                        let tail: String = text
                            .lines()
                            .rev()
                            .take(30)
                            .collect::<Vec<_>>()
                            .into_iter()
                            .rev()
                            .collect::<Vec<_>>()
                            .join("\n");
                        failures.lock().unwrap().push(format!(
                            "`{command}` (in {}): {}\n--- its output (last 30 lines):\n{tail}",
                            dir.display(),
                            bad.join("; ")
                        ));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// GitHub's anchor for a heading: lower case, spaces to `-`, punctuation other than `-` and `_`
/// dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// A page's text outside fenced blocks.
fn prose(text: &str) -> String {
    let mut fenced = false;
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn every_link_between_pages_resolves() {
    let mut bad = Vec::new();
    for page in pages() {
        let text = prose(&std::fs::read_to_string(&page).unwrap());
        let dir = page.parent().unwrap();
        // `](target)` of Markdown links and images.
        for piece in text.split("](").skip(1) {
            let Some(end) = piece.find(')') else { continue };
            let link = &piece[..end];
            if link.contains("://") || link.starts_with("mailto:") || link.contains(' ') {
                continue;
            }
            let (path, frag) = link.split_once('#').unwrap_or((link, ""));
            let target = if path.is_empty() {
                page.clone()
            } else {
                dir.join(path)
            };
            if !target.exists() {
                bad.push(format!("{}: {link}: no such file", page.display()));
                continue;
            }
            if !frag.is_empty() && target.extension().is_some_and(|x| x == "md") {
                let headings: BTreeSet<String> = prose(&std::fs::read_to_string(&target).unwrap())
                    .lines()
                    .filter(|l| l.starts_with('#'))
                    .map(|l| anchor(l.trim_start_matches('#')))
                    .collect();
                if !headings.contains(frag) {
                    bad.push(format!(
                        "{}: {link}: no heading with that anchor in {}",
                        page.display(),
                        target.display()
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "broken links:\n{}", bad.join("\n"));
}
