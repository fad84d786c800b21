//! The `cranetwin` command line: parse, set up logging, call into the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use cranetwin::app;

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

#[derive(Subcommand)]
enum Command {
    /// Validate a scene file and print a summary of it.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
    },
    /// Run a scene headless and write its outputs.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Simulated duration [s] (default: the scene's `scene.duration_s`).
        #[arg(long, value_name = "SECS")]
        duration: Option<f64>,
        /// Write the signals as CSV, one row per output interval.
        #[arg(long, value_name = "FILE.csv")]
        signals: Option<PathBuf>,
        /// Write PNG plots of pressures, flows, stroke, velocity and force.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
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
    },
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("CRANETWIN_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { scene } => app::check(&scene).map(|s| print!("{s}")),
        Command::Run {
            scene,
            duration,
            signals,
            plots,
            frames,
            video,
            fps,
            size,
            camera,
            assets,
        } => size
            .as_deref()
            .map(app::parse_size)
            .transpose()
            .and_then(|size| {
                app::run(&app::RunRequest {
                    scene,
                    duration_s: duration,
                    signals,
                    plots,
                    progress: true,
                    frames,
                    video,
                    fps,
                    size,
                    camera,
                    assets,
                })
            })
            .map(|outcome| {
                print!(
                    "{}",
                    app::summary::run_summary(&outcome.model, &outcome.signals)
                );
                for f in &outcome.files {
                    println!("  wrote {}", f.display());
                }
            }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
