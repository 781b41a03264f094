//! The editing panels: history with undo/redo, the paint brush, the general-object list
//! (select, frame, relabel, merge, split by the region box, mark reviewed), the region tool
//! (refine with preview, apply or discard), and the dialogs about unsaved edits and recovery.

use super::editing::{Brush, GoSort, Pending};
use super::{Inspector, Orbit};
use occ3d_core::edit::EditCommand;
use occ3d_core::edit::command::split_by_box;
use occ3d_core::edit::voxel_box::VoxelBox;
use occ3d_core::pipeline::config::UnmatchedRays;

fn class_picker(ui: &mut egui::Ui, id: &str, class: &mut u8, names: &[&'static str]) {
    egui::ComboBox::from_id_salt(id)
        .selected_text(names.get(*class as usize).copied().unwrap_or("?"))
        .show_ui(ui, |ui| {
            for (i, n) in names.iter().enumerate() {
                ui.selectable_value(class, i as u8, *n);
            }
        });
}

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    let Some(frame) = &app.frame else { return };
    let tax = frame.label.taxonomy();
    let names: Vec<&'static str> = tax.classes.iter().map(|c| c.name).collect();
    let mut list = frame.stats.instances();
    let mut result: Option<occ3d_core::error::Result<usize>> = None;

    ui.heading("Edit");
    ui.horizontal(|ui| {
        let (undo, redo) = app.editor.doc.as_ref().map_or((false, false), |d| {
            (
                !d.session.history().is_empty(),
                !d.session.redoable().is_empty(),
            )
        });
        if ui.add_enabled(undo, egui::Button::new("Undo")).clicked() {
            app.undo();
        }
        if ui.add_enabled(redo, egui::Button::new("Redo")).clicked() {
            app.redo();
        }
        if ui
            .add_enabled(app.is_dirty(), egui::Button::new("Save  Ctrl+S"))
            .clicked()
            && let Err(e) = app.save()
        {
            app.error = Some(e.to_string());
        }
    });
    egui::CollapsingHeader::new("History")
        .default_open(true)
        .show(ui, |ui| match &app.editor.doc {
            Some(d) if !d.session.history().is_empty() || !d.session.redoable().is_empty() => {
                ui.weak(format!(
                    "{} edits, {:.1} KB of deltas",
                    d.session.history().len() + d.session.redoable().len(),
                    d.session.history_bytes() as f64 / 1024.0
                ));
                for a in d.session.history() {
                    ui.label(format!("{}: {}", a.tool, a.command.name()));
                }
                for a in d.session.redoable().iter().rev() {
                    ui.weak(format!("(undone) {}: {}", a.tool, a.command.name()));
                }
            }
            _ => {
                ui.weak("no edits");
            }
        });

    egui::CollapsingHeader::new("Paint").show(ui, |ui| {
        let e = &mut app.editor;
        ui.horizontal(|ui| {
            ui.radio_value(&mut e.brush, Brush::Off, "off");
            ui.radio_value(&mut e.brush, Brush::Paint, "paint");
            ui.radio_value(&mut e.brush, Brush::Erase, "erase");
        });
        class_picker(ui, "brush-class", &mut e.class, &names[..names.len() - 1]);
        let shape = &mut e.shape;
        ui.add(egui::Slider::new(&mut shape.radius, 0..=6).text("radius (voxels)"));
        ui.checkbox(&mut shape.pierce, "pierce: every depth of the columns");
        ui.checkbox(&mut shape.camera_visible_only, "only camera-visible voxels");
        ui.label("protect classes:");
        ui.horizontal_wrapped(|ui| {
            for (i, n) in names.iter().enumerate().take(names.len() - 1) {
                ui.checkbox(&mut shape.protect[i], *n);
            }
        });
    });

    egui::CollapsingHeader::new("General objects").show(ui, |ui| {
        if list.is_empty() {
            ui.weak("no general-object instances in this frame");
        }
        ui.horizontal(|ui| {
            ui.label("sort by");
            ui.radio_value(&mut app.editor.go_sort, GoSort::Id, "id");
            ui.radio_value(&mut app.editor.go_sort, GoSort::Size, "size");
            ui.radio_value(&mut app.editor.go_sort, GoSort::Distance, "distance");
        });
        match app.editor.go_sort {
            GoSort::Id => {}
            GoSort::Size => list.sort_by_key(|i| std::cmp::Reverse(i.voxels)),
            GoSort::Distance => list.sort_by(|a, b| a.distance.total_cmp(&b.distance)),
        }
        let mut select = None;
        egui::Grid::new("go-list").striped(true).show(ui, |ui| {
            for inst in &list {
                let sel = app.editor.go_selected == Some(inst.id);
                if ui
                    .selectable_label(
                        sel,
                        format!(
                            "GO {} · {} voxels · {:.1} m",
                            inst.id, inst.voxels, inst.distance
                        ),
                    )
                    .clicked()
                {
                    select = Some(inst.id);
                }
                let mut mark = app.reviewed().contains(&inst.id);
                if ui.checkbox(&mut mark, "reviewed").changed() {
                    let command = EditCommand::MarkReviewed {
                        instance: inst.id,
                        reviewed: mark,
                    };
                    result = Some(app.apply_edit("go-review", command));
                }
                ui.end_row();
            }
        });
        if let Some(id) = select {
            app.editor.go_selected = Some(id);
            if let Some(inst) = list.iter().find(|i| i.id == id) {
                app.orbit = Orbit {
                    target: inst.centroid,
                    distance: 15.0,
                    ..app.orbit
                };
            }
            app.highlight_instance(Some(id));
        }
        if let Some(id) = app.editor.go_selected {
            ui.horizontal(|ui| {
                ui.label(format!("GO {id} as"));
                class_picker(
                    ui,
                    "go-class",
                    &mut app.editor.relabel_class,
                    &names[..names.len() - 1],
                );
                if ui.button("Relabel").clicked() {
                    let class = app.editor.relabel_class;
                    result = Some(app.apply_edit(
                        "go-relabel",
                        EditCommand::RelabelInstance {
                            instance: id,
                            class,
                        },
                    ));
                }
            });
            ui.horizontal(|ui| {
                let others: Vec<u16> = list.iter().map(|i| i.id).filter(|&o| o != id).collect();
                egui::ComboBox::from_id_salt("go-merge")
                    .selected_text(
                        app.editor
                            .merge_from
                            .map_or("merge…".into(), |m| format!("GO {m}")),
                    )
                    .show_ui(ui, |ui| {
                        for o in others {
                            ui.selectable_value(
                                &mut app.editor.merge_from,
                                Some(o),
                                format!("GO {o}"),
                            );
                        }
                    });
                if let Some(m) = app.editor.merge_from
                    && ui.button("Merge into selected").clicked()
                {
                    app.editor.merge_from = None;
                    result = Some(app.apply_edit(
                        "go-merge",
                        EditCommand::MergeInstances { keep: id, merge: m },
                    ));
                }
            });
            if ui
                .button("Split off the part inside the region box")
                .clicked()
            {
                let (min, max) = app.editor.region;
                let label = &app.frame.as_ref().expect("shown").label;
                let command = split_by_box(label, id, &VoxelBox { min, max });
                result = Some(app.apply_edit("go-split", command));
            }
        }
    });

    egui::CollapsingHeader::new("Region").show(ui, |ui| {
        let dims = app.frame.as_ref().map_or([1; 3], |f| f.label.grid.dims);
        let (min, max) = &mut app.editor.region;
        for (a, axis) in ["i", "j", "k"].iter().enumerate() {
            ui.horizontal(|ui| {
                ui.label(*axis);
                ui.add(egui::DragValue::new(&mut min[a]).range(0..=dims[a] - 1));
                ui.label("to");
                ui.add(egui::DragValue::new(&mut max[a]).range(0..=dims[a] - 1));
            });
        }
        let r = &mut app.editor.refine;
        ui.add(egui::Slider::new(&mut r.min_free_fraction, 0.0..=1.0).text("min free fraction"));
        ui.horizontal(|ui| {
            ui.radio_value(&mut r.unmatched, UnmatchedRays::Keep, "keep unmatched rays");
            ui.radio_value(&mut r.unmatched, UnmatchedRays::FreeTraversed, "free them");
        });
        let refinable = app.region_refinable();
        let button = ui.add_enabled(refinable.is_ok(), egui::Button::new("Refine region"));
        if let Err(why) = refinable {
            ui.weak(why);
        }
        if button.clicked() {
            result = Some(app.preview_region().map(|c| c.total()));
        }
        if let Some(p) = &app.editor.preview {
            ui.label(format!(
                "preview: {} added · {} removed · {} relabelled",
                p.counts.added, p.counts.removed, p.counts.relabelled
            ));
            ui.horizontal(|ui| {
                if ui.button("Apply").clicked() {
                    result = Some(app.apply_preview());
                }
                if ui.button("Discard").clicked() {
                    app.discard_preview();
                }
            });
        }
    });
    if let Some(flat) = app
        .probe
        .selected()
        .map(|s| app.frame.as_ref().map(|f| f.label.grid.flat(s.ijk)))
    {
        ui.horizontal(|ui| {
            ui.label("clicked component as");
            class_picker(
                ui,
                "component-class",
                &mut app.editor.relabel_class,
                &names[..names.len() - 1],
            );
            if ui.button("Relabel component").clicked()
                && let Some(flat) = flat
            {
                let class = app.editor.relabel_class;
                result = Some(app.relabel_component(flat, class));
            }
        });
    }
    match result {
        Some(Ok(n)) => app.editor.message = Some(format!("{n} voxels changed")),
        Some(Err(e)) => app.editor.message = Some(format!("error: {e}")),
        None => {}
    }
    if let Some(m) = &app.editor.message {
        ui.label(m);
    }
}

