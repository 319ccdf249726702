//! The hand of a scene, by name or by spec (docs/grippers.md): the bundled parallel-jaw models —
//! the Franka hand (`mjcf/franka_hand.xml`, in ACRONYM's frame) and the Robotiq 2F-85 and 2F-140
//! (`mjcf/robotiq_2f85.xml`, `mjcf/robotiq_2f140.xml`, in Robotiq's and GraspGen's base frame) —
//! or any parallel-jaw gripper described by a URDF and a spec file ([`urdf`]). These share one
//! MJCF shape: a free `hand` body whose frame is the grasp frame, two fingers on slide joints whose
//! value is each finger's opening, and a `tcp` site. Any other gripper comes as MJCF with an
//! interface file ([`mjcf`]; bundled: MuJoCo Menagerie's 2F-85), attached whole under a free
//! `hand` body with the `tcp` site.

pub mod mjcf;
pub mod urdf;

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_editing::MjtOrientation;
use serde::{Deserialize, Serialize};

pub use mjcf::MjcfGripper;
pub use urdf::UrdfGripper;

use crate::protocol::Protocol;

/// A bundled gripper model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Named {
    Franka,
    Robotiq2f85,
    Robotiq2f140,
}

/// What a bundled model is (figures in docs/grippers.md).
pub struct Model {
    /// The `--gripper` name.
    pub name: &'static str,
    /// Recorded in reports; its version goes up when the model's geometry changes.
    pub description: &'static str,
    /// Its MJCF document (`mjcf/`): the free `hand` body in the grasp frame.
    pub document: &'static str,
    /// Each finger's opening, m (half the published stroke).
    pub stroke: f64,
    /// Published grip force range per finger, N.
    pub force_range: [f64; 2],
    /// Fingertip (top of the pads) along the approach axis from the grasp frame's origin, m.
    pub fingertip_depth: f64,
    /// Names generators give this gripper (GraspGen's config names).
    pub aliases: &'static [&'static str],
}

pub const MODELS: [(Named, Model); 3] = [
    (
        Named::Franka,
        Model {
            name: "franka",
            description: "franka v2 (mjcf/franka_hand.xml, rounded fingertips)",
            document: include_str!("../../../mjcf/franka_hand.xml"),
            stroke: 0.04,
            force_range: [0.0, 140.0],
            fingertip_depth: 0.1122,
            aliases: &["franka_panda", "panda", "franka-panda"],
        },
    ),
    (
        Named::Robotiq2f85,
        Model {
            name: "robotiq-2f-85",
            description: "robotiq-2f-85 v1 (mjcf/robotiq_2f85.xml, parallel jaws at the four-bar's mid height)",
            document: include_str!("../../../mjcf/robotiq_2f85.xml"),
            stroke: 0.0425,
            force_range: [20.0, 235.0],
            fingertip_depth: 0.15615,
            aliases: &["robotiq_2f_85", "robotiq-2f85", "2f-85"],
        },
    ),
    (
        Named::Robotiq2f140,
        Model {
            name: "robotiq-2f-140",
            description: "robotiq-2f-140 v1 (mjcf/robotiq_2f140.xml, parallel jaws at the four-bar's mid height)",
            document: include_str!("../../../mjcf/robotiq_2f140.xml"),
            stroke: 0.07,
            force_range: [10.0, 125.0],
            fingertip_depth: 0.2238,
            aliases: &["robotiq_2f_140", "robotiq-2f140", "2f-140"],
        },
    ),
];

