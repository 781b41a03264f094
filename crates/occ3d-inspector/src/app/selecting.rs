//! The selection carried out: shapes drawn in the viewport join the selection anchored to the
//! shown keyframe's pose, the selection is evaluated on the shown keyframe (its voxels drawn
//! highlighted, counted by class) after every shape, filter change, edit and frame switch, and
//! operations on it become edits of the keyframe or, with the scene scope, of every keyframe
//! of its scene, each on the selection evaluated there.

use super::Inspector;
use crate::edit::Scope;
use crate::select::{SelectAction, SelectTool, Selecting};
use occ3d_core::edit::region::refine_selection;
use occ3d_core::edit::selection::{Combine, Region, Shape};
use occ3d_core::edit::selection_op::SelectionOp;
use occ3d_core::edit::voxel_box::VoxelBox;
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::Pose;
use occ3d_render::camera_pick::first_hits;

impl Inspector {
    /// The selection state.
    pub fn selecting(&self) -> &Selecting {
        &self.state.selecting
    }

    /// The selection panel's state.
    pub fn selection_panel_mut(&mut self) -> &mut crate::select::panel::SelectionPanel {
        &mut self.panels.selection
    }

    /// Carries out a selection action; an error goes to the edit panel's message line.
    pub(crate) fn perform_select(&mut self, action: SelectAction) {
        let s = &mut self.state.selecting;
        let result = match action {
            SelectAction::Tool(tool) => {
                s.tool = tool;
                s.lasso.clear();
                Ok(None)
            }
            SelectAction::Draw(region, combine) => {
                self.add_shape(*region, combine);
                Ok(None)
            }
            SelectAction::LassoCorner(c) => {
                s.lasso.push(c);
                Ok(None)
            }
            SelectAction::LassoClose(combine) => {
                let mut polygon = std::mem::take(&mut s.lasso);
                polygon.dedup();
                if let (true, Some(z)) = (polygon.len() >= 3, self.state.slice_heights()) {
                    self.add_shape(Region::Prism { polygon, z }, combine);
                }
                Ok(None)
            }
            SelectAction::LassoCancel => {
                s.lasso.clear();
                Ok(None)
            }
            SelectAction::Through(through) => {
                s.through = through;
                Ok(None)
            }
            SelectAction::DrawOnCamera {
                camera,
                polygon,
                combine,
            } => self.draw_on_camera(camera, polygon, combine).map(|_| None),
            SelectAction::SelectRegionBox(combine) => self
                .region_box_prism()
                .map(|region| self.add_shape(region, combine))
                .map(|_| None),
            SelectAction::GizmoBox => self.gizmo_box().map(|_| None),
            SelectAction::Filter(filter) => {
                s.selection.filter = filter;
                self.reselect();
                Ok(None)
            }
            SelectAction::Clear => {
                self.clear_selection();
                Ok(None)
            }
            SelectAction::Operate(op) => self.operate(op).map(Some),
            SelectAction::Refine => {
                let voxels = self.state.selecting.voxels.clone();
                self.preview_refined(|label, masked, cameras, config| {
                    refine_selection(label, masked, cameras, config, &voxels)
                })
                .map(|c| Some(format!("{} voxels changed in the preview", c.total())))
            }
        };
        match result {
            Ok(Some(m)) => self.state.editor.message = Some(m),
            Ok(None) => {}
            Err(e) => self.state.editor.message = Some(format!("error: {e}")),
        }
    }

    /// Adds a shape drawn in the shown keyframe.
    pub fn add_shape(&mut self, region: Region, combine: Combine) {
        let s = &mut self.state.selecting;
        if combine == Combine::Replace {
            s.gizmo_shape = None;
        }
        s.selection.push(Shape {
            region,
            ego_to_global: s.pose,
            combine,
        });
        s.scene = self
            .state
            .frames
            .frame
            .as_ref()
            .map(|f| f.frame.scene.clone());
        self.reselect();
    }

    /// Adds the shape of `polygon` (pixels) drawn on camera `camera`'s image: its frustum, or
    /// the voxels drawn first under it.
    fn draw_on_camera(
        &mut self,
        camera: usize,
        polygon: Vec<[f64; 2]>,
        combine: Combine,
    ) -> Result<()> {
        let (frame, scene) = (&self.state.frames.frame, &self.state.display.scene);
        let (Some(frame), Some(scene)) = (frame, scene) else {
            return Err(no_frame());
        };
        let cam = &frame
            .cameras
            .get(camera)
            .ok_or_else(|| Error::Invalid(format!("no camera {camera} in this frame")))?
            .camera;
        let region = if self.state.selecting.through {
            Region::Frustum {
                camera: cam.clone(),
                polygon,
            }
        } else {
            Region::Voxels {
                grid: frame.label.grid,
                voxels: first_hits(&scene.grid, &scene.codes, cam, &polygon),
            }
        };
        self.add_shape(region, combine);
        Ok(())
    }

