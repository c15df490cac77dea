//! Hostile outputs: inputs that turn a study's outputs against the user. Pages that would run
//! or load what a path says, writes through planted links and into FIFOs, reads of devices,
//! argument bytes that are not UTF-8, outputs that would replace an input, a user's file or
//! another study's files, and smaller ones (a lock whose pid was reused, a 5000-character
//! variant label, the Reproduce line). Every case runs the real `cosim` binary in its own
//! temporary directory (`common::Case`); the scenarios are 0.05 s long without the analysis runs, so each case takes well
//! under a few seconds.

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::common::{self, Case, ROOT, quick};
use serde_json::json;

/// Writes the quick scenario to `path` (any bytes), creating its folder.
fn scenario_at(path: &Path) {
    let mut v = common::read_json(common::root().join("scenarios/paper.json"));
    v["plant"]["model"] = json!(format!("{ROOT}/models/planar3.xml"));
    v["duration"] = json!(0.05);
    quick(&mut v);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, v.to_string()).unwrap();
}

/// `cosim ARGS` in the case directory, stopped after 120 s (a hang is a failure, not a stuck
/// suite).
fn cosim(c: &Case, args: &[&OsStr]) -> Output {
    let mut child = common::cosim_command(args)
        .current_dir(&c.dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("cosim starts");
    // 120 s: far beyond any case here (each takes under 2 s); COSIM_HANG_S shortens it when
    // checking an older binary, where the FIFO cases hang.
    let limit = std::env::var("COSIM_HANG_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(120);
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if t0.elapsed() > Duration::from_secs(limit) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("cosim {args:?} hung (killed after {limit} s)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn s(p: &Path) -> &OsStr {
    p.as_os_str()
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stderr:\n{}\n--- stdout:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    )
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", text(o));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

/// Refused before anything was simulated: exit 2, `error:` and each needle, no panic.
fn refused(o: &Output, needles: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    assert!(e.starts_with("error: "), "{}", text(o));
    assert!(!e.contains("panicked"), "{}", text(o));
    for n in needles {
        assert!(e.contains(n), "stderr lacks {n:?}\n{}", text(o));
    }
}

// =============================================================================================
// Class 1: no page runs or loads what an input says. The scenario's folder is a Markdown image
// pointing at a loopback port, its file name a code span that closes, a link to
// `javascript:`, an autolink, a newline with a fence and an HTML tag, and a bidi override.

/// The scenario path of the corpus, relative to the case directory as typed.
const HOSTILE_DIR: &str = "![i](http://127.0.0.1:9/x.png)";
const HOSTILE_FILE: &str = "x`[click](javascript:alert(1))`<javascript:alert(2)>\n```\n<img src=x onerror=alert(3)>\u{202E}nosj.json";

fn hostile_scenario(c: &Case) -> PathBuf {
    let rel = PathBuf::from(HOSTILE_DIR).join(HOSTILE_FILE);
    scenario_at(&c.dir.join(&rel));
    rel
}

/// A tag of the page: its name (lower case) and attributes (lower-case names, raw values).
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
}

/// The start tags of `html`, by HTML's tokenizer rules for what this check needs: comments and
/// doctypes skipped, the raw text of `<script>` and `<style>` skipped to their end tag,
/// attribute values quoted with `"` or `'` or bare. (A hand tokenizer rather than an HTML5
/// parser crate: the pages are written by cosim, every `<` of text is `&lt;`, so a tag found
/// here is a tag a browser builds.)
fn tags(html: &str) -> Vec<Tag> {
    let b = html.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = html[i..].find('<') {
        i += k + 1;
        if html[i..].starts_with("!--") {
            i += html[i..].find("-->").map_or(html.len() - i, |e| e + 3);
            continue;
        }
        if i >= b.len() || !b[i].is_ascii_alphabetic() {
            continue;
        }
        let start = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'-') {
            i += 1;
        }
        let name = html[start..i].to_ascii_lowercase();
        let mut attrs = Vec::new();
        loop {
            while i < b.len() && (b[i].is_ascii_whitespace() || b[i] == b'/') {
                i += 1;
            }
            if i >= b.len() || b[i] == b'>' {
                i += 1;
                break;
            }
            let a0 = i;
            while i < b.len() && !b[i].is_ascii_whitespace() && !b"=>/".contains(&b[i]) {
                i += 1;
            }
            let an = html[a0..i].to_ascii_lowercase();
            let mut value = String::new();
            if i < b.len() && b[i] == b'=' {
                i += 1;
                if i < b.len() && (b[i] == b'"' || b[i] == b'\'') {
                    let q = b[i] as char;
                    let end = html[i + 1..].find(q).map_or(html.len(), |e| i + 1 + e);
                    value = html[i + 1..end].to_string();
                    i = (end + 1).min(html.len());
                } else {
                    let v0 = i;
                    while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b'>' {
                        i += 1;
                    }
                    value = html[v0..i].to_string();
                }
            }
            attrs.push((an, value));
        }
        if name == "script" || name == "style" {
            let close = format!("</{name}");
            i += html[i..].to_ascii_lowercase().find(&close).unwrap_or(0);
        }
        out.push(Tag { name, attrs });
    }
    out
}

/// Asserts that `html` can neither run nor load anything an input put there: no `javascript:`
/// URL, no element that loads from outside the file (img only with a `data:` source, no
/// iframe/object/embed/link/base/media/form, our one inline script and style only), links only
/// to files beside the page, no event handler, and no raw bidi override.
fn assert_inert(html: &str, what: &str) {
    let all = tags(html);
    assert!(all.iter().any(|t| t.name == "body"), "{what}: no <body>");
    for t in &all {
        let ctx = || format!("{what}: <{} {:?}>", t.name, t.attrs);
        assert!(
            !matches!(
                t.name.as_str(),
                "iframe"
                    | "frame"
                    | "object"
                    | "embed"
                    | "link"
                    | "base"
                    | "video"
                    | "audio"
                    | "source"
                    | "track"
                    | "form"
                    | "svg"
                    | "math"
            ),
            "{}",
            ctx()
        );
        for (n, v) in &t.attrs {
            let v = v.to_ascii_lowercase();
            assert!(!v.contains("javascript:"), "{}", ctx());
            assert!(!n.starts_with("on"), "{}", ctx());
            match n.as_str() {
                "src" | "srcset" | "poster" | "data" | "action" | "formaction" => {
                    assert!(t.name == "img" && v.starts_with("data:image/"), "{}", ctx());
                }
                "href" => assert!(
                    !v.contains(':') && !v.starts_with("//") && !v.contains('/'),
                    "{}",
                    ctx()
                ),
                "style" => assert!(!v.contains("url("), "{}", ctx()),
                "http-equiv" => panic!("{}", ctx()),
                _ => {}
            }
        }
        if t.name == "script" {
            assert!(t.attrs.is_empty(), "{}", ctx());
        }
    }
    assert!(
        all.iter().filter(|t| t.name == "script").count() <= 1,
        "{what}: more than the page's own script"
    );
    assert!(!html.contains('\u{202E}'), "{what}: a raw U+202E");
    // The tag in the file name stayed text.
    assert!(!html.to_ascii_lowercase().contains("<img src=x"), "{what}");
}

fn page(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("report.html")).expect("report.html")
}

