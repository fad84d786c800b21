//! MCAP recordings (`run --mcap FILE`): the run as Foxglove, PlotJuggler or
//! any MCAP reader opens it — the signals, one message per CSV row, and the
//! scene in 3D: every drawn part's pose as `foxglove.FrameTransforms`, its
//! geometry once as a `foxglove.SceneUpdate` (the triangles the renderer
//! draws, from the same assets and the same instances, [`clip::scene_instances`]),
//! the ropes and overlay lines as line lists each frame. docs/recordings.md.
//!
//! Messages are JSON with JSON Schemas (MCAP's `json` / `jsonschema`
//! encodings), uncompressed chunks (no C compression library in the build).
//! Log times are simulated times, so a recording is as deterministic as the
//! run: the same scene gives the same bytes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use anyhow::{Context, Result, anyhow};

use super::clip;
use crate::assets::ASSET_NAMES;
use crate::mechanics::CranePoses;
use crate::model::Model;
use crate::output::StreamFile;
use crate::output::csv::RowSink;

/// The signals' topic: one message per output row, the CSV's columns.
pub const SIGNALS_TOPIC: &str = "/signals";
/// The drawn parts' poses, one message per frame.
pub const TRANSFORMS_TOPIC: &str = "/tf";
/// The geometry: parts as they appear (and go), the lines each frame.
pub const SCENE_TOPIC: &str = "/scene";
/// The frame every pose is given in: the twin's world frame (x east, y
/// north, z up from the calm sea surface, metres; docs/vessel-motion.md).
pub const WORLD_FRAME: &str = "world";
/// Schema names: Foxglove's for the scene (it recognises them by name).
pub const SIGNALS_SCHEMA: &str = "cranetwin.Signals";
const TRANSFORMS_SCHEMA: &str = "foxglove.FrameTransforms";
const SCENE_SCHEMA: &str = "foxglove.SceneUpdate";
/// Width of the drawn ropes and overlay lines [m].
const LINE_THICKNESS_M: f64 = 0.08;

/// A mesh as triangle lists, one per material colour (RGBA): the vertices
/// of its triangles, three by three.
type ColouredTriangles = Vec<([f32; 4], Vec<[f32; 3]>)>;

/// A recording being written. Shared between the signal stream (its rows,
/// [`Recording::rows`]) and the frame hook (the poses); finished once by
/// [`Recording::finish`].
pub struct Recording {
    /// `None` once finished.
    writer: Option<mcap::Writer<StreamFile>>,
    path: PathBuf,
    /// Channel ids: signals, transforms, scene.
    channels: [u16; 3],
    sequence: [u32; 3],
    /// Each signal column's JSON key (`"name":`).
    keys: Vec<String>,
    /// Every asset's triangles (by mesh id).
    meshes: Vec<ColouredTriangles>,
    /// The parts drawn now: entity name → (mesh id, scale baked into its points).
    shown: BTreeMap<String, (usize, [f32; 3])>,
    /// The first error; the recording stops writing at it.
    error: Option<String>,
}

impl std::fmt::Debug for Recording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recording")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// A recording shared by the run's two writers.
pub type SharedRecording = Arc<Mutex<Recording>>;

/// The lock, whatever a panicking holder left (the recording's own state
/// stays consistent: each write is whole or recorded as the error).
pub fn lock(r: &SharedRecording) -> MutexGuard<'_, Recording> {
    r.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A JSON Schema's text for a plain object of properties.
fn object_schema(title: &str, description: &str, properties: &serde_json::Value) -> Vec<u8> {
    serde_json::json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
    })
    .to_string()
    .into_bytes()
}

/// JSON Schema pieces of Foxglove's message types (field names and types
/// as Foxglove's schema definitions give them).
mod schema {
    use serde_json::{Value, json};

