//! Every item's [`ItemState`], with the number of items still waiting for their pickup kept
//! alongside, so the admission limit ([`super::PlannerConfig::max_waiting_per_robot`]) is
//! checked at each request without a scan over every item ever requested (a server's item list
//! only grows).
//!
//! States are changed only through [`ItemStates::set`] and [`ItemStates::push`] (there is no
//! `IndexMut`), which is how the count cannot drift from the states.

use super::ItemState;
use crate::model::ItemIdx;

/// The items' states and how many are [`ItemState::Planned`].
#[derive(Clone, Debug, Default)]
pub(super) struct ItemStates {
    states: Vec<ItemState>,
    waiting: usize,
}

impl ItemStates {
    /// States as given.
    pub(super) fn new(states: Vec<ItemState>) -> ItemStates {
        let waiting = states.iter().filter(|s| is_waiting(s)).count();
        ItemStates { states, waiting }
    }

    /// A new item in state `s`.
    pub(super) fn push(&mut self, s: ItemState) {
        self.waiting += usize::from(is_waiting(&s));
        self.states.push(s);
    }

    /// Item `m` is now in state `s`.
    pub(super) fn set(&mut self, m: ItemIdx, s: ItemState) {
        self.waiting -= usize::from(is_waiting(&self.states[m]));
        self.waiting += usize::from(is_waiting(&s));
        self.states[m] = s;
    }

    /// Items accepted and not yet picked up.
    pub(super) fn waiting(&self) -> usize {
        self.waiting
    }

    pub(super) fn len(&self) -> usize {
        self.states.len()
    }

    pub(super) fn iter(&self) -> std::slice::Iter<'_, ItemState> {
        self.states.iter()
    }
}

impl std::ops::Index<ItemIdx> for ItemStates {
    type Output = ItemState;
    fn index(&self, m: ItemIdx) -> &ItemState {
        &self.states[m]
    }
}

/// Whether an item in state `s` waits for its pickup (counts against the admission limit).
fn is_waiting(s: &ItemState) -> bool {
    matches!(s, ItemState::Planned)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_waiting_count_follows_every_change_of_state() {
        let mut st = ItemStates::new(vec![ItemState::Planned, ItemState::Held(0)]);
        assert_eq!(st.waiting(), 1);
        st.push(ItemState::Planned);
        st.push(ItemState::Rejected("no".into()));
        assert_eq!(st.waiting(), 2);
        st.set(0, ItemState::Held(1));
        assert_eq!(st.waiting(), 1);
        // Planned again (a re-plan keeps it so) and then back: counted once.
        st.set(2, ItemState::Planned);
        assert_eq!(st.waiting(), 1);
        st.set(1, ItemState::Planned);
        assert_eq!(st.waiting(), 2);
        st.set(2, ItemState::Cancelled);
        st.set(1, ItemState::Delivered(crate::units::Time(3.0)));
        assert_eq!(st.waiting(), 0);
        let scanned = st.iter().filter(|s| is_waiting(s)).count();
        assert_eq!(st.waiting(), scanned);
    }
}