impl Named {
    pub fn model(self) -> &'static Model {
        &MODELS.iter().find(|(n, _)| *n == self).expect("every model is listed").1
    }

    /// A bundled model by its name or a generator's name for it.
    pub fn find(name: &str) -> Option<Named> {
        let wanted = name.trim().to_ascii_lowercase();
        MODELS.iter().find(|(_, m)| m.name == wanted || m.aliases.contains(&wanted.as_str())).map(|(n, _)| *n)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Gripper {
    Named(Named),
    Urdf(UrdfGripper),
    Mjcf(MjcfGripper),
}

/// What reports record about the gripper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperInfo {
    pub name: String,
    /// The spec file of a URDF gripper or the interface file of an MJCF one; null for a bundled
    /// parallel-jaw model.
    pub spec: Option<PathBuf>,
    /// Closing force per finger when the gripper sets it (it replaces the protocol's).
    pub grip_force: Option<f64>,
    /// Why this gripper: requested, named by the grasps, or fixed by their format (absent before 0.3).
    #[serde(default)]
    pub chosen_by: Option<String>,
    /// A bundled model's published grip force per finger, N: a protocol's force outside it is
    /// run as given, and this shows it beside `protocol.grip_force` (absent before 0.7.1).
    #[serde(default)]
    pub force_range: Option<[f64; 2]>,
    /// The gripper the grasps, and so their dataset labels, were made for, when another judges
    /// them (`--force-gripper`): label agreement then scores one gripper against another's labels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub labels_for: Option<String>,
    /// What of the protocol an MJCF gripper does not take, and what acts instead (absent when
    /// everything applies).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub protocol_not_applied: Vec<String>,
}

/// The gripper of a run and why it was chosen (recorded in the summary).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChosenGripper {
    pub gripper: Gripper,
    /// `requested`, `named by <file or convention>`, or the format that fixes it.
    pub chosen_by: String,
    /// The gripper the grasps were made for, when this one was forced over it.
    pub labels_for: Option<String>,
}

impl ChosenGripper {
    pub fn info(&self) -> GripperInfo {
        GripperInfo { chosen_by: Some(self.chosen_by.clone()), labels_for: self.labels_for.clone(), ..self.gripper.info() }
    }
}

impl Default for Gripper {
    fn default() -> Self {
        Gripper::Named(Named::Franka)
    }
}

impl Gripper {
    /// `protocol` as this gripper runs it: a URDF gripper closes with its own force; a bundled
    /// one with the protocol's, said on stderr when it lies outside the gripper's published range
    /// (which the records carry as `gripper.force_range`).
    pub fn runs(&self, mut protocol: Protocol) -> Protocol {
        let info = self.info();
        if let Some(force) = info.grip_force {
            protocol.grip_force = force;
        }
        for what in &info.protocol_not_applied {
            eprintln!("mjgrasp: warning: protocol {} on {}: {what}", protocol.name, self.name());
        }
        if let Some([low, high]) = self.force_range()
            && !(low..=high).contains(&protocol.grip_force)
        {
            eprintln!(
                "mjgrasp: warning: protocol {} closes with {} N per finger, outside the {}'s published {low}–{high} N",
                protocol.name,
                protocol.grip_force,
                self.name()
            );
        }
        protocol
    }

    /// The gripper a report names (a bundled model's description, or a URDF gripper's spec).
    pub fn from_info(info: &GripperInfo) -> Result<Gripper> {
        if info.spec.as_deref().is_some_and(mjcf::is_bundled_interface) {
            return MjcfGripper::menagerie_2f85().map(Gripper::Mjcf);
        }
        if let Some(spec) = &info.spec {
            return Gripper::from_spec_file(spec);
        }
        match MODELS.iter().find(|(_, m)| m.description == info.name) {
            Some((named, _)) => Ok(Gripper::Named(*named)),
            None => bail!("gripper {:?}: not a model of this mjgrasp (it bundles {})", info.name, MODELS.map(|(_, m)| m.description).join("; ")),
        }
    }