#[test]
fn run_page_of_a_hostile_scenario_path_is_inert() {
    let c = Case::new("o_page_run");
    let sc = hostile_scenario(&c);
    let o = cosim(
        &c,
        &[
            s(Path::new("run")),
            s(Path::new("--scenario")),
            s(&sc),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    ok(&o);
    assert_inert(&page(&c.dir.join("out")), "run page");
}

#[test]
fn sweep_page_of_a_hostile_scenario_path_is_inert() {
    let c = Case::new("o_page_sweep");
    let sc = hostile_scenario(&c);
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            s(&sc),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    ok(&o);
    let html = page(&c.dir.join("out"));
    assert_inert(&html, "sweep page");
    // The path is shown, as code, with the override as an escape.
    assert!(html.contains("\\u{202E}nosj.json"), "{html}");
    let md = std::fs::read_to_string(c.dir.join("out/report.md")).unwrap();
    assert!(
        !md.contains('\u{202E}')
            && md.contains("Scenario ````![i](http://127.0.0.1:9/x.png)/x`[click]"),
        "{md}"
    );
}

#[test]
fn monte_carlo_page_of_a_hostile_scenario_path_is_inert() {
    let c = Case::new("o_page_mc");
    let sc = hostile_scenario(&c);
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            s(&sc),
            "--samples".as_ref(),
            "2".as_ref(),
            "--dist".as_ref(),
            "payload=uniform:0:1".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    ok(&o);
    assert_inert(&page(&c.dir.join("out")), "Monte-Carlo page");
}

#[test]
fn merge_page_of_hostile_shards_is_inert() {
    let c = Case::new("o_page_merge");
    let sc = hostile_scenario(&c);
    for k in ["1/2", "2/2"] {
        let out = format!("shard{}", &k[..1]);
        let o = cosim(
            &c,
            &[
                "sweep".as_ref(),
                "--scenario".as_ref(),
                s(&sc),
                "--vary".as_ref(),
                "payload=0:1:2".as_ref(),
                "--shard".as_ref(),
                k.as_ref(),
                "--out".as_ref(),
                out.as_ref(),
            ],
        );
        ok(&o);
    }
    let o = cosim(
        &c,
        &[
            "merge".as_ref(),
            "shard1".as_ref(),
            "shard2".as_ref(),
            "--out".as_ref(),
            "merged".as_ref(),
        ],
    );
    ok(&o);
    assert_inert(&page(&c.dir.join("merged")), "merge page");
}

#[test]
fn compare_page_of_a_hostile_scenario_path_is_inert() {
    let c = Case::new("o_page_compare");
    let sc = hostile_scenario(&c);
    let o = cosim(
        &c,
        &[
            "compare".as_ref(),
            "--scenario".as_ref(),
            s(&sc),
            "--controllers".as_ref(),
            "paper".as_ref(),
            "--params".as_ref(),
            "payload".as_ref(),
            "--samples".as_ref(),
            "2".as_ref(),
            "--precision".as_ref(),
            "0.5".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    ok(&o);
    assert_inert(&page(&c.dir.join("out")), "compare page");
}

#[test]
fn margin_page_of_a_hostile_scenario_path_is_inert() {
    let c = Case::new("o_page_margin");
    let sc = hostile_scenario(&c);
    let o = cosim(
        &c,
        &[
            "margin".as_ref(),
            "--scenario".as_ref(),
            s(&sc),
            "--param".as_ref(),
            "payload".as_ref(),
            "--range".as_ref(),
            "0:1".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    ok(&o);
    let html = page(&c.dir.join("out"));
    assert_inert(&html, "margin page");
    // The fence held: the whole report is one code block.
    assert_eq!(html.matches("<pre><code").count(), 1, "{html}");
}

// =============================================================================================
// Class 2: no write through a planted link, no FIFO waited on, no device read, no truncated
// figure under its final name.

/// Links at every temporary and probe name cosim used before (fixed names beside the file):
/// the victim outside `out` stays as it was.
#[test]
fn links_planted_at_temporary_names_are_not_written_through() {
    let c = Case::new("o_link_tmp");
    let sc = c.scenario("s.json", quick);
    let victim = c.dir.join("victim");
    std::fs::write(&victim, "keep").unwrap();
    let out = c.dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for name in [
        "report.html.partial",
        "summary.json.partial",
        "timeseries.csv.partial",
        ".errors.png.partial.png",
        ".cosim-write-probe",
        "sweep.csv.partial",
        "report.md.partial",
        "sweep-meta.json.partial",
    ] {
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
    }
    ok(&cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            s(&out),
            "--no-animation".as_ref(),
        ],
    ));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    let sweep_out = c.dir.join("sweep");
    std::fs::create_dir_all(&sweep_out).unwrap();
    for name in [
        "sweep.csv.partial",
        "report.md.partial",
        "sweep-meta.json.partial",
        "report.html.partial",
        ".cosim-write-probe",
    ] {
        std::os::unix::fs::symlink(&victim, sweep_out.join(name)).unwrap();
    }
    ok(&cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            s(&sweep_out),
        ],
    ));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    assert!(sweep_out.join("sweep.png").is_file() && sweep_out.join("report.html").is_file());
}

/// A link at a final name cosim writes is not cosim's file: refused, and the victim intact.
#[test]
fn a_link_planted_at_a_final_name_is_refused() {
    let c = Case::new("o_link_final");
    let sc = c.scenario("s.json", quick);
    let victim = c.dir.join("victim");
    std::fs::write(&victim, "keep").unwrap();
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    std::os::unix::fs::symlink(&victim, c.dir.join("out/sweep.png")).unwrap();
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(
        &o,
        &[
            "out/sweep.png",
            "a symbolic link that cosim did not write there",
        ],
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
}

fn mkfifo(p: &Path) {
    let ok = Command::new("mkfifo").arg(p).status().expect("mkfifo runs");
    assert!(ok.success(), "mkfifo {}", p.display());
}

#[test]
fn a_fifo_at_a_temporary_name_does_not_hang_the_run() {
    let c = Case::new("o_fifo_tmp");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    mkfifo(&c.dir.join("out/report.html.partial"));
    mkfifo(&c.dir.join("out/summary.json.partial"));
    ok(&cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    ));
    assert!(c.dir.join("out/report.html").is_file());
}

#[test]
fn a_fifo_as_the_lock_is_refused_not_waited_on() {
    let c = Case::new("o_fifo_lock");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    mkfifo(&c.dir.join("out/.cosim.lock"));
    let o = cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    refused(&o, &[".cosim.lock", "it is a FIFO"]);
}

/// `.cosim.lock` linked to /dev/zero: refused at once (before, read until memory ran out).
#[test]
fn a_lock_linked_to_dev_zero_is_not_read() {
    let c = Case::new("o_zero_lock");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", c.dir.join("out/.cosim.lock")).unwrap();
    let o = cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    refused(&o, &[".cosim.lock", "symbolic link"]);
}

/// Shards whose `sweep-meta.json` is a FIFO and whose journal is a link to /dev/zero: merge
/// refuses each, naming the file, instead of hanging or aborting out of memory.
#[test]
fn merge_of_a_fifo_meta_or_a_dev_zero_journal_is_refused() {
    let c = Case::new("o_merge_fifo");
    let sc = c.scenario("s.json", quick);
    for k in ["1/2", "2/2"] {
        let out = format!("shard{}", &k[..1]);
        ok(&cosim(
            &c,
            &[
                "sweep".as_ref(),
                "--scenario".as_ref(),
                sc.as_ref(),
                "--vary".as_ref(),
                "payload=0:1:2".as_ref(),
                "--shard".as_ref(),
                k.as_ref(),
                "--out".as_ref(),
                out.as_ref(),
            ],
        ));
    }
    let journal = c.dir.join("shard2/shard-2-of-2.jsonl");
    std::fs::remove_file(&journal).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &journal).unwrap();
    let o = cosim(
        &c,
        &[
            "merge".as_ref(),
            "shard1".as_ref(),
            "shard2".as_ref(),
            "--out".as_ref(),
            "merged".as_ref(),
        ],
    );
    refused(&o, &["shard-2-of-2.jsonl", "symbolic link"]);
    let meta = c.dir.join("shard1/sweep-meta.json");
    std::fs::remove_file(&meta).unwrap();
    mkfifo(&meta);
    let o = cosim(
        &c,
        &[
            "merge".as_ref(),
            "shard1".as_ref(),
            "shard2".as_ref(),
            "--out".as_ref(),
            "merged".as_ref(),
        ],
    );
    refused(&o, &["sweep-meta.json", "it is a FIFO"]);
}

/// `--resume` with a FIFO as the journal: refused (it is not cosim's), not waited on.
#[test]
fn resume_with_a_fifo_journal_is_refused() {
    let c = Case::new("o_fifo_journal");
    let sc = c.scenario("s.json", quick);
    let args = [
        "sweep",
        "--scenario",
        &sc,
        "--vary",
        "payload=0:1:2",
        "--out",
        "out",
    ];
    let a: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
    ok(&cosim(&c, &a));
    std::fs::remove_file(c.dir.join("out/cases.jsonl")).unwrap();
    mkfifo(&c.dir.join("out/cases.jsonl"));
    let mut r = a.clone();
    r.push(OsStr::new("--resume"));
    refused(
        &cosim(&c, &r),
        &["cases.jsonl", "a FIFO that cosim did not write there"],
    );
}

/// Mounts a tmpfs of `size` at `dir`; false where mounting is not allowed.
fn tmpfs(dir: &Path, size: &str) -> bool {
    std::fs::create_dir_all(dir).unwrap();
    Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// What is left in `dir` (names), then unmounts it.
fn unmount(mnt: &Path, dir: &Path) -> Vec<(String, u64)> {
    let left = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| {
                    (
                        e.file_name().to_string_lossy().into_owned(),
                        e.metadata().map_or(0, |m| m.len()),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    // A just-ended process can keep the mount busy for a moment; lazily detached at last.
    for _ in 0..20 {
        let quiet = Command::new("umount")
            .arg(mnt)
            .stderr(std::process::Stdio::null())
            .status();
        if quiet.is_ok_and(|s| s.success()) {
            return left;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = Command::new("umount").arg("-l").arg(mnt).status();
    left
}

/// A disk that fills while the sweep draws its figure: exit 3 and no sweep.png under its final
/// name (it was drawn straight onto it). The table and journal of 2 cases take about 10 kB,
/// the figure about 60 kB: a 32 kB tmpfs holds the first, not the second.
#[test]
fn a_full_disk_during_a_sweep_leaves_no_truncated_sweep_png() {
    let c = Case::new("o_full_sweep");
    let mnt = c.dir.join("mnt");
    if !tmpfs(&mnt, "32k") {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    }
    let sc = c.scenario("s.json", quick);
    let out = mnt.join("out");
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            s(&out),
        ],
    );
    let left = unmount(&mnt, &out);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(text(&o).contains("No space left on device"), "{}", text(&o));
    assert!(
        left.iter()
            .all(|(n, _)| n != "sweep.png" && !n.ends_with(".partial")),
        "left: {left:?}"
    );
}

/// The same for a merge: the merged table fits, its figure does not.
#[test]
fn a_full_disk_during_a_merge_leaves_no_truncated_sweep_png() {
    let c = Case::new("o_full_merge");
    let sc = c.scenario("s.json", quick);
    for k in ["1/2", "2/2"] {
        let out = format!("shard{}", &k[..1]);
        ok(&cosim(
            &c,
            &[
                "sweep".as_ref(),
                "--scenario".as_ref(),
                sc.as_ref(),
                "--vary".as_ref(),
                "payload=0:1:2".as_ref(),
                "--shard".as_ref(),
                k.as_ref(),
                "--out".as_ref(),
                out.as_ref(),
            ],
        ));
    }
    let mnt = c.dir.join("mnt");
    if !tmpfs(&mnt, "32k") {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    }
    let out = mnt.join("out");
    let o = cosim(
        &c,
        &[
            "merge".as_ref(),
            "shard1".as_ref(),
            "shard2".as_ref(),
            "--out".as_ref(),
            s(&out),
        ],
    );
    let left = unmount(&mnt, &out);
    // A merge simulates nothing: exit 2 (exit 3 is "simulated, but not written").
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("No space left on device"), "{}", text(&o));
    assert!(
        left.iter()
            .all(|(n, _)| n != "sweep.png" && !n.ends_with(".partial")),
        "left: {left:?}"
    );
}

// =============================================================================================
// Class 3: argument bytes that are not UTF-8 never panic; the page shows them as escapes.

fn raw(bytes: &[u8]) -> &OsStr {
    OsStr::from_bytes(bytes)
}

#[test]
fn sweep_with_a_scenario_path_that_is_not_utf8() {
    let c = Case::new("o_utf8_sweep");
    scenario_at(&c.dir.join(raw(b"s\xff.json")));
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            raw(b"s\xff.json"),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    ok(&o);
    assert!(page(&c.dir.join("out")).contains("--scenario $&#39;s\\xFF.json&#39;"));
}

#[test]
fn margin_out_that_is_not_utf8() {
    let c = Case::new("o_utf8_margin");
    let sc = c.scenario("s.json", quick);
    let o = cosim(
        &c,
        &[
            "margin".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--param".as_ref(),
            "payload".as_ref(),
            "--range".as_ref(),
            "0:1".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            raw(b"m\xfe"),
        ],
    );
    ok(&o);
    assert!(page(&c.dir.join(raw(b"m\xfe"))).contains("--out $&#39;m\\xFE&#39;"));
}

#[test]
fn compare_out_that_is_not_utf8() {
    let c = Case::new("o_utf8_compare");
    let sc = c.scenario("s.json", quick);
    let o = cosim(
        &c,
        &[
            "compare".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--controllers".as_ref(),
            "paper".as_ref(),
            "--params".as_ref(),
            "payload".as_ref(),
            "--samples".as_ref(),
            "2".as_ref(),
            "--precision".as_ref(),
            "0.5".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--out".as_ref(),
            raw(b"c\x80\xff"),
        ],
    );
    ok(&o);
    assert!(page(&c.dir.join(raw(b"c\x80\xff"))).contains("--out $&#39;c\\x80\\xFF&#39;"));
}

#[test]
fn merge_of_shard_folders_that_are_not_utf8() {
    let c = Case::new("o_utf8_merge");
    let sc = c.scenario("s.json", quick);
    for (k, d) in [("1/2", raw(b"a\xff")), ("2/2", raw(b"b\xff"))] {
        ok(&cosim(
            &c,
            &[
                "sweep".as_ref(),
                "--scenario".as_ref(),
                sc.as_ref(),
                "--vary".as_ref(),
                "payload=0:1:2".as_ref(),
                "--shard".as_ref(),
                k.as_ref(),
                "--out".as_ref(),
                d,
            ],
        ));
    }
    let o = cosim(
        &c,
        &[
            "merge".as_ref(),
            raw(b"a\xff"),
            raw(b"b\xff"),
            "--out".as_ref(),
            raw(b"m\xff"),
        ],
    );
    ok(&o);
    assert!(page(&c.dir.join(raw(b"m\xff"))).contains("merge $&#39;a\\xFF&#39; $&#39;b\\xFF&#39;"));
}

/// Class 7: the run page's Reproduce line keeps the bytes (no U+FFFD) and shows a bidi
/// override as an escape (not raw, where it would reverse the rest of the line).
#[test]
fn the_reproduce_line_is_lossless_and_shows_hidden_characters() {
    let c = Case::new("o_reproduce");
    let mut name = b"s\xff".to_vec();
    name.extend("\u{202E}.json".as_bytes());
    scenario_at(&c.dir.join(raw(&name)));
    let o = cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            raw(&name),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    ok(&o);
    let html = page(&c.dir.join("out"));
    let at = html.find("<pre class=\"cmd\">").unwrap();
    let line = &html[at..at + html[at..].find("</pre>").unwrap()];
    assert!(
        line.contains("--scenario $&#39;s\\xFF\\u202E.json&#39;"),
        "{line}"
    );
    assert!(
        !line.contains('\u{FFFD}') && !line.contains('\u{202E}'),
        "{line}"
    );
}

// =============================================================================================
// Class 6: no input and no file cosim did not write is replaced or removed; one folder, one
// kind of study; the folder checked and locked before anything runs.

#[test]
fn sweep_out_that_would_replace_its_own_scenario() {
    let c = Case::new("o_in_sweep");
    std::fs::create_dir_all(c.dir.join("study")).unwrap();
    let sc = c.scenario("study/sweep.json", quick);
    let before = std::fs::read(&sc).unwrap();
    let o = cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            "study".as_ref(),
        ],
    );
    refused(&o, &["study/sweep.json", "would replace its own input"]);
    assert_eq!(std::fs::read(&sc).unwrap(), before);
}

#[test]
fn margin_out_with_a_users_own_report_md() {
    let c = Case::new("o_user_md");
    let sc = c.scenario("s.json", quick);
    std::fs::write(c.dir.join("report.md"), "my notes").unwrap();
    let o = cosim(
        &c,
        &[
            "margin".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--param".as_ref(),
            "payload".as_ref(),
            "--range".as_ref(),
            "0:1".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            ".".as_ref(),
        ],
    );
    refused(&o, &["report.md", "cosim did not write there"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).is_empty(),
        "ran before refusing"
    );
    assert_eq!(
        std::fs::read_to_string(c.dir.join("report.md")).unwrap(),
        "my notes"
    );
}

#[test]
fn compare_into_a_sweeps_folder_is_refused_and_the_sweep_kept() {
    let c = Case::new("o_kinds");
    let sc = c.scenario("s.json", quick);
    ok(&cosim(
        &c,
        &[
            "sweep".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--vary".as_ref(),
            "payload=0:1:2".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    ));
    let md = std::fs::read(c.dir.join("out/report.md")).unwrap();
    let o = cosim(
        &c,
        &[
            "compare".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--controllers".as_ref(),
            "paper".as_ref(),
            "--params".as_ref(),
            "payload".as_ref(),
            "--samples".as_ref(),
            "2".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(
        &o,
        &[
            "holds the outputs of a cosim sweep",
            "give this compare its own --out",
        ],
    );
    assert_eq!(std::fs::read(c.dir.join("out/report.md")).unwrap(), md);
    for f in ["sweep.png", "report.html", "sweep.csv", "cases.jsonl"] {
        assert!(c.dir.join("out").join(f).is_file(), "{f} removed");
    }
}

/// The lock is held for the whole command: a compare (or margin) into a folder another live
/// cosim holds is refused before its first run (exit 2), not after every run (exit 3).
#[test]
fn compare_and_margin_into_a_held_folder_are_refused_before_running() {
    let c = Case::new("o_held");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    let me = std::process::id();
    let start = std::fs::read_to_string(format!("/proc/{me}/stat")).unwrap();
    let start = start[start.rfind(')').unwrap() + 1..]
        .split_whitespace()
        .nth(19)
        .unwrap()
        .to_string();
    std::fs::write(
        c.dir.join("out/.cosim.lock"),
        format!("compare {me} {start}\n"),
    )
    .unwrap();
    let o = cosim(
        &c,
        &[
            "compare".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--controllers".as_ref(),
            "paper".as_ref(),
            "--params".as_ref(),
            "payload".as_ref(),
            "--samples".as_ref(),
            "2".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(
        &o,
        &[&format!("another cosim compare (pid {me}) is writing")],
    );
    let o = cosim(
        &c,
        &[
            "margin".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--param".as_ref(),
            "payload".as_ref(),
            "--range".as_ref(),
            "0:1".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(&o, &["another cosim compare"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).is_empty(),
        "ran before refusing"
    );
}

#[test]
fn compare_and_margin_out_that_is_a_regular_file_are_refused_before_running() {
    let c = Case::new("o_out_file");
    let sc = c.scenario("s.json", quick);
    std::fs::write(c.dir.join("out"), "a file").unwrap();
    let o = cosim(
        &c,
        &[
            "compare".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--controllers".as_ref(),
            "paper".as_ref(),
            "--params".as_ref(),
            "payload".as_ref(),
            "--samples".as_ref(),
            "2".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(&o, &["out"]);
    let o = cosim(
        &c,
        &[
            "margin".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--param".as_ref(),
            "payload".as_ref(),
            "--range".as_ref(),
            "0:1".as_ref(),
            "--criterion".as_ref(),
            "stable".as_ref(),
            "--duration".as_ref(),
            "0.05".as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
        ],
    );
    refused(&o, &["out"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).is_empty(),
        "ran before refusing"
    );
    assert_eq!(
        std::fs::read_to_string(c.dir.join("out")).unwrap(),
        "a file"
    );
}

#[test]
fn run_out_with_a_users_own_figure_is_refused_and_the_figure_kept() {
    let c = Case::new("o_user_png");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    std::fs::write(c.dir.join("out/errors.png"), "mine").unwrap();
    let o = cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    refused(&o, &["out/errors.png", "cosim did not write there"]);
    assert_eq!(
        std::fs::read_to_string(c.dir.join("out/errors.png")).unwrap(),
        "mine"
    );
}

// =============================================================================================
// Class 7: a lock whose pid was reused; a variant label too long for a folder name.

/// pid 1 is alive, but its start time is not the one the lock recorded: the holder is gone and
/// the pid reused, so the lock is stale and taken over.
#[test]
fn a_lock_whose_pid_was_reused_is_taken_over() {
    let c = Case::new("o_reused_pid");
    let sc = c.scenario("s.json", quick);
    std::fs::create_dir_all(c.dir.join("out")).unwrap();
    std::fs::write(c.dir.join("out/.cosim.lock"), "sweep 1 999999999999\n").unwrap();
    ok(&cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    ));
    assert!(c.dir.join("out/summary.json").is_file());
    assert!(!c.dir.join("out/.cosim.lock").exists());
}

#[test]
fn a_5000_character_variant_label() {
    let c = Case::new("o_long_label");
    let sc = c.scenario("s.json", |v| {
        quick(v);
        let forces = v["forces"].clone();
        let mut variants: Vec<serde_json::Value> = (0..3)
            .map(|i| json!({"label": format!("v{i}"), "forces": forces}))
            .collect();
        variants.push(json!({"label": "L".repeat(5000), "forces": forces}));
        v["variants"] = json!(variants);
    });
    let o = cosim(
        &c,
        &[
            "run".as_ref(),
            "--scenario".as_ref(),
            sc.as_ref(),
            "--out".as_ref(),
            "out".as_ref(),
            "--no-figures".as_ref(),
        ],
    );
    refused(&o, &["variants[3].label", "5000 bytes", "at most 100"]);
    assert!(
        String::from_utf8_lossy(&o.stderr).len() < 1000,
        "{}",
        text(&o)
    );
    assert!(!c.dir.join("out").exists(), "folders left");
}
