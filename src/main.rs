//! The `cranetwin` command line: parse, set up logging, call into the library.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::{Parser, Subcommand};
use cranetwin::app;

/// `print!` that ends the process quietly when stdout is a closed pipe
/// (`cranetwin check … | head -1`: status 0, as a Unix tool ends on SIGPIPE)
/// instead of panicking as `print!` does; any other write error is one line
/// on stderr and status 1. Everything a command wrote to files is complete
/// before it prints.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = cranetwin::output::escape_lines(&format!($($arg)*));
        if let Err(e) = write!(std::io::stdout().lock(), "{text}") {
            stdout_failed(e);
        }
    }};
}

/// [`out!`] with a newline.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = cranetwin::output::escape_lines(&format!($($arg)*));
        if let Err(e) = writeln!(std::io::stdout().lock(), "{text}") {
            stdout_failed(e);
        }
    }};
}

fn stdout_failed(e: std::io::Error) -> ! {
    cranetwin::output::stdout_failed(&e)
}

#[derive(Parser)]
#[command(
    name = "cranetwin",
    version,
    about = "Digital twin of an offshore knuckle-boom crane on its vessel"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ControlArg {
    /// The scene's command programs.
    Scene,
    /// Commands from the iceoryx2 service cranetwin/INSTANCE/commands.
    External,
    /// A Beckhoff TwinCAT PLC over ADS (--ads-route; docs/plc.md).
    Ads,
    /// OPC UA clients: the twin serves the object `Crane` (--opcua-endpoint; docs/plc.md).
    Opcua,
}

/// `--ads-plant`: who computes the hydraulics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AdsPlantArg {
    /// The twin's own hydraulics.
    Hydraulics,
    /// The PLC's: forces mode.
    Mechanics,
}

/// `--csv-digits`: `exact` or a number of significant digits in range.
fn parse_csv_digits(s: &str) -> Result<cranetwin::sim::signals::CsvPrecision, String> {
    use cranetwin::sim::signals::CsvPrecision;
    if s == "exact" {
        return Ok(CsvPrecision::Exact);
    }
    let range = CsvPrecision::DIGITS;
    match s.parse::<u8>() {
        Ok(n) if range.contains(&n) => Ok(CsvPrecision::Significant(n)),
        _ => Err(format!(
            "`{s}` is neither `exact` nor a number of significant digits in {range:?}"
        )),
    }
}

/// Where the hydraulic task runs (`--task-placement`); never changes a result.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PlacementArg {
    /// Chosen by the kind of run (docs/ipc.md, "Where the hydraulic task runs").
    Auto,
    /// The task's own thread, placed by the OS; waits spin briefly, then park.
    Thread,
    /// The sim computes the task's steps itself (the same function), the task thread parked.
    Sim,
}

