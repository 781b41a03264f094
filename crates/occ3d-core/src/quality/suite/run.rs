//! Running the suite's scenes: for each scene of this task's shard, write the synthetic scene
//! (through the caller's `synthesize`, which knows `synth`'s options), generate its labels with
//! the run's configuration, score them with `check`, and write the scene's record. The run's
//! description, `suite.json`, is written by the first task and must match in every other, so
//! shards of one run cannot mix scenes or configurations; a scene whose record has the run's
//! fingerprint is kept, so a resubmitted task redoes only what is missing.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::record::{SceneResult, StepSeconds};
use super::spec::{SuiteScene, SuiteSpec};
use crate::batch::generate::{GenerateRequest, generate};
use crate::batch::shard::Shard;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::pipeline::Timings;
use crate::quality::check::check_roots;
use crate::visibility::CameraCaster;

/// What a suite run is: the suite, the scenes chosen from it and the pipeline configuration
/// (its file name and text; the defaults when `None`). Stored as `suite.json` in the run folder.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SuiteRun {
    /// The whole suite file.
    pub spec: SuiteSpec,
    /// The scenes this run scores, in suite order.
    pub scenes: Vec<SuiteScene>,
    /// The configuration every scene is generated with: its file and text.
    pub config: Option<(PathBuf, String)>,
}

/// The folders and files of a run folder.
pub struct RunLayout<'a>(pub &'a Path);

impl RunLayout<'_> {
    /// `suite.json`.
    pub fn description(&self) -> PathBuf {
        self.0.join("suite.json")
    }
    /// `scenes/<name>/`.
    pub fn scene(&self, name: &str) -> PathBuf {
        self.0.join("scenes").join(name)
    }
    /// The synthetic dataroot of a scene, removed once scored unless kept.
    pub fn data(&self, name: &str) -> PathBuf {
        self.scene(name).join("data")
    }
    /// The generated release root of a scene.
    pub fn labels(&self, name: &str) -> PathBuf {
        self.scene(name).join("labels")
    }
    /// The scene's record.
    pub fn record(&self, name: &str) -> PathBuf {
        self.scene(name).join("record.json")
    }
    /// `report.json` and `report.md`.
    pub fn report(&self, ext: &str) -> PathBuf {
        self.0.join(format!("report.{ext}"))
    }
}

/// How to run.
pub struct RunOptions<'a> {
    /// The run folder.
    pub out: &'a Path,
    /// This task's share of the scenes.
    pub shard: Shard,
    /// Redo scenes whose record is current.
    pub force: bool,
    /// Keep each scene's synthetic dataroot (`scenes/<name>/data`) after scoring.
    pub keep_data: bool,
    /// Who casts the camera rays of generation.
    pub cameras_cast_by: &'a dyn CameraCaster,
    /// Writes the scene a suite scene describes into an empty dataroot folder.
    pub synthesize: &'a (dyn Fn(&SuiteScene, &Path) -> Result<()> + Sync),
    /// Told what happens to each scene.
    pub on_scene: &'a (dyn Fn(&SuiteScene, SceneEvent<'_>) + Sync),
}

/// What happens to a scene of a run.
pub enum SceneEvent<'a> {
    /// It is about to be written, generated and scored.
    Started,
    /// It was scored.
    Scored(&'a SceneResult),
    /// Its record was current and is kept.
    Kept(&'a SceneResult),
}

impl SuiteRun {
    /// The fingerprint of a scene's result: the scene, the configuration and the library
    /// version. (A change to the code within one version is not seen: score a new build into a
    /// new folder, or pass `force`.)
    pub fn fingerprint(&self, scene: &SuiteScene) -> String {
        let mut h = blake3::Hasher::new();
        h.update(concat!("occ3d-core ", env!("CARGO_PKG_VERSION"), "\n").as_bytes());
        h.update(
            serde_json::to_string(&(scene, &self.config))
                .expect("serialisable")
                .as_bytes(),
        );
        h.finalize().to_hex().to_string()
    }

    /// The record of `scene` in the run folder when it was scored for this run (its scene and
    /// fingerprint match); `None` when there is none, or it is stale.
    pub fn current_record(
        &self,
        layout: &RunLayout<'_>,
        scene: &SuiteScene,
    ) -> Result<Option<SceneResult>> {
        let record = SceneResult::read(&layout.record(&scene.name))?;
        Ok(record.filter(|r| r.fingerprint == self.fingerprint(scene) && r.scene == *scene))
    }

    /// Writes `suite.json` into `out`, or checks that the one there describes this run.
    pub fn claim(&self, out: &Path) -> Result<()> {
        let path = RunLayout(out).description();
        match SuiteRun::read(&path) {
            Ok(other) if other == *self => Ok(()),
            Ok(_) => Err(Error::bad_file(
                &path,
                "describes another suite run (other scenes, suite or configuration); score this \
                 one into another folder",
            )),
            Err(Error::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
                let json = serde_json::to_string_pretty(self).expect("serialisable");
                write_atomic(&path, json.as_bytes())
            }
            Err(e) => Err(e),
        }
    }

    /// Reads a run's `suite.json`.
    pub fn read(path: &Path) -> Result<SuiteRun> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::bad_file(path, format!("not a suite run description: {e}")))
    }

    /// Scores this task's scenes (claiming the folder first); returns their results in order.
    pub fn run(&self, o: &RunOptions<'_>) -> Result<Vec<SceneResult>> {
        self.claim(o.out)?;
        let layout = RunLayout(o.out);
        let mut results = Vec::new();
        for scene in o.shard.take(&self.scenes) {
            if !o.force
                && let Some(kept) = self.current_record(&layout, scene)?
            {
                (o.on_scene)(scene, SceneEvent::Kept(&kept));
                results.push(kept);
                continue;
            }
            (o.on_scene)(scene, SceneEvent::Started);
            let result = self.score(scene, self.fingerprint(scene), o)?;
            result.write(&layout.record(&scene.name))?;
            if !o.keep_data {
                let data = layout.data(&scene.name);
                std::fs::remove_dir_all(&data).map_err(|e| Error::io(&data, e))?;
            }
            (o.on_scene)(scene, SceneEvent::Scored(&result));
            results.push(result);
        }
        Ok(results)
    }

    fn score(
        &self,
        scene: &SuiteScene,
        fingerprint: String,
        o: &RunOptions<'_>,
    ) -> Result<SceneResult> {
        let layout = RunLayout(o.out);
        let dir = layout.scene(&scene.name);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        }
        let (data, labels) = (layout.data(&scene.name), layout.labels(&scene.name));
        let mut seconds = StepSeconds::default();
        let t = Instant::now();
        (o.synthesize)(scene, &data)?;
        seconds.synth = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let timings = Timings::default();
        let request = GenerateRequest {
            root: &data,
            out: &labels,
            version: None,
            config: self.config.clone(),
            scenes: Vec::new(),
            shard: (Shard::WHOLE, "the suite scene"),
            force: true,
            flow: false,
            cameras_cast_by: o.cameras_cast_by,
            timings: &timings,
        };
        let summary = generate(&request, &|_| {})?;
        if let Some(f) = summary.failures.first() {
            return Err(Error::Invalid(format!(
                "suite scene {}: generation failed ({} failures; first: {f}), so it has no score",
                scene.name,
                summary.failures.len()
            )));
        }
        seconds.generate = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let (report, taxonomy) = check_roots(&[labels], None)?;
        seconds.check = t.elapsed().as_secs_f64();
        SceneResult::of_report(scene, fingerprint, (&report, taxonomy), seconds)
    }
}
