//! The HTML report (`eval --html`, `report --html`) loaded in a real browser — Debian's
//! chromium-headless-shell, WebGL through SwiftShader, no network: the page has no error, its
//! replay viewer draws the trial half-way through lift (a screenshot against one of the empty
//! viewer), and its tables show n and 95 % intervals.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{demo_dataset, mjgrasp, stderr};

/// The browser: $MJGRASP_CHROMIUM, else chromium-headless-shell on PATH (scripts/test.sh installs
/// it). Without it the test is skipped on a developer's machine and fails under CI=true.
fn chromium() -> Option<PathBuf> {
    let found = std::env::var_os("MJGRASP_CHROMIUM")
        .map(PathBuf::from)
        .or_else(|| std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join("chromium-headless-shell")).find(|p| p.is_file()));
    if found.is_none() && std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but chromium-headless-shell is not installed (scripts/fetch-chromium.sh)");
    }
    found
}

/// Loads `page#hash` and returns what `mode` (`--dump-dom` or `--screenshot=FILE`) printed, and stderr.
fn browse(browser: &Path, page: &Path, hash: &str, mode: &str) -> (String, String) {
    browse_in(browser, page, hash, mode, "1280,900")
}

/// [`browse`] in a window of `size` (`width,height`). A page taller than the window is scrolled to
/// its viewer, and headless Chromium's screenshot of a scrolled page comes out blank: a long page
/// is shot in a window that holds it.
fn browse_in(browser: &Path, page: &Path, hash: &str, mode: &str, size: &str) -> (String, String) {
    let window = format!("--window-size={size}");
    let url = format!("file://{}#{hash}", page.display());
    let out = Command::new(browser)
        .args([
            "--no-sandbox",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            "--hide-scrollbars",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            &window,
            "--virtual-time-budget=20000",
            mode,
            &url,
        ])
        .output()
        .expect("the browser runs");
    assert!(out.status.success(), "{} {mode} {url}: {}", browser.display(), stderr(&out));
    (String::from_utf8_lossy(&out.stdout).into_owned(), stderr(&out))
}

/// The `<html …>` start tag's attribute `name`.
fn html_attribute(dom: &str, name: &str) -> Option<String> {
    let tag = &dom[dom.find("<html")?..];
    let tag = &tag[..tag.find('>')?];
    let start = tag.find(&format!("{name}=\""))? + name.len() + 2;
    Some(tag[start..start + tag[start..].find('"')?].to_string())
}

/// The cells of each body row of the first `<table class="{class}"…>`.
fn table_rows(dom: &str, class: &str) -> Vec<Vec<String>> {
    let start = dom.find(&format!("<table class=\"{class}")).unwrap_or_else(|| panic!("no {class} table"));
    let table = &dom[start..start + dom[start..].find("</table>").unwrap()];
    let body = &table[table.find("<tbody>").unwrap()..];
    body.split("<tr").skip(1).map(|row| row.split("<td").skip(1).map(|cell| strip_tags(&cell[cell.find('>').unwrap() + 1..])).collect()).collect()
}

fn strip_tags(html: &str) -> String {
    let mut text = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => text.push(c),
            _ => {}
        }
    }
    text.trim().to_string()
}

/// `83.5 % [77.7, 88.0]`: a rate inside its interval.
fn is_interval(cell: &str) -> bool {
    let Some((rate, bounds)) = cell.split_once(" % [") else { return false };
    let Some((low, high)) = bounds.trim_end_matches(']').split_once(", ") else { return false };
    let [rate, low, high] = [rate, low, high].map(|v| v.parse::<f64>().unwrap_or(f64::NAN));
    low <= rate && rate <= high && (0.0..=100.0).contains(&low) && high <= 100.0
}

struct Image {
    width: usize,
    rgb: Vec<[u8; 3]>,
}

fn read_png(path: &Path) -> Image {
    let mut decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).expect("screenshot")));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buffer = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buffer).expect("a frame");
    let channels = info.color_type.samples();
    let rgb = buffer[..info.buffer_size()].chunks(channels).map(|p| [p[0], p[1], p[2]]).collect();
    Image { width: info.width as usize, rgb }
}