    /// A bundled model's name, `mjcf:` and an MJCF gripper, or a spec file (`.json`) naming a URDF.
    pub fn from_arg(text: &str) -> Result<Gripper> {
        if let Some(named) = Named::find(text) {
            return Ok(Gripper::Named(named));
        }
        if text.trim().eq_ignore_ascii_case(mjcf::MENAGERIE_2F85) {
            return MjcfGripper::menagerie_2f85().map(Gripper::Mjcf);
        }
        if let Some(path) = mjcf::interface_arg(text) {
            return mjcf::from_arg(path).map(Gripper::Mjcf);
        }
        let path = Path::new(text);
        if path.extension().is_some_and(|e| e == "json") || path.is_file() {
            return Gripper::from_spec_file(path);
        }
        let names: Vec<&str> = MODELS.iter().map(|(_, m)| m.name).chain([mjcf::MENAGERIE_2F85]).collect();
        bail!("{text}: not a bundled gripper ({}), an MJCF gripper (mjcf:FILE) nor a gripper spec file (.json)", names.join(", "))
    }

    /// The gripper a spec file describes: an MJCF gripper's interface, or a URDF gripper's spec.
    fn from_spec_file(path: &Path) -> Result<Gripper> {
        if MjcfGripper::is_interface(path) {
            return MjcfGripper::read(path).map(Gripper::Mjcf);
        }
        urdf::read_urdf_gripper(path).map(Gripper::Urdf)
    }

    /// The name grasp files are matched against: a bundled model's, or the spec's `name`.
    pub fn name(&self) -> &str {
        match self {
            Gripper::Named(n) => n.model().name,
            Gripper::Urdf(g) => &g.name,
            Gripper::Mjcf(g) => &g.name,
        }
    }

    /// Whether a grasp file made for `name` (a generator's name for a gripper) was made for this one.
    pub fn answers_to(&self, name: &str) -> bool {
        match (self, Named::find(name)) {
            (Gripper::Named(n), Some(m)) => *n == m,
            (Gripper::Mjcf(g), _) if g.answers_to.iter().any(|a| a.eq_ignore_ascii_case(name.trim())) => true,
            _ => self.name().eq_ignore_ascii_case(name.trim()),
        }
    }

    /// Fingertip depth along the approach axis, m (GraspNet rows are placed by it); a URDF
    /// gripper's TCP.
    pub fn fingertip_depth(&self) -> f64 {
        match self {
            Gripper::Named(n) => n.model().fingertip_depth,
            Gripper::Urdf(g) => g.tcp_depth,
            Gripper::Mjcf(g) => g.tcp[2],
        }
    }

    /// Each finger's opening, m.
    pub fn stroke(&self) -> f64 {
        match self {
            Gripper::Named(n) => n.model().stroke,
            Gripper::Urdf(g) => g.stroke,
            Gripper::Mjcf(g) => g.stroke,
        }
    }

    /// The published grip force range per finger, for a bundled model or an MJCF one that says it.
    pub fn force_range(&self) -> Option<[f64; 2]> {
        match self {
            Gripper::Named(n) => Some(n.model().force_range),
            Gripper::Urdf(_) => None,
            Gripper::Mjcf(g) => g.force_range,
        }
    }

    /// The MJCF gripper to attach into the scene's hand body, if this is one.
    pub fn attached_mjcf(&self) -> Option<&MjcfGripper> {
        match self {
            Gripper::Mjcf(g) => Some(g),
            _ => None,
        }
    }

    pub fn info(&self) -> GripperInfo {
        let (name, spec, grip_force) = match self {
            Gripper::Named(n) => (n.model().description.into(), None, None),
            Gripper::Urdf(g) => (g.name.clone(), Some(g.spec.clone()), Some(g.grip_force)),
            Gripper::Mjcf(g) => (g.name.clone(), Some(g.interface.clone()), None),
        };
        let protocol_not_applied = match self {
            Gripper::Mjcf(_) => vec![mjcf::FINGER_DAMPING_NOT_APPLIED.to_string()],
            _ => Vec::new(),
        };
        GripperInfo { name, spec, grip_force, chosen_by: None, force_range: self.force_range(), labels_for: None, protocol_not_applied }
    }

