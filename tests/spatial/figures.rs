//! The figures of a spatial run: the files `cosim run` writes (valid pictures of the documented
//! size, listed in `summary.json`), and the geometry they draw: the arm of each snapshot is the
//! plant chain's forward kinematics at the snapshot's joint angles, its projections land where
//! an independent computation puts them, and the front view's plane holds the base and x0.
//!
//! `cargo test --release --test spatial -- figures::`.

use std::path::Path;

use cosim::cosim::PlantKind;
use cosim::io::figures::views::Projection;
use cosim::scenario::spatial::SpatialScenario;
use cosim::sim::SpatialPoint;
use nalgebra::{SVector, Vector3};
use serde_json::{Value, json};

use crate::common::{Case, ROOT, read_json};

/// A shipped spatial scenario with its model path made absolute and `duration` s long.
fn shipped(case: &Case, name: &str, duration: f64) -> String {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios").join(name))
        .expect("shipped scenario");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7.xml"));
    v["duration"] = json!(duration);
    case.write(name, &serde_json::to_string_pretty(&v).expect("json"))
}

/// The width and height of the PNG at `path` (its IHDR chunk), after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 24 && &bytes[..8] == b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    (be(16), be(20))
}

/// The size of the GIF at `path` and its number of frames; with `COSIM_KEEP_PLOTS` set, its
/// last frame composed as a PNG beside it (`animation-last.png`), to look at.
fn gif_frames(path: &Path) -> ((u32, u32), usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(bytes.as_slice()).expect("a GIF");
    let (w, h) = (usize::from(dec.width()), usize::from(dec.height()));
    let mut canvas = vec![255u8; w * h * 4];
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().expect("a frame") {
        let (l, t, fw) = (
            usize::from(f.left),
            usize::from(f.top),
            usize::from(f.width),
        );
        for y in 0..usize::from(f.height) {
            let at = ((t + y) * w + l) * 4;
            canvas[at..at + fw * 4].copy_from_slice(&f.buffer[y * fw * 4..(y + 1) * fw * 4]);
        }
        n += 1;
    }
    if let Some(dir) = std::env::var_os("COSIM_KEEP_PLOTS") {
        let file = std::fs::File::create(Path::new(&dir).join("animation-last.png")).expect("png");
        let mut enc = png::Encoder::new(file, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().expect("header");
        wr.write_image_data(&canvas).expect("data");
    }
    ((w as u32, h as u32), n)
}

/// A description that is HTML is shown as text on the page, never as markup.
#[test]
fn the_spatial_page_escapes_what_the_scenario_says() {
    let case = Case::new("spatial-figures-html");
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/panda7-paper.json"))
        .expect("shipped");
    let mut v: Value = serde_json::from_str(&text).expect("parses");
    v["plant"]["model"] = json!(format!("{ROOT}/models/panda7.xml"));
    v["duration"] = json!(0.05);
    v["description"] = json!("<script>alert(1)</script><img src=http://127.0.0.1/x>");
    let file = case.write("evil.json", &serde_json::to_string(&v).expect("json"));
    let out = case.path("out");
    let r = case.cosim(&["run", "--scenario", &file, "--out", &out, "--no-figures"]);
    assert!(
        r.output.status.success(),
        "{}",
        String::from_utf8_lossy(&r.output.stderr)
    );
    let page = std::fs::read_to_string(Path::new(&out).join("report.html")).expect("page");
    assert!(
        page.contains("&lt;script&gt;alert(1)&lt;/script&gt;&lt;img src=http://127.0.0.1/x&gt;")
    );
    assert!(!page.contains("<script>alert") && !page.contains("<img src=http"));
    // Under --no-figures the page says which pictures it lacks; the one script is its own.
    assert!(page.contains("Not written for this run: animation.gif, response.png"));
    assert_eq!(page.matches("<script>").count(), 1);
}

#[test]
fn a_spatial_run_writes_its_figures_and_lists_them() {
    let case = Case::new("spatial-figures");
    let file = shipped(&case, "panda7-paper.json", 1.0);
    let out = case.dir.join("out");
    let r = case.cosim(&[
        "run",
        "--scenario",
        &file,
        "--out",
        &out.display().to_string(),
    ]);
    assert!(
        r.output.status.success(),
        "{}",
        String::from_utf8_lossy(&r.output.stderr)
    );
    let summary = read_json(out.join("summary.json"));
    let listed: Vec<&str> = summary["files"]
        .as_array()
        .expect("files")
        .iter()
        .map(|f| f.as_str().expect("name"))
        .collect();
    for (name, size) in [
        ("timeseries.png", (1200, 1400)),
        ("poses.png", cosim::io::figures::SPATIAL_POSES_SIZE),
        // x, y, z, the settle distance, the force, the posture and the paper's ϑ̃.
        (
            "response.png",
            (1600, cosim::io::figures::spatial_response_height(3, true)),
        ),
    ] {
        assert_eq!(png_size(&out.join(name)), size, "{name}");
        assert!(listed.contains(&name), "{name} not in {listed:?}");
    }
    assert_eq!(listed.last(), Some(&"summary.json"));
    // The animation: the front and the top view side by side, one frame per snapshot.
    let (w, h) = cosim::io::figures::ANIMATION_SIZE;
    let (size, frames) = gif_frames(&out.join("animation.gif"));
    assert_eq!(size, (2 * w, h));
    let snaps = cosim::sim::snapshot_times(1.0, &[0.0, 0.1]);
    assert_eq!(frames, snaps.len(), "one frame per snapshot");
    for name in ["animation.gif", "report.html"] {
        assert!(listed.contains(&name), "{name} not in {listed:?}");
    }
    // The page embeds the four pictures and loads nothing.
    let page = std::fs::read_to_string(out.join("report.html")).expect("report.html");
    for name in [
        "animation.gif",
        "response.png",
        "timeseries.png",
        "poses.png",
    ] {
        assert!(
            page.contains(&format!("<img data-name=\"{name}\"")),
            "{name}"
        );
    }
    assert!(
        !page.contains("src=\"http") && !page.contains("href=") && !page.contains("<script src")
    );
    assert_eq!(
        cosim::io::figures::spatial_response_height(3, true),
        52 + 7 * 260
    );
    for name in &listed {
        assert!(out.join(name).is_file(), "{name} listed but not written");
    }
}

/// The elbow push (20 N in +y on link 4, scenarios/panda7-elbow-push.json) on the analytic
/// plant, 1 s: every snapshot's drawn arm is the chain's forward kinematics at its q (the same
/// arithmetic: equal to the last bit), the elbow force is drawn at the point it acts on, and
/// the projections put the tip where the geometry of the views says.
#[test]
fn the_drawn_arm_is_the_forward_kinematics_in_both_views() {
    let case = Case::new("spatial-figures-fk");
    let file = shipped(&case, "panda7-elbow-push.json", 1.0);
    let path = Path::new(&file);
    let r = SpatialScenario::from_file(path)
        .expect("reads")
        .resolve(path, None)
        .expect("resolves");
    let (_, run) = cosim::spatial_run::run_spatial(&r, PlantKind::Analytic).expect("runs");
    let chain = cosim::model::spatial::SpatialChain::<7>::new(&r.arm.params).expect("chain");
    let snaps = &run.outcome.poses;
    assert!(run.frames.len() > 100, "{} frames", run.frames.len());
    assert_eq!(run.frames.len(), snaps.times.len());
    let x0 = Vector3::from_column_slice(&run.statics.x0[..3]);
    let base = run.frames[0].points[0];
    let front = Projection::front(&base, &x0);
    // The plane of the front view holds the base and x0 (its normal is horizontal, and both
    // lie on it to rounding: |x0| ≈ 0.7 m, so 1e-15 m is a few ulps).
    let n = front.normal();
    assert!(n.z.abs() < 1e-15 && (n.norm() - 1.0).abs() < 1e-15);
    assert!((x0 - base).dot(&n).abs() < 1e-15, "{}", (x0 - base).dot(&n));
    let horizontal = |p: &Vector3<f64>| {
        let (d, h) = ((p - base).xy(), (x0 - base).xy());
        d.dot(&h) / h.norm()
    };
    let SpatialPoint::Link { link, point } = r.loads[0].at else {
        panic!("the elbow push acts on a link: {:?}", r.loads[0].at)
    };
    assert_eq!(link, 3, "link4, 0-based");
    let mut worst: f64 = 0.0;
    for (i, f) in run.frames.iter().enumerate() {
        let q = SVector::<f64, 7>::from_column_slice(snaps.joints(i));
        let tip = chain.tip_pose(&q).position;
        assert_eq!(f.tip(), Some(tip), "frame {i}");
        assert_eq!(f.points.len(), 9, "base, 7 link origins, tip");
        assert_eq!(
            f.points[4],
            chain.link_pose(3, &q).expect("link 4").position
        );
        // The elbow push at its point on link 4, scaled by its profile at the snapshot.
        let (at, force) = f.forces[0];
        assert_eq!(at, chain.point_position(link, &point, &q).expect("link"));
        assert_eq!(force, r.loads[0].force * r.loads[0].profile.at(f.t));
        // Independently: the front view is (horizontal distance toward x0, z), the top (x, y).
        let [h, z] = front.point(&tip);
        worst = worst
            .max((h - horizontal(&tip)).abs())
            .max((z - tip.z).abs());
        assert_eq!(Projection::top().point(&tip), [tip.x, tip.y]);
    }
    println!("front view vs the independent projection: {worst:.1e} m");
    // Rounding of two dot products of ~1 m vectors.
    assert!(worst < 1e-15, "{worst:e}");
}
