//! Offscreen clips: builds a frame description from the crane's poses, renders
//! it, and hands the pixels to two writer threads through bounded queues: one
//! writes PNG frames (atomically), one pipes them into ffmpeg (H.264, yuv420p,
//! bit-exact flags, one thread). Rendering the next frame overlaps writing
//! the last ones.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Quat, Vec3};

use crate::assets::{ASSET_NAMES, mesh_id};
use crate::mechanics::CranePoses;
use crate::model::{CameraKind, CameraModel, Model};
use crate::render::{CameraDesc, FrameDesc, Instance, Renderer};

/// Converts a rapier pose to a glam matrix (f32, for the GPU).
pub fn pose_matrix(p: &glamx::DPose3) -> Mat4 {
    let q = p.rotation;
    let t = p.translation;
    Mat4::from_rotation_translation(
        Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize(),
        Vec3::new(t.x as f32, t.y as f32, t.z as f32),
    )
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

/// The camera of `cam` at time `t_s`, given the crane's poses.
pub fn camera_at(cam: &CameraModel, t_s: f64, poses: &CranePoses) -> CameraDesc {
    let p = poses.tool_point_m;
    let tool_point_m = Vec3::new(p.x as f32, p.y as f32, p.z as f32);
    let (eye_m, target_m) = match cam.kind {
        CameraKind::Fixed { eye_m, target_m } => (v3(eye_m), v3(target_m)),
        CameraKind::Orbit {
            target_m,
            distance_m,
            azimuth_rad,
            elevation_rad,
            rate_rad_s,
        } => {
            let az = azimuth_rad + rate_rad_s * t_s;
            let (c, s) = (elevation_rad.cos(), elevation_rad.sin());
            let offset = [
                distance_m * c * az.cos(),
                distance_m * c * az.sin(),
                distance_m * s,
            ];
            (v3(target_m) + v3(offset), v3(target_m))
        }
        CameraKind::Follow { offset_m, target } => {
            let at = match target {
                crate::model::FollowTarget::Tool => None,
                crate::model::FollowTarget::Hook => poses.hook.map(|h| h.translation),
                crate::model::FollowTarget::SupplyDeck => poses.supply.map(|s| s.translation),
            }
            .map_or(tool_point_m, |t| {
                Vec3::new(t.x as f32, t.y as f32, t.z as f32)
            });
            (at + v3(offset_m), at)
        }
        CameraKind::Cabin => {
            let e = poses
                .king
                .transform_point(glam::DVec3::from_array(crate::model::CABIN_EYE_IN_KING_M));
            // the operator watches the load: the hook, or the tool point without one
            let at = poses.hook.map_or(tool_point_m, |h| {
                let t = h.translation;
                Vec3::new(t.x as f32, t.y as f32, t.z as f32)
            });
            (Vec3::new(e.x as f32, e.y as f32, e.z as f32), at)
        }
    };
    CameraDesc {
        eye_m,
        target_m,
        vertical_fov_rad: cam.fov_rad as f32,
    }
}

/// The frame description of the crane on its vessel at `t_s`.
pub fn frame_desc(model: &Model, poses: &CranePoses, t_s: f64, cam: &CameraModel) -> FrameDesc {
    let base = poses.king.translation;
    FrameDesc {
        time_s: t_s,
        camera: camera_at(cam, t_s, poses),
        sun_direction: v3(model.render.sun_direction),
        shadow_focus_m: Vec3::new(base.x as f32 + 12.0, base.y as f32, 6.0),
        shadow_radius_m: 62.0,
        instances: scene_instances(model, poses),
        waves: sea_waves(model, t_s),
        waterlines: waterlines(model, poses),
    }
}

/// Every solid part and line of the scene at `poses`: the one description
/// of its geometry that clips, the viewer and recordings draw.
pub fn scene_instances(model: &Model, poses: &CranePoses) -> Vec<Instance> {
    // mesh ids resolved at compile time: a name that is no asset fails the build
    const VESSEL: usize = mesh_id("vessel");
    const KING: usize = mesh_id("king");
    const BOOM: usize = mesh_id("boom");
    const JIB: usize = mesh_id("jib");
    const CYLINDERS: [(usize, usize); 2] = [
        (mesh_id("main_barrel"), mesh_id("main_rod")),
        (mesh_id("knuckle_barrel"), mesh_id("knuckle_rod")),
    ];
    let instance = |mesh: usize, pose: &glamx::DPose3| Instance {
        mesh,
        world_from_mesh: pose_matrix(pose),
        line: false,
    };
    let mut instances = vec![
        instance(VESSEL, &poses.vessel),
        instance(KING, &poses.king),
        instance(BOOM, &poses.boom),
        instance(JIB, &poses.jib),
    ];
    for ((pair, count), (barrel, rod)) in [&poses.main, &poses.knuckle]
        .into_iter()
        .zip(poses.cylinder_counts)
        .zip(CYLINDERS)
    {
        for (b, r) in &pair[..count] {
            instances.push(instance(barrel, b));
            instances.push(instance(rod, r));
        }
    }
    if let crate::model::Plant::Crane(crane) = &model.plant {
        load_instances(crane, poses, &mut instances);
    }
    path_instances(model, poses, &mut instances);
    // the overlays: where the latest impact struck, the controller's target
    const MARKERS: [usize; 2] = [mesh_id("impact"), mesh_id("marker")];
    for (mesh, at) in MARKERS.into_iter().zip([poses.impact_m, poses.target_m]) {
        if let Some(t) = at.filter(|_| model.render.overlays) {
            instances.push(Instance {
                mesh,
                world_from_mesh: Mat4::from_translation(Vec3::new(
                    t.x as f32, t.y as f32, t.z as f32,
                )),
                line: false,
            });
        }
    }
    instances
}

/// The hulls' waterlines (the crane vessel's, the supply vessel's) for the
/// sea's foam band.
fn waterlines(model: &Model, poses: &CranePoses) -> Vec<crate::render::Waterline> {
    let line = |pose: &glamx::DPose3, [half_length_m, half_beam_m, bow_m]: [f64; 3]| {
        let x = pose.rotation * glam::DVec3::X;
        crate::render::Waterline {
            centre_m: glam::Vec2::new(pose.translation.x as f32, pose.translation.y as f32),
            heading_rad: x.y.atan2(x.x) as f32,
            half_size_m: glam::Vec2::new(half_length_m as f32, half_beam_m as f32),
            bow_length_m: bow_m as f32,
        }
    };
    let [l, b, bow] = crate::assets::VESSEL_WATERLINE_M;
    let mut out = vec![line(&poses.vessel, [l / 2.0, b / 2.0, bow])];
    if let (Some(pose), crate::model::Plant::Crane(crane)) = (poses.supply, &model.plant)
        && let Some(deck) = crane.supply_deck
    {
        let [sl, _] = crate::assets::SUPPLY_VESSEL_SIZE_M;
        let bow = crate::assets::SUPPLY_VESSEL_BOW_M * deck.length_m / sl;
        out.push(line(&pose, [deck.length_m / 2.0, deck.beam_m / 2.0, bow]));
    }
    out
}

/// The controller's path as a magenta polyline through its waypoints, in
/// its frame as that frame is now (the vessel's, the supply deck's, or the
/// world), while the controller drives and overlays are on.
fn path_instances(model: &Model, poses: &CranePoses, out: &mut Vec<Instance>) {
    const PATH: usize = mesh_id("path");
    let Some(control) = model.control.as_ref() else {
        return;
    };
    if !model.render.overlays || poses.target_m.is_none() || control.path.len() < 2 {
        return;
    }
    let frame = match control.frame {
        crate::control::Frame::Vessel => Some(poses.vessel),
        // a heave-riding path is drawn where it lies in calm water
        crate::control::Frame::World | crate::control::Frame::SupplyHeave => {
            Some(glamx::DPose3::IDENTITY)
        }
        crate::control::Frame::SupplyDeck => poses.supply,
    };
    let Some(frame) = frame else {
        return;
    };
    let points: Vec<Vec3> = control
        .path
        .iter()
        .map(|w| {
            let p = frame.transform_point(glam::DVec3::from_array(w.position_m));
            Vec3::new(p.x as f32, p.y as f32, p.z as f32)
        })
        .collect();
    for pair in points.windows(2) {
        if out.len() + 1 >= crate::render::MAX_INSTANCES {
            break;
        }
        out.extend(line_instance(PATH, pair[0], pair[1]));
    }
}

/// A rope (or sling leg) from `a` to `b` [m]: the unit rope mesh turned onto
/// the segment and stretched along it.
fn rope_instance(a: Vec3, b: Vec3) -> Option<Instance> {
    line_instance(mesh_id("rope"), a, b)
}

/// A line of the unit-length mesh `mesh` (along its x) from `a` to `b` [m].
fn line_instance(mesh: usize, a: Vec3, b: Vec3) -> Option<Instance> {
    let d = b - a;
    let length = d.length();
    if length < 1e-4 {
        return None;
    }
    let rotation = Quat::from_rotation_arc(Vec3::X, d / length);
    Some(Instance {
        mesh,
        world_from_mesh: Mat4::from_scale_rotation_translation(
            Vec3::new(length, 1.0, 1.0),
            rotation,
            a,
        ),
        line: true,
    })
}

/// The hoist and the supply vessel: hook, rope, payload with its sling legs.
fn load_instances(crane: &crate::model::CraneModel, poses: &CranePoses, out: &mut Vec<Instance>) {
    const HOOK: usize = mesh_id("hook");
    const CONTAINER: usize = mesh_id("container");
    const SUPPLY: usize = mesh_id("supply_vessel");
    let f = |v: glam::DVec3| Vec3::new(v.x as f32, v.y as f32, v.z as f32);
    if let (Some(pose), Some(deck)) = (poses.supply, crane.supply_deck) {
        let ([sx, sy, sz], lift_m) = crate::assets::supply_vessel_placement(&deck);
        let lift = glamx::DPose3::from_translation(glam::DVec3::new(0.0, 0.0, lift_m));
        out.push(Instance {
            mesh: SUPPLY,
            world_from_mesh: pose_matrix(&(pose * lift))
                * Mat4::from_scale(Vec3::new(sx as f32, sy as f32, sz as f32)),
            line: false,
        });
    }
    let (Some(hook), Some(load)) = (poses.hook, crane.load) else {
        return;
    };
    out.push(Instance {
        mesh: HOOK,
        world_from_mesh: pose_matrix(&hook),
        line: false,
    });
    out.extend(rope_instance(f(poses.tool_point_m), f(hook.translation)));
    if let Some(p) = load.payload {
        let centre = hook
            * glamx::DPose3::from_translation(glam::DVec3::new(
                0.0,
                0.0,
                -(p.sling_length_m + p.size_m[2] / 2.0),
            ));
        let s = crate::assets::CONTAINER_SIZE_M;
        out.push(Instance {
            mesh: CONTAINER,
            world_from_mesh: pose_matrix(&centre)
                * Mat4::from_scale(Vec3::new(
                    (p.size_m[0] / s[0]) as f32,
                    (p.size_m[1] / s[1]) as f32,
                    (p.size_m[2] / s[2]) as f32,
                )),
            line: false,
        });
        // four sling legs from the hook's eye to the top corners
        let eye = hook.transform_point(glam::DVec3::new(0.0, 0.0, -1.0));
        for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let corner = centre.transform_point(glam::DVec3::new(
                sx * (p.size_m[0] / 2.0 - 0.1),
                sy * (p.size_m[1] / 2.0 - 0.1),
                p.size_m[2] / 2.0,
            ));
            out.extend(rope_instance(f(eye), f(corner)));
        }
    }
}

