//! The quality suite: a fixed set of synthetic scenes over conditions (clean, pose noise,
//! calibration error, LiDAR motion, each realism flag, long scenes, the Waymo rig), split into
//! tune and test seeds (`spec.rs`); each scene written, generated and scored against its exact
//! truth by one task of a possibly sharded run (`run.rs`), into a record (`record.rs`); the
//! records merged into the report (`report.rs`), written as Markdown (`markdown.rs`).

pub mod markdown;
pub mod record;
pub mod report;
pub mod run;
pub mod spec;
