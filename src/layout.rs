//! What the JSON layouts (protocols, decomposition settings) share: optional settings that mjgrasp
//! leaves out of what it writes (records, summaries, content hashes) when unset, yet that the
//! strict reader (`spec::strict`) lists among the known keys.

use std::cell::Cell;

thread_local! {
    /// Set while [`with_every_key`] runs.
    static EVERY_KEY: Cell<bool> = const { Cell::new(false) };
}

/// `skip_serializing_if` for an optional setting: left out when unset, except inside
/// [`with_every_key`].
pub fn unset<T>(value: &Option<T>) -> bool {
    value.is_none() && !EVERY_KEY.with(Cell::get)
}

/// Runs `write` with unset optional settings written as `null`, so that every key shows.
pub fn with_every_key<R>(write: impl FnOnce() -> R) -> R {
    EVERY_KEY.with(|every| every.set(true));
    let written = write();
    EVERY_KEY.with(|every| every.set(false));
    written
}