/// The largest wave components, ramped like the vessel's motion, for the sea surface.
pub fn sea_waves(model: &Model, t_s: f64) -> Vec<[f32; 5]> {
    let ramp = model.sea.ramp(t_s);
    model
        .sea
        .field
        .components
        .iter()
        .take(crate::render::MAX_WAVES)
        .map(|c| {
            let (s, co) = c.direction_rad.sin_cos();
            let k = c.wavenumber_per_m;
            [
                (k * co) as f32,
                (k * s) as f32,
                c.omega_rad_s as f32,
                (c.amplitude_m * ramp) as f32,
                // the shader sums a·cos(k·x − ωt + φ′), the elevation with φ′ = −φ
                -c.phase_rad as f32,
            ]
        })
        .collect()
}

/// The asset files, in mesh-id order.
pub fn asset_files(assets_dir: &Path) -> Vec<PathBuf> {
    ASSET_NAMES
        .iter()
        .map(|n| assets_dir.join(format!("{n}.glb")))
        .collect()
}

/// Where a clip goes.
#[derive(Debug, Clone, Default)]
pub struct ClipRequest {
    /// Folder for `frame_NNNNNN.png`.
    pub frames_dir: Option<PathBuf>,
    /// MP4 file.
    pub video: Option<PathBuf>,
    /// Frames per second.
    pub fps: u32,
    /// Size [px].
    pub width: u32,
    /// Size [px].
    pub height: u32,
    /// Anti-aliasing and shadow map.
    pub quality: crate::render::Quality,
}

