//! A rectangle dragged with the primary button, as the viewport's box tool and the enlarged
//! camera's draw it: its corners are remembered while the drag lasts, since on the pass the
//! button is released egui no longer says where the press began.

/// The drag in progress.
#[derive(Clone, Copy, Debug, Default)]
pub struct DragRect {
    /// Where the press began and where the pointer is now (points).
    corners: Option<(egui::Pos2, egui::Pos2)>,
}

/// What a pass of the drag gives.
pub enum Dragged {
    /// No primary drag.
    None,
    /// Dragging: the rectangle so far.
    Moving(egui::Pos2, egui::Pos2),
    /// Released: the final rectangle.
    Done(egui::Pos2, egui::Pos2),
}

impl DragRect {
    /// Follows `response` for one pass.
    pub fn follow(&mut self, ui: &egui::Ui, response: &egui::Response) -> Dragged {
        let primary = egui::PointerButton::Primary;
        if response.drag_started_by(primary) {
            let start = ui.input(|i| i.pointer.press_origin());
            self.corners = start.map(|s| (s, s));
        }
        if response.dragged_by(primary)
            && let (Some((start, _)), Some(now)) = (self.corners, response.interact_pointer_pos())
        {
            self.corners = Some((start, now));
        }
        match self.corners {
            Some((a, b)) if response.drag_stopped_by(primary) => {
                self.corners = None;
                Dragged::Done(a, b)
            }
            Some((a, b)) if response.dragged_by(primary) => Dragged::Moving(a, b),
            _ => Dragged::None,
        }
    }
}
