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
    /// Clears the flag even if `write` panics: left set, it would change what records and
    /// content hashes say.
    struct Clear;
    impl Drop for Clear {
        fn drop(&mut self) {
            EVERY_KEY.with(|every| every.set(false));
        }
    }
    EVERY_KEY.with(|every| every.set(true));
    let _clear = Clear;
    write()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unset_settings_show_only_inside_with_every_key_even_after_a_panic() {
        let none: Option<u32> = None;
        assert!(unset(&none));
        assert!(!with_every_key(|| unset(&none)));
        assert!(std::panic::catch_unwind(|| with_every_key(|| panic!("a layout that fails to write"))).is_err());
        assert!(unset(&none), "the flag outlived a panic");
        assert!(!unset(&Some(1)));
    }
}
