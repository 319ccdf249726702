//! Colours: one per model (Okabe & Ito's colour-blind-safe eight), and one per stage, fixed by the
//! stage's record name so that a stage looks the same in every report.

use std::sync::OnceLock;

use plotters::style::RGBColor;

use crate::protocol::{PRESETS, Phase, Protocol};

/// Okabe & Ito (2008), without its black (the baseline's crosses) and yellow (too light on white).
const MODELS: [RGBColor; 6] =
    [RGBColor(0, 114, 178), RGBColor(230, 159, 0), RGBColor(0, 158, 115), RGBColor(213, 94, 0), RGBColor(86, 180, 233), RGBColor(204, 121, 167)];

pub fn model(index: usize) -> RGBColor {
    MODELS[index % MODELS.len()]
}

/// Paul Tol's colour-blind-safe "muted" and "light" schemes, alternated so that the stages next to
/// each other in a protocol (and so in a stack) differ in lightness too.
const STAGES: [RGBColor; 18] = [
    RGBColor(0x33, 0x22, 0x88),
    RGBColor(0xEE, 0x88, 0x66),
    RGBColor(0x44, 0xAA, 0x99),
    RGBColor(0xFF, 0xAA, 0xBB),
    RGBColor(0x99, 0x99, 0x33),
    RGBColor(0x77, 0xAA, 0xDD),
    RGBColor(0x88, 0x22, 0x55),
    RGBColor(0xBB, 0xCC, 0x33),
    RGBColor(0x11, 0x77, 0x33),
    RGBColor(0xEE, 0xDD, 0x88),
    RGBColor(0xAA, 0x44, 0x99),
    RGBColor(0x99, 0xDD, 0xFF),
    RGBColor(0xCC, 0x66, 0x77),
    RGBColor(0x44, 0xBB, 0x99),
    RGBColor(0x88, 0xCC, 0xEE),
    RGBColor(0xAA, 0xAA, 0x00),
    RGBColor(0xDD, 0xCC, 0x77),
    RGBColor(0x55, 0x55, 0x55),
];

/// A simulation error is no stage of the grasp's: grey.
const SIM_ERROR: RGBColor = RGBColor(0xBB, 0xBB, 0xBB);

/// Every `failed_stage` the presets can record, in the order a trial meets them: the checks before
/// any stage, each preset's stages, the checks after them.
pub fn known_stages() -> &'static [String] {
    static KNOWN: OnceLock<Vec<String>> = OnceLock::new();
    KNOWN.get_or_init(|| {
        let mut names: Vec<String> = vec!["start_penetration".into(), "nothing_grasped".into()];
        for preset in PRESETS {
            let protocol = Protocol::preset(preset).expect("every preset loads");
            // A trial fails in its own stages; the robustness stages' losses are another record field.
            let trial = protocol.stage_ids().map(|(id, _)| id.phase == Phase::Trial);
            names.extend(protocol.stage_names().into_iter().zip(trial).filter(|(_, trial)| *trial).map(|(name, _)| name));
        }
        names.extend(["final", "slipped", "too_far"].map(String::from));
        let mut seen = std::collections::HashSet::new();
        names.retain(|n| seen.insert(n.clone()));
        names
    })
}

/// A stage's colour: its place among the presets' names, or for a custom protocol's stage a
/// colour picked by its name (the same name, the same colour; it may share one with another).
pub fn stage(name: &str) -> RGBColor {
    if name == "sim_error" {
        return SIM_ERROR;
    }
    let index = known_stages().iter().position(|n| n == name).unwrap_or_else(|| {
        // FNV-1a: stable across runs and platforms, unlike the standard hasher.
        let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
        hash as usize
    });
    STAGES[index % STAGES.len()]
}

/// Stages in the order a trial meets them (the presets' order, then custom names by name).
pub fn stage_order(name: &str) -> (usize, &str) {
    (known_stages().iter().position(|n| n == name).unwrap_or(usize::MAX), name)
}
