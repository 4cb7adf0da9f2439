//! What the recognition models and worlds share as POMDPs.

/// Implements [`pomdp_core::Pomdp`] for a recognition model or world `$ty` whose actions are its
/// field `actions` and whose state's visible part is its field `visible`: undiscounted (an episode
/// ends with its classify action) and terminal once the visible part has a label. Further items of
/// the trait (an `is_available`, say) follow the associated types.
macro_rules! recognition_pomdp {
    ($ty:ty { State = $state:ty, Action = $action:ty, Observation = $obs:ty } $($item:tt)*) => {
        impl ::pomdp_core::Pomdp for $ty {
            type State = $state;
            type Action = $action;
            type Observation = $obs;

            fn actions(&self) -> &[$action] {
                &self.actions
            }
            fn discount(&self) -> f64 {
                1.0
            }
            fn is_terminal(&self, s: &$state) -> bool {
                s.visible.label.is_some()
            }
            $($item)*
        }
    };
}
pub(crate) use recognition_pomdp;