/// A rendered frame on its way to the writers (shared: PNG and MP4 read the
/// same pixels).
struct Encoded {
    index: u64,
    rgba: Vec<u8>,
    /// Where the pixel buffer goes back once every writer is done with it.
    recycle: std::sync::mpsc::Sender<Vec<u8>>,
}

impl Drop for Encoded {
    fn drop(&mut self) {
        // buffers are reused: a fresh 3.7 MB buffer per frame costs page
        // faults and zeroing on every frame
        let _ = self.recycle.send(std::mem::take(&mut self.rgba));
    }
}

/// The writer threads' results: the ffmpeg child to wait for, if any.
type WriterResult = Result<Option<Child>>;

/// One writer on its own thread, fed through a bounded queue.
struct Writer {
    to: SyncSender<std::sync::Arc<Encoded>>,
    thread: JoinHandle<WriterResult>,
}

impl Writer {
    /// A thread named `name` owning `state`, running `each` on every frame,
    /// then `last` once the queue closes.
    fn spawn<S: Send + 'static>(
        name: &str,
        mut state: S,
        each: impl Fn(&mut S, &Encoded) -> Result<()> + Send + 'static,
        last: impl FnOnce(S) -> WriterResult + Send + 'static,
    ) -> Result<Self> {
        // bounded: the renderer runs at most two frames ahead of a writer
        let (to, rx) = sync_channel::<std::sync::Arc<Encoded>>(2);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                for frame in rx {
                    if let Err(e) = each(&mut state, &frame) {
                        // finish what the writer started (ffmpeg: its stdin
                        // closed, the process reaped) before reporting
                        if let Ok(Some(mut child)) = last(state) {
                            let _ = child.wait();
                        }
                        return Err(e);
                    }
                }
                last(state)
            })
            .with_context(|| format!("cannot start the {name} thread"))?;
        Ok(Self { to, thread })
    }
}