/// The modal questions: unsaved edits before switching frame or quitting, and recovery of an
/// autosaved session.
pub fn dialogs(app: &mut Inspector, ctx: &egui::Context) {
    if let Some(pending) = app.editor.pending {
        let mut answer = None;
        egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
            ui.heading("Unsaved edits");
            ui.label("This frame has edits that are not saved.");
            ui.horizontal(|ui| {
                if ui.button("Save").clicked() {
                    answer = Some(0);
                }
                if ui.button("Discard").clicked() {
                    answer = Some(1);
                }
                if ui.button("Cancel").clicked() {
                    answer = Some(2);
                }
            });
        });
        if let Some(a) = answer {
            app.editor.pending = None;
            let proceed = match a {
                0 => match app.save() {
                    Ok(()) => true,
                    Err(e) => {
                        app.error = Some(e.to_string());
                        false
                    }
                },
                1 => {
                    // Discarded on purpose: no recovery offer next time.
                    if let Some(doc) = app.editor.doc.take()
                        && let Err(e) = occ3d_core::edit::Document::discard_autosave(&doc.path)
                    {
                        app.error = Some(e.to_string());
                    }
                    true
                }
                _ => false,
            };
            if proceed {
                match pending {
                    Pending::Frame(i) => app.go_to(i),
                    Pending::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
                }
            }
        }
    }
    if app.editor.offer_recovery {
        let mut answer = None;
        egui::Modal::new(egui::Id::unique("recover")).show(ctx, |ui| {
            ui.heading("Recover unsaved edits?");
            ui.label("An earlier session left unsaved edits of this frame (autosaved journal).");
            ui.horizontal(|ui| {
                if ui.button("Recover").clicked() {
                    answer = Some(true);
                }
                if ui.button("Discard them").clicked() {
                    answer = Some(false);
                }
            });
        });
        let r = match answer {
            Some(true) => app.recover(),
            Some(false) => app.discard_recovery(),
            None => Ok(()),
        };
        if let Err(e) = r {
            app.error = Some(e.to_string());
        }
    }
}
