//! Remembered choices of deterministic rules.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Remembered choices beyond this many are forgotten all at once (a bound on memory, not a cache
/// policy that could change a result).
pub(crate) const MEMO_LIMIT: usize = 1 << 18;

/// The choices of a deterministic rule by key (a visible part), shared by clones. The choice is a
/// function of the key, so remembering it changes no result, whatever the order in which threads
/// fill it. Used by [`crate::rc::RcBase`] and by the greedy rules of [`crate::dc::DcBase`].
#[derive(Debug)]
pub(crate) struct Memo<K, A>(Arc<Mutex<HashMap<K, A>>>);

impl<K, A> Clone for Memo<K, A> {
    fn clone(&self) -> Self {
        Memo(Arc::clone(&self.0))
    }
}

impl<K, A> Default for Memo<K, A> {
    fn default() -> Self {
        Memo(Arc::new(Mutex::new(HashMap::new())))
    }
}

impl<K: std::hash::Hash + Eq, A: Copy> Memo<K, A> {
    /// The remembered choice for `key`, or `choose()` remembered.
    pub(crate) fn get_or(&self, key: K, choose: impl FnOnce() -> A) -> A {
        if let Some(a) = self.0.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return *a;
        }
        let a = choose();
        let mut memo = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if memo.len() >= MEMO_LIMIT {
            memo.clear();
        }
        memo.insert(key, a);
        a
    }
}
