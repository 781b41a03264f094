//! What a panel is: a struct that owns its own state and, once per pass, shows itself from the
//! read-only [`State`] and answers with the [`Action`]s its widgets asked for. The app lays the
//! panels out and applies their actions; no panel changes the state itself.

use super::action::Action;
use super::state::State;

/// A panel of the inspector.
pub trait Panel {
    /// Shows the panel in `ui` for this pass; the changes asked for.
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action>;
}