/// The viewer's background, #f5f5f2.
const BACKGROUND: [u8; 3] = [245, 245, 242];

fn differs(p: [u8; 3], from: [u8; 3], by: u8) -> bool {
    p.iter().zip(from).any(|(a, b)| a.abs_diff(b) > by)
}

/// The bounding box (x0, y0, x1, y1) of the background-coloured pixels: the empty canvas.
fn background_box(image: &Image) -> (usize, usize, usize, usize) {
    let mut bounds = (usize::MAX, usize::MAX, 0, 0);
    for (i, p) in image.rgb.iter().enumerate() {
        if !differs(*p, BACKGROUND, 1) {
            let (x, y) = (i % image.width, i / image.width);
            bounds = (bounds.0.min(x), bounds.1.min(y), bounds.2.max(x), bounds.3.max(y));
        }
    }
    bounds
}

/// The share of the box's pixels that `keep`.
fn share(image: &Image, (x0, y0, x1, y1): (usize, usize, usize, usize), keep: impl Fn([u8; 3]) -> bool) -> f64 {
    let mut kept = 0;
    for y in y0..=y1 {
        for x in x0..=x1 {
            kept += keep(image.rgb[y * image.width + x]) as usize;
        }
    }
    kept as f64 / ((x1 - x0 + 1) * (y1 - y0 + 1)) as f64
}

/// The object's orange (0.90, 0.55, 0.20), lit: red well above blue, green between.
fn orange([r, g, b]: [u8; 3]) -> bool {
    r > 120 && r as i32 - b as i32 > 60 && g > b && g < r
}

/// The fingers' dark grey (0.25), lit: no floor grid line is this dark.
fn finger([r, g, b]: [u8; 3]) -> bool {
    r.max(g).max(b) < 130 && r.abs_diff(b) < 20
}

