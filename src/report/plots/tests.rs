//! The plots' layout, checked on the drawn SVG as a renderer lays it out (usvg, the bundled font):
//! a column's size, no text under 7 pt, no text on a bar or on other text, no legend on the data,
//! a stage's colour the same in every report, and the three files of each plot.

use std::collections::BTreeMap;

use resvg::usvg::{self, Node, Paint, Rect};

use super::render::Figure;
use super::*;
use crate::report::stats::Rate;

fn rates(n: u64, shares: &[(&str, f64)]) -> BTreeMap<String, Rate> {
    shares.iter().map(|(class, share)| (class.to_string(), Rate::of((share * n as f64).round() as u64, n).unwrap())).collect()
}

fn failures(stages: &[(&str, u64)]) -> BTreeMap<String, u64> {
    stages.iter().map(|(s, n)| (s.to_string(), *n)).collect()
}

/// Three models over six classes, one with 2 000 grasps per class (its n is wider than its bar),
/// failing at several stages.
fn data() -> PlotData {
    let classes = ["Bottle", "Bowl", "Box", "Cylinder", "Mug", "Scissors"];
    let shares = |s: f64| classes.iter().enumerate().map(|(k, c)| (*c, (s + 0.13 * k as f64) % 1.0)).collect::<Vec<_>>();
    PlotData {
        models: vec!["se3dif".into(), "graspldm".into(), "random".into()],
        success_by_class: vec![rates(2000, &shares(0.99)), rates(20, &shares(0.35)), rates(100, &shares(0.0))],
        emd: vec![vec![("a".into(), 0.4, 0.3), ("b".into(), 0.5, 0.35)], vec![("a".into(), 0.6, 0.3)], vec![("a".into(), 0.9, 0.3)]],
        sigma: vec![vec![(0.01, 1e3), (0.2, 1e5)], vec![(0.05, 2e4)], vec![]],
        stages: vec![
            (12000, failures(&[("lift", 40), ("nothing_grasped", 900), ("start_penetration", 300)])),
            (120, failures(&[("nothing_grasped", 30), ("shake_vertical", 8), ("hold_after_lift", 2)])),
            (600, failures(&[("start_penetration", 410), ("nothing_grasped", 190)])),
        ],
    }
}

/// Six models with long names over ten classes: bars narrower than a line of text, names wider
/// than their slot.
fn crowded() -> PlotData {
    let classes = ["Bottle", "Bowl", "Box", "Cylinder", "Mug", "Scissors", "ScrewDriver", "WineGlass", "Knife", "Pan"];
    let models: Vec<String> = (0..6).map(|m| format!("graspldm-vae-ablation-{m}")).collect();
    let shares = |m: usize| classes.iter().enumerate().map(|(k, c)| (*c, ((m * 7 + k * 3) % 11) as f64 / 10.0)).collect::<Vec<_>>();
    PlotData {
        success_by_class: (0..6).map(|m| rates(2000, &shares(m))).collect(),
        emd: (0..6).map(|m| vec![("a".into(), 0.3 + 0.05 * m as f64, 0.3)]).collect(),
        sigma: (0..6).map(|m| vec![(0.01 * (m + 1) as f64, 1e3 * (m + 1) as f64)]).collect(),
        stages: (0..6).map(|m| (100, failures(&[("nothing_grasped", 10 + m as u64), ("hold_after_gravity", 3), ("shake_approach", 2)]))).collect(),
        models,
    }
}

struct Drawn {
    texts: Vec<(String, f32, Rect)>,
    /// Filled rectangles in a palette colour: bars, stack segments, legend swatches.
    boxes: Vec<((u8, u8, u8), Rect)>,
    size: usvg::Size,
}

fn drawn(svg: &str) -> Drawn {
    let figure = Figure::parse(svg).unwrap();
    let tree = figure.tree();
    let mut found = Drawn { texts: Vec::new(), boxes: Vec::new(), size: tree.size() };
    collect(tree.root(), &mut found);
    found
}

fn collect(group: &usvg::Group, found: &mut Drawn) {
    for node in group.children() {
        match node {
            Node::Group(g) => collect(g, found),
            Node::Text(text) => {
                // The size as printed: user units through the SVG's scale to CSS pixels, 0.75 pt each.
                let scale = text.abs_transform().get_scale();
                let size = text.chunks()[0].spans()[0].font_size().get() * scale.0.max(scale.1) * 0.75;
                let string: String = text.chunks().iter().map(|c| c.text()).collect();
                found.texts.push((string, size, text.abs_bounding_box()));
            }
            Node::Path(path) => {
                let Some(Paint::Color(c)) = path.fill().map(|f| f.paint()) else { continue };
                let colour = (c.red, c.green, c.blue);
                let in_palette = (0..6).any(|m| palette::model(m) == RGBColor(c.red, c.green, c.blue))
                    || palette::known_stages().iter().any(|s| palette::stage(s) == RGBColor(c.red, c.green, c.blue));
                // Rectangles only (a rect is a move and three or four lines): the dots of the
                // scatter plots may overlap each other.
                if in_palette && path.stroke().is_none() && path.data().points().len() <= 5 {
                    found.boxes.push((colour, path.abs_bounding_box()));
                }
            }
            Node::Image(_) => {}
        }
    }
}

