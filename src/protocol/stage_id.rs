//! Where in a protocol a trial is, or where it failed, as typed values, and the one place that
//! turns them into the names records carry. A stage is known by its phase and position; its
//! record name is the stage's own name, made unique when the protocol repeats it (`lift` holds
//! twice: `hold_after_gravity`, `hold_after_lift`).

use super::{Protocol, Stage};

/// The two lists of stages a protocol runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Phase {
    /// `stages`: the trial that decides success.
    Trial,
    /// `robustness`: the perturbations after a success.
    Robustness,
}

/// One stage of a protocol: its phase and its position in that phase's list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StageId {
    pub phase: Phase,
    pub index: usize,
}

/// Where a trial failed: in a stage, or at one of the checks around the stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FailedAt {
    /// The open hand overlapped the object before anything ran.
    StartPenetration,
    /// During a stage, or at the contact check right after it.
    Stage(StageId),
    /// The fingers closed without touching the object.
    NothingGrasped,
    /// The success rule's last check found the object out of both fingers.
    Final,
    /// The object stayed in the hand but moved or turned past the success rule's limits.
    Slipped,
    /// The hand ended too far from the object (`hand_object_distance`).
    TooFar,
    /// The simulation became unstable or ran out of its step budget.
    SimError,
}

impl FailedAt {
    /// The outcomes that are not stages, with their record names; no stage may take these.
    const CHECKS: [(FailedAt, &'static str); 6] = [
        (FailedAt::StartPenetration, "start_penetration"),
        (FailedAt::NothingGrasped, "nothing_grasped"),
        (FailedAt::Final, "final"),
        (FailedAt::Slipped, "slipped"),
        (FailedAt::TooFar, "too_far"),
        (FailedAt::SimError, "sim_error"),
    ];

    fn check_name(self) -> Option<&'static str> {
        Self::CHECKS.iter().find(|(at, _)| *at == self).map(|(_, name)| *name)
    }
}

/// What a trial is doing at a recorded frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Running {
    /// Before the first stage.
    Start,
    Stage(StageId),
    /// After the last stage.
    End,
}

impl Protocol {
    /// Every stage with its identity, trial stages first.
    pub fn stage_ids(&self) -> impl Iterator<Item = (StageId, &Stage)> {
        let trial = self.stages.iter().enumerate().map(|(index, stage)| (StageId { phase: Phase::Trial, index }, stage));
        let robustness = self.robustness.iter().enumerate().map(|(index, stage)| (StageId { phase: Phase::Robustness, index }, stage));
        trial.chain(robustness)
    }

    pub fn stage(&self, id: StageId) -> &Stage {
        match id.phase {
            Phase::Trial => &self.stages[id.index],
            Phase::Robustness => &self.robustness[id.index],
        }
    }

    /// The stages' record names, in [`Protocol::stage_ids`] order. A name the protocol uses once
    /// is kept; a repeated one is told apart by the stage before it (`hold_after_lift`), and
    /// where even that repeats, by its count (`hold_2`).
    pub fn stage_names(&self) -> Vec<String> {
        let base: Vec<&str> = self.stage_ids().map(|(_, stage)| stage.name()).collect();
        let count = |names: &[String], name: &str| names.iter().filter(|n| *n == name).count();
        let own: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        let after: Vec<String> = (0..base.len())
            .map(|i| match i.checked_sub(1) {
                _ if count(&own, base[i]) == 1 => own[i].clone(),
                Some(before) => format!("{}_after_{}", base[i], base[before]),
                None => format!("{}_first", base[i]),
            })
            .collect();
        // Where telling repeats apart by their predecessor still repeats, every stage of that
        // name is numbered instead.
        let numbered: Vec<&str> = base.iter().zip(&after).filter(|(_, name)| count(&after, name) > 1).map(|(b, _)| *b).collect();
        let mut seen = std::collections::HashMap::new();
        base.iter()
            .zip(after)
            .map(|(b, name)| match numbered.contains(b) {
                true => {
                    let n = seen.entry(*b).or_insert(0);
                    *n += 1;
                    format!("{b}_{n}")
                }
                false => name,
            })
            .collect()
    }

    /// The record name of a stage.
    pub fn stage_name(&self, id: StageId) -> String {
        let position = self.stage_ids().position(|(other, _)| other == id).expect("a stage of this protocol");
        self.stage_names().swap_remove(position)
    }

    /// The name records carry for where a trial failed (`failed_stage`).
    pub fn failure_name(&self, at: FailedAt) -> String {
        match at {
            FailedAt::Stage(id) => self.stage_name(id),
            check => check.check_name().expect("every check has a name").to_string(),
        }
    }