/// PNG frames, atomically, one file each.
fn png_writer(dir: PathBuf, width: u32, height: u32) -> Result<Writer> {
    Writer::spawn(
        "clip-png",
        Vec::new(),
        move |rgb: &mut Vec<u8>, frame| {
            rgb.clear();
            rgb.extend(frame.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]));
            let path = dir.join(format!("frame_{:06}.png", frame.index));
            crate::output::write_png_rgb(&path, width, height, rgb)
        },
        |_| Ok(None),
    )
}

/// Raw frames into ffmpeg's stdin; closing it ends the stream.
fn ffmpeg_writer(child: Child, stdin: ChildStdin) -> Result<Writer> {
    Writer::spawn(
        "clip-ffmpeg",
        (child, stdin),
        |(_, stdin), frame| {
            stdin
                .write_all(&frame.rgba)
                .context("ffmpeg stopped reading frames")
        },
        |(child, stdin)| {
            drop(stdin);
            Ok(Some(child))
        },
    )
}

/// A running clip: the renderer here, PNG frames and the MP4 pipe each on
/// their own thread (ffmpeg encodes in its own process).
pub struct ClipSink {
    renderer: Renderer,
    camera: CameraModel,
    writers: Vec<Writer>,
    video_part: Option<PathBuf>,
    video: Option<PathBuf>,
    ffmpeg_missing: bool,
    /// Frame indices submitted to the renderer and not yet handed on.
    in_flight: std::collections::VecDeque<u64>,
    /// Pixel buffers the writers are done with, for the next frames.
    spare: (
        std::sync::mpsc::Sender<Vec<u8>>,
        std::sync::mpsc::Receiver<Vec<u8>>,
    ),
    /// Frames rendered so far.
    pub frames: u64,
}

fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn spawn_ffmpeg(req: &ClipRequest, part: &Path) -> Result<(Child, ChildStdin)> {
    let mut child = Command::new("ffmpeg")
        .args([
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgba",
        ])
        .args(["-s", &format!("{}x{}", req.width, req.height)])
        .args(["-framerate", &req.fps.to_string(), "-i", "-"])
        .args([
            "-c:v", "libx264", "-preset", "veryfast", "-crf", "20", "-pix_fmt", "yuv420p",
        ])
        .args([
            "-threads",
            "1",
            "-x264-params",
            "threads=1:sliced-threads=0",
        ])
        .args([
            "-fflags",
            "+bitexact",
            "-flags:v",
            "+bitexact",
            "-map_metadata",
            "-1",
        ])
        .args(["-movflags", "+faststart", "-f", "mp4"])
        .arg(part)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .context("cannot start ffmpeg")?;
    let stdin = child
        .stdin
        .take()
        .ok_or_else(|| anyhow!("ffmpeg has no stdin"))?;
    Ok((child, stdin))
}

impl ClipSink {
    /// Opens the renderer and the encoder for a clip of `model` with `camera`.
    pub fn start(camera: &CameraModel, req: &ClipRequest, assets_dir: &Path) -> Result<Self> {
        let renderer = Renderer::new(
            (req.width, req.height),
            &asset_files(assets_dir),
            req.quality,
        )?;
        tracing::info!("rendering on {}", renderer.adapter_name());
        if let Some(dir) = &req.frames_dir {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let mut ffmpeg_missing = false;
        let mut ffmpeg = None;
        let mut video_part = None;
        if let Some(video) = &req.video {
            if ffmpeg_available() {
                let part = video.with_extension("mp4.part");
                if let Some(parent) = part.parent().filter(|p| !p.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)?;
                }
                ffmpeg = Some(spawn_ffmpeg(req, &part)?);
                video_part = Some(part);
            } else {
                ffmpeg_missing = true;
                if req.frames_dir.is_none() {
                    bail!(
                        "ffmpeg is not installed, so {} cannot be written (Debian/Ubuntu: apt-get install ffmpeg)",
                        video.display()
                    );
                }
            }
        }
        let mut writers = Vec::new();
        if let Some(dir) = &req.frames_dir {
            writers.push(png_writer(dir.clone(), req.width, req.height)?);
        }
        if let Some((child, stdin)) = ffmpeg {
            writers.push(ffmpeg_writer(child, stdin)?);
        }
        Ok(Self {
            renderer,
            camera: camera.clone(),
            writers,
            video_part,
            video: req.video.clone(),
            ffmpeg_missing,
            in_flight: Default::default(),
            spare: std::sync::mpsc::channel(),
            frames: 0,
        })
    }

    /// Renders one frame and queues it for encoding.
    pub fn frame(&mut self, model: &Model, index: u64, t_s: f64, poses: &CranePoses) -> Result<()> {
        let camera = self.camera.clone();
        self.frame_with_camera(model, index, t_s, poses, &camera)
    }

    /// Renders one frame seen from `camera` (the viewer's, when it records).
    pub fn frame_with_camera(
        &mut self,
        model: &Model,
        index: u64,
        t_s: f64,
        poses: &CranePoses,
        camera: &CameraModel,
    ) -> Result<()> {
        // the next frame renders while the last is read back and written
        if self.in_flight.len() >= crate::render::FRAMES_IN_FLIGHT
            && let Err(e) = self.hand_on_oldest()
        {
            // a writer's own error (reported by finish) says more
            return self.finish().and(Err(e));
        }
        let desc = frame_desc(model, poses, t_s, camera);
        self.renderer.submit(&desc)?;
        self.in_flight.push_back(index);
        self.frames += 1;
        Ok(())
    }

    /// Reads the oldest frame in flight back and queues it for the writers.
    fn hand_on_oldest(&mut self) -> Result<()> {
        let Some(index) = self.in_flight.pop_front() else {
            return Ok(());
        };
        let mut rgba = self.spare.1.try_recv().unwrap_or_default();
        if !self.renderer.collect_into(&mut rgba)? {
            return Ok(());
        }
        let frame = std::sync::Arc::new(Encoded {
            index,
            rgba,
            recycle: self.spare.0.clone(),
        });
        for w in &self.writers {
            if w.to.send(frame.clone()).is_err() {
                bail!("the clip writer stopped");
            }
        }
        Ok(())
    }

