//! The commands a user runs (`check`, `run`), shared by the binary and the
//! tests: load the scene, run it, write outputs, print a summary.

pub mod clip;
pub mod interrupt;
pub mod recording;
pub mod summary;
pub mod viewer;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::hydraulics::ActuatorParams;
use crate::model::{Model, Plant};
use crate::output;
use crate::sim::{self, RunOptions, Signals};

/// The longest run [s] (scene `duration_s` and `--duration`): 1e6 s, 11.6 days.
pub const MAX_DURATION_S: f64 = 1.0e6;

/// What `cranetwin run` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    /// The scene file.
    pub scene: PathBuf,
    /// Simulated duration [s]; the scene's when `None`.
    pub duration_s: Option<f64>,
    /// Where to write the signals CSV.
    pub signals: Option<PathBuf>,
    /// Where to write the MCAP recording (signals and the scene in 3D).
    pub mcap: Option<PathBuf>,
    /// Folder for the plots.
    pub plots: Option<PathBuf>,
    /// Show a progress bar (when on a terminal).
    pub progress: bool,
    /// Folder for PNG frames.
    pub frames: Option<PathBuf>,
    /// MP4 video file.
    pub video: Option<PathBuf>,
    /// Frames per second (default: the scene's).
    pub fps: Option<u32>,
    /// Frame size (default: the scene's).
    pub size: Option<(u32, u32)>,
    /// Camera name (default: the scene's first).
    pub camera: Option<String>,
    /// Folder of the glTF assets (default: the repository's `assets/`).
    pub assets: Option<PathBuf>,
    /// External control over iceoryx2 instead of the scene's command programs.
    pub control: Option<crate::ipc::control::ControlConfig>,
    /// A PLC over ADS as the controller (`--control ads`).
    pub ads: Option<crate::ipc::ads::AdsConfig>,
    /// An OPC UA server for the controller (`--control opcua`).
    pub opcua: Option<crate::ipc::opcua::OpcUaConfig>,
    /// Real-time runs: where to write the per-step latency CSV.
    pub latency_csv: Option<PathBuf>,
    /// Replay a viewer's command log (`step,main,knuckle,slew`) instead of the programs.
    pub replay: Option<PathBuf>,
    /// Save the twin's state to this file at [`RunRequest::save_at_s`].
    pub save_state: Option<PathBuf>,
    /// Simulated time of the saved state [s] (a whole number of output intervals).
    pub save_at_s: Option<f64>,
    /// Start from a state file saved from the same scene.
    pub from_state: Option<PathBuf>,
    /// Set by a signal handler: the run stops at the next step boundary and
    /// keeps what it computed.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Keep no signal rows in memory (they stream to `signals`): memory stays
    /// flat with run length. Plots need the rows, so `plots` keeps them.
    pub stream_only: bool,
    /// Where the hydraulic task runs; chosen by the kind of run when `None`.
    pub placement: Option<crate::hydraulics::task::Placement>,
    /// How the signals CSV writes its numbers.
    pub csv_precision: crate::sim::signals::CsvPrecision,
}

pub use crate::model::default_assets_dir;

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow::anyhow!("--size `{s}` must look like 1280x720"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| anyhow::anyhow!("--size `{s}` must look like 1280x720"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size {w}x{h}: each side must be within 16..=8192 pixels");
    }
    Ok((w, h))
}

/// What a finished run produced.
#[derive(Debug)]
pub struct RunOutcome {
    /// The compiled model.
    pub model: Model,
    /// The recorded signals.
    pub signals: Signals,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Set when a signal stopped the run: the simulated time it stopped at [s].
    pub interrupted_at_s: Option<f64>,
    /// With a controller on: the same scene's tracking statistics with the
    /// controller off (the uncompensated reference of the efficiency).
    pub reference_tracking: Option<crate::control::TrackingStats>,
}

/// A plot of optional columns: file, title, y label, curves (label, column, scale).
type ExtraPlot = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str, f64)],
);

/// The uncompensated reference: the controller's statistics, and with
/// `keep_rows` its signals (for the comparison plots).
type Reference = (Option<crate::control::TrackingStats>, Option<Signals>);

