//! Undo / redo of parameter changes (`u`, `Ctrl-R`): the parameters before each change, the
//! changes undone, and a one-line account of the last few changes for the message line.

use crate::model::Params;

/// Changes the one-line history names.
const SHOWN: usize = 3;

/// Changes kept for undo.
const KEPT: usize = 100;

/// One parameter change: the parameters before and after it, and what changed
/// ("gamma 2.1 -> 2.11").
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub before: Params,
    pub after: Params,
    pub what: String,
}

/// The changes that can be undone (newest last) and those undone that can be redone.
#[derive(Debug, Clone, Default)]
pub struct UndoHistory {
    done: Vec<Change>,
    undone: Vec<Change>,
}

impl UndoHistory {
    /// A new change: it can be undone, what was undone can no longer be redone.
    pub fn record(&mut self, change: Change) {
        self.done.push(change);
        if self.done.len() > KEPT {
            self.done.remove(0);
        }
        self.undone.clear();
    }

    /// Take the newest change to undo it (its `before` is what to go back to).
    pub fn undo(&mut self) -> Option<Change> {
        let c = self.done.pop()?;
        self.undone.push(c.clone());
        Some(c)
    }

    /// Take the newest change undone to redo it (its `after` is what to go to).
    pub fn redo(&mut self) -> Option<Change> {
        let c = self.undone.pop()?;
        self.done.push(c.clone());
        Some(c)
    }

    /// Forget everything (a new preset).
    pub fn clear(&mut self) {
        self.done.clear();
        self.undone.clear();
    }

    /// The last few changes, newest first, and how many can be redone:
    /// "history: d 0.2 -> 0 · gamma 2.1 -> 2.11 · 1 to redo".
    pub fn line(&self) -> String {
        let mut parts: Vec<String> = self
            .done
            .iter()
            .rev()
            .take(SHOWN)
            .map(|c| c.what.clone())
            .collect();
        if self.done.len() > SHOWN {
            parts.push(format!("{} earlier", self.done.len() - SHOWN));
        }
        if parts.is_empty() {
            parts.push("nothing to undo".into());
        }
        if !self.undone.is_empty() {
            parts.push(format!("{} to redo", self.undone.len()));
        }
        format!("history: {}", parts.join(" · "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn change(g0: f64, g1: f64) -> Change {
        let before = Params {
            gamma: g0,
            ..Params::default()
        };
        let mut after = before;
        after.gamma = g1;
        Change {
            before,
            after,
            what: format!("gamma {g0} -> {g1}"),
        }
    }

    #[test]
    fn undo_redo_and_a_new_change_forgets_the_redo() {
        let mut h = UndoHistory::default();
        assert!(h.undo().is_none());
        h.record(change(1.0, 2.0));
        h.record(change(2.0, 3.0));
        assert_eq!(h.undo().unwrap().before.gamma, 2.0);
        assert_eq!(h.line(), "history: gamma 1 -> 2 · 1 to redo");
        assert_eq!(h.redo().unwrap().after.gamma, 3.0);
        assert!(h.redo().is_none());
        h.undo();
        h.record(change(2.0, 5.0));
        assert!(h.redo().is_none());
        assert_eq!(h.line(), "history: gamma 2 -> 5 · gamma 1 -> 2");
    }
}