/// How much two boxes overlap, in CSS pixels² (touching edges are no overlap).
fn overlap(a: &Rect, b: &Rect) -> f32 {
    let w = a.right().min(b.right()) - a.left().max(b.left());
    let h = a.bottom().min(b.bottom()) - a.top().max(b.top());
    if w > 0.05 && h > 0.05 { w * h } else { 0.0 }
}

fn layout_faults(name: &str, d: &Drawn) -> Vec<String> {
    let mut faults = Vec::new();
    let page = Rect::from_xywh(0.0, 0.0, d.size.width(), d.size.height()).unwrap();
    for (k, (text, size, bbox)) in d.texts.iter().enumerate() {
        if *size < 6.99 {
            faults.push(format!("{name}: '{text}' at {size:.2} pt"));
        }
        if bbox.left() < page.left() - 0.5 || bbox.right() > page.right() + 0.5 || bbox.top() < -0.5 || bbox.bottom() > page.bottom() + 0.5 {
            faults.push(format!("{name}: '{text}' runs off the figure ({bbox:?})"));
        }
        for (other, _, other_box) in &d.texts[k + 1..] {
            if overlap(bbox, other_box) > 0.3 {
                faults.push(format!("{name}: '{text}' overlaps '{other}'"));
            }
        }
        for (_, bar) in &d.boxes {
            if overlap(bbox, bar) > 0.3 {
                faults.push(format!("{name}: '{text}' overlaps a bar at {bar:?}"));
            }
        }
    }
    for (k, (_, a)) in d.boxes.iter().enumerate() {
        for (_, b) in &d.boxes[k + 1..] {
            if overlap(a, b) > 0.3 {
                faults.push(format!("{name}: a bar or legend key at {a:?} covers another at {b:?}"));
            }
        }
    }
    faults
}