    /// Waits for the encoder and ffmpeg, then moves the video into place.
    pub fn finish(&mut self) -> Result<()> {
        let mut handoff_error = None;
        while !self.in_flight.is_empty() && !self.writers.is_empty() {
            if let Err(e) = self.hand_on_oldest() {
                handoff_error = Some(e);
                break;
            }
        }
        self.in_flight.clear();
        let mut first_error = None;
        // every writer is joined (closing its queue first) before an error is
        // reported, so ffmpeg's stdin is closed whatever failed
        let mut child = None;
        for w in std::mem::take(&mut self.writers) {
            drop(w.to);
            match w.thread.join() {
                Ok(Ok(c)) => child = child.or(c),
                Ok(Err(e)) => first_error = first_error.or(Some(e)),
                Err(_) => first_error = first_error.or(Some(anyhow!("a clip writer panicked"))),
            }
        }
        if let Some(e) = first_error.or(handoff_error) {
            if let Some(mut c) = child {
                let _ = c.wait();
            }
            if let Some(p) = self.video_part.take() {
                let _ = std::fs::remove_file(p);
            }
            return Err(e);
        }
        if let Some(mut child) = child {
            let status = child.wait().context("ffmpeg did not finish")?;
            let part = self.video_part.take();
            if !status.success() {
                if let Some(p) = &part {
                    let _ = std::fs::remove_file(p);
                }
                bail!("ffmpeg failed ({status}); no video was written");
            }
            if let (Some(part), Some(video)) = (part, &self.video) {
                std::fs::rename(&part, video)
                    .with_context(|| format!("cannot move the video to {}", video.display()))?;
            }
        }
        if self.ffmpeg_missing
            && let Some(video) = &self.video
        {
            bail!(
                "ffmpeg is not installed, so {} was not written; the PNG frames were (Debian/Ubuntu: apt-get install ffmpeg)",
                video.display()
            );
        }
        Ok(())
    }

    /// The adapter rendering the clip.
    pub fn adapter_name(&self) -> String {
        self.renderer.adapter_name()
    }
}

impl Drop for ClipSink {
    fn drop(&mut self) {
        // an unfinished clip leaves no half-written video behind
        for w in std::mem::take(&mut self.writers) {
            drop(w.to);
            if let Ok(Ok(Some(mut child))) = w.thread.join() {
                let _ = child.wait();
            }
        }
        if let Some(p) = self.video_part.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Renders one still of a crane scene at its initial state (t = 0) with the
/// named camera: the golden-image tests and the render benchmark use it.
pub fn render_still(
    model: &Model,
    camera: &str,
    width: u32,
    height: u32,
    assets_dir: &Path,
) -> Result<Vec<u8>> {
    let crate::model::Plant::Crane(crane) = &model.plant else {
        bail!("a still needs a crane scene");
    };
    let cam = model
        .render
        .cameras
        .iter()
        .find(|c| c.name == camera)
        .ok_or_else(|| anyhow!("no camera `{camera}`"))?;
    let mechanics = crate::mechanics::Mechanics::new(
        crane,
        model.solver.mechanics_step_s,
        crate::mechanics::still_vessel_pose(),
        model.sea.supply_pose(0.0),
    )?;
    let mut poses = mechanics.poses();
    // the controller's target at t = 0, as a run's first frame shows it
    if let Some(c) = model
        .control
        .as_ref()
        .filter(|c| c.mode != crate::control::Mode::Off && c.engage_s <= 0.0)
    {
        let tool = mechanics
            .vessel_pose()
            .inverse_transform_point(poses.tool_point_m);
        let controller = crate::control::Controller::new(model, c, tool.to_array());
        poses.target_m = Some(glam::DVec3::from_array(
            controller.target_world_at(model, 0.0),
        ));
    }
    let mut renderer = Renderer::new(
        (width, height),
        &asset_files(assets_dir),
        model.render.quality,
    )?;
    renderer.render(&frame_desc(model, &poses, 0.0, cam))
}