#[test]
fn the_report_page_draws_a_replay_mid_lift_and_shows_its_intervals() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: chromium-headless-shell not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 12);
    let (run, cache, report) = (dir.path().join("run"), dir.path().join("cache"), dir.path().join("report"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let done =
        mjgrasp(&["eval", "--dataset", &s(&dataset), "--protocol", "lift", "--out", &s(&run), "--cache", &s(&cache), "--quiet", "--html", "--replays", "6"]);
    assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    let page = run.join("report.html");
    let text = std::fs::read_to_string(&page).unwrap();
    assert!(String::from_utf8_lossy(&done.stdout).contains("6 replays"), "{}", String::from_utf8_lossy(&done.stdout));
    assert!(!text.contains("<script src") && !text.contains("<link "), "the page loads nothing from outside");

    // The first replay that held goes through lift.
    let replays = table_rows(&text, "replays");
    assert_eq!(replays.len(), 6);
    let held = replays.iter().position(|r| r[5] == "held").expect("a held grasp among the replays");
    let (dom, log) = browse(&browser, &page, &format!("replay={held}&at=lift:0.5"), "--dump-dom");
    assert_eq!(html_attribute(&dom, "data-errors").as_deref(), Some("0"), "page errors: {log}");
    assert_eq!(html_attribute(&dom, "data-viewer").as_deref(), Some("drawn:lift"), "{log}");
    assert!(!log.contains("Uncaught"), "{log}");

    // Tables: n and Wilson intervals per model and per object.
    let models = table_rows(&dom, "models");
    assert_eq!(models.len(), 1);
    assert_eq!(models[0][3], "60", "grasps (n) of 5 objects × 12");
    assert!(is_interval(&models[0][4]), "success cell {:?}", models[0][4]);
    let objects = table_rows(&dom, "objects");
    assert_eq!(objects.len(), 5);
    assert!(objects.iter().all(|o| o[3] == "12" && is_interval(&o[4])), "{objects:?}");

    // The canvas mid-lift against the empty viewer.
    let (lift, empty) = (dir.path().join("lift.png"), dir.path().join("empty.png"));
    browse(&browser, &page, &format!("replay={held}&at=lift:0.5"), &format!("--screenshot={}", lift.display()));
    browse(&browser, &page, "replay=none", &format!("--screenshot={}", empty.display()));
    let (lift, empty) = (read_png(&lift), read_png(&empty));
    let canvas = background_box(&empty);
    assert!(canvas.2 - canvas.0 > 600 && canvas.3 - canvas.1 > 200, "the empty canvas is on the screenshot: {canvas:?}");
    let drawn = |p| differs(p, BACKGROUND, 24);
    let blank = share(&empty, canvas, drawn);
    assert!(blank < 0.001, "the empty viewer is blank: {blank}");
    let (drawn, object, fingers) = (share(&lift, canvas, drawn), share(&lift, canvas, orange), share(&lift, canvas, finger));
    eprintln!("canvas {canvas:?}: drawn {drawn:.4}, object {object:.4}, fingers {fingers:.4}");
    assert!(drawn > 0.03 && object > 0.01 && fingers > 0.001, "the replay mid-lift draws the object and the fingers: {drawn} {object} {fingers}");

    // `report --html` over two models: the page has both rows and their difference.
    let done =
        mjgrasp(&["report", &format!("a={}", s(&run)), &format!("b={}", s(&run)), "--out", &s(&report), "--html", "--replays", "2", "--cache", &s(&cache)]);
    assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    let (dom, log) = browse(&browser, &report.join("report.html"), "", "--dump-dom");
    assert_eq!(html_attribute(&dom, "data-errors").as_deref(), Some("0"), "page errors: {log}");
    assert!(html_attribute(&dom, "data-viewer").is_some_and(|v| v.starts_with("drawn:")), "{log}");
    assert_eq!(table_rows(&dom, "models").len(), 2);
    assert_eq!(table_rows(&dom, "differences")[0][2], "+0.0 pp [+0.0, +0.0]");
    assert_eq!(table_rows(&dom, "replays").len(), 2);
}

#[test]
fn replays_without_html_are_refused() {
    let done = mjgrasp(&["report", "x", "--out", "y", "--replays", "3"]);
    assert_eq!(done.status.code(), Some(2));
    assert!(stderr(&done).contains("--html"), "{}", stderr(&done));
}

#[test]
fn the_comparison_page_shows_both_engines_and_draws_a_disagreement_side_by_side() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: chromium-headless-shell not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 12);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (mujoco, rapier, cache, page) = (dir.path().join("mujoco"), dir.path().join("rapier"), dir.path().join("cache"), dir.path().join("engines.html"));
    for (engine, out) in [("mujoco", &mujoco), ("rapier", &rapier)] {
        let done = mjgrasp(&["eval", "--dataset", &s(&dataset), "--engine", engine, "--out", &s(out), "--cache", &s(&cache), "--quiet"]);
        assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    }
    let done = mjgrasp(&["compare", &s(&mujoco), &s(&rapier), "--html", &s(&page), "--replays", "2", "--cache", &s(&cache)]);
    assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    let printed = String::from_utf8_lossy(&done.stdout).into_owned();
    let (dom, log) = browse(&browser, &page, "replay=0&at=close:1", "--dump-dom");
    assert_eq!(html_attribute(&dom, "data-errors").as_deref(), Some("0"), "page errors: {log}");
    assert_eq!(html_attribute(&dom, "data-viewer").as_deref(), Some("drawn:close"), "{log}");

    // The runs' table marks the engine as what differs; the confusion matrix holds every grasp.
    let runs = dom[dom.find("<table class=\"runs\"").unwrap()..].split("</table>").next().unwrap().to_string();
    assert!(runs.contains("<tr class=\"differs\"><th>engine</th><td>mujoco 3.17.0</td><td>rapier"), "{runs}");
    let confusion: Vec<u64> = table_rows(&dom, "confusion").iter().flatten().map(|c| c.parse().unwrap()).collect();
    assert_eq!(confusion.iter().sum::<u64>(), 60);
    let disagreements = confusion[1] + confusion[2];
    assert!(disagreements >= 1, "the demo sample has grasps the engines judge differently: {printed}");
    assert!(table_rows(&dom, "figures")[0][0].contains('['), "agreement with its interval");

    // Replays come in pairs, A's then B's of the same grasp, and the viewer shows both.
    let replays = table_rows(&dom, "replays");
    assert!(replays.len() >= 2 && replays.len().is_multiple_of(2), "{replays:?}");
    assert!(replays[0][1].starts_with("A (mujoco)") && replays[1][1].starts_with("B (rapier)"), "{replays:?}");
    assert_eq!((&replays[0][2], &replays[0][3]), (&replays[1][2], &replays[1][3]), "one grasp per pair");
    assert!(dom.contains("left A (mujoco)") && dom.contains("right B (rapier)"), "the viewer's title names both sides");
    // The canvas where the viewer says it is once the moment is drawn, in a window that holds the page.
    let (tall, _) = browse_in(&browser, &page, "replay=0&at=close:1", "--dump-dom", "1280,4000");
    let rect: Vec<usize> = html_attribute(&tall, "data-canvas-rect").expect("the viewer's canvas rect").split(',').map(|v| v.parse().unwrap()).collect();
    let shot = dir.path().join("pair.png");
    browse_in(&browser, &page, "replay=0&at=close:1", &format!("--screenshot={}", shot.display()), "1280,4000");
    let image = read_png(&shot);
    let (x0, y0, x1, y1) = (rect[0], rect[1], rect[0] + rect[2] - 1, rect[1] + rect[3] - 1);
    let width = (x1 - x0) * 9 / 20;
    let (left, right) = (share(&image, (x0, y0, x0 + width, y1), orange), share(&image, (x1 - width, y0, x1, y1), orange));
    eprintln!("canvas {rect:?}: object left {left:.4}, right {right:.4}");
    assert!(left > 0.002 && right > 0.002, "both trials' objects are drawn, side by side: {left} {right}");
}

