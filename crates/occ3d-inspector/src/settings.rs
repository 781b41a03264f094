//! Settings that persist between runs (through eframe's storage): theme, palette, layer
//! defaults, camera overlay opacity and the last opened path (where file dialogs start).

use std::path::PathBuf;

use occ3d_render::Layer;

/// Key under which the settings are stored.
pub const KEY: &str = "occ3d-studio-settings";

/// Window theme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Theme {
    /// Dark.
    #[default]
    Dark,
    /// Light.
    Light,
}

/// Persisted settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Window theme.
    pub theme: Theme,
    /// Ground and background classes drawn muted so that objects stand out.
    pub muted_background: bool,
    /// The layer a newly opened source starts in.
    pub default_layer: Layer,
    /// Mask layers draw free unobserved voxels only as the grid floor.
    pub unobserved_floor_only: bool,
    /// Voxel opacity over camera images.
    pub overlay_opacity: f32,
    /// The last path opened.
    pub last_path: Option<PathBuf>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            theme: Theme::Dark,
            muted_background: false,
            default_layer: Layer::Semantics,
            unobserved_floor_only: true,
            overlay_opacity: 0.5,
            last_path: None,
        }
    }
}

impl Settings {
    /// A native file dialog starting in the folder of the last opened path.
    pub fn file_dialog(&self) -> rfd::FileDialog {
        let dialog = rfd::FileDialog::new();
        let dir = self.last_path.as_ref().map(|p| {
            if p.is_dir() {
                p.clone()
            } else {
                p.parent().map(PathBuf::from).unwrap_or_default()
            }
        });
        match dir {
            Some(d) if d.is_dir() => dialog.set_directory(d),
            _ => dialog,
        }
    }
}
