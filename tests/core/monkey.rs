//! The monkey: seeded random input driven through the real window (egui_kittest on the
//! software adapter) over a writable copy of a root: clicks and drags anywhere, wheel turns,
//! every shortcut but the file dialogs', clicks on any button, checkbox, radio button or combo
//! box of any panel (so every tool, both scopes and the dialogs get their turn). It checks that
//! nothing panics and that after every save, of one keyframe or a scene edit's several, each
//! saved file's journal replayed on its `labels.orig.npz` gives the saved file exactly, as
//! `apply-edits` does; at the end `apply-edits` itself replays each edited file.
//!
//! `OCC3D_MONKEY_EVENTS` (default 2,000), `OCC3D_MONKEY_SEED` (default 1) and
//! `OCC3D_MONKEY_ROOT` (a generated root to copy; default the bundled sample) set the run; the
//! issue's long runs are `OCC3D_MONKEY_EVENTS=10000` over the bundled sample, a 40-keyframe
//! synthetic root and the real extract's generated root.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use occ3d_core::edit::EditSession;
use occ3d_core::edit::journal::{Op, journal_path, original_path, read_journal};
use occ3d_core::inspect::Source;
use occ3d_core::io::load_label;
use occ3d_core::rng::Rng;
use occ3d_inspector::Inspector;

use crate::common::{copy_dir, set_source, temp_dir};
use crate::inspector::{bundled_sample, inspector, wait_for};
use crate::scene_edits::replays_alone;

/// Widgets the monkey leaves alone: they open native file dialogs (which would wait for a
/// person), close the window, or write screenshots outside the test's folder.
fn off_limits(label: &str) -> bool {
    label.contains('…')
        || ["Quit", "Export", "Write"]
            .iter()
            .any(|w| label.contains(w))
}

/// Keys the monkey presses: every shortcut's key, Enter and Esc (the lasso), the fly keys.
const KEYS: &[egui::Key] = &[
    egui::Key::ArrowLeft,
    egui::Key::ArrowRight,
    egui::Key::B,
    egui::Key::R,
    egui::Key::Num1,
    egui::Key::Num2,
    egui::Key::Num3,
    egui::Key::Num4,
    egui::Key::M,
    egui::Key::L,
    egui::Key::G,
    egui::Key::V,
    egui::Key::O,
    egui::Key::F,
    egui::Key::X,
    egui::Key::U,
    egui::Key::J,
    egui::Key::F1,
    egui::Key::Enter,
    egui::Key::Escape,
    egui::Key::W,
    egui::Key::A,
];

/// The widgets that open the tools' sections, choose a tool or scope, or edit: the monkey
/// favours them now and then, since among every panel's widgets (a 41-frame root's queue has a
/// row per frame) it would seldom reach one, and edits are what saves check.
const TOOL_WIDGETS: &[&str] = &[
    "Select",
    "Paint",
    "General objects",
    "Region",
    "History",
    "paint",
    "erase",
    "box  M",
    "lasso  L",
    "gizmo  G",
    "this keyframe",
    "the whole scene",
    "Select the region box",
    "Relabel",
    "Relabel component",
    "Fill free voxels",
    "Erase",
    "Make one general object",
    "Merge into selected",
    "Split off the part inside the region box",
    "Refine inside (region parameters)",
    "Apply",
    "Apply to the scene",
];

/// Chords with Ctrl: save, undo, redo, select nothing (not open: a file dialog).
const CTRL_KEYS: &[egui::Key] = &[egui::Key::S, egui::Key::Z, egui::Key::Y, egui::Key::D];

/// Each label file's modification time and length.
fn stamps(files: &[PathBuf]) -> BTreeMap<PathBuf, (SystemTime, u64)> {
    files
        .iter()
        .filter_map(|f| {
            let m = std::fs::metadata(f).ok()?;
            Some((f.clone(), (m.modified().ok()?, m.len())))
        })
        .collect()
}

/// The saved file `path` is its original with its journal replayed; `trail` is what the last
/// events were, for the message.
fn replays(path: &Path, event: usize, trail: &VecDeque<String>) {
    let entries = read_journal(&journal_path(path)).unwrap();
    let mut label = load_label(original_path(path)).unwrap();
    EditSession::replay(&mut label, &entries).unwrap();
    let saved = load_label(path).unwrap();
    if label != saved {
        let differ = (0..saved.grid.len())
            .filter(|&f| {
                label.semantics.as_slice()[f] != saved.semantics.as_slice()[f]
                    || label.mask_camera.as_slice()[f] != saved.mask_camera.as_slice()[f]
                    || label.mask_lidar.as_slice()[f] != saved.mask_lidar.as_slice()[f]
            })
            .count();
        let tools: Vec<&str> = entries
            .iter()
            .map(|e| match &e.op {
                Op::Apply(a) => a.tool.as_str(),
                Op::Undo => "undo",
                Op::Redo => "redo",
            })
            .collect();
        panic!(
            "event {event}: {} does not replay from its journal ({differ} voxels differ; the \
             journal's tools {tools:?}); the last events:\n{}",
            path.display(),
            Vec::from(trail.clone()).join("\n")
        );
    }
}

fn point(r: &mut Rng, window: egui::Vec2) -> egui::Pos2 {
    egui::pos2(
        r.range(1.0, window.x as f64 - 1.0) as f32,
        r.range(1.0, window.y as f64 - 1.0) as f32,
    )
}

