//! The commands a user runs (`check`, `run`), shared by the binary and the
//! tests: load the scene, run it, write outputs, print a summary.

pub mod summary;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::hydraulics::ActuatorParams;
use crate::model::{Model, Plant};
use crate::output;
use crate::sim::{self, RunOptions, Signals};

/// What `cranetwin run` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    /// The scene file.
    pub scene: PathBuf,
    /// Simulated duration [s]; the scene's when `None`.
    pub duration_s: Option<f64>,
    /// Where to write the signals CSV.
    pub signals: Option<PathBuf>,
    /// Folder for the plots.
    pub plots: Option<PathBuf>,
    /// Show a progress bar (when on a terminal).
    pub progress: bool,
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
}

/// `cranetwin check`: validates a scene and describes it.
pub fn check(scene: &Path) -> Result<String> {
    let model = crate::scene::load(scene)?;
    Ok(summary::describe(&model))
}

/// `cranetwin run`: loads, validates, simulates and writes the outputs. A run
/// that stops on a non-finite state still writes the signals up to the stop and
/// then returns the error.
pub fn run(req: &RunRequest) -> Result<RunOutcome> {
    let model = crate::scene::load(&req.scene)?;
    let duration_s = req.duration_s.unwrap_or(model.duration_s);
    if !(duration_s.is_finite() && duration_s > 0.0) {
        bail!("--duration must be a finite number of seconds > 0, got {duration_s}");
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

    let bar = progress_bar(req.progress, rows);
    let mut on_progress = |f: f64| bar.set_position((f * rows as f64) as u64);
    let mut options = RunOptions {
        duration_s,
        progress: &mut on_progress,
    };
    let result = sim::run(&model, &mut options);
    bar.finish_and_clear();
    let (signals, failure) = match result {
        Ok(s) => (s, None),
        Err((s, e)) => (s, Some(e)),
    };

    let mut files = Vec::new();
    if let Some(path) = &req.signals {
        output::write_atomic(path, signals.to_csv().as_bytes())?;
        files.push(path.clone());
    }
    if let Some(failure) = failure {
        let kept = if req.signals.is_some() {
            format!(
                "; the signals up to the stop were written ({} rows)",
                signals.len()
            )
        } else {
            String::new()
        };
        bail!("{failure}{kept}");
    }
    if let Some(dir) = &req.plots {
        files.extend(
            output::plots::write_plots(dir, &model.name, &signals, &plotted_actuators(&model))
                .with_context(|| format!("cannot write plots to {}", dir.display()))?,
        );
        if matches!(model.plant, Plant::Crane(_)) {
            let path = dir.join("joint_angles.png");
            output::plots::write_custom_plot(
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
        }
    }
    Ok(RunOutcome {
        model,
        signals,
        files,
    })
}

fn plotted_actuators(model: &Model) -> Vec<(String, bool)> {
    let used: Vec<usize> = match &model.plant {
        Plant::Bench(b) => vec![b.actuator],
        Plant::Crane(c) => vec![c.main_actuator, c.knuckle_actuator, c.slew_actuator],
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
        "{spinner} simulating [{bar:40}] {percent:>3}%  {elapsed_precise} elapsed, ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
