//! What can be wrong with a run specification, as typed errors that each front end words in its
//! own terms: the CLI names its flags (`--threads`), Python its keyword arguments (`threads=`).

use std::fmt;
use std::path::PathBuf;

/// A setting a user gives, whatever the front end calls it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    Objects,
    Dataset,
    Subset,
    Grasps,
    Manifest,
    Format,
    Convention,
    Gripper,
    ForceGripper,
    Protocol,
    Decomposition,
    Threads,
    Sample,
    Density,
    StepBudget,
    Out,
}

impl Setting {
    /// The neutral name, as the library's own messages use it (and as Python's keywords are).
    pub fn key(self) -> &'static str {
        match self {
            Setting::Objects => "objects",
            Setting::Dataset => "dataset",
            Setting::Subset => "subset",
            Setting::Grasps => "grasps",
            Setting::Manifest => "manifest",
            Setting::Format => "format",
            Setting::Convention => "convention",
            Setting::Gripper => "gripper",
            Setting::ForceGripper => "force_gripper",
            Setting::Protocol => "protocol",
            Setting::Decomposition => "decomposition",
            Setting::Threads => "threads",
            Setting::Sample => "sample",
            Setting::Density => "density",
            Setting::StepBudget => "step_budget",
            Setting::Out => "out",
        }
    }
}

/// How a front end names its settings in messages: `--threads` or `threads=`.
pub trait SettingNames {
    /// The setting as the user would write it, without a value.
    fn name(&self, setting: Setting) -> String;
    /// The setting written with a value.
    fn with_value(&self, setting: Setting, value: &str) -> String;
    /// The setting switched on (a flag; a keyword set to true).
    fn switched_on(&self, setting: Setting) -> String;
    /// One key of a structured setting with its value (`decomposition: resolution=0`).
    fn key_with_value(&self, setting: Setting, key: &str, value: &str) -> String {
        format!("{}: {key}={value}", self.name(setting))
    }
}

/// The library's neutral wording (`threads 0`), for logs and `Display`.
pub struct NeutralNames;

impl SettingNames for NeutralNames {
    fn name(&self, setting: Setting) -> String {
        setting.key().into()
    }
    fn with_value(&self, setting: Setting, value: &str) -> String {
        format!("{} {value}", setting.key())
    }
    fn switched_on(&self, setting: Setting) -> String {
        setting.key().into()
    }
}

/// A run specification that cannot run, and why.
#[derive(Debug)]
pub enum SpecError {
    /// A value outside its range: `rule` says what is allowed.
    OutOfRange { setting: Setting, value: String, rule: &'static str },
    /// A value inside a structured setting (a decomposition key) outside its range.
    KeyOutOfRange { setting: Setting, key: String, value: String, rule: &'static str },
    /// Two settings that exclude each other, or one that needs another.
    Conflict { setting: Setting, other: Setting, why: &'static str },
    /// A key that the setting's layout does not have (a typo would otherwise be ignored).
    UnknownKey { setting: Setting, file: Option<PathBuf>, key: String, known: Vec<String> },
    /// A grasp file whose format neither its extension nor the user gives.
    FormatUnknown { file: PathBuf },
    /// Grasps that do not say which gripper they were made for.
    GripperUnknown { file: PathBuf, format: &'static str },
    /// Grasps made for one gripper, to be judged with another.
    GripperMismatch { source: String, made_for: String, chosen: String },
    /// Grasps made for a gripper that is not bundled.
    GripperNotBundled { source: String, name: String },
    /// Two sources naming different grippers for the same grasps.
    GripperClaimsDisagree { first: (String, String), second: (String, String) },
    /// No object to evaluate.
    NoObjects { why: String },
    /// A setting whose file or value could not be read (the error names the file).
    Invalid { setting: Setting, error: anyhow::Error },
}

impl SpecError {
    /// The message in a front end's words.
    pub fn message(&self, names: &dyn SettingNames) -> String {
        match self {
            SpecError::OutOfRange { setting, value, rule } => format!("{}: {rule}", names.with_value(*setting, value)),
            SpecError::KeyOutOfRange { setting, key, value, rule } => format!("{}: {rule}", names.key_with_value(*setting, key, value)),
            SpecError::Conflict { setting, other, why } => format!("{} and {}: {why}", names.name(*setting), names.name(*other)),
            SpecError::UnknownKey { setting, file, key, known } => {
                let place = file.as_ref().map_or_else(String::new, |f| format!(" {}", f.display()));
                format!("{}{place}: unknown key {key:?} (known: {})", names.name(*setting), known.join(", "))
            }
            SpecError::FormatUnknown { file } => format!(
                "{}: cannot tell the grasp format from the file's extension: pass {} (acronym, graspldm, graspnet, graspgen, pose-quat)",
                file.display(),
                names.name(Setting::Format)
            ),
            SpecError::GripperUnknown { file, format } => format!(
                "{}: {format} grasps do not say which gripper they were made for: pass {} (franka, robotiq-2f-85, \
                 robotiq-2f-140, or a gripper spec)",
                file.display(),
                names.name(Setting::Gripper)
            ),
            SpecError::GripperMismatch { source, made_for, chosen } => format!(
                "{source} is for gripper {made_for}, not {chosen}: pass {} to evaluate its grasps with {chosen} anyway",
                names.switched_on(Setting::ForceGripper)
            ),
            SpecError::GripperNotBundled { source, name } => {
                format!("{source} names gripper {name}, which is not bundled: pass {} with a gripper spec", names.name(Setting::Gripper))
            }
            SpecError::GripperClaimsDisagree { first, second } => {
                format!("{} is for gripper {} but {} is for {}", first.1, first.0, second.1, second.0)
            }
            SpecError::NoObjects { why } => why.clone(),
            SpecError::Invalid { setting, error } => format!("{}: {error:#}", names.name(*setting)),
        }
    }

    /// The same error, said of the file the setting was read from.
    pub fn in_file(self, path: &std::path::Path) -> SpecError {
        match self {
            SpecError::UnknownKey { setting, key, known, .. } => SpecError::UnknownKey { setting, file: Some(path.to_path_buf()), key, known },
            SpecError::Invalid { setting, error } => SpecError::Invalid { setting, error: error.context(format!("{}: not a valid protocol", path.display())) },
            other => other,
        }
    }

    pub fn invalid(setting: Setting) -> impl FnOnce(anyhow::Error) -> SpecError {
        move |error| SpecError::Invalid { setting, error }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(&NeutralNames))
    }
}

impl std::error::Error for SpecError {}
