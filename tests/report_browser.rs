//! `report.html` in a real browser: headless Chromium loads the page a run writes, every
//! picture must decode (the page's own check sets `data-images` / `data-broken` on `<body>`),
//! the console must stay free of errors, and a screenshot is taken. A copy of the page with one
//! picture corrupted must be caught by the same checks, so the test can fail.
//!
//! Skipped, with a message, where no Chromium is installed (`.ci/run` installs Debian's
//! `chromium` through `scripts/install-deps.sh --browser`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            std::env::var_os("PATH")?
                .to_string_lossy()
                .split(':')
                .map(|d| Path::new(d).join(name))
                .find(|p| p.is_file())
        })
}

struct Page {
    dom: String,
    console: String,
}

/// Loads `page` headless (60 s at most) and returns the DOM after the load event and what the
/// browser logged.
fn load(browser: &Path, profile: &Path, page: &Path, extra: &[String]) -> Page {
    let out = Command::new("timeout")
        .arg("60")
        .arg(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium starts");
    Page {
        dom: String::from_utf8_lossy(&out.stdout).into_owned(),
        console: String::from_utf8_lossy(&out.stderr)
            .lines()
            .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

fn body_attr(dom: &str, name: &str) -> Option<usize> {
    let body = &dom[dom.find("<body")?..];
    let body = &body[..body.find('>')?];
    let at = body.find(&format!("{name}=\""))? + name.len() + 2;
    body[at..].split('"').next()?.parse().ok()
}

#[test]
fn the_run_report_renders_with_every_picture_and_no_console_error() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: no chromium on PATH (install Debian's chromium to run this test)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("cosim-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // The paper scenario, shortened to 1 s so the test is quick; its outputs are the same kind.
    let scenario = common::short_paper(&dir, "paper-1s.json", 1.0, |_| {});
    let out = dir.join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing fetched from anywhere.
    assert!(!html.contains("http://") && !html.contains("https://"));

    let profile = dir.join("profile");
    let p = load(&browser, &profile, &page, &["--dump-dom".into()]);
    println!("console: {:?}", p.console);
    // The animation and four figures (io::html::PICTURES).
    assert_eq!(
        body_attr(&p.dom, "data-images"),
        Some(5),
        "{}",
        &p.dom[..p.dom.len().min(400)]
    );
    assert_eq!(body_attr(&p.dom, "data-broken"), Some(0));
    assert!(p.console.is_empty(), "console: {}", p.console);

    let shot = dir.join("report.png");
    load(
        &browser,
        &profile,
        &page,
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1300,3000".into(),
            "--hide-scrollbars".into(),
        ],
    );
    let png = std::fs::read(&shot).expect("a screenshot");
    assert_eq!(&png[1..4], b"PNG");
    // A blank 1300 × 3000 page compresses to a few kB; the rendered report is ~150-200 kB.
    assert!(png.len() > 50_000, "screenshot of {} bytes", png.len());

    // The same checks catch a picture that does not decode.
    let marker = "data-name=\"errors.png\" alt=";
    let at = html.find(marker).expect("errors.png is embedded");
    let data = at + html[at..].find("base64,").unwrap() + "base64,".len();
    let broken = format!("{}AAAA{}", &html[..data], &html[data + 40..]);
    let bad_page = dir.join("broken.html");
    std::fs::write(&bad_page, broken).unwrap();
    let b = load(&browser, &profile, &bad_page, &["--dump-dom".into()]);
    assert_eq!(body_attr(&b.dom, "data-broken"), Some(1));
    assert!(
        b.console.contains("image failed to load: errors.png"),
        "console: {}",
        b.console
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_report_renders_its_table_and_figure_with_no_console_error() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: no chromium on PATH (install Debian's chromium to run this test)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("cosim-study-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = common::short_paper(&dir, "paper-1s.json", 1.0, |v| {
        v["analysis"] = serde_json::json!({"realized_impedance": false, "null_space_audit": false});
    });
    let out = dir.join("sweep out");
    let run = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "sweep",
            "--vary",
            "payload=0:1:2",
            "--vary",
            "delay=0,5",
            "--scenario",
        ])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"));
    // The command as typed, quoted where the shell needs it (the space in the directory).
    assert!(
        html.contains("--out &#39;"),
        "{}",
        &html[..html.len().min(2000)]
    );
    assert!(html.contains("<table>") && html.contains("<a href=\"sweep.csv\">"));
    let p = load(
        &browser,
        &dir.join("profile"),
        &page,
        &["--dump-dom".into()],
    );
    // One picture: sweep.png.
    assert_eq!(body_attr(&p.dom, "data-images"), Some(1));
    assert_eq!(body_attr(&p.dom, "data-broken"), Some(0));
    assert!(p.console.is_empty(), "console: {}", p.console);
    let _ = std::fs::remove_dir_all(&dir);
}