    pub fn time() -> Value {
        json!({"type": "object", "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
    }
    pub fn vector3() -> Value {
        json!({"type": "object", "title": "foxglove.Vector3", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
    }
    pub fn quaternion() -> Value {
        json!({"type": "object", "title": "foxglove.Quaternion", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"},
            "z": {"type": "number"}, "w": {"type": "number"}}})
    }
    pub fn color() -> Value {
        json!({"type": "object", "title": "foxglove.Color", "properties": {
            "r": {"type": "number"}, "g": {"type": "number"},
            "b": {"type": "number"}, "a": {"type": "number"}}})
    }
    pub fn pose() -> Value {
        json!({"type": "object", "title": "foxglove.Pose", "properties": {
            "position": vector3(), "orientation": quaternion()}})
    }
    pub fn frame_transforms() -> Value {
        json!({"transforms": {"type": "array", "items": {
            "type": "object", "title": "foxglove.FrameTransform", "properties": {
                "timestamp": time(),
                "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"},
                "translation": vector3(),
                "rotation": quaternion()}}}})
    }
    pub fn scene_update() -> Value {
        let array = |title: &str, properties: Value| {
            json!({"type": "array", "items": {"type": "object", "title": title,
                "properties": properties}})
        };
        let points = json!({"type": "array", "items": vector3()});
        let colors = json!({"type": "array", "items": color()});
        let indices = json!({"type": "array", "items": {"type": "integer", "minimum": 0}});
        json!({
            "deletions": array("foxglove.SceneEntityDeletion", json!({
                "timestamp": time(),
                "type": {"oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
                "id": {"type": "string"}})),
            "entities": array("foxglove.SceneEntity", json!({
                "timestamp": time(),
                "frame_id": {"type": "string"},
                "id": {"type": "string"},
                "lifetime": time(),
                "frame_locked": {"type": "boolean"},
                "metadata": array("foxglove.KeyValuePair", json!({
                    "key": {"type": "string"}, "value": {"type": "string"}})),
                "arrows": {"type": "array"},
                "cubes": {"type": "array"},
                "spheres": {"type": "array"},
                "cylinders": {"type": "array"},
                "lines": array("foxglove.LinePrimitive", json!({
                    "type": {"oneOf": [{"title": "LINE_STRIP", "const": 0},
                        {"title": "LINE_LOOP", "const": 1}, {"title": "LINE_LIST", "const": 2}]},
                    "pose": pose(),
                    "thickness": {"type": "number", "minimum": 0},
                    "scale_invariant": {"type": "boolean"},
                    "points": points.clone(),
                    "color": color(),
                    "colors": colors.clone(),
                    "indices": indices.clone()})),
                "triangles": array("foxglove.TriangleListPrimitive", json!({
                    "pose": pose(),
                    "points": points,
                    "color": color(),
                    "colors": colors,
                    "indices": indices})),
                "texts": {"type": "array"},
                "models": {"type": "array"}}))
        })
    }
}

/// `{"sec":…,"nsec":…}` of a simulated time [s] (never negative).
fn time_json(t_s: f64) -> serde_json::Value {
    let ns = log_time_ns(t_s);
    serde_json::json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// A simulated time [s] as MCAP's log time [ns].
pub fn log_time_ns(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

/// An f32 as the f64 of its shortest text (JSON writes f64s: `0.02f32`
/// would otherwise be written `0.019999999552965164`).
fn short(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::NAN)
}

fn point(p: [f32; 3]) -> serde_json::Value {
    serde_json::json!({"x": short(p[0]), "y": short(p[1]), "z": short(p[2])})
}

fn colour(c: [f32; 4]) -> serde_json::Value {
    serde_json::json!({"r": short(c[0]), "g": short(c[1]), "b": short(c[2]), "a": short(c[3])})
}

const IDENTITY_POSE: fn() -> serde_json::Value = || {
    serde_json::json!({"position": {"x": 0.0, "y": 0.0, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
};

/// An entity of the scene: its frame, id and primitives (the rest empty).
fn entity(
    t_s: f64,
    frame: &str,
    id: &str,
    lines: Vec<serde_json::Value>,
    triangles: Vec<serde_json::Value>,
) -> serde_json::Value {
    serde_json::json!({
        "timestamp": time_json(t_s),
        "frame_id": frame,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": true,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": lines,
        "triangles": triangles,
        "texts": [], "models": [],
    })
}

impl Recording {
    /// Starts the recording at `path` for `model`'s signals, with the meshes
    /// of `assets_dir`.
    pub fn create(path: &Path, model: &Model, assets_dir: &Path) -> Result<SharedRecording> {
        let file = StreamFile::create(path)?;
        let context = || format!("cannot write the recording {}", path.display());
        let options = mcap::WriteOptions::new()
            .compression(None)
            .library(format!("cranetwin {}", env!("CARGO_PKG_VERSION")))
            // written in one pass: a FIFO or device takes it too
            .disable_seeking(true);
        let mut writer = options.create(file).with_context(context)?;
        let columns: serde_json::Map<String, serde_json::Value> = model
            .signals
            .iter()
            .map(|s| {
                let unit = if s.unit.is_empty() { "1" } else { s.unit };
                (
                    s.name.clone(),
                    serde_json::json!({"type": "number", "description": format!("{} [{unit}]", s.description)}),
                )
            })
            .collect();
        let signals_schema = object_schema(
            SIGNALS_SCHEMA,
            &format!(
                "the signals of scene `{}`, one message per output row ({} s), the columns of the signals CSV",
                model.name, model.solver.output_interval_s
            ),
            &serde_json::Value::Object(columns),
        );
        let transforms_schema = object_schema(
            TRANSFORMS_SCHEMA,
            "An array of FrameTransform messages",
            &schema::frame_transforms(),
        );
        let scene_schema = object_schema(
            SCENE_SCHEMA,
            "An update to the entities displayed in a 3D scene",
            &schema::scene_update(),
        );
        let no_metadata = BTreeMap::new();
        let mut channel = |name: &str, schema: &[u8], topic: &str| -> Result<u16> {
            let id = writer
                .add_schema(name, "jsonschema", schema)
                .with_context(context)?;
            writer
                .add_channel(id, topic, "json", &no_metadata)
                .with_context(context)
        };
        let crane = matches!(model.plant, crate::model::Plant::Crane(_));
        let mut channels = [
            channel(SIGNALS_SCHEMA, &signals_schema, SIGNALS_TOPIC)?,
            0,
            0,
        ];
        // a hydraulics bench has no scene: its signals only
        if crane {
            channels[1] = channel(TRANSFORMS_SCHEMA, &transforms_schema, TRANSFORMS_TOPIC)?;
            channels[2] = channel(SCENE_SCHEMA, &scene_schema, SCENE_TOPIC)?;
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "cranetwin".into(),
                metadata: BTreeMap::from([
                    ("scene".into(), model.name.clone()),
                    (
                        "mechanics_step_s".into(),
                        model.solver.mechanics_step_s.to_string(),
                    ),
                    (
                        "output_interval_s".into(),
                        model.solver.output_interval_s.to_string(),
                    ),
                    ("world_frame".into(), WORLD_FRAME.into()),
                ]),
            })
            .with_context(context)?;
        let meshes = if crane {
            clip::asset_files(assets_dir)
                .iter()
                .map(|p| crate::render::load_glb(p).map(|v| by_colour(&v)))
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        Ok(Arc::new(Mutex::new(Self {
            writer: Some(writer),
            path: path.to_path_buf(),
            channels,
            sequence: [0; 3],
            keys: model
                .signals
                .iter()
                .map(|s| format!("{}:", serde_json::Value::String(s.name.clone())))
                .collect(),
            meshes,
            shown: BTreeMap::new(),
            error: None,
        })))
    }

    /// The signal rows' sink for the run's stream (beside the CSV's).
    pub fn rows(shared: &SharedRecording) -> Box<dyn RowSink + Send> {
        Box::new(Rows(Arc::clone(shared)))
    }

    /// Writes one message on channel `k` (0 signals, 1 transforms, 2 scene).
    fn write(&mut self, k: usize, t_s: f64, data: &[u8]) -> Result<()> {
        if let Some(e) = &self.error {
            return Err(anyhow!("{e}"));
        }
        let Some(writer) = self.writer.as_mut() else {
            return Err(anyhow!(
                "the recording {} is already finished",
                self.path.display()
            ));
        };
        let time = log_time_ns(t_s);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[k],
            sequence: self.sequence[k],
            log_time: time,
            publish_time: time,
        };
        self.sequence[k] = self.sequence[k].wrapping_add(1);
        if let Err(e) = writer.write_to_known_channel(&header, data) {
            let e = format!("cannot write the recording {}: {e}", self.path.display());
            self.error = Some(e.clone());
            return Err(anyhow!(e));
        }
        Ok(())
    }

    /// One signal row (column 0 is `t`).
    fn signal_row(&mut self, row: &[f64]) -> Result<()> {
        let mut json = String::with_capacity(row.len() * 28);
        json.push('{');
        for (i, (key, v)) in self.keys.iter().zip(row).enumerate() {
            if i > 0 {
                json.push(',');
            }
            json.push_str(key);
            if v.is_finite() {
                // the shortest text that reads back to the same f64
                let _ = write!(json, "{v:?}");
            } else {
                json.push_str("null");
            }
        }
        json.push('}');
        self.write(0, row.first().copied().unwrap_or(0.0), json.as_bytes())
    }

    /// The scene at frame time `t_s` [s]: the parts' poses, the parts that
    /// appear (their geometry) or go, and the lines.
    pub fn frame(&mut self, model: &Model, t_s: f64, poses: &CranePoses) -> Result<()> {
        let stamp = time_json(t_s);
        let mut transforms = Vec::new();
        let mut appear = Vec::new();
        let mut lines: BTreeMap<usize, Vec<serde_json::Value>> = BTreeMap::new();
        let mut seen: BTreeMap<String, (usize, [f32; 3])> = BTreeMap::new();
        let mut counts = [0usize; ASSET_NAMES.len()];
        for inst in clip::scene_instances(model, poses) {
            let m = &inst.world_from_mesh;
            if inst.line {
                // the unit mesh along x from the translation: a segment
                let a = m.w_axis.truncate();
                let b = a + m.x_axis.truncate();
                let entry = lines.entry(inst.mesh).or_default();
                entry.push(point(a.to_array()));
                entry.push(point(b.to_array()));
                continue;
            }
            let Some(count) = counts.get_mut(inst.mesh) else {
                continue;
            };
            let name = match *count {
                0 => ASSET_NAMES[inst.mesh].to_string(),
                k => format!("{}_{k}", ASSET_NAMES[inst.mesh]),
            };
            *count += 1;
            let (scale, rotation, translation) = m.to_scale_rotation_translation();
            let scale = scale.to_array();
            let same = |s: &[f32; 3]| {
                s.iter()
                    .zip(&scale)
                    .all(|(a, b)| (a - b).abs() <= 1e-6 * b.abs().max(1.0))
            };
            if !self
                .shown
                .get(&name)
                .is_some_and(|(mesh, s)| *mesh == inst.mesh && same(s))
            {
                appear.push(self.part_entity(t_s, &name, inst.mesh, scale));
            }
            transforms.push(serde_json::json!({
                "timestamp": stamp,
                "parent_frame_id": WORLD_FRAME,
                "child_frame_id": name,
                "translation": point(translation.to_array()),
                "rotation": {"x": short(rotation.x), "y": short(rotation.y),
                    "z": short(rotation.z), "w": short(rotation.w)},
            }));
            seen.insert(name, (inst.mesh, scale));
        }
        let deletions: Vec<serde_json::Value> = self
            .shown
            .keys()
            .filter(|k| !seen.contains_key(*k))
            .map(|k| serde_json::json!({"timestamp": stamp, "type": 0, "id": k}))
            .collect();
        self.shown = seen;
        let lines: Vec<serde_json::Value> = lines
            .into_iter()
            .map(|(mesh, points)| {
                let c = self
                    .meshes
                    .get(mesh)
                    .and_then(|m| m.first())
                    .map_or([0.1, 0.1, 0.1, 1.0], |(c, _)| *c);
                serde_json::json!({
                    "type": 2,
                    "pose": IDENTITY_POSE(),
                    "thickness": LINE_THICKNESS_M,
                    "scale_invariant": false,
                    "points": points,
                    "color": colour(c),
                    "colors": [],
                    "indices": [],
                })
            })
            .collect();
        // the lines entity is replaced each frame (an empty one clears it)
        appear.push(entity(t_s, WORLD_FRAME, "lines", lines, Vec::new()));
        let transforms = serde_json::json!({ "transforms": transforms }).to_string();
        self.write(1, t_s, transforms.as_bytes())?;
        let scene = serde_json::json!({"deletions": deletions, "entities": appear}).to_string();
        self.write(2, t_s, scene.as_bytes())
    }

    /// A part's entity: its mesh's triangles, scaled, in its own frame.
    fn part_entity(&self, t_s: f64, name: &str, mesh: usize, scale: [f32; 3]) -> serde_json::Value {
        let triangles = self
            .meshes
            .get(mesh)
            .map(|parts| {
                parts
                    .iter()
                    .map(|(c, vertices)| {
                        let points: Vec<serde_json::Value> = vertices
                            .iter()
                            .map(|v| point([v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]]))
                            .collect();
                        serde_json::json!({
                            "pose": IDENTITY_POSE(),
                            "points": points,
                            "color": colour(*c),
                            "colors": [],
                            "indices": [],
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        entity(t_s, name, name, Vec::new(), triangles)
    }

    /// Completes the file (summary, footer; renamed into place). The first
    /// error of the run's writes, or of this, is returned.
    pub fn finish(&mut self) -> Result<()> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        if let Some(e) = self.error.take() {
            // dropped unfinished: its temporary file goes
            drop(writer.into_inner());
            return Err(anyhow!(e));
        }
        writer
            .finish()
            .with_context(|| format!("cannot write the recording {}", self.path.display()))?;
        writer.into_inner().finish_file()
    }
}

/// Triangle vertices (the renderer's: position, normal, colour, …) grouped
/// by colour, in first-seen order.
fn by_colour(vertices: &[[f32; 12]]) -> ColouredTriangles {
    let mut out: ColouredTriangles = Vec::new();
    for v in vertices {
        let c = [v[6], v[7], v[8], v[9]];
        match out.iter_mut().find(|(k, _)| *k == c) {
            Some((_, list)) => list.push([v[0], v[1], v[2]]),
            None => out.push((c, vec![[v[0], v[1], v[2]]])),
        }
    }
    out
}

/// The recording's end of the signal stream.
#[derive(Debug)]
struct Rows(SharedRecording);

impl RowSink for Rows {
    fn write_line(&mut self, _header: &str) -> Result<()> {
        // the columns are the recording's schema, written at its start
        Ok(())
    }

    fn write_row(&mut self, _line: &str, row: &[f64]) -> Result<()> {
        lock(&self.0).signal_row(row)
    }

    fn finish(self: Box<Self>) -> Result<()> {
        // the recording is finished with its frames (Recording::finish)
        Ok(())
    }
}
