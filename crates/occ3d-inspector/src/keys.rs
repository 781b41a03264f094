//! The keyboard shortcuts: one table that both the key handling and the F1 help overlay read,
//! so the overlay cannot list a key that does nothing or miss one that does something.

use egui::Key;
use occ3d_core::review::state::Status;
use occ3d_render::Layer;

use super::select::SelectTool;

/// What a shortcut does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Show the next frame.
    NextFrame,
    /// Show the previous frame.
    PreviousFrame,
    /// Bird's-eye view on or off.
    ToggleBev,
    /// Reset the view.
    ResetView,
    /// Show a layer.
    Layer(Layer),
    /// Open the screenshot export.
    Screenshot,
    /// Save the edits.
    Save,
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Open a label file.
    OpenFile,
    /// Open a folder.
    OpenFolder,
    /// Show or hide the shortcut overlay.
    Help,
    /// Set the shown frame's review status (saved at once to the root's `review.json`).
    Review(Status),
    /// Show the next unreviewed frame.
    NextUnreviewed,
    /// Draw with this selection tool (or stop, when it is the one in use).
    SelectTool(SelectTool),
    /// Select nothing.
    ClearSelection,
    /// Draw the compared label set B instead of the shown labels, or back.
    FlickerAB,
}

/// A key with the modifiers it needs. Without Ctrl the chord matches only while no Ctrl (or
/// Cmd) is held; Shift is required when `shift` and ignored otherwise, so Ctrl+Shift chords
/// come before their Ctrl-only twins in [`SHORTCUTS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chord {
    /// The key.
    pub key: Key,
    /// Ctrl (Cmd on macOS) held.
    pub ctrl: bool,
    /// Shift held.
    pub shift: bool,
}

const fn plain(key: Key) -> Chord {
    Chord {
        key,
        ctrl: false,
        shift: false,
    }
}

const fn ctrl(key: Key) -> Chord {
    Chord {
        key,
        ctrl: true,
        shift: false,
    }
}

const fn ctrl_shift(key: Key) -> Chord {
    Chord {
        key,
        ctrl: true,
        shift: true,
    }
}

/// One shortcut: its chords, its command and the overlay's description.
pub struct Shortcut {
    /// Any of these triggers it.
    pub chords: &'static [Chord],
    /// What it does.
    pub command: Command,
    /// The help overlay's text.
    pub help: &'static str,
}

/// Every keyboard shortcut, in the order the overlay lists them (and chords are matched).
pub const SHORTCUTS: &[Shortcut] = &[
    Shortcut {
        chords: &[plain(Key::ArrowLeft), plain(Key::PageUp), plain(Key::P)],
        command: Command::PreviousFrame,
        help: "previous frame",
    },
    Shortcut {
        chords: &[plain(Key::ArrowRight), plain(Key::PageDown), plain(Key::N)],
        command: Command::NextFrame,
        help: "next frame",
    },
    Shortcut {
        chords: &[plain(Key::B)],
        command: Command::ToggleBev,
        help: "bird's-eye view on / off",
    },
    Shortcut {
        chords: &[plain(Key::R)],
        command: Command::ResetView,
        help: "reset the view",
    },
    Shortcut {
        chords: &[plain(Key::Num1)],
        command: Command::Layer(Layer::Semantics),
        help: "semantics",
    },
    Shortcut {
        chords: &[plain(Key::Num2)],
        command: Command::Layer(Layer::LidarMask),
        help: "LiDAR mask",
    },
    Shortcut {
        chords: &[plain(Key::Num3)],
        command: Command::Layer(Layer::CameraMask),
        help: "camera mask",
    },
    Shortcut {
        chords: &[plain(Key::Num4)],
        command: Command::Layer(Layer::Flow),
        help: "flow (colour by direction and speed)",
    },
    Shortcut {
        chords: &[ctrl_shift(Key::S)],
        command: Command::Screenshot,
        help: "export a screenshot",
    },
    Shortcut {
        chords: &[ctrl(Key::S)],
        command: Command::Save,
        help: "save the edits (keeps labels.orig.npz, writes the journal)",
    },
    Shortcut {
        chords: &[ctrl_shift(Key::Z), ctrl(Key::Y)],
        command: Command::Redo,
        help: "redo",
    },
    Shortcut {
        chords: &[ctrl(Key::Z)],
        command: Command::Undo,
        help: "undo",
    },
    Shortcut {
        chords: &[ctrl_shift(Key::O)],
        command: Command::OpenFolder,
        help: "open a folder",
    },
    Shortcut {
        chords: &[ctrl(Key::O)],
        command: Command::OpenFile,
        help: "open a file",
    },
    Shortcut {
        chords: &[plain(Key::O)],
        command: Command::Review(Status::Ok),
        help: "review: this frame is ok",
    },
    Shortcut {
        chords: &[plain(Key::F)],
        command: Command::Review(Status::NeedsFix),
        help: "review: this frame needs a fix",
    },
    Shortcut {
        chords: &[plain(Key::X)],
        command: Command::Review(Status::Fixed),
        help: "review: this frame was fixed",
    },
    Shortcut {
        chords: &[plain(Key::U)],
        command: Command::Review(Status::Unreviewed),
        help: "review: back to unreviewed",
    },
    Shortcut {
        chords: &[plain(Key::J)],
        command: Command::NextUnreviewed,
        help: "jump to the next unreviewed frame",
    },
    Shortcut {
        chords: &[plain(Key::M)],
        command: Command::SelectTool(SelectTool::Box),
        help: "select with a box (bird's-eye view) / stop",
    },
    Shortcut {
        chords: &[plain(Key::L)],
        command: Command::SelectTool(SelectTool::Lasso),
        help: "select with a lasso (bird's-eye view) / stop",
    },
    Shortcut {
        chords: &[plain(Key::G)],
        command: Command::SelectTool(SelectTool::Gizmo),
        help: "select with the region box's 3D gizmo / stop",
    },
    Shortcut {
        chords: &[ctrl(Key::D)],
        command: Command::ClearSelection,
        help: "select nothing",
    },
    Shortcut {
        chords: &[plain(Key::V)],
        command: Command::FlickerAB,
        help: "compare: show B instead of A / A again",
    },
    Shortcut {
        chords: &[plain(Key::F1), plain(Key::Questionmark)],
        command: Command::Help,
        help: "this help",
    },
];

