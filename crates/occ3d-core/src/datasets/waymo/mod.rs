//! Waymo Open Dataset v1 segments: `.tfrecord` files of `Frame` protocol buffers. [`tfrecord`]
//! reads the record framing and its masked CRC32C checks, [`proto`] declares the part of the
//! `Frame` schema the project reads (from the published field numbers), and [`segment`] indexes a
//! segment's records and decodes a frame at a time, on request; [`describe`] summarises a
//! segment for the `scene` subcommand; [`range_image`] turns range images into points; [`camera`]
//! converts camera calibrations and [`classes`] maps Waymo's class sets onto Occ3D-Waymo;
//! [`sequence`] reads a segment as a [`crate::scene::Sequence`] for the pipeline.

pub mod camera;
pub mod classes;
pub mod describe;
pub mod proto;
pub mod range_image;
pub mod segment;
pub mod sequence;
pub mod tfrecord;
