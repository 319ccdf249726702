//! How a command ended, for scripts that read exit statuses: every object done, some of them
//! (the others' results kept and said), or nothing — and the exit status of each (README,
//! "Exit status").

/// The end of a command that works on several objects (or runs, or shards).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// Everything asked for was done.
    Complete,
    /// Some was done and written; what failed is in the output and on stderr.
    Partial,
    /// Nothing was done (or the command itself was wrong).
    Nothing,
}

impl Outcome {
    /// From how many of `total` items failed.
    pub fn of(total: usize, failed: usize) -> Outcome {
        match failed {
            0 if total > 0 => Outcome::Complete,
            f if f < total => Outcome::Partial,
            _ => Outcome::Nothing,
        }
    }

    /// 0, 1 and 2: success, some failed, nothing done or a wrong command.
    pub fn exit_code(self) -> u8 {
        match self {
            Outcome::Complete => 0,
            Outcome::Partial => 1,
            Outcome::Nothing => 2,
        }
    }

    /// The outcome of two commands' work taken together (`eval` over several models).
    pub fn and(self, other: Outcome) -> Outcome {
        match (self, other) {
            (Outcome::Complete, Outcome::Complete) => Outcome::Complete,
            (Outcome::Nothing, Outcome::Nothing) => Outcome::Nothing,
            _ => Outcome::Partial,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_decide_the_status() {
        assert_eq!(Outcome::of(3, 0).exit_code(), 0);
        assert_eq!(Outcome::of(3, 1).exit_code(), 1);
        assert_eq!(Outcome::of(3, 3).exit_code(), 2);
        assert_eq!(Outcome::of(0, 0).exit_code(), 2);
        assert_eq!(Outcome::Complete.and(Outcome::Nothing), Outcome::Partial);
        assert_eq!(Outcome::Nothing.and(Outcome::Nothing), Outcome::Nothing);
    }
}
