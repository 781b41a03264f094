//! The inspector's editing state and actions: the document of the shown frame, undo/redo, safe
//! saving with confirmation before unsaved edits are dropped, autosave recovery, and the tools
//! (paint, GO instances, connected components, region refinement). Every change is an
//! `edit::EditCommand` applied through the library's edit model.

use super::Inspector;
use crate::edit::region::refine_region;
use crate::edit::{Document, EditCommand};
use crate::error::{Error, Result};
use crate::label::OccLabel;
use crate::pipeline::config::RefineConfig;
use crate::pipeline::general_objects::general_objects;
use crate::pipeline::refine::MaskedCamera;

/// The paint tool's mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Brush {
    /// Clicks inspect.
    #[default]
    Off,
    /// Clicks set the brush class.
    Paint,
    /// Clicks free voxels.
    Erase,
}

/// Order of the general-object list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GoSort {
    /// By instance id.
    #[default]
    Id,
    /// Largest first.
    Size,
    /// Nearest to the ego first.
    Distance,
}

/// What waits for the user's answer about unsaved edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pending {
    /// Switch to this frame.
    Frame(usize),
    /// Close the window.
    Quit,
}

/// A refined region shown as a diff before it is applied.
pub struct RegionPreview {
    /// The command to apply.
    pub command: EditCommand,
    /// The label as it would be.
    pub label: OccLabel,
    /// Added, removed and relabelled voxels.
    pub counts: [usize; 3],
}

/// Editing state of the inspector.
pub struct Editor {
    /// The document of the shown frame, once edited.
    pub doc: Option<Document>,
    /// Paint mode.
    pub brush: Brush,
    /// Brush radius, voxels.
    pub radius: u32,
    /// Class painted.
    pub class: u8,
    /// Paint through every depth instead of the surface under the cursor.
    pub pierce: bool,
    /// Classes the brush never changes.
    pub protect: [bool; 32],
    /// Only voxels the cameras observe are painted.
    pub camera_visible_only: bool,
    /// Selected general object.
    pub go_selected: Option<u16>,
    /// Order of the GO list.
    pub go_sort: GoSort,
    /// Class for relabelling.
    pub relabel_class: u8,
    /// Instance to merge into the selected one.
    pub merge_from: Option<u16>,
    /// Region box, voxel indices (inclusive).
    pub region: ([usize; 3], [usize; 3]),
    /// Refinement parameters of the region tool.
    pub refine: RefineConfig,
    /// The previewed region result.
    pub preview: Option<RegionPreview>,
    /// A question about unsaved edits.
    pub pending: Option<Pending>,
    /// An autosave exists for the shown frame: offer recovery.
    pub offer_recovery: bool,
    /// Result of the last action.
    pub message: Option<String>,
}

impl Default for Editor {
    fn default() -> Self {
        Editor {
            doc: None,
            brush: Brush::Off,
            radius: 1,
            class: 0,
            pierce: false,
            protect: [false; 32],
            camera_visible_only: false,
            go_selected: None,
            go_sort: GoSort::Id,
            relabel_class: 4,
            merge_from: None,
            region: ([90, 90, 0], [110, 110, 15]),
            refine: RefineConfig::default(),
            preview: None,
            pending: None,
            offer_recovery: false,
            message: None,
        }
    }
}

