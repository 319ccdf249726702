//! Reports: per-grasp records (JSONL), run summaries (JSON) and agreement with labels.

pub mod agreement;
pub mod compare;
pub mod jsonl;
pub mod paper;
pub mod plots;
pub mod record;
pub mod summary;
