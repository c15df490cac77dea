//! `report.html` in a real browser: headless Chromium loads the page a run writes, every
//! picture must decode (the page's own check sets `data-images` / `data-broken` on `<body>`),
//! the console must stay free of errors, and a screenshot is taken. A copy of the page with one
//! picture corrupted must be caught by the same checks, so the test can fail.
//!
//! Every page is loaded with the network denied: the browser's only route out is a proxy on a
//! loopback port this test listens on (loopback included, `--proxy-bypass-list=<-loopback>`),
//! and any request that reaches it fails the test. A study page whose scenario path is a
//! Markdown image pointing at that port must make no request; a page with a real remote
//! picture must make one, so the check can fail.
//!
//! Skipped, with a message, where no Chromium is installed (`.ci/run` installs Debian's
//! `chromium` through `scripts/install-deps.sh --browser`).

use crate::common;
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
    /// The first line of every request that reached the network (the proxy).
    requests: Vec<String>,
}

/// A loopback listener standing in for the network: it records the first line of every
/// connection and answers 403.
struct Net {
    port: u16,
    seen: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl Net {
    fn start() -> Net {
        use std::io::{BufRead as _, Write as _};
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a loopback port");
        let port = l.local_addr().unwrap().port();
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let s2 = seen.clone();
        std::thread::spawn(move || {
            for c in l.incoming().flatten() {
                let _ = c.set_read_timeout(Some(std::time::Duration::from_secs(2)));
                let mut line = String::new();
                let mut r = std::io::BufReader::new(&c);
                let _ = r.read_line(&mut line);
                s2.lock().unwrap().push(line.trim().to_string());
                let _ = (&c).write_all(b"HTTP/1.1 403 Forbidden\r\nContent-Length: 0\r\n\r\n");
            }
        });
        Net { port, seen }
    }
}

/// Whether a request is one Chromium makes by itself at start, whatever the page (network
/// time, the component updater, sign-in: to its vendor's hosts, over the same proxy, despite
/// `--disable-background-networking` and `--disable-component-update`). Every other request
/// fails the test.
fn browser_own(request: &str) -> bool {
    let Some(target) = request.split_whitespace().nth(1) else {
        return false;
    };
    let host = target
        .trim_start_matches("http://")
        .trim_start_matches("https://")
        .split(['/', ':'])
        .next()
        .unwrap_or_default();
    [
        "clients2.google.com",
        "update.googleapis.com",
        "accounts.google.com",
    ]
    .contains(&host)
}

/// Loads `page` headless (60 s at most) and returns the DOM after the load event and what the
/// browser logged.
fn load(browser: &Path, profile: &Path, page: &Path, extra: &[String]) -> Page {
    let net = Net::start();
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
            // No way out but the recording proxy; nothing the browser does by itself.
            "--proxy-bypass-list=<-loopback>",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-domain-reliability",
            "--no-default-browser-check",
            "--no-pings",
            "--disable-client-side-phishing-detection",
            "--disable-features=NetworkTimeServiceQuerying,OptimizationHints,Translate,MediaRouter",
        ])
        .arg(format!("--proxy-server=http://127.0.0.1:{}", net.port))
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
        requests: net
            .seen
            .lock()
            .unwrap()
            .iter()
            .filter(|r| !browser_own(r))
            .cloned()
            .collect(),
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
    let run = common::cosim_command(["run", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    common::succeeded(&run);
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
    assert!(p.requests.is_empty(), "network requests: {:?}", p.requests);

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
    let scenario = common::short_paper(&dir, "paper-1s.json", 1.0, common::quick);
    let out = dir.join("sweep out");
    let run = common::cosim_command([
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
    common::succeeded(&run);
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
    assert!(p.requests.is_empty(), "network requests: {:?}", p.requests);
    let _ = std::fs::remove_dir_all(&dir);
}

/// No page loads what an input says: a scenario whose folder is a Markdown image of a remote
/// URL and whose name holds a `javascript:` link: the sweep page opened in the browser makes no
/// request and has no link or picture but its own figure; a page with a real remote picture,
/// loaded the same way, is seen by the proxy (the check works).
#[test]
fn a_hostile_sweep_page_loads_nothing_with_the_network_denied() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: no chromium on PATH (install Debian's chromium to run this test)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("cosim-hostile-page-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let folder = dir
        .join("![i](http:")
        .join("cosim-test.invalid")
        .join("x.png)");
    let scenario = common::short_paper(
        &folder,
        "x`[click](javascript:alert(1))`<javascript:alert(2)>.json",
        0.05,
        common::quick,
    );
    // As typed: `http://` with its two slashes, as a Markdown image needs.
    let typed = scenario.display().to_string().replace("http:/", "http://");
    let out = dir.join("out");
    let run = common::cosim_command(["sweep", "--vary", "payload=0:1:2", "--scenario", &typed])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    common::succeeded(&run);
    let page = out.join("report.html");
    let p = load(
        &browser,
        &dir.join("profile"),
        &page,
        &["--dump-dom".into()],
    );
    assert!(p.requests.is_empty(), "network requests: {:?}", p.requests);
    assert_eq!(body_attr(&p.dom, "data-images"), Some(1), "only sweep.png");
    assert!(!p.dom.contains("href=\"javascript:"), "a javascript: link");

    // The control: the same load of a page with a remote picture reaches the proxy.
    let control = dir.join("control.html");
    std::fs::write(
        &control,
        "<!DOCTYPE html><html><body><img src=\"http://cosim-test.invalid/x.png\"></body></html>",
    )
    .unwrap();
    let c = load(
        &browser,
        &dir.join("profile"),
        &control,
        &["--dump-dom".into()],
    );
    assert!(
        c.requests
            .iter()
            .any(|r| r.contains("cosim-test.invalid/x.png")),
        "the proxy saw {:?}",
        c.requests
    );
    let _ = std::fs::remove_dir_all(&dir);
}