impl Inspector {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.editor
            .doc
            .as_ref()
            .is_some_and(|d| d.session.is_dirty())
    }

    /// The editing state.
    pub fn editor(&self) -> &Editor {
        &self.editor
    }

    /// The editing state, mutably (tool options).
    pub fn editor_mut(&mut self) -> &mut Editor {
        &mut self.editor
    }

    fn document(&mut self) -> Result<&mut Document> {
        if self.editor.doc.is_none() {
            let frame = self
                .frame
                .as_ref()
                .ok_or_else(|| Error::Invalid("no frame to edit".into()))?;
            self.editor.doc = Some(Document::with_label(
                &frame.frame.label,
                frame.label.clone(),
            )?);
        }
        Ok(self.editor.doc.as_mut().expect("just made"))
    }

    /// Applies `command` from `tool`; returns the voxels changed.
    pub fn apply_edit(&mut self, tool: &str, command: EditCommand) -> Result<usize> {
        let doc = self.document()?;
        let n = doc.session.apply(tool, command)?;
        doc.autosave()?;
        self.after_edit();
        Ok(n)
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) -> bool {
        let done = self.editor.doc.as_mut().is_some_and(|d| d.session.undo());
        if done {
            self.autosave_and_refresh();
        }
        done
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) -> bool {
        let done = self.editor.doc.as_mut().is_some_and(|d| d.session.redo());
        if done {
            self.autosave_and_refresh();
        }
        done
    }

    fn autosave_and_refresh(&mut self) {
        if let Some(Err(e)) = self.editor.doc.as_ref().map(|d| d.autosave()) {
            self.error = Some(e.to_string());
        }
        self.after_edit();
    }

    fn after_edit(&mut self) {
        if let (Some(doc), Some(frame)) = (&self.editor.doc, &mut self.frame) {
            frame.label = doc.session.label().clone();
        }
        self.editor.preview = None;
        self.scene_dirty = true;
    }

    /// Saves the shown frame's edits (Ctrl+S).
    pub fn save(&mut self) -> Result<()> {
        let Some(doc) = &mut self.editor.doc else {
            return Ok(());
        };
        doc.save()?;
        self.editor.message = Some(format!("saved {}", doc.path.display()));
        Ok(())
    }

    /// The instances marked reviewed (journaled with the edits, so they persist).
    pub fn reviewed(&self) -> std::collections::BTreeSet<u16> {
        self.editor
            .doc
            .as_ref()
            .map(|d| d.reviewed())
            .unwrap_or_default()
    }

    /// Called when a new frame is shown: opens its document (with the journal of earlier
    /// sessions) and offers recovery of an autosave.
    pub(super) fn editor_frame_changed(&mut self) {
        self.editor.doc = self.frame.as_ref().and_then(|f| {
            Document::with_label(&f.frame.label, f.label.clone())
                .map_err(|e| self.error = Some(e.to_string()))
                .ok()
        });
        self.editor.preview = None;
        self.editor.go_selected = None;
        self.editor.offer_recovery = self
            .frame
            .as_ref()
            .is_some_and(|f| Document::has_autosave(&f.frame.label));
    }

    /// Recovers the autosaved session of the shown frame.
    pub fn recover(&mut self) -> Result<()> {
        let path = self
            .frame
            .as_ref()
            .map(|f| f.frame.label.clone())
            .ok_or_else(|| Error::Invalid("no frame".into()))?;
        self.editor.doc = Some(Document::recover(&path)?);
        self.editor.offer_recovery = false;
        self.after_edit();
        Ok(())
    }

    /// Declines recovery: the autosave is deleted.
    pub fn discard_recovery(&mut self) -> Result<()> {
        self.editor.offer_recovery = false;
        match &self.frame {
            Some(f) => Document::discard_autosave(&f.frame.label),
            None => Ok(()),
        }
    }

    /// Paints (or erases) around voxel `flat` with the brush options.
    pub fn paint_at(&mut self, flat: usize) -> Result<usize> {
        let Some(frame) = &self.frame else {
            return Ok(0);
        };
        let label = &frame.label;
        let e = &self.editor;
        let free = label.taxonomy().free_id();
        let class = if e.brush == Brush::Erase {
            free
        } else {
            e.class
        };
        let [ci, cj, ck] = label.grid.unflat(flat);
        let r = e.radius as i64;
        let dims = label.grid.dims;
        let mut voxels = Vec::new();
        let sem = label.semantics.as_slice();
        let (k_lo, k_hi) = if e.pierce {
            (0, dims[2] as i64 - 1)
        } else {
            (ck as i64 - r, ck as i64 + r)
        };
        for di in -r..=r {
            for dj in -r..=r {
                for k in k_lo..=k_hi {
                    let dk = if e.pierce { 0 } else { k - ck as i64 };
                    if di * di + dj * dj + dk * dk > r * r {
                        continue;
                    }
                    let (i, j) = (ci as i64 + di, cj as i64 + dj);
                    if i < 0
                        || j < 0
                        || k < 0
                        || i >= dims[0] as i64
                        || j >= dims[1] as i64
                        || k >= dims[2] as i64
                    {
                        continue;
                    }
                    let f = label.grid.flat([i as usize, j as usize, k as usize]);
                    let s = sem[f];
                    let visible = !e.camera_visible_only || label.mask_camera.as_slice()[f] != 0;
                    if s != free && !e.protect[s as usize] && visible {
                        voxels.push(f as u32);
                    }
                }
            }
        }
        let tool = if e.brush == Brush::Erase {
            "erase"
        } else {
            "paint"
        };
        self.apply_edit(tool, EditCommand::SetClass { voxels, class })
    }

    /// Relabels the 26-connected component of same-class voxels containing `flat`.
    pub fn relabel_component(&mut self, flat: usize, class: u8) -> Result<usize> {
        let Some(frame) = &self.frame else {
            return Ok(0);
        };
        let label = &frame.label;
        let own = label.semantics.as_slice()[flat];
        if own == label.taxonomy().free_id() {
            return Err(Error::Invalid("the clicked voxel is free".into()));
        }
        let ids = general_objects(&label.semantics, own, 1)?;
        let id = ids.as_slice()[flat];
        let voxels = ids
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, v)| **v == id)
            .map(|(i, _)| i as u32)
            .collect();
        self.apply_edit("component-relabel", EditCommand::SetClass { voxels, class })
    }

    /// Whether region refinement can run on the shown frame, or why not.
    pub fn region_refinable(&self) -> std::result::Result<(), &'static str> {
        match &self.frame {
            None => Err("no frame loaded"),
            Some(f) if !f.cameras.iter().any(|c| c.mask.is_some()) => Err(
                "only labels are loaded: refinement needs the scene's cameras and 2D masks (open a generate output beside its scene)",
            ),
            Some(_) => Ok(()),
        }
    }

    /// Computes the refined region as a preview (not applied).
    pub fn preview_region(&mut self) -> Result<[usize; 3]> {
        self.region_refinable()
            .map_err(|e| Error::Invalid(e.into()))?;
        let frame = self.frame.as_ref().expect("checked");
        let masked: Vec<MaskedCamera> = frame
            .cameras
            .iter()
            .filter_map(|c| {
                c.mask.as_ref().map(|m| MaskedCamera {
                    camera: c.camera.clone(),
                    mask: m.clone(),
                })
            })
            .collect();
        let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
        let (min, max) = self.editor.region;
        let command = refine_region(
            &frame.label,
            &masked,
            &cameras,
            &self.editor.refine,
            min,
            max,
        )?;
        let mut label = frame.label.clone();
        command.apply(&mut label)?;
        let free = label.taxonomy().free_id();
        let mut counts = [0; 3];
        for (a, b) in label
            .semantics
            .as_slice()
            .iter()
            .zip(frame.label.semantics.as_slice())
        {
            match (*a != free, *b != free) {
                (true, false) => counts[0] += 1,
                (false, true) => counts[1] += 1,
                (true, true) if a != b => counts[2] += 1,
                _ => {}
            }
        }
        self.editor.preview = Some(RegionPreview {
            command,
            label,
            counts,
        });
        self.scene_dirty = true;
        Ok(counts)
    }

    /// Applies the previewed region.
    pub fn apply_preview(&mut self) -> Result<usize> {
        match self.editor.preview.take() {
            Some(p) => self.apply_edit("refine-region", p.command),
            None => Ok(0),
        }
    }

    /// Drops the preview.
    pub fn discard_preview(&mut self) {
        self.editor.preview = None;
        self.scene_dirty = true;
    }
}