/// Clicks a widget picked at random among the enabled buttons, checkboxes, radio buttons and
/// combo boxes whose label `wanted` accepts (none off limits).
fn click_widget(
    h: &mut Harness<'_, Inspector>,
    r: &mut Rng,
    wanted: impl Fn(&str) -> bool,
) -> String {
    let widgets: Vec<String> = h
        .query_all_by(|n| {
            matches!(
                n.role(),
                Role::Button | Role::CheckBox | Role::RadioButton | Role::ComboBox
            ) && !n.is_disabled()
        })
        .filter_map(|n| {
            let label = n.accesskit_node().label().unwrap_or_default();
            (!off_limits(&label) && wanted(&label)).then_some(label)
        })
        .collect();
    let pick = r.below(widgets.len().max(1) as u64) as usize;
    match widgets.get(pick) {
        Some(label) => {
            if let Some(node) = h.query_all_by_label(label).next() {
                node.click();
            }
            format!("click {label:?}")
        }
        None => "no widget to click".into(),
    }
}

/// One random event; what it was.
fn event(h: &mut Harness<'_, Inspector>, r: &mut Rng, window: egui::Vec2) -> String {
    let modifiers = match r.below(6) {
        0 => egui::Modifiers::SHIFT,
        1 => egui::Modifiers::COMMAND,
        _ => egui::Modifiers::NONE,
    };
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers,
    };
    let what = match r.below(12) {
        0..=3 => click_widget(h, r, |_| true),
        4 => click_widget(h, r, |label| {
            TOOL_WIDGETS
                .iter()
                .any(|w| label == *w || label.starts_with(&format!("{w} (")))
        }),
        5 => {
            h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
            "Ctrl+S".into()
        }
        6..=7 => {
            let at = point(r, window);
            h.event(egui::Event::ModifiersChanged(modifiers));
            h.hover_at(at);
            h.run_steps(1);
            h.event(button(at, true));
            h.event(button(at, false));
            h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
            format!("click at {at:?} {modifiers:?}")
        }
        8 => {
            let (a, b) = (point(r, window), point(r, window));
            h.event(egui::Event::ModifiersChanged(modifiers));
            h.hover_at(a);
            h.run_steps(1);
            h.event(button(a, true));
            for n in 1..=3 {
                h.hover_at(a + (b - a) * n as f32 / 3.0);
                h.run_steps(1);
            }
            h.event(button(b, false));
            h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
            format!("drag {a:?} -> {b:?} {modifiers:?}")
        }
        9 => {
            let at = point(r, window);
            let delta = r.range(-120.0, 120.0) as f32;
            h.hover_at(at);
            h.event(egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Point,
                delta: egui::vec2(0.0, delta),
                phase: egui::TouchPhase::Move,
                source: egui::MouseWheelSource::Wheel,
                modifiers: egui::Modifiers::NONE,
            });
            format!("wheel {delta:.0} at {at:?}")
        }
        10 => {
            let key = CTRL_KEYS[r.below(CTRL_KEYS.len() as u64) as usize];
            h.key_press_modifiers(egui::Modifiers::COMMAND, key);
            format!("Ctrl+{key:?}")
        }
        _ => {
            let key = KEYS[r.below(KEYS.len() as u64) as usize];
            h.key_press(key);
            format!("key {key:?}")
        }
    };
    h.run_steps(2);
    what
}

#[test]
fn the_monkey_finds_no_panic_and_every_save_replays_from_its_journal() {
    let env = |k: &str| std::env::var(k).ok();
    let events: usize = env("OCC3D_MONKEY_EVENTS").map_or(2000, |v| v.parse().unwrap());
    let seed: u64 = env("OCC3D_MONKEY_SEED").map_or(1, |v| v.parse().unwrap());
    let dir = temp_dir("monkey");
    let root = dir.path().join("root");
    let from = env("OCC3D_MONKEY_ROOT").map_or_else(bundled_sample, PathBuf::from);
    copy_dir(&from, &root);
    let source = Source::open(&from).unwrap();
    if let Some(scene) = source.scene_root.as_ref() {
        set_source(&root, &scene.canonicalize().unwrap());
    }
    let files: Vec<PathBuf> = Source::open(&root)
        .unwrap()
        .frames
        .iter()
        .map(|f| f.label.clone())
        .collect();
    let window = egui::vec2(1400.0, 900.0);
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", |s| s.frame().is_some());
    let mut r = Rng::new(seed);
    let mut seen = stamps(&files);
    let mut saves = 0;
    let started = std::time::Instant::now();
    let mut trail = VecDeque::new();
    for n in 0..events {
        trail.push_back(format!("{n}: {}", event(&mut h, &mut r, window)));
        if trail.len() > 60 {
            trail.pop_front();
        }
        let now = stamps(&files);
        for (path, stamp) in &now {
            if seen.get(path) != Some(stamp) {
                replays(path, n, &trail);
                saves += 1;
            }
        }
        seen = now;
    }
    let edited: Vec<&PathBuf> = files.iter().filter(|f| journal_path(f).is_file()).collect();
    eprintln!(
        "monkey: {events} events (seed {seed}) in {:.0} s, {saves} saved files checked, {} files edited",
        started.elapsed().as_secs_f64(),
        edited.len()
    );
    drop(h);
    replays_alone(dir.path(), &edited);
}
