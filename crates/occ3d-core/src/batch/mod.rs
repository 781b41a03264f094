//! Dataset-scale generation: which scenes one task of an array job takes ([`shard`]), a
//! fingerprint of a scene's inputs and configuration ([`fingerprint`]), the record each finished
//! scene leaves beside its labels ([`scene_record`]), generating one scene with skip-on-rerun
//! ([`run`]), merging the records of every shard into the release index ([`merge`]), and a
//! whole run of a task over its scenes ([`generate`]).

pub mod fingerprint;
pub mod generate;
pub mod merge;
pub mod run;
pub mod scene_record;
pub mod shard;