/// Runs `model` without outputs and returns its controller's statistics (and
/// its rows when `keep_rows`).
/// Stops at the run's interrupt, as the run does (an error: no efficiency
/// from a reference that covers less than the run).
fn reference_tracking(
    model: &Model,
    duration_s: f64,
    keep_rows: bool,
    interrupt: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Reference> {
    let mut progress = |_: f64| {};
    let mut options = RunOptions {
        duration_s,
        progress: &mut progress,
        frames: None,
        external: None,
        replay: None,
        state: sim::crane::StateIo::default(),
        interrupt,
        sink: None,
        stream_only: !keep_rows,
        placement: None,
    };
    match sim::run(model, &mut options) {
        Ok(s) => Ok((s.tracking, keep_rows.then_some(s))),
        Err((_, e)) => Err(anyhow::anyhow!("{e}")),
    }
}

/// Compensated against uncompensated: the world trajectory of the hook (or
/// the tool point without a hoist) of both runs and the target, one table.
fn comparison_table(run: &Signals, reference: &Signals) -> Option<(Signals, &'static str)> {
    let what = if run.column_index("hook_z_m").is_some() {
        "hook"
    } else {
        "tool"
    };
    let cols: Vec<String> = ["x", "y", "z"]
        .iter()
        .map(|a| format!("{what}_{a}_m"))
        .collect();
    let target: Vec<String> = ["x", "y", "z"]
        .iter()
        .map(|a| format!("target_{a}_m"))
        .collect();
    let idx = |s: &Signals, c: &[String]| -> Option<Vec<usize>> {
        c.iter().map(|n| s.column_index(n)).collect()
    };
    let (a, b, tg) = (idx(run, &cols)?, idx(reference, &cols)?, idx(run, &target)?);
    let mut names = vec!["t".to_string()];
    for k in ["x", "y", "z"] {
        names.push(format!("comp_{k}"));
        names.push(format!("ref_{k}"));
        names.push(format!("target_{k}"));
    }
    let mut table = Signals::new(names);
    for i in 0..run.len().min(reference.len()) {
        let (r, q) = (run.row(i), reference.row(i));
        let mut row = vec![r[0]];
        for k in 0..3 {
            row.extend([r[a[k]], q[b[k]], r[tg[k]]]);
        }
        table.push_row(&row);
    }
    Some((table, what))
}

/// `cranetwin check`: validates a scene and describes it (with `signals`, its
/// signal table too).
pub fn check(scene: &Path, signals: bool) -> Result<String> {
    let model = crate::scene::load(scene)?;
    // the initial state too: what only the crane's pose decides (a load
    // placed beyond the rope's reach) is found here, not at the run's start
    if matches!(model.plant, Plant::Crane(_)) {
        sim::crane::Stepper::placed(
            std::sync::Arc::new(model.clone()),
            crate::hydraulics::task::Placement::SimThread,
        )
        .with_context(|| format!("{}: the initial state", scene.display()))?;
    }
    let mut text = summary::describe(&model);
    if signals {
        text.push_str(&summary::signal_table(&model));
    }
    Ok(text)
}

/// `cranetwin run`: loads, validates, simulates and writes the outputs. A run
/// that stops on a non-finite state still writes the signals up to the stop and
/// then returns the error.
pub fn run(req: &RunRequest) -> Result<RunOutcome> {
    let model = crate::scene::load(&req.scene)?;
    let duration_s = req.duration_s.unwrap_or(model.duration_s);
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        bail!(
            "--duration must be a finite number of seconds in (0, {MAX_DURATION_S}], got {duration_s}"
        );
    }
    if let Some(c) = &req.control {
        let ms = c.watchdog_s * 1e3;
        if !(ms.is_finite() && (1.0..=60_000.0).contains(&ms)) {
            bail!(
                "--watchdog-ms {ms}: the watchdog must trip after 1 to 60000 ms of silence (a finite number)"
            );
        }
        if !(1..=1_000_000).contains(&c.state_every) {
            bail!(
                "--state-every {}: must be 1 to 1000000 steps",
                c.state_every
            );
        }
        if !(c.startup_timeout_s.is_finite() && (0.001..=3600.0).contains(&c.startup_timeout_s)) {
            bail!(
                "--startup-timeout-s {}: must be 0.001 to 3600 s",
                c.startup_timeout_s
            );
        }
    }
    let rows = model.output_rows_for(duration_s);
    if rows == 0 {
        bail!(
            "--duration {duration_s} s is shorter than one output interval ({} s)",
            model.solver.output_interval_s
        );
    }
    // check the outputs can be written before spending the run's time
    for path in [&req.signals, &req.plots].into_iter().flatten() {
        if path.as_os_str().is_empty() {
            bail!("an output path is empty");
        }
    }
    // no output replaces an input or another output
    let inputs: Vec<(&str, &Path)> = [
        ("scene", Some(&req.scene)),
        ("--replay", req.replay.as_ref()),
        ("--from-state", req.from_state.as_ref()),
    ]
    .into_iter()
    .filter_map(|(w, p)| Some((w, p?.as_path())))
    .collect();
    let outputs: Vec<(&str, &Path)> = [
        ("--signals", req.signals.as_ref()),
        ("--mcap", req.mcap.as_ref()),
        ("--latency", req.latency_csv.as_ref()),
        ("--video", req.video.as_ref()),
        ("--save-state", req.save_state.as_ref()),
    ]
    .into_iter()
    .filter_map(|(w, p)| Some((w, p?.as_path())))
    .collect();
    output::refuse_aliases(&inputs, &outputs)?;
    // every output is checked before the run spends its time
    for path in [&req.signals, &req.mcap, &req.latency_csv, &req.video]
        .into_iter()
        .flatten()
    {
        output::probe_writable(path)?;
    }
    for dir in [&req.plots, &req.frames].into_iter().flatten() {
        output::probe_folder(dir)?;
    }

    let fps = req.fps.unwrap_or(model.render.fps);
    if !(1..=240).contains(&fps) {
        bail!("--fps {fps} must be within 1..=240");
    }
    let clipping = req.frames.is_some() || req.video.is_some();
    let assets = req.assets.clone().unwrap_or_else(default_assets_dir);
    let mut sink = None;
    if clipping {
        if !matches!(model.plant, Plant::Crane(_)) {
            bail!(
                "--frames and --video need a crane scene; `{}` is a hydraulics bench",
                req.scene.display()
            );
        }
        let camera = match &req.camera {
            None => model.render.cameras.first(),
            Some(name) => model.render.cameras.iter().find(|c| &c.name == name),
        }
        .ok_or_else(|| {
            anyhow::anyhow!(
                "no camera `{}` in the scene; cameras: {}",
                req.camera.as_deref().unwrap_or(""),
                model
                    .render
                    .cameras
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?
        .clone();
        let (width, height) = req
            .size
            .unwrap_or((model.render.width, model.render.height));
        let clip_req = clip::ClipRequest {
            frames_dir: req.frames.clone(),
            video: req.video.clone(),
            fps,
            width,
            height,
            quality: model.render.quality,
        };
        sink = Some(clip::ClipSink::start(&camera, &clip_req, &assets)?);
    }
    // the recording: its rows beside the CSV's, its scene at the frame times
    let recording = match &req.mcap {
        Some(path) => Some(recording::Recording::create(path, &model, &assets)?),
        None => None,
    };
    let recorded_scene = recording.is_some() && matches!(model.plant, Plant::Crane(_));

    let bar = progress_bar(req.progress, rows);
    let mut on_progress = |f: f64| bar.set_position((f * rows as f64) as u64);
    let mut on_frame = |k: u64, t: f64, poses: &crate::mechanics::CranePoses| -> Result<()> {
        if let Some(r) = &recording {
            recording::lock(r).frame(&model, t, poses)?;
        }
        if let Some(s) = sink.as_mut() {
            s.frame(&model, k, t, poses)?;
            bar.set_message(format!("{} frames", s.frames));
        }
        Ok(())
    };
    let crane = match &model.plant {
        Plant::Crane(c) => Some(&**c),
        Plant::Bench(_) => None,
    };
    let need_crane = |flag: &str| -> Result<&crate::model::CraneModel> {
        crane.ok_or_else(|| {
            anyhow::anyhow!(
                "{flag} needs a crane scene; `{}` is a hydraulics bench",
                req.scene.display()
            )
        })
    };
    let replay = match &req.replay {
        None => None,
        Some(path) => {
            let crane = need_crane("--replay")?;
            let text = output::read_text_limited(path, output::MAX_INPUT_BYTES)?;
            Some(
                sim::commands::ReplayLog::parse(
                    &text,
                    crane.drives.iter().map(|d| d.name.clone()).collect(),
                )
                .with_context(|| format!("{}", path.display()))?,
            )
        }
    };
    let from_state = match &req.from_state {
        None => None,
        Some(path) => {
            need_crane("--from-state")?;
            let bytes = output::read_bytes_limited(path, output::MAX_STATE_BYTES)?;
            Some(
                sim::crane::Snapshot::from_bytes(&bytes, &model)
                    .with_context(|| format!("{}", path.display()))?,
            )
        }
    };
    if let Some(snap) = &from_state
        && snap.time_s(&model) + model.solver.output_interval_s > duration_s + 1e-9
    {
        bail!(
            "--duration {duration_s} s: a run from a state saved at t = {} s must end at least one output interval after it ({} s; --duration is the end time)",
            output::time_text(snap.time_s(&model), model.solver.mechanics_step_s),
            model.solver.output_interval_s
        );
    }
    let save_at_step = match (&req.save_state, req.save_at_s) {
        (None, None) => None,
        (Some(_), None) | (None, Some(_)) => {
            bail!("--save-state FILE and --at T go together")
        }
        (Some(_), Some(at)) => {
            need_crane("--save-state")?;
            let interval = model.solver.output_interval_s;
            let rows = at / interval;
            if !(at.is_finite() && at >= 0.0 && at <= duration_s)
                || (rows - rows.round()).abs() > 1e-6
            {
                bail!(
                    "--at {at}: the state is saved at a whole number of output intervals ({interval} s) within the run (0..={duration_s} s)"
                );
            }
            let step = rows.round() as u64 * model.solver.mechanics_steps_per_output;
            if from_state.as_ref().is_some_and(|s| s.step > step) {
                bail!("--at {at} s lies before the state the run starts from");
            }
            Some(step)
        }
    };
    if let Some(path) = &req.save_state {
        output::probe_writable(path)?;
    }
    let mut on_save = |snap: &sim::crane::Snapshot| -> Result<()> {
        if let Some(path) = &req.save_state {
            output::write_atomic(path, &snap.to_bytes(&model)?)?;
            eprintln!(
                "saved the state at t = {} s to {}",
                snap.time_s(&model),
                path.display()
            );
        }
        Ok(())
    };
    let tool_point = crate::ipc::ToolPointSupport {
        controller: model.control.is_some(),
        supply_vessel: model.sea.supply().is_some(),
    };
    let links = [
        req.control.is_some(),
        req.ads.is_some(),
        req.opcua.is_some(),
    ];
    if links.iter().filter(|&&l| l).count() > 1 {
        bail!("one controller at a time: iceoryx2, ADS or OPC UA");
    }
    let mut external: Option<Box<dyn crate::ipc::Link>> = if let Some(c) = &req.control {
        need_crane("--control external")?;
        let mut c = c.clone();
        c.dt_s = model.solver.mechanics_step_s;
        c.tool_point = tool_point;
        Some(Box::new(crate::ipc::control::ExternalControl::open(c)?))
    } else if let Some(a) = &req.ads {
        need_crane("--control ads")?;
        let mut a = a.clone();
        a.plc.dt_s = model.solver.mechanics_step_s;
        a.plc.tool_point = tool_point;
        Some(Box::new(crate::ipc::ads::AdsLink::open(a)?))
    } else if let Some(o) = &req.opcua {
        need_crane("--control opcua")?;
        let mut o = o.clone();
        o.plc.dt_s = model.solver.mechanics_step_s;
        o.plc.tool_point = tool_point;
        Some(Box::new(crate::ipc::opcua::OpcUaLink::open(o)?))
    } else {
        None
    };
    let mut options = RunOptions {
        duration_s,
        progress: &mut on_progress,
        frames: (clipping || recorded_scene).then_some(sim::FrameHook {
            fps,
            on_frame: &mut on_frame,
        }),
        external: external.as_deref_mut(),
        replay: replay.as_ref(),
        state: sim::crane::StateIo {
            save_at_step,
            on_save: Some(&mut on_save),
            from: from_state.as_ref(),
        },
        interrupt: req.interrupt.as_deref(),
        sink: {
            let mut sinks: Vec<Box<dyn sim::signals::RowSink + Send>> = Vec::new();
            if let Some(path) = &req.signals {
                sinks.push(Box::new(
                    output::StreamFile::create(path)?.with_precision(req.csv_precision),
                ));
            }
            if let Some(r) = &recording {
                sinks.push(recording::Recording::rows(r));
            }
            match sinks.len() {
                0 => None,
                1 => sinks.pop(),
                _ => Some(Box::new(output::csv::Tee(sinks))),
            }
        },
        stream_only: req.stream_only && req.plots.is_none(),
        placement: req.placement,
    };
    // the uncompensated reference: the same scene with the controller off,
    // run beside it on the other core (a run pins itself to one), from the
    // start also when this run resumes a state (which holds the controller's
    // statistics so far: the efficiency is the straight run's)
    let polling = interrupt::polling();
    let reference = model
        .uncompensated()
        .map(|off| {
            let keep_rows = req.plots.is_some();
            let interrupt = req.interrupt.clone();
            std::thread::Builder::new()
                .name("reference".into())
                .spawn(move || {
                    reference_tracking(&off, duration_s, keep_rows, interrupt.as_deref())
                })
        })
        .transpose()
        .context("cannot start the reference run")?;
    let result = sim::run(&model, &mut options);
    let (reference_tracking, reference_rows) = match reference.map(std::thread::JoinHandle::join) {
        Some(Ok(Ok(r))) => r,
        Some(Ok(Err(e))) => {
            if !req
                .interrupt
                .as_ref()
                .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
            {
                tracing::warn!("the uncompensated reference run failed: {e:#}");
            }
            (None, None)
        }
        Some(Err(_)) => {
            tracing::warn!("the uncompensated reference run panicked");
            (None, None)
        }
        None => (None, None),
    };
    drop(polling);
    if let Some(x) = external.as_deref() {
        for line in x.report() {
            eprintln!("{}", output::escape_lines(&line));
        }
    }
    if let Some(x) = external.as_deref()
        && x.is_realtime()
    {
        let p = x.pacer();
        let [p50, p99, p999, max] = p.latency.percentiles_us();
        let setup = if p.realtime_setup.is_empty() {
            "normal scheduling, not pinned".to_string()
        } else {
            p.realtime_setup.join(", ")
        };
        eprintln!(
            "real time ({setup}): {} steps, step latency p50 {p50} µs, p99 {p99} µs, p99.9 {p999} µs, max {max} µs, {} overruns; {} commands rejected",
            p.latency.step_latency_us.len(),
            p.latency.overruns,
            x.rejected()
        );
        if let Some(path) = &req.latency_csv {
            let mut csv = String::from("step,latency_us\n");
            for (k, v) in p.latency.step_latency_us.iter().enumerate() {
                csv.push_str(&format!("{k},{v}\n"));
            }
            output::write_atomic(path, csv.as_bytes())?;
        }
    }
    bar.finish_and_clear();
    let (mut signals, mut failure) = match result {
        Ok(s) => (s, None),
        Err((s, e)) => (s, Some(e)),
    };
    // the signals streamed so far go into place, whatever stopped the run
    let (stream, stream_error) = signals.take_stream();
    let streamed = match stream {
        Some(s) => s.finish().map(|()| true),
        None => Ok(false),
    };
    // an interrupted run keeps what it computed: the clip so far is finished,
    // the signals and plots up to the interruption are written
    let interrupted = match failure {
        Some(sim::SimError::Interrupted { time_s, .. }) => {
            failure = None;
            Some(time_s)
        }
        _ => None,
    };

    let mut files = Vec::new();
    if let Some(mut s) = sink.take() {
        let finished = if failure.is_none() {
            s.finish()
        } else {
            Ok(())
        };
        if let Some(dir) = &req.frames {
            files.push(dir.clone());
        }
        if failure.is_none() {
            finished?;
            if let Some(v) = &req.video {
                files.push(v.clone());
            }
        }
    }
    if let Some(e) = stream_error {
        bail!("{e}");
    }
    let streamed = streamed?;
    if streamed && let Some(path) = &req.signals {
        files.push(path.clone());
    }
    // the recording up to the stop, whatever stopped the run (as the signals)
    if let (Some(r), Some(path)) = (&recording, &req.mcap) {
        recording::lock(r).finish()?;
        files.push(path.clone());
    }
    if let Some(failure) = failure {
        let kept = if req.signals.is_some() {
            format!(
                "; the signals up to the stop were written ({} rows)",
                signals.recorded()
            )
        } else {
            String::new()
        };
        bail!("{failure}{kept}");
    }
    if let Some(dir) = &req.plots {
        files.extend(
            crate::plots::write_plots(dir, &model.name, &signals, &plotted_actuators(&model))
                .with_context(|| format!("cannot write plots to {}", dir.display()))?,
        );
        if matches!(model.plant, Plant::Crane(_)) {
            let path = dir.join("joint_angles.png");
            crate::plots::write_custom_plot(
                &path,
                &model.name,
                &signals,
                "joint angles: boom θ1, jib φ, slew",
                "angle [deg]",
                &[
                    ("boom angle θ1", "boom_angle_deg", 1.0),
                    ("jib angle φ", "jib_angle_deg", 1.0),
                    ("slew angle", "slew_angle_deg", 1.0),
                ],
            )
            .with_context(|| format!("cannot write {}", path.display()))?;
            files.push(path);
            // the hoist, the supply line and the controller, where the scene has them
            let extra: [ExtraPlot; 5] = [
                (
                    "rope.png",
                    "hoist rope: tension",
                    "tension [kN]",
                    &[("rope tension", "rope_tension_n", 1e-3)],
                ),
                (
                    "hook_height.png",
                    "hook height and rope length",
                    "[m]",
                    &[
                        ("hook z (world)", "hook_z_m", 1.0),
                        ("hook z (vessel frame)", "hook_vessel_z_m", 1.0),
                        ("rope length", "rope_length_m", 1.0),
                    ],
                ),
                (
                    "supply.png",
                    "supply line: pressure",
                    "pressure [bar]",
                    &[("supply pressure", "supply_p_pa", 1e-5)],
                ),
                (
                    "pump.png",
                    "pump flow and valve demand",
                    "flow [L/min]",
                    &[
                        ("pump flow", "pump_q_m3_s", 60_000.0),
                        ("valves' demand", "supply_demand_m3_s", 60_000.0),
                    ],
                ),
                (
                    "tracking_error.png",
                    "tool-point tracking error per axis (path frame)",
                    "error [cm]",
                    &[
                        ("x", "err_x_m", 100.0),
                        ("y", "err_y_m", 100.0),
                        ("z", "err_z_m", 100.0),
                    ],
                ),
            ];
            // compensated against uncompensated, where the reference ran
            if let Some((table, what)) = reference_rows
                .as_ref()
                .and_then(|r| comparison_table(&signals, r))
            {
                let who = if what == "hook" { "hook" } else { "tool point" };
                for (file, axis) in [
                    ("compensation_vertical.png", "z"),
                    ("compensation_x.png", "x"),
                    ("compensation_y.png", "y"),
                ] {
                    let title = format!(
                        "{who} {} in the world: compensated vs uncompensated",
                        if axis == "z" { "height" } else { axis }
                    );
                    let (comp, reference, target) = (
                        format!("comp_{axis}"),
                        format!("ref_{axis}"),
                        format!("target_{axis}"),
                    );
                    let mut curves = vec![
                        ("compensated", comp.as_str(), 1.0),
                        ("uncompensated", reference.as_str(), 1.0),
                    ];
                    // the target is the tool point's; the hook hangs a rope below it
                    if what == "tool" {
                        curves.push(("target", target.as_str(), 1.0));
                    }
                    let path = dir.join(file);
                    crate::plots::write_custom_plot(
                        &path,
                        &model.name,
                        &table,
                        &title,
                        "[m]",
                        &curves,
                    )
                    .with_context(|| format!("cannot write {}", path.display()))?;
                    files.push(path);
                }
            }
            for (file, title, y_label, curves) in extra {
                if signals.column_index(curves[0].1).is_none() {
                    continue;
                }
                let path = dir.join(file);
                crate::plots::write_custom_plot(
                    &path,
                    &model.name,
                    &signals,
                    title,
                    y_label,
                    curves,
                )
                .with_context(|| format!("cannot write {}", path.display()))?;
                files.push(path);
            }
        }
    }
    Ok(RunOutcome {
        model,
        signals,
        files,
        interrupted_at_s: interrupted,
        reference_tracking,
    })
}

fn plotted_actuators(model: &Model) -> Vec<(String, bool)> {
    let used: Vec<usize> = match &model.plant {
        Plant::Bench(b) => vec![b.actuator],
        Plant::Crane(c) => c.drives.iter().map(|d| d.actuator).collect(),
    };
    used.into_iter()
        .map(|i| {
            let a = &model.actuators[i];
            (a.name.clone(), matches!(a.params, ActuatorParams::Motor(_)))
        })
        .collect()
}

fn progress_bar(enabled: bool, rows: u64) -> indicatif::ProgressBar {
    if !enabled {
        return indicatif::ProgressBar::hidden();
    }
    // indicatif draws only when stderr is a terminal
    let bar = indicatif::ProgressBar::new(rows);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} simulating [{bar:40}] {percent:>3}%  {elapsed_precise} elapsed, ETA {eta}  {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
