//! The instance list as a component: its three filters (text, verdict,
//! error category), the rows they leave visible, the selection, the marks a
//! run targets, and the scroll window the drawing keeps. The app decides
//! which rows pass the filters (it holds the runs and the prompt scope); the
//! list keeps its own rules: the selection is always a visible row, marks
//! outlive a filter, the window follows the selection.

use std::cell::Cell;
use std::collections::BTreeSet;

/// Which instances the verdict filter keeps (cycled with `v`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerdictFilter {
    All,
    Failed,
    Passed,
    /// Pass/fail differs between the current run and the baseline.
    Changed,
    /// No reply in the current run.
    Unscored,
}

impl VerdictFilter {
    pub fn next(self) -> Self {
        match self {
            VerdictFilter::All => VerdictFilter::Failed,
            VerdictFilter::Failed => VerdictFilter::Passed,
            VerdictFilter::Passed => VerdictFilter::Changed,
            VerdictFilter::Changed => VerdictFilter::Unscored,
            VerdictFilter::Unscored => VerdictFilter::All,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            VerdictFilter::All => "all",
            VerdictFilter::Failed => "failed",
            VerdictFilter::Passed => "passed",
            VerdictFilter::Changed => "changed since baseline",
            VerdictFilter::Unscored => "not scored",
        }
    }
}

/// The list's state. Rows are indices into the app's rows (the dev set, or
/// the prompt file's entries).
#[derive(Debug)]
pub struct InstanceList {
    /// Text the identifier, task name or instruction must contain.
    pub filter: String,
    pub verdict: VerdictFilter,
    /// The error category the current run's record must show.
    pub category: Option<String>,
    /// Rows that pass the filters, in order.
    visible: Vec<usize>,
    /// Position of the selection in `visible`.
    cursor: usize,
    marked: BTreeSet<usize>,
    /// First visible row drawn, and how many rows the last draw showed.
    offset: Cell<usize>,
    height: Cell<usize>,
}

impl InstanceList {
    /// `rows` rows, all visible, the first selected.
    pub fn new(rows: usize) -> InstanceList {
        InstanceList {
            filter: String::new(),
            verdict: VerdictFilter::All,
            category: None,
            visible: (0..rows).collect(),
            cursor: 0,
            marked: BTreeSet::new(),
            offset: Cell::new(0),
            height: Cell::new(20),
        }
    }

    pub fn visible(&self) -> &[usize] {
        &self.visible
    }

    /// Position of the selection among the visible rows.
    pub fn cursor(&self) -> usize {
        self.cursor
    }

    /// The selected row, if the filters leave any.
    pub fn selected(&self) -> Option<usize> {
        self.visible.get(self.cursor).copied()
    }

    pub fn marked(&self) -> &BTreeSet<usize> {
        &self.marked
    }

    /// The rows a run goes over: the marked ones, else the selected one.
    pub fn targets(&self) -> Vec<usize> {
        if self.marked.is_empty() {
            self.selected().into_iter().collect()
        } else {
            self.marked.iter().copied().collect()
        }
    }

    /// A new set of rows: the selection back at the top, no marks. The
    /// filters stay; the caller shows the rows that pass them.
    pub fn reset(&mut self) {
        self.cursor = 0;
        self.offset.set(0);
        self.marked.clear();
    }

    /// Marks the selected row, or unmarks it; `false` when nothing is selected.
    pub fn toggle_mark(&mut self) -> bool {
        let Some(i) = self.selected() else {
            return false;
        };
        if !self.marked.remove(&i) {
            self.marked.insert(i);
        }
        true
    }

    /// Marks every visible row, or clears the marks when all of them are
    /// marked already; how many rows are marked after.
    pub fn toggle_all_visible(&mut self) -> usize {
        if self.visible.iter().all(|i| self.marked.contains(i)) {
            self.marked.clear();
        } else {
            self.marked.extend(self.visible.iter().copied());
        }
        self.marked.len()
    }

    /// Moves the selection by `delta` rows, stopping at either end;
    /// whether it moved.
    pub fn move_by(&mut self, delta: isize) -> bool {
        if self.visible.is_empty() {
            return false;
        }
        let last = self.visible.len() as isize - 1;
        let next = (self.cursor as isize).saturating_add(delta).clamp(0, last) as usize;
        let moved = next != self.cursor;
        self.cursor = next;
        moved
    }

    /// Shows `visible`; the selection goes to the first row `keep` accepts,
    /// else to the first row.
    pub fn show(&mut self, visible: Vec<usize>, keep: impl Fn(usize) -> bool) {
        self.visible = visible;
        self.cursor = self.visible.iter().position(|&n| keep(n)).unwrap_or(0);
    }

    /// Selects the first visible row `pick` accepts; whether there was one.
    pub fn select(&mut self, pick: impl Fn(usize) -> bool) -> bool {
        match self.visible.iter().position(|&n| pick(n)) {
            Some(pos) => {
                self.cursor = pos;
                true
            }
            None => false,
        }
    }

    /// How many rows a page key moves (the height of the last draw).
    pub fn page(&self) -> usize {
        self.height.get().max(1)
    }

    /// For drawing `height` rows: the first visible row to draw, moved just
    /// enough to keep the selection in view, and remembered with the height.
    pub fn window(&self, height: usize) -> usize {
        self.height.set(height);
        let mut offset = self.offset.get();
        if self.cursor < offset {
            offset = self.cursor;
        } else if height > 0 && self.cursor >= offset + height {
            offset = self.cursor + 1 - height;
        }
        self.offset.set(offset);
        offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_selection_stays_on_a_visible_row_and_marks_outlive_a_filter() {
        let mut list = InstanceList::new(10);
        assert!(list.move_by(3));
        assert_eq!(list.selected(), Some(3));
        assert!(list.toggle_mark());
        assert_eq!(list.targets(), vec![3]);
        list.show(vec![1, 5, 7], |n| n == 3);
        assert_eq!(list.selected(), Some(1), "row 3 is hidden: the first row");
        assert_eq!(list.targets(), vec![3], "the mark stays");
        assert!(!list.move_by(-1), "already at the top");
        assert!(list.move_by(99));
        assert_eq!(list.selected(), Some(7));
        assert_eq!(list.toggle_all_visible(), 4);
        assert_eq!(list.toggle_all_visible(), 0, "all marked: cleared");
        assert_eq!(list.targets(), vec![7], "no marks: the selection");
        list.show(Vec::new(), |_| true);
        assert_eq!(list.selected(), None);
        assert!(!list.toggle_mark() && !list.move_by(1));
        assert!(list.targets().is_empty());
    }

    #[test]
    fn the_window_follows_the_selection_and_a_reset_goes_back_to_the_top() {
        let mut list = InstanceList::new(100);
        assert_eq!(list.window(10), 0);
        list.move_by(15);
        assert_eq!(list.window(10), 6, "the selection on the last drawn row");
        list.move_by(-10);
        assert_eq!(list.window(10), 5, "up past the window's top");
        assert_eq!(list.page(), 10);
        assert!(list.select(|n| n == 42));
        assert!(!list.select(|n| n == 1000));
        list.toggle_mark();
        list.reset();
        assert_eq!((list.selected(), list.window(10)), (Some(0), 0));
        assert!(list.marked().is_empty());
    }
}