    /// The region tool's box as a prism (its voxels' outer faces).
    fn region_box_prism(&self) -> Result<Region> {
        let frame = self.state.frames.frame.as_ref().ok_or_else(no_frame)?;
        let g = &frame.label.grid;
        let (min, max) = self.state.tools.region;
        let voxels = VoxelBox { min, max };
        if !voxels.fits(g.dims) {
            return Err(Error::Invalid(format!(
                "the region box {min:?}..{max:?} is not inside the grid {:?}",
                g.dims
            )));
        }
        let (lo, hi) = voxels.faces(g);
        Ok(Region::Prism {
            polygon: vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]],
            z: [lo.z, hi.z],
        })
    }

    /// The gizmo's box, released: its shape in the selection takes the region tool's box (drawn
    /// in the shown keyframe), or the box joins the selection as a new shape that adds.
    fn gizmo_box(&mut self) -> Result<()> {
        let region = self.region_box_prism()?;
        let s = &mut self.state.selecting;
        match s.gizmo_shape.filter(|&i| i < s.selection.shapes.len()) {
            Some(i) => {
                let shape = &mut s.selection.shapes[i];
                shape.region = region;
                shape.ego_to_global = s.pose;
                self.reselect();
            }
            None => {
                self.add_shape(region, Combine::Add);
                let s = &mut self.state.selecting;
                s.gizmo_shape = Some(s.selection.shapes.len() - 1);
            }
        }
        Ok(())
    }

    /// Selects nothing.
    pub fn clear_selection(&mut self) {
        let s = &mut self.state.selecting;
        s.selection.shapes.clear();
        s.gizmo_shape = None;
        s.lasso.clear();
        self.reselect();
    }

    /// Evaluates the selection on the shown keyframe and draws its voxels highlighted.
    pub(crate) fn reselect(&mut self) {
        let s = &mut self.state.selecting;
        let had = !s.voxels.is_empty();
        let Some(frame) = &self.state.frames.frame else {
            s.voxels = Default::default();
            s.counts.clear();
            return;
        };
        let started = std::time::Instant::now();
        let voxels = s.selection.voxels(&frame.label, &s.pose);
        s.counts = occ3d_core::edit::selection::counts_by_class(&frame.label, &voxels);
        s.took_ms = started.elapsed().as_secs_f64() * 1e3;
        s.voxels = std::sync::Arc::new(voxels);
        if had || !s.voxels.is_empty() {
            self.state.display.highlight_voxels(frame, &s.voxels);
        }
    }

    /// A new frame is shown: the selection stays when the scope is the scene and the frame is
    /// of the scene it was drawn in (its shapes are anchored to the global frame), and is
    /// dropped otherwise.
    pub(crate) fn selection_frame_changed(&mut self) {
        let (frame, source) = (&self.state.frames.frame, &self.state.frames.source);
        let s = &mut self.state.selecting;
        s.pose = frame
            .as_ref()
            .zip(source.as_ref())
            .and_then(|(f, src)| src.ego_to_global(&f.frame))
            .unwrap_or(Pose::IDENTITY);
        s.lasso.clear();
        let same_scene = frame.as_ref().map(|f| &f.frame.scene) == s.scene.as_ref();
        if !(self.state.tools.scope == Scope::Scene && same_scene) {
            s.selection.shapes.clear();
            s.gizmo_shape = None;
        }
        s.voxels = Default::default();
        self.reselect();
    }

    /// Does `op` to the selection, in the shown keyframe or, with the scene scope, planned for
    /// every keyframe of its scene (previewed first); the outcome for the panel.
    pub fn operate(&mut self, op: SelectionOp) -> Result<String> {
        if self.state.selecting.selection.is_empty() {
            return Err(Error::Invalid("nothing is selected".into()));
        }
        if self.state.tools.scope == Scope::Scene {
            let selection = self.state.selecting.selection.clone();
            let n = self.plan_scene_selection(op, &selection)?;
            return Ok(format!(
                "scene edit previewed: {n} voxels in the keyframes listed, not applied yet"
            ));
        }
        let frame = self.state.frames.frame.as_ref().ok_or_else(no_frame)?;
        let command = op.command(&frame.label, &self.state.selecting.voxels)?;
        let n = self.apply_edit(op.tool(), command)?;
        self.reselect();
        Ok(format!("{n} voxels changed"))
    }

    /// The tool shortcuts: the tool, or off when it is on already.
    pub(crate) fn toggle_tool(&mut self, tool: SelectTool) {
        let now = self.state.selecting.tool;
        let tool = if now == tool { SelectTool::Off } else { tool };
        self.perform_select(SelectAction::Tool(tool));
    }
}

fn no_frame() -> Error {
    Error::Invalid("no frame loaded".into())
}
