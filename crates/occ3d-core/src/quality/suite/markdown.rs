//! The suite's report as Markdown (`report.md`, and what `quality` and `merge` print): the
//! conditions' mean and worst truth mIoU, then per split the per-class and per-distance tables,
//! the measures' rank correlations, and every scene with the `synth` options that make it.

use std::fmt::Write;

use super::report::{Group, SuiteReport};
use super::spec::Split;

fn num(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

fn rho(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

fn summary_row(out: &mut String, g: &Group) {
    let worst = g
        .worst
        .as_ref()
        .map_or("-".into(), |(name, v)| format!("{v:.2} ({name})"));
    let _ = writeln!(
        out,
        "| {} | {} | {} | {} | {worst} | {} | {} | {:.0} |",
        g.condition,
        g.split,
        g.scenes,
        num(g.mean),
        num(g.mean_overall),
        num(g.mean_geometric_iou),
        g.seconds_per_scene
    );
}

impl SuiteReport {
    /// The report as Markdown.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        out.push_str(
            "Truth mIoU is inside the truth's camera mask, each scene's the official metric over \
             its keyframes; means and worst are over scenes.\n\n",
        );
        out.push_str("| Condition | Split | Scenes | Mean truth mIoU | Worst (scene) | Mean mIoU, whole grid | Mean geometric IoU | s per scene |\n");
        out.push_str("|---|---|---|---|---|---|---|---|\n");
        self.groups.iter().for_each(|g| summary_row(&mut out, g));
        self.totals.iter().for_each(|g| summary_row(&mut out, g));
        for split in [Split::Tune, Split::Test] {
            let groups: Vec<&Group> = self.groups.iter().filter(|g| g.split == split).collect();
            if groups.is_empty() {
                continue;
            }
            self.per_class(&mut out, split, &groups);
            self.by_distance(&mut out, split, &groups);
            self.rank_table(&mut out, split);
        }
        let _ = writeln!(out, "\n### Every scene\n");
        out.push_str("| Scene | Split | Truth mIoU | Whole grid | Geometric IoU | Keyframes | Seconds | `synth` options |\n");
        out.push_str("|---|---|---|---|---|---|---|---|\n");
        for s in &self.scenes {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {:.0} | `{}` |",
                s.name,
                s.split,
                num(s.miou),
                num(s.miou_overall),
                num(s.geometric_iou),
                s.keyframes,
                s.seconds,
                s.synth_args.join(" ")
            );
        }
        out
    }

    fn per_class(&self, out: &mut String, split: Split, groups: &[&Group]) {
        let mut classes: Vec<&str> = Vec::new();
        for g in groups {
            for c in &g.classes {
                if !classes.contains(&c.as_str()) {
                    classes.push(c);
                }
            }
        }
        let _ = writeln!(
            out,
            "\n### Per class, {split} scenes (IoU of each condition's keyframes together)\n"
        );
        let names: Vec<&str> = groups.iter().map(|g| g.condition.as_str()).collect();
        let _ = writeln!(out, "| Class | {} |", names.join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(groups.len()));
        for class in classes {
            let cells: Vec<String> = groups
                .iter()
                .map(|g| match g.classes.iter().position(|c| c == class) {
                    Some(i) => num(g.class_iou[i]),
                    None => "n/a".into(),
                })
                .collect();
            let _ = writeln!(out, "| {class} | {} |", cells.join(" | "));
        }
    }

    fn by_distance(&self, out: &mut String, split: Split, groups: &[&Group]) {
        let _ = writeln!(
            out,
            "\n### By distance from the ego, {split} scenes (mIoU of each condition's keyframes together)\n"
        );
        let _ = writeln!(out, "| Condition | {} |", self.bands.join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(self.bands.len()));
        for g in groups {
            let cells: Vec<String> = g.band_miou.iter().map(|&v| num(v)).collect();
            let _ = writeln!(out, "| {} | {} |", g.condition, cells.join(" | "));
        }
    }

    fn rank_table(&self, out: &mut String, split: Split) {
        let Some((_, rows)) = self.ranking.iter().find(|(s, _)| *s == split) else {
            return;
        };
        let _ = writeln!(
            out,
            "\n### How each label-free measure ranks by truth mIoU, {split} scenes (Spearman rho; 1 = as the truth does)\n"
        );
        out.push_str("| Measure | Keyframes | rho over keyframes | Scenes | rho over scenes |\n");
        out.push_str("|---|---|---|---|---|\n");
        for r in rows {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} |",
                r.measure,
                r.keyframes,
                rho(r.rho_keyframes),
                r.scenes,
                rho(r.rho_scenes)
            );
        }
    }
}