    /// Whether a record's `failed_stage` names `at`. Records written before stage names were
    /// made unique (0.11 and older) name a repeated stage by its own name (`hold`), which reads
    /// as any stage of that name.
    pub fn names_failure(&self, name: &str, at: FailedAt) -> bool {
        name == self.failure_name(at) || matches!(at, FailedAt::Stage(id) if self.stage(id).name() == name)
    }

    /// The name a trajectory frame carries for what was running.
    pub fn running_name(&self, running: Running) -> String {
        match running {
            Running::Start => "start".into(),
            Running::Stage(id) => self.stage_name(id),
            Running::End => "end".into(),
        }
    }

    /// Refuses a stage name that reads as a check's (`final`, `sim_error`, …) or as a frame's
    /// (`start`, `end`), which records could not tell apart.
    pub(super) fn check_stage_names(&self) -> Result<(), String> {
        let reserved = FailedAt::CHECKS.iter().map(|(_, name)| *name).chain(["start", "end"]);
        for reserved in reserved {
            if let Some((_, stage)) = self.stage_ids().find(|(_, stage)| stage.name() == reserved) {
                return Err(format!("a stage is named `{}`, which records use for {}: give it another name", stage.name(), reserved_meaning(reserved)));
            }
        }
        Ok(())
    }
}

fn reserved_meaning(name: &str) -> &'static str {
    match name {
        "start" | "end" => "a replay's frames before the first stage and after the last",
        _ => "a failure outside the stages",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_names_each_stage_once() {
        for name in super::super::PRESETS {
            let protocol = Protocol::preset(name).unwrap();
            let names = protocol.stage_names();
            let unique: std::collections::BTreeSet<&String> = names.iter().collect();
            assert_eq!(unique.len(), names.len(), "{name}: {names:?}");
            protocol.check_stage_names().unwrap();
        }
    }

    #[test]
    fn lift_names_its_two_holds_by_what_comes_before() {
        let lift = Protocol::preset("lift").unwrap();
        assert_eq!(lift.stage_names(), ["close", "gravity", "hold_after_gravity", "lift", "hold_after_lift", "shake_vertical"]);
    }

    #[test]
    fn thesis_names_its_three_pauses_apart() {
        let names = Protocol::preset("thesis").unwrap().stage_names();
        assert_eq!(names[6..], ["hold_after_shake_z", "rotate", "hold_after_rotate", "rotate_translate", "hold_after_rotate_translate"]);
    }

    #[test]
    fn repeats_that_follow_the_same_stage_are_numbered() {
        let mut lift = Protocol::preset("lift").unwrap();
        lift.stages = vec![Stage::Hold { duration: 0.1 }, Stage::Lift { height: 0.1, duration: 0.1 }, Stage::Hold { duration: 0.1 }];
        assert_eq!(lift.stage_names(), ["hold_first", "lift", "hold_after_lift"]);
        lift.stages = vec![Stage::Hold { duration: 0.1 }, Stage::Hold { duration: 0.1 }, Stage::Hold { duration: 0.1 }];
        assert_eq!(lift.stage_names(), ["hold_1", "hold_2", "hold_3"]);
    }

    #[test]
    fn old_records_name_a_repeated_stage_by_its_own_name() {
        let lift = Protocol::preset("lift").unwrap();
        let second_hold = FailedAt::Stage(StageId { phase: Phase::Trial, index: 4 });
        assert!(lift.names_failure("hold_after_lift", second_hold));
        assert!(lift.names_failure("hold", second_hold));
        assert!(!lift.names_failure("hold_after_gravity", second_hold));
        assert!(!lift.names_failure("lift", second_hold));
        assert!(lift.names_failure("final", FailedAt::Final));
    }

    #[test]
    fn a_stage_named_like_a_check_is_refused() {
        let mut full = Protocol::preset("full").unwrap();
        if let Some(Stage::Oscillate { name, .. }) = full.robustness.first_mut() {
            *name = "final".into();
        }
        let error = full.check_stage_names().unwrap_err();
        assert!(error.contains("`final`") && error.contains("failure outside the stages"), "{error}");
        if let Some(Stage::Oscillate { name, .. }) = full.robustness.first_mut() {
            *name = "start".into();
        }
        let error = full.check_stage_names().unwrap_err();
        assert!(error.contains("`start`") && error.contains("a replay's frames before the first stage"), "{error}");
    }

    #[test]
    fn frames_name_what_was_running() {
        let lift = Protocol::preset("lift").unwrap();
        let hold = StageId { phase: Phase::Trial, index: 2 };
        let names = [Running::Start, Running::Stage(hold), Running::End].map(|r| lift.running_name(r));
        assert_eq!(names, ["start", "hold_after_gravity", "end"]);
    }
}