impl PlacementArg {
    fn placement(self) -> Option<cranetwin::hydraulics::task::Placement> {
        use cranetwin::hydraulics::task::Placement;
        match self {
            Self::Auto => None,
            Self::Thread => Some(Placement::Thread),
            Self::Sim => Some(Placement::SimThread),
        }
    }
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // reason: parsed once per process; boxing clap args buys nothing
enum Command {
    /// Validate a scene file and print a summary of it.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Also list the signal table: every CSV column with its unit and meaning.
        #[arg(long)]
        signals: bool,
    },
    /// Open the interactive viewer: window, camera, HMI, keyboard and gamepad.
    View {
        /// Scene file (TOML), a crane scene.
        scene: PathBuf,
        /// Window size, e.g. 1600x900.
        #[arg(long, value_name = "WxH", default_value = "1600x900")]
        size: String,
        /// Close after N frames (scripted runs).
        #[arg(long, value_name = "N")]
        frames: Option<u64>,
        /// Screenshot file: written after the last scripted frame, and by the P key.
        #[arg(long, value_name = "FILE.png")]
        screenshot: Option<PathBuf>,
        /// Set valve commands at start, e.g. main=0.8,slew=-0.5 (scripted input).
        #[arg(long, value_name = "NAME=U,...")]
        set: Option<String>,
        /// Move sliders at given frames, e.g. "10:main=0.8;25:main=0,slew=-1" (scripted input).
        #[arg(long, value_name = "FRAME:NAME=U,...;...")]
        script: Option<String>,
        /// Start paused: Space (or the run button) starts the simulation.
        #[arg(long)]
        paused: bool,
        /// Start running as fast as possible instead of real time.
        #[arg(long)]
        fast: bool,
        /// On exit, write the session's signals (since the last reset) as CSV.
        #[arg(long, value_name = "FILE.csv")]
        signals: Option<PathBuf>,
        /// On exit, write the valve commands by step, for `cranetwin run --replay`.
        #[arg(long, value_name = "FILE.csv")]
        log_commands: Option<PathBuf>,
        /// Record the session as an MP4 (30 frames per simulated second, the viewer's camera).
        #[arg(long, value_name = "FILE.mp4")]
        record: Option<PathBuf>,
        /// Folder of the glTF assets (default: the repository's assets/).
        #[arg(long, value_name = "DIR")]
        assets: Option<PathBuf>,
    },
    /// Run a scene headless and write its outputs.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Simulated duration [s] (default: the scene's `scene.duration_s`).
        #[arg(long, value_name = "SECS", allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Write the signals as CSV, one row per output interval.
        #[arg(long, value_name = "FILE.csv")]
        signals: Option<PathBuf>,
        /// Write PNG plots of pressures, flows, stroke, velocity and force.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Record the run as MCAP (Foxglove): the signals, one message per CSV row, and the
        /// scene in 3D (every part's pose at the clip's frame rate, its geometry) (docs/recordings.md).
        #[arg(long, value_name = "FILE.mcap")]
        mcap: Option<PathBuf>,
        /// Render the clip's frames as PNG files into DIR (crane scenes).
        #[arg(long, value_name = "DIR")]
        frames: Option<PathBuf>,
        /// Render the clip as an H.264 MP4 through the ffmpeg CLI (crane scenes).
        #[arg(long, value_name = "FILE.mp4")]
        video: Option<PathBuf>,
        /// Frames per second of the clip (default: the scene's render.fps, 30).
        #[arg(long, value_name = "N")]
        fps: Option<u32>,
        /// Frame size, e.g. 1280x720 (default: the scene's render.width × height).
        #[arg(long, value_name = "WxH")]
        size: Option<String>,
        /// Camera by name (default: the scene's render.camera, or its first camera).
        #[arg(long, value_name = "NAME")]
        camera: Option<String>,
        /// Folder of the glTF assets (default: the repository's assets/).
        #[arg(long, value_name = "DIR")]
        assets: Option<PathBuf>,
        /// Where valve commands come from: the scene's programs, or external controllers over iceoryx2.
        #[arg(long, value_enum, default_value_t = ControlArg::Scene)]
        control: ControlArg,
        /// Instance name in the IPC service names (cranetwin/INSTANCE/...).
        #[arg(long, value_name = "NAME", default_value = "default")]
        instance: String,
        /// --control ads: the PLC, HOST[:TCPPORT]/AMSNETID:AMSPORT (TwinCAT 3 PLC 1: port 851).
        #[arg(long, value_name = "ROUTE")]
        ads_route: Option<String>,
        /// --control ads: rename or leave out symbols ([symbols] KEY = "NAME" or "").
        #[arg(long, value_name = "FILE.toml", requires = "ads_route")]
        ads_map: Option<PathBuf>,
        /// --control ads: the twin's AMS NetID (its route's entry on the PLC).
        #[arg(long, value_name = "NETID", requires = "ads_route")]
        ads_local_netid: Option<String>,
        /// --control ads: the PLC cycle [ms], a whole number of mechanics steps.
        #[arg(
            long,
            value_name = "MS",
            default_value_t = 1.0,
            allow_negative_numbers = true
        )]
        ads_cycle_ms: f64,
        /// --control ads: what computes the hydraulics: the twin (`hydraulics`, the PLC
        /// commands the valves) or the PLC (`mechanics`, forces mode: the PLC writes
        /// GVL_Twin.aForce, the twin is the crane's mechanics; docs/plc.md).
        #[arg(long, value_enum, default_value_t = AdsPlantArg::Hydraulics, requires = "ads_route")]
        ads_plant: AdsPlantArg,
        /// --control opcua: where the twin's OPC UA server listens.
        #[arg(long, value_name = "URL", default_value = "opc.tcp://0.0.0.0:4840")]
        opcua_endpoint: String,
        /// --control opcua: the exchange cycle [ms], a whole number of mechanics steps.
        #[arg(
            long,
            value_name = "MS",
            default_value_t = 10.0,
            allow_negative_numbers = true
        )]
        opcua_cycle_ms: f64,
        /// --control opcua: anonymous clients may write the inputs (else they only read).
        #[arg(long)]
        opcua_allow_anonymous_write: bool,
        /// --control opcua: a user that may write; the password is read from the
        /// environment variable CRANETWIN_OPCUA_PASSWORD.
        #[arg(long, value_name = "NAME")]
        opcua_user: Option<String>,
        /// --control opcua: the server's PKI folder (its certificate, made on the first
        /// run, and the clients' it trusts).
        #[arg(long, value_name = "DIR", default_value = "opcua-pki")]
        opcua_pki: PathBuf,
        /// Pace the physics step to the wall clock (watchdog in wall time).
        #[arg(long, conflicts_with = "lockstep")]
        realtime: bool,
        /// Advance `steps` mechanics steps per command message (deterministic co-simulation).
        #[arg(long)]
        lockstep: bool,
        /// Watchdog: valves go neutral when no valid command arrives within this time [ms].
        #[arg(
            long,
            value_name = "MS",
            default_value_t = 100.0,
            allow_negative_numbers = true
        )]
        watchdog_ms: f64,
        /// Real time: SCHED_FIFO at this priority (1–99) for the sim and hydraulic threads.
        #[arg(long, value_name = "N", requires = "realtime", value_parser = clap::value_parser!(u8).range(1..=99))]
        rt_priority: Option<u8>,
        /// Real time: pin the sim thread to this CPU.
        #[arg(long, value_name = "CPU", requires = "realtime")]
        pin_cpu: Option<usize>,
        /// Lockstep: wait at most this long for the controller's first command [s].
        #[arg(
            long,
            value_name = "S",
            default_value_t = 30.0,
            allow_negative_numbers = true
        )]
        startup_timeout_s: f64,
        /// Publish the state every N mechanics steps.
        #[arg(long, value_name = "N", default_value_t = 10)]
        state_every: u64,
        /// Real-time runs: write the per-step latency as CSV.
        #[arg(long, value_name = "FILE.csv")]
        latency: Option<PathBuf>,
        /// Replay the valve commands a viewer session logged (`cranetwin view --log-commands`).
        #[arg(long, value_name = "FILE.csv")]
        replay: Option<PathBuf>,
        /// Save the twin's state (joints, vessel motion, hoist, hydraulic states, step) to FILE at `--at T`.
        #[arg(long, value_name = "FILE", requires = "at")]
        save_state: Option<PathBuf>,
        /// Simulated time of `--save-state` [s], a whole number of output intervals.
        #[arg(
            long,
            value_name = "T",
            requires = "save_state",
            allow_negative_numbers = true
        )]
        at: Option<f64>,
        /// Resume from a state saved from the same scene; `--duration` is then the end time.
        #[arg(long, value_name = "FILE")]
        from_state: Option<PathBuf>,
        /// Where the hydraulic task runs: in its own thread, or computed in the sim's thread on
        /// one CPU. Only the speed depends on it, never a result.
        #[arg(long, value_enum, default_value_t = PlacementArg::Auto)]
        task_placement: PlacementArg,
        /// The signals CSV's numbers: N significant digits (3–17; default 15, as many as a
        /// double always carries), or `exact`: shortest round-trip digits (up to 17), the
        /// text reading back to the same bits (two runs compare to the last bit).
        #[arg(long, value_name = "N|exact", value_parser = parse_csv_digits, requires = "signals")]
        csv_digits: Option<cranetwin::sim::signals::CsvPrecision>,
    },
    /// Package a crane scene as an FMI 2.0 co-simulation FMU (docs/fmu.md).
    ///
    /// Writes FILE.fmu (modelDescription.xml, binaries/linux64/cranetwin_fmu.so,
    /// resources/scene.toml and the RAO tables it names) and
    /// MODELNAME_OspModelDescription.xml (the scene's name, as libcosim looks for it) beside it. The
    /// library is found beside this executable or at CRANETWIN_FMU_LIB.
    Fmu {
        /// Scene file (TOML), a crane scene.
        scene: PathBuf,
        /// The FMU file to write.
        #[arg(
            short,
            long,
            value_name = "FILE.fmu",
            required_unless_present = "variables"
        )]
        output: Option<PathBuf>,
        /// Print the FMU's variable table (Markdown) instead of writing it.
        #[arg(long)]
        variables: bool,
    },
    /// Run an operability sweep (many cases of one scene), or merge its results.
    ///
    /// Without --shard, a shard index is read from a Kubernetes Indexed Job
    /// (JOB_COMPLETION_INDEX and CRANETWIN_SHARDS), a Slurm job array
    /// (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT) or an
    /// AWS Batch array job (AWS_BATCH_JOB_ARRAY_INDEX and CRANETWIN_SHARDS).
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// Sweep file (TOML), e.g. sweeps/lift_operability.toml.
        sweep: Option<PathBuf>,
        /// Cases run at once (default: the CPUs this process may use).
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only slice I of N (0-based) of the cases, in id order.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Output folder (default: out/sweeps/NAME).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum SweepAction {
    /// Merge the case results of a sweep folder into DIR/results.csv and the operability plots.
    Merge {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

/// `cranetwin sweep`: runs a shard (or merges); prints a line per case.
fn sweep_command(
    action: Option<SweepAction>,
    sweep: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<String>,
    out: Option<PathBuf>,
    interrupt: &AtomicBool,
) -> anyhow::Result<bool> {
    use cranetwin::sweep;
    if let Some(SweepAction::Merge { dir }) = action {
        let m = sweep::merge::merge(&dir)?;
        outln!(
            "merged {} cases: {} pass, {} fail",
            m.cases,
            m.passed,
            m.cases - m.passed
        );
        for f in &m.files {
            outln!("  wrote {}", f.display());
        }
        return Ok(false);
    }
    let Some(file) = sweep else {
        anyhow::bail!("cranetwin sweep needs a sweep file (or `merge DIR`); see --help");
    };
    let shard = match shard {
        Some(s) => sweep::Shard::parse(&s)?,
        None => match sweep::Shard::from_env(&|k| std::env::var(k).ok())? {
            Some((s, who)) => {
                eprintln!("shard {}/{} from {who}", s.index, s.count);
                s
            }
            None => sweep::Shard::ALL,
        },
    };
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let report = |line: &str| eprintln!("{}", cranetwin::output::escape_lines(line));
    let started = std::time::Instant::now();
    let polling = app::interrupt::polling();
    let o = sweep::run(&sweep::SweepRequest {
        sweep: file,
        out,
        jobs,
        shard,
        interrupt: Some(interrupt),
        report: &report,
    })?;
    drop(polling);
    let minutes = started.elapsed().as_secs_f64() / 60.0;
    outln!(
        "ran {} cases ({} pass, {} fail), skipped {} done before, in {:.1} min ({:.1} cases/min); results in {}",
        o.ran,
        o.passed,
        o.ran - o.passed,
        o.skipped,
        minutes,
        if minutes > 0.0 {
            o.ran as f64 / minutes
        } else {
            0.0
        },
        o.out.join("cases").display()
    );
    if !o.errors.is_empty() {
        anyhow::bail!(
            "{} case(s) could not run and were not written (a rerun tries them again): {}",
            o.errors.len(),
            o.errors.join("; ")
        );
    }
    Ok(o.interrupted)
}

/// Exit status of a run stopped by SIGINT or SIGTERM (its outputs were kept).
const EXIT_INTERRUPTED: u8 = app::interrupt::EXIT_INTERRUPTED;

fn main() -> ExitCode {
    // SAFETY: first thing in `main`, before any thread exists.
    #[allow(unsafe_code)]
    unsafe {
        cranetwin::render::quiet_window_system_probe();
    }
    // `CRANETWIN_LOG`: a level (`info`) or `target=level` directives, comma
    // separated (tracing-subscriber's `Targets`, no regular expressions)
    let filter = match std::env::var("CRANETWIN_LOG") {
        Ok(text) => text.parse::<tracing_subscriber::filter::Targets>().unwrap_or_else(|e| {
            eprintln!(
                "CRANETWIN_LOG=`{}` is not a log filter ({e}; e.g. `info` or `cranetwin::sim=debug`): logging warnings only",
                cranetwin::output::escape(&text)
            );
            tracing_subscriber::filter::Targets::new().with_default(tracing::Level::WARN)
        }),
        Err(_) => tracing_subscriber::filter::Targets::new().with_default(tracing::Level::WARN),
    };
    use tracing_subscriber::layer::SubscriberExt as _;
    use tracing_subscriber::util::SubscriberInitExt as _;
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
                .without_time(),
        )
        .with(filter)
        .init();
    let cli = Cli::parse();
    // SIGINT and SIGTERM: app::interrupt (a polling loop stops at its next
    // boundary and keeps what it computed; anything else ends at once)
    let interrupt = app::interrupt::install();
    let mut interrupted = false;
    let result = match cli.command {
        Command::Check { scene, signals } => app::check(&scene, signals).map(|s| out!("{s}")),
        Command::View {
            scene,
            size,
            frames,
            screenshot,
            set,
            script,
            paused,
            fast,
            assets,
            signals,
            log_commands,
            record,
        } => app::parse_size(&size)
            .and_then(|size| {
                Ok((
                    size,
                    app::viewer::parse_valves(set.as_deref().unwrap_or(""))?,
                    app::viewer::parse_script(script.as_deref().unwrap_or(""))?,
                ))
            })
            .and_then(|(size, set_valves, script)| {
                app::viewer::view(app::viewer::ViewRequest {
                    scene,
                    assets: assets.unwrap_or_else(app::default_assets_dir),
                    size,
                    exit_after_frames: frames,
                    screenshot,
                    set_valves,
                    script,
                    paused,
                    fast,
                    signals,
                    log_commands,
                    record,
                    interrupt: Some(Arc::clone(&interrupt)),
                })
            }),
        Command::Run {
            scene,
            duration,
            signals,
            plots,
            mcap,
            frames,
            video,
            fps,
            size,
            camera,
            assets,
            control,
            instance,
            ads_route,
            ads_map,
            ads_local_netid,
            ads_cycle_ms,
            ads_plant,
            opcua_endpoint,
            opcua_cycle_ms,
            opcua_allow_anonymous_write,
            opcua_user,
            opcua_pki,
            realtime,
            lockstep,
            watchdog_ms,
            startup_timeout_s,
            rt_priority,
            pin_cpu,
            state_every,
            latency,
            replay,
            save_state,
            at,
            from_state,
            task_placement,
            csv_digits,
        } => size
            .as_deref()
            .map(app::parse_size)
            .transpose()
            .and_then(|size| {
                if (control == ControlArg::Ads) != ads_route.is_some() {
                    anyhow::bail!("--control ads and --ads-route ROUTE go together");
                }
                let plc = |cycle_ms: f64| cranetwin::ipc::plc::PlcSettings {
                    pacing: if lockstep {
                        cranetwin::ipc::control::Pacing::Lockstep
                    } else {
                        cranetwin::ipc::control::Pacing::Realtime
                    },
                    cycle_s: cycle_ms / 1000.0,
                    watchdog_s: watchdog_ms / 1000.0,
                    startup_timeout_s,
                    rt_priority,
                    pin_cpu,
                    dt_s: 1e-3,
                    interrupt: Some(Arc::clone(&interrupt)),
                    tool_point: Default::default(),
                };
                let ads = ads_route.map(|route| cranetwin::ipc::ads::AdsConfig {
                    route,
                    map: ads_map,
                    local_netid: ads_local_netid,
                    plc: plc(ads_cycle_ms),
                    plant: match ads_plant {
                        AdsPlantArg::Hydraulics => cranetwin::ipc::ads::AdsPlant::Hydraulics,
                        AdsPlantArg::Mechanics => cranetwin::ipc::ads::AdsPlant::Mechanics,
                    },
                });
                if control != ControlArg::Opcua
                    && (opcua_user.is_some() || opcua_allow_anonymous_write)
                {
                    anyhow::bail!(
                        "--opcua-user and --opcua-allow-anonymous-write are for --control opcua"
                    );
                }
                let user = opcua_user
                    .map(|name| {
                        std::env::var("CRANETWIN_OPCUA_PASSWORD")
                            .map(|password| (name, password))
                            .map_err(|_| {
                                anyhow::anyhow!(
                                    "--opcua-user: set its password in the environment \
                                     variable CRANETWIN_OPCUA_PASSWORD"
                                )
                            })
                    })
                    .transpose()?;
                let opcua =
                    (control == ControlArg::Opcua).then(|| cranetwin::ipc::opcua::OpcUaConfig {
                        endpoint: opcua_endpoint,
                        allow_anonymous_write: opcua_allow_anonymous_write,
                        user,
                        pki_dir: opcua_pki,
                        plc: plc(opcua_cycle_ms),
                    });
                app::run(&app::RunRequest {
                    scene,
                    duration_s: duration,
                    signals,
                    mcap,
                    plots,
                    progress: true,
                    frames,
                    video,
                    fps,
                    size,
                    camera,
                    assets,
                    control: (control == ControlArg::External).then(|| {
                        cranetwin::ipc::control::ControlConfig {
                            instance,
                            pacing: if realtime {
                                cranetwin::ipc::control::Pacing::Realtime
                            } else if lockstep {
                                cranetwin::ipc::control::Pacing::Lockstep
                            } else {
                                cranetwin::ipc::control::Pacing::Batch
                            },
                            watchdog_s: watchdog_ms / 1000.0,
                            state_every,
                            dt_s: 1e-3,
                            startup_timeout_s,
                            rt_priority,
                            pin_cpu,
                            tool_point: Default::default(),
                            interrupt: Some(Arc::clone(&interrupt)),
                        }
                    }),
                    ads,
                    opcua,
                    latency_csv: latency,
                    replay,
                    save_state,
                    save_at_s: at,
                    from_state,
                    interrupt: Some(Arc::clone(&interrupt)),
                    // the CLI streams its signals: memory stays flat with run length
                    stream_only: true,
                    placement: task_placement.placement(),
                    csv_precision: csv_digits.unwrap_or_default(),
                })
            })
            .map(|outcome| {
                out!(
                    "{}",
                    app::summary::run_summary(
                        &outcome.model,
                        &outcome.signals,
                        outcome.reference_tracking.as_ref()
                    )
                );
                if let Some(t) = outcome.interrupted_at_s {
                    let t = cranetwin::output::time_text(t, 1e-6);
                    outln!("  interrupted at t = {t} s: the results above cover 0 … {t} s");
                    interrupted = true;
                }
                for f in &outcome.files {
                    outln!("  wrote {}", f.display());
                }
            }),
        Command::Fmu {
            scene,
            output,
            variables,
        } => match (variables, output) {
            (true, _) => cranetwin::scene::load(&scene)
                .map_err(anyhow::Error::from)
                .and_then(|m| cranetwin::fmu::variable_table_markdown(&m))
                .map(|t| out!("{t}")),
            (false, Some(out)) => cranetwin::fmu::package(&scene, &out).map(|files| {
                for f in files {
                    outln!("wrote {}", f.display());
                }
            }),
            (false, None) => Err(anyhow::anyhow!("cranetwin fmu needs -o FILE.fmu")),
        },
        Command::Sweep {
            action,
            sweep,
            jobs,
            shard,
            out,
        } => sweep_command(action, sweep, jobs, shard, out, &interrupt).map(|stopped| {
            if stopped {
                outln!("  interrupted: rerun the same command to run the remaining cases");
                interrupted = true;
            }
        }),
    };
    match result {
        Ok(()) if interrupted => ExitCode::from(EXIT_INTERRUPTED),
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // every message reaches the terminal escaped, whatever user text it holds
            eprintln!(
                "error: {}",
                cranetwin::output::escape_lines(&format!("{e:#}"))
            );
            ExitCode::FAILURE
        }
    }
}
