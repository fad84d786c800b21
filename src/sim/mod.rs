//! The fixed-step simulation: runs a compiled model for a duration and records
//! its signals; detects a non-finite state and stops with where and what.

pub mod bench;
pub mod clock;
pub mod commands;
pub mod crane;
pub mod signals;

pub use signals::Signals;

use crate::model::{Model, Plant};

/// A simulation that could not go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A state quantity became NaN or infinite.
    #[error(
        "non-finite {quantity} of `{actuator}` ({value}) at t = {} s (step {step}); the run was stopped", crate::output::time_text(*time_s, 1e-6)
    )]
    NonFinite {
        /// Simulated time [s].
        time_s: f64,
        /// Step index.
        step: u64,
        /// Which actuator or body.
        actuator: String,
        /// Which quantity.
        quantity: String,
        /// The value found.
        value: f64,
    },
    /// The state left the physically possible range: the step is too large
    /// for the coupled system (docs/hydraulics.md: about 25 ms diverges).
    #[error("diverged at t = {} s (step {step}): {what}; the run was stopped ({cause})", crate::output::time_text(*time_s, 1e-6))]
    Diverged {
        /// Simulated time [s].
        time_s: f64,
        /// Step index.
        step: u64,
        /// What left its range.
        what: String,
        /// The likely cause, read from the state.
        cause: String,
    },
    /// The user stopped the run (SIGINT, SIGTERM); the state up to the step
    /// boundary is what an uninterrupted run computes.
    #[error("interrupted at t = {} s (step {step})", crate::output::time_text(*time_s, 1e-6))]
    Interrupted {
        /// Simulated time [s].
        time_s: f64,
        /// Step index.
        step: u64,
    },
    /// The run could not start or its hydraulic link failed.
    #[error("at t = {} s (step {step}): {message}", crate::output::time_text(*time_s, 1e-6))]
    Setup {
        /// Simulated time [s].
        time_s: f64,
        /// Step index.
        step: u64,
        /// What failed.
        message: String,
    },
}

impl SimError {
    /// Where the run stopped: (simulated time [s], step).
    pub fn place(&self) -> (f64, u64) {
        match self {
            SimError::NonFinite { time_s, step, .. }
            | SimError::Diverged { time_s, step, .. }
            | SimError::Interrupted { time_s, step }
            | SimError::Setup { time_s, step, .. } => (*time_s, *step),
        }
    }
}

/// Checks named quantities for finiteness.
pub fn check_finite(
    time_s: f64,
    step: u64,
    owner: &str,
    quantities: &[(&str, f64)],
) -> Result<(), SimError> {
    match quantities.iter().find(|(_, v)| !v.is_finite()) {
        None => Ok(()),
        Some((q, v)) => Err(SimError::NonFinite {
            time_s,
            step,
            actuator: owner.to_string(),
            quantity: (*q).to_string(),
            value: *v,
        }),
    }
}

/// Receives the crane's poses at each frame time t = k / fps.
pub struct FrameHook<'a> {
    /// Frames per second.
    pub fps: u32,
    /// Called with the frame index, its time [s] and the poses interpolated to it.
    pub on_frame: &'a mut dyn FnMut(u64, f64, &crate::mechanics::CranePoses) -> anyhow::Result<()>,
}

/// Options of one run.
pub struct RunOptions<'a> {
    /// Simulated duration [s].
    pub duration_s: f64,
    /// Called with the completed fraction after each output row.
    pub progress: &'a mut dyn FnMut(f64),
    /// Frame sampling for clips (crane scenes); `None` renders nothing.
    pub frames: Option<FrameHook<'a>>,
    /// External control: iceoryx2 or a PLC over ADS (crane scenes); `None`
    /// follows the scene's programs.
    pub external: Option<&'a mut (dyn crate::ipc::Link + 'static)>,
    /// A recorded command log to replay (a viewer session), by step.
    pub replay: Option<&'a commands::ReplayLog>,
    /// Saving the state during the run, or starting from a saved one (crane scenes).
    pub state: crane::StateIo<'a>,
    /// When set (by a signal handler), the run stops at the next step boundary.
    pub interrupt: Option<&'a std::sync::atomic::AtomicBool>,
    /// Stream the signal rows here as the run goes (a CSV file).
    pub sink: Option<Box<dyn signals::RowSink + Send>>,
    /// Keep no rows in memory (statistics and the stream only): flat memory.
    pub stream_only: bool,
    /// Where the hydraulic task runs; `None` chooses by the kind of run
    /// ([`crane::run`]). Never changes a result, only the speed.
    pub placement: Option<crate::hydraulics::task::Placement>,
}

impl RunOptions<'_> {
    /// The run's signal table, streaming and keeping rows as asked.
    pub fn new_signals(&mut self, model: &Model) -> Result<Signals, (Signals, SimError)> {
        let mut signals = Signals::for_table(&model.signals);
        if self.stream_only {
            signals.drop_rows();
        }
        if let Some(sink) = self.sink.take()
            && let Err(e) = signals.stream_to(sink)
        {
            let e = SimError::Setup {
                time_s: 0.0,
                step: 0,
                message: format!("{e:#}"),
            };
            return Err((signals, e));
        }
        Ok(signals)
    }

    /// True once the run has been asked to stop.
    pub fn interrupted(&self) -> bool {
        self.interrupt
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// Runs a model; on failure the signals recorded so far come with the error.
pub fn run(model: &Model, options: &mut RunOptions<'_>) -> Result<Signals, (Signals, SimError)> {
    match &model.plant {
        Plant::Bench(bench) => bench::run(model, bench, options),
        Plant::Crane(_) => crane::run(model, options),
    }
}