/// Keys held down rather than pressed, and pointer gestures (the overlay lists them too).
pub const GESTURES: &[(&str, &str)] = &[
    ("Left drag", "orbit"),
    ("Right / middle / Shift + drag", "pan"),
    ("Wheel", "zoom"),
    (
        "W A S D",
        "fly forward / left / back / right (Shift: faster)",
    ),
    ("Q / E", "fly down / up"),
    (
        "Click a voxel",
        "pin it (height above ground, distance from the last click), highlight its object",
    ),
    (
        "Hover / click a camera pixel",
        "probe / pin the voxel its ray meets; a click enlarges the camera",
    ),
    ("Click (paint / erase on)", "paint or erase with the brush"),
    (
        "Ctrl + drag in bird's-eye view",
        "draw the region tool's box",
    ),
    (
        "Drag (box tool, bird's-eye view)",
        "select a box between the z-slice's heights",
    ),
    (
        "Click / double click (lasso)",
        "place a corner / close the lasso (Enter closes, Esc drops)",
    ),
    (
        "Drag a gizmo handle (gizmo tool)",
        "a face's: resize along its axis (Shift: move along it); the centre's: move over the ground",
    ),
    (
        "Shift / Ctrl + box or lasso",
        "add to / subtract from the selection",
    ),
    ("Legend: checkbox / solo", "hide a class / show only it"),
    ("Esc", "close this help"),
];

impl Chord {
    /// Whether a press of `key` with `modifiers` is this chord.
    pub fn matches(&self, key: Key, modifiers: egui::Modifiers) -> bool {
        key == self.key && modifiers.command == self.ctrl && (!self.shift || modifiers.shift)
    }

    /// `Ctrl+Shift+S`, `→`.
    pub fn text(&self) -> String {
        let mut s = String::new();
        if self.ctrl {
            s += "Ctrl+";
        }
        if self.shift {
            s += "Shift+";
        }
        // Symbols the bundled fonts have (egui's own arrow symbols are not in them).
        s + match self.key {
            Key::ArrowLeft => "←",
            Key::ArrowRight => "→",
            Key::Questionmark => "?",
            k => k.name(),
        }
    }
}

impl Shortcut {
    /// The chords as the overlay shows them: `← / PageUp / P`.
    pub fn keys_text(&self) -> String {
        let texts: Vec<String> = self.chords.iter().map(Chord::text).collect();
        texts.join(" / ")
    }
}

/// The command of a key press, if any.
pub fn command_for(key: Key, modifiers: egui::Modifiers) -> Option<Command> {
    SHORTCUTS
        .iter()
        .find(|s| s.chords.iter().any(|c| c.matches(key, modifiers)))
        .map(|s| s.command)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ctrl_shift_chords_win_over_their_ctrl_twins_and_plain_keys_need_no_ctrl() {
        let m = |command, shift| egui::Modifiers {
            ctrl: command,
            command,
            shift,
            ..Default::default()
        };
        assert_eq!(
            command_for(Key::S, m(true, true)),
            Some(Command::Screenshot)
        );
        assert_eq!(command_for(Key::S, m(true, false)), Some(Command::Save));
        assert_eq!(command_for(Key::S, m(false, false)), None, "plain S flies");
        assert_eq!(command_for(Key::Z, m(true, true)), Some(Command::Redo));
        assert_eq!(command_for(Key::Z, m(true, false)), Some(Command::Undo));
        assert_eq!(
            command_for(Key::N, m(false, true)),
            Some(Command::NextFrame)
        );
        assert_eq!(command_for(Key::N, m(true, false)), None);
        assert_eq!(SHORTCUTS[0].keys_text(), "← / PageUp / P");
        let undo = SHORTCUTS.iter().find(|s| s.command == Command::Undo);
        assert_eq!(undo.unwrap().keys_text(), "Ctrl+Z");
    }

    #[test]
    fn no_chord_is_bound_twice() {
        let chords: Vec<&Chord> = SHORTCUTS.iter().flat_map(|s| s.chords).collect();
        for (i, a) in chords.iter().enumerate() {
            assert!(!chords[i + 1..].contains(a), "{} is bound twice", a.text());
        }
    }
}