#[test]
fn every_plot_is_a_column_wide_with_legible_text_that_covers_no_data() {
    let plots = svg_plots(&data()).unwrap();
    assert_eq!(plots.iter().map(|p| p.name).collect::<Vec<_>>(), ["emd", "sigma", "success_by_class", "failure_stages"]);
    let crowded = svg_plots(&crowded()).unwrap();
    assert!(crowded.iter().any(|p| p.svg.contains("n in the table")), "bars too narrow for their n leave it to the table");
    let mut faults = Vec::new();
    for plot in plots.iter().chain(&crowded) {
        let d = drawn(&plot.svg);
        // 3.5 in at CSS's 96 px per inch.
        assert!((d.size.width() - 336.0).abs() < 0.5, "{}: {} px wide", plot.name, d.size.width());
        assert!(d.texts.len() > 5, "{}: {} texts", plot.name, d.texts.len());
        faults.extend(layout_faults(plot.name, &d));
    }
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

#[test]
fn each_bar_has_its_n_above_it() {
    let plots = svg_plots(&data()).unwrap();
    let d = drawn(&plots.iter().find(|p| p.name == "success_by_class").unwrap().svg);
    let bars: Vec<&Rect> = d.boxes.iter().filter(|(c, _)| (0..3).any(|m| palette::model(m) == RGBColor(c.0, c.1, c.2))).map(|(_, r)| r).collect();
    let mut zero_bars = 0;
    for n in ["2000", "20", "100"] {
        // The n labels are the smallest text; the axis's "20" is larger.
        let labels: Vec<&Rect> = d.texts.iter().filter(|(t, size, _)| t == n && *size < figure::LABEL_PT as f32 - 0.5).map(|(_, _, r)| r).collect();
        assert_eq!(labels.len(), 6, "{n}: one per class");
        for label in labels {
            let centre = (label.left() + label.right()) / 2.0;
            // Every label is centred over a bar (or the zero-height bar's place) and above its top.
            // (a legend key is above every label: a bar reaches down to the axis, below them)
            let under = bars
                .iter()
                .filter(|b| b.left() <= centre && centre <= b.right() && b.bottom() > label.bottom())
                .max_by(|a, b| a.bottom().total_cmp(&b.bottom()));
            // A 0 % bar is drawn as nothing: its label stands over the axis alone.
            let Some(bar) = under else {
                zero_bars += 1;
                continue;
            };
            assert!(label.bottom() <= bar.top() + 0.5, "n={n} at {label:?} is not above its bar {bar:?}");
            // (within a point: upright text is centred on its baseline's box, not its ink)
            assert!((centre - (bar.left() + bar.right()) / 2.0).abs() < 1.3, "n={n} at {label:?} is not centred on its bar {bar:?}");
        }
    }
    // Every label with no bar under it is a 0 % bar's.
    let zero_rates = data().success_by_class.iter().flat_map(|m| m.values()).filter(|r| r.rate == 0.0).count();
    assert!(zero_rates > 0 && zero_bars == zero_rates, "{zero_bars} labels without a bar, {zero_rates} bars of 0 %");
}

/// The colour of the legend key just left of `label`.
fn key_colour(d: &Drawn, label: &str) -> (u8, u8, u8) {
    let (_, _, text) = d.texts.iter().find(|(t, _, _)| t == label).unwrap_or_else(|| panic!("no '{label}' in the legend"));
    let (colour, _) = d
        .boxes
        .iter()
        .filter(|(_, b)| {
            b.right() <= text.left() + 0.5
                && text.left() - b.right() < 5.0
                && overlap(&Rect::from_ltrb(b.left(), text.top(), text.left(), text.bottom()).unwrap(), b) > 0.0
        })
        .min_by(|a, b| (text.left() - a.1.right()).total_cmp(&(text.left() - b.1.right())))
        .unwrap_or_else(|| panic!("no key beside '{label}'"));
    *colour
}

#[test]
fn a_stage_keeps_its_colour_from_report_to_report_and_only_failures_are_drawn() {
    let first = data();
    let mut second = data();
    second.stages = vec![(50, failures(&[("lift", 5), ("final", 3)]))];
    second.models.truncate(1);
    let draw = |data: &PlotData| drawn(&svg_plots(data).unwrap().into_iter().find(|p| p.name == "failure_stages").unwrap().svg);
    let (a, b) = (draw(&first), draw(&second));
    assert_eq!(key_colour(&a, "lift"), key_colour(&b, "lift"));
    let stages = ["start_penetration", "nothing_grasped", "lift", "hold_after_lift", "shake_vertical"];
    let colours: std::collections::HashSet<_> = stages.iter().map(|s| key_colour(&a, s)).collect();
    assert_eq!(colours.len(), stages.len(), "two stages share a colour in one plot");
    assert!(!a.texts.iter().any(|(t, _, _)| t == "held"), "the failure plot draws failures only");
    // The axis ends at the last model: no empty slot after it.
    let last = a.boxes.iter().map(|(_, r)| r.right()).fold(0.0, f32::max);
    assert!(a.size.width() - last < 0.12 * a.size.width(), "{} px of empty axis after the last bar", a.size.width() - last);
}

#[test]
fn the_presets_stages_have_distinct_colours() {
    let known = palette::known_stages();
    let colours: std::collections::HashSet<_> = known.iter().map(|s| format!("{:?}", palette::stage(s))).collect();
    assert_eq!(colours.len(), known.len(), "{known:?}");
    // The colours are the reports' promise: a change of palette or order shows here.
    assert_eq!(palette::stage("start_penetration"), RGBColor(0x33, 0x22, 0x88));
    assert_eq!(palette::stage("nothing_grasped"), RGBColor(0xEE, 0x88, 0x66));
    assert_eq!(palette::stage("sim_error"), RGBColor(0xBB, 0xBB, 0xBB));
}

#[test]
fn each_plot_is_written_as_svg_png_and_pdf_at_a_columns_size() {
    let dir = tempfile::tempdir().unwrap();
    let plots = svg_plots(&data()).unwrap();
    let written = write_plots(&plots, dir.path()).unwrap();
    assert_eq!(written.len(), 12);
    let png = std::fs::read(dir.path().join("success_by_class.png")).unwrap();
    // The IHDR chunk: width and height, big-endian, at bytes 16..24.
    let (w, h) = (u32::from_be_bytes(png[16..20].try_into().unwrap()), u32::from_be_bytes(png[20..24].try_into().unwrap()));
    assert_eq!((w, h), (1050, 788), "300 dpi of 3.5 × 2.625 in");
    let pdf = std::fs::read(dir.path().join("success_by_class.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-"));
    let text = String::from_utf8_lossy(&pdf);
    assert!(text.contains("/MediaBox [0 0 252 189]"), "a 3.5 × 2.625 in page");
    assert!(text.contains("/FontFile2"), "its text embedded as text, in the bundled font");
    // A plot with nothing to draw removes the earlier report's files.
    let mut no_emd = data();
    no_emd.emd = vec![vec![], vec![], vec![]];
    write_plots(&svg_plots(&no_emd).unwrap(), dir.path()).unwrap();
    assert!(!dir.path().join("emd.pdf").exists() && !dir.path().join("emd.png").exists());
}