/// A lit grey of the MJCF gripper's bodies (0.35): darker than the floor, not the orange object.
fn grey([r, g, b]: [u8; 3]) -> bool {
    r.max(g).max(b) < 170 && r.abs_diff(b) < 20 && r.abs_diff(g) < 20
}

#[test]
fn the_report_page_draws_a_menagerie_2f85_replay_with_its_linkage() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: chromium-headless-shell not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let dataset = demo_dataset(dir.path(), 2);
    let run = dir.path().join("run");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let args = [
        "eval",
        "--dataset",
        &s(&dataset),
        "--gripper",
        "menagerie-robotiq-2f-85",
        "--force-gripper",
        "--out",
        &s(&run),
        "--quiet",
        "--html",
        "--replays",
        "1",
    ];
    let done = mjgrasp(&args);
    assert_eq!(done.status.code(), Some(0), "{}", stderr(&done));
    assert!(String::from_utf8_lossy(&done.stdout).contains("1 replay)"), "{}", String::from_utf8_lossy(&done.stdout));
    let page = run.join("report.html");
    let (dom, log) = browse_in(&browser, &page, "replay=0", "--dump-dom", "1280,2000");
    assert_eq!(html_attribute(&dom, "data-errors").as_deref(), Some("0"), "page errors: {log}");
    assert!(html_attribute(&dom, "data-viewer").is_some_and(|v| v.starts_with("drawn:")), "{log}");
    let (shot, empty) = (dir.path().join("menagerie.png"), dir.path().join("empty.png"));
    browse_in(&browser, &page, "replay=0", &format!("--screenshot={}", shot.display()), "1280,2000");
    browse_in(&browser, &page, "replay=none", &format!("--screenshot={}", empty.display()), "1280,2000");
    let (shot, empty) = (read_png(&shot), read_png(&empty));
    let canvas = background_box(&empty);
    let gripper = share(&shot, canvas, grey);
    eprintln!("canvas {canvas:?}: gripper {gripper:.4}, empty {:.4}", share(&empty, canvas, grey));
    assert!(gripper > 0.01 && gripper > 10.0 * share(&empty, canvas, grey), "the Menagerie 2F-85's bodies are drawn: {gripper}");
}