    /// The files a URDF or MJCF gripper was read from (spec or interface, then the model); none
    /// for a bundled parallel-jaw model.
    pub fn files(&self) -> Vec<(crate::inputs::fingerprint::InputRole, PathBuf)> {
        use crate::inputs::fingerprint::InputRole;
        match self {
            Gripper::Named(_) => Vec::new(),
            Gripper::Urdf(g) => vec![(InputRole::GripperSpec, g.spec.clone()), (InputRole::GripperUrdf, g.urdf.clone())],
            // The bundled Menagerie interface is built in (its path may not exist where mjgrasp runs).
            Gripper::Mjcf(g) if g.is_bundled() => vec![(InputRole::GripperMjcf, g.mjcf.clone())],
            Gripper::Mjcf(g) => vec![(InputRole::GripperSpec, g.interface.clone()), (InputRole::GripperMjcf, g.mjcf.clone())],
        }
    }

    /// Axis-aligned boxes covering a bundled hand's collision geoms with the fingers open, as
    /// (centre, half size) in the hand frame, read from its MJCF as MuJoCo parses it, so that no
    /// other copy of its dimensions exists: boxes as written, capsules (written with `fromto`) by
    /// their bounding boxes; turned boxes are left out. Empty for a URDF or MJCF gripper.
    pub fn open_hand_boxes(&self) -> Vec<([f64; 3], [f64; 3])> {
        let Gripper::Named(named) = self else { return Vec::new() };
        let spec = MjSpec::from_xml_string(named.model().document).expect("a bundled hand is valid MJCF");
        spec.geom_iter()
            .filter_map(|geom| match geom.type_() {
                MjtGeomBase::mjGEOM_BOX if geom.alt().type_ == MjtOrientation::mjORIENTATION_QUAT && *geom.quat() == [1.0, 0.0, 0.0, 0.0] => {
                    Some((*geom.pos(), *geom.size()))
                }
                MjtGeomBase::mjGEOM_CAPSULE if !geom.fromto()[0].is_nan() => {
                    let (ends, radius) = (geom.fromto(), geom.size()[0]);
                    Some(([0, 1, 2].map(|i| (ends[i] + ends[i + 3]) / 2.0), [0, 1, 2].map(|i| (ends[i] - ends[i + 3]).abs() / 2.0 + radius)))
                }
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_generator_aliases_find_the_bundled_models() {
        assert_eq!(Named::find("robotiq_2f_140"), Some(Named::Robotiq2f140));
        assert_eq!(Named::find("Franka_Panda"), Some(Named::Franka));
        assert!(Gripper::Named(Named::Robotiq2f85).answers_to("robotiq_2f_85"));
        assert!(!Gripper::Named(Named::Robotiq2f85).answers_to("robotiq_2f_140"));
        let e = Gripper::from_arg("robotiq-3f").unwrap_err().to_string();
        assert!(e.contains("robotiq-3f: not a bundled gripper (franka, robotiq-2f-85, robotiq-2f-140, menagerie-robotiq-2f-85)"), "{e}");
    }

    #[test]
    fn each_model_opens_by_its_stroke_with_pads_below_the_fingertip() {
        for (named, model) in &MODELS {
            let boxes = Gripper::Named(*named).open_hand_boxes();
            let pad_face = boxes.iter().filter(|(c, _)| c[0] > 0.0).map(|(c, h)| c[0] - h[0]).fold(f64::INFINITY, f64::min);
            assert!((pad_face - model.stroke).abs() < 1e-9, "{}: pad face at {pad_face}", model.name);
            let tip = boxes.iter().map(|(c, h)| c[2] + h[2]).fold(0.0, f64::max);
            assert!((tip - model.fingertip_depth).abs() < 1e-9, "{}: fingertip at {tip}", model.name);
        }
    }
}
