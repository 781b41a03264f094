//! Settings that persist between runs (through eframe's storage): theme, palette, layer
//! defaults, camera overlay opacity and the last opened path.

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
