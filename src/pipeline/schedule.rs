//! The pipeline's scheduling policy, as pure state: what a free worker does next. The threaded
//! runner ([`super::run`]) and the schedule model ([`super::model`]) drive this same struct, so
//! the model predicts the code rather than a description of it.
//!
//! Objects are prepared (read, decomposed, compiled) in input order and their items (grasp
//! trials) handed out in input order, earliest object first. A free worker
//! - prepares the next object when fewer than `ahead` objects are prepared-but-not-handed-out or
//!   being prepared, or when there is no item to run (an idle worker prepares rather than waits);
//! - else runs the next item of the earliest object that has one;
//! - never starts an object more than `window` objects past the oldest one not yet written, so
//!   the results waiting to be written in order stay bounded.

use std::collections::VecDeque;

/// The policy's two bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Objects kept prepared ahead of the workers (memory: one compiled model each).
    pub ahead: usize,
    /// Objects between the oldest unwritten one and the newest started, inclusive (memory:
    /// their finished results wait to be written in order).
    pub window: usize,
}

impl Limits {
    /// `ahead` = one object per worker; `window` = four per worker and four more.
    pub fn for_workers(workers: usize) -> Limits {
        let workers = workers.max(1);
        Limits { ahead: workers, window: 4 * workers + 4 }
    }
}

/// What a free worker does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    Prepare(usize),
    Run {
        object: usize,
        item: usize,
    },
    /// Nothing to do now; something will come (a preparation finishing, the window moving).
    Wait,
    /// Nothing will come: the worker can stop.
    Finished,
}

/// A prepared object whose items are not all handed out.
#[derive(Debug)]
struct Runnable {
    object: usize,
    next_item: usize,
    items: usize,
}

#[derive(Debug)]
pub struct Schedule {
    limits: Limits,
    objects: usize,
    next_to_prepare: usize,
    preparing: usize,
    /// In object order.
    runnable: VecDeque<Runnable>,
    /// The oldest object not yet written (retired).
    oldest_unwritten: usize,
    stopped: bool,
}

impl Schedule {
    pub fn new(objects: usize, limits: Limits) -> Self {
        assert!(limits.ahead >= 1 && limits.window >= 1, "limits must allow one object");
        Schedule { limits, objects, next_to_prepare: 0, preparing: 0, runnable: VecDeque::new(), oldest_unwritten: 0, stopped: false }
    }

    pub fn next_task(&mut self) -> Task {
        if self.stopped {
            return Task::Finished;
        }
        let pending = self.next_to_prepare < self.objects;
        let in_window = self.next_to_prepare < self.oldest_unwritten + self.limits.window;
        let ahead = self.preparing + self.runnable.len();
        if pending && in_window && (ahead < self.limits.ahead || self.runnable.is_empty()) {
            let object = self.next_to_prepare;
            self.next_to_prepare += 1;
            self.preparing += 1;
            return Task::Prepare(object);
        }
        if let Some(first) = self.runnable.front_mut() {
            let task = Task::Run { object: first.object, item: first.next_item };
            first.next_item += 1;
            if first.next_item == first.items {
                self.runnable.pop_front();
            }
            return task;
        }
        if pending || self.preparing > 0 { Task::Wait } else { Task::Finished }
    }

    /// Object `object` is ready with `items` items (zero: nothing to run, only to write).
    pub fn prepared(&mut self, object: usize, items: usize) {
        self.preparing -= 1;
        if items > 0 {
            // Preparations finish out of order; items are handed out in object order.
            let at = self.runnable.iter().position(|r| r.object > object).unwrap_or(self.runnable.len());
            self.runnable.insert(at, Runnable { object, next_item: 0, items });
        }
    }

    pub fn prepare_failed(&mut self) {
        self.preparing -= 1;
    }

    /// Hands out no more items of `object` (one of them failed).
    pub fn abandon(&mut self, object: usize) {
        self.runnable.retain(|r| r.object != object);
    }

    /// Every object before `object`, and `object` itself, is written.
    pub fn written(&mut self, object: usize) {
        self.oldest_unwritten = self.oldest_unwritten.max(object + 1);
    }

    /// Hands out nothing more, whatever is left (the results could not be written).
    pub fn stop(&mut self) {
        self.stopped = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepares_ahead_then_runs_items_in_object_order() {
        let mut s = Schedule::new(3, Limits { ahead: 1, window: 8 });
        assert_eq!(s.next_task(), Task::Prepare(0));
        // Nothing runnable: an idle worker prepares rather than waits.
        assert_eq!(s.next_task(), Task::Prepare(1));
        s.prepared(1, 1);
        s.prepared(0, 2);
        assert_eq!(s.next_task(), Task::Run { object: 0, item: 0 });
        assert_eq!(s.next_task(), Task::Run { object: 0, item: 1 });
        // Object 1 is the one object ahead: run it before preparing more.
        assert_eq!(s.next_task(), Task::Run { object: 1, item: 0 });
        assert_eq!(s.next_task(), Task::Prepare(2));
    }

    #[test]
    fn the_window_holds_back_objects_until_the_oldest_is_written() {
        let mut s = Schedule::new(4, Limits { ahead: 4, window: 2 });
        assert_eq!(s.next_task(), Task::Prepare(0));
        assert_eq!(s.next_task(), Task::Prepare(1));
        assert_eq!(s.next_task(), Task::Wait, "object 2 lies outside the window");
        s.prepared(0, 0);
        s.prepared(1, 0);
        assert_eq!(s.next_task(), Task::Wait);
        s.written(0);
        assert_eq!(s.next_task(), Task::Prepare(2));
        s.written(1);
        assert_eq!(s.next_task(), Task::Prepare(3));
        s.prepared(2, 0);
        s.prepared(3, 0);
        assert_eq!(s.next_task(), Task::Finished);
    }

    #[test]
    fn an_abandoned_object_hands_out_nothing_more_and_stop_ends_everything() {
        let mut s = Schedule::new(2, Limits { ahead: 2, window: 4 });
        assert_eq!(s.next_task(), Task::Prepare(0));
        s.prepared(0, 3);
        assert_eq!(s.next_task(), Task::Prepare(1));
        assert_eq!(s.next_task(), Task::Run { object: 0, item: 0 });
        s.abandon(0);
        assert_eq!(s.next_task(), Task::Wait, "object 1 is still being prepared");
        s.stop();
        assert_eq!(s.next_task(), Task::Finished);
    }
}
