//! A whole run: from the start or a saved state to the duration, a row at
//! every output interval, the state saved where asked.
#[allow(clippy::wildcard_imports)]
use super::*;

/// Receives the state saved during a run.
pub type SaveHook<'a> = &'a mut dyn FnMut(&Snapshot) -> Result<()>;

/// When to save the state during a run, and from which state to start.
#[derive(Default)]
pub struct StateIo<'a> {
    /// Save the state at the start of this step.
    pub save_at_step: Option<u64>,
    /// Called with the saved state.
    pub on_save: Option<SaveHook<'a>>,
    /// Start from this state instead of the initial one.
    pub from: Option<&'a Snapshot>,
}

/// Where a run's hydraulic task steps are computed when the run does not
/// say: in the task's own thread in real time (a PLC task of its own, paced
/// to the wall clock), in the sim's thread for everything else — batch runs,
/// clips, lockstep control — where a hand-over between two threads costs
/// more than the step (docs/ipc.md).
fn auto_placement(options: &RunOptions<'_>) -> task::Placement {
    match options.external.as_deref() {
        Some(x) if x.is_realtime() => task::Placement::Thread,
        _ => task::Placement::SimThread,
    }
}

/// Runs the crane to `options.duration_s` (from the start, or from a saved
/// state), recording a row at every output interval. On failure the signals
/// recorded so far come with the error.
pub fn run(model: &Model, options: &mut RunOptions<'_>) -> Result<Signals, (Signals, SimError)> {
    let mut signals = options.new_signals(model)?;
    let setup = |e: anyhow::Error, step: u64| SimError::Setup {
        time_s: step as f64 * model.solver.mechanics_step_s,
        step,
        message: format!("{e:#}"),
    };
    let placement = options.placement.unwrap_or_else(|| auto_placement(options));
    tracing::debug!("hydraulic task placement: {placement:?}");
    let mut stepper = match Stepper::placed(Arc::new(model.clone()), placement) {
        Ok(s) => s,
        Err(e) => return Err((signals, setup(e, 0))),
    };
    if let Some(snap) = options.state.from
        && let Err(e) = stepper.restore(snap)
    {
        return Err((signals, setup(e, 0)));
    }
    let first_step = stepper.step_index();
    let rows = model.output_rows_for(options.duration_s);
    let per_row = model.solver.mechanics_steps_per_output;
    let last_step = rows * per_row;
    if last_step < first_step {
        let e = anyhow!(
            "the run ends at t = {} s, before the saved state's t = {} s",
            options.duration_s,
            stepper.time_s()
        );
        return Err((signals, setup(e, first_step)));
    }
    if !options.stream_only {
        signals.reserve_rows(((last_step - first_step) / per_row) as usize + 1);
    }
    if let Some(hook) = options.frames.as_mut()
        && let Err(e) = stepper.begin_frames(hook)
    {
        return Err((signals, e));
    }
    let span = (last_step - first_step).max(1) as f64;
    loop {
        let step = stepper.step_index();
        if options.state.save_at_step == Some(step)
            && let Some(save) = options.state.on_save.as_mut()
        {
            let saved = stepper.snapshot().and_then(|s| save(&s));
            if let Err(e) = saved {
                return Err((signals, setup(e, step)));
            }
        }
        let last = step == last_step;
        if !last && options.interrupted() {
            return Err((
                signals,
                SimError::Interrupted {
                    time_s: stepper.time_s(),
                    step,
                },
            ));
        }
        let mut io = StepIo {
            sources: CommandSources {
                replay: options.replay,
                external: options.external.as_deref_mut(),
                overrides: None,
            },
            signals: Some(&mut signals),
            frames: options.frames.as_mut(),
            last,
            observe: false,
        };
        if let Err(e) = stepper.step(&mut io) {
            // a wait inside the step (lockstep: the controller) ended by the
            // interrupt: the step did not happen
            if options.interrupted() {
                return Err((
                    signals,
                    SimError::Interrupted {
                        time_s: stepper.time_s(),
                        step,
                    },
                ));
            }
            if let Some(x) = options.external.as_deref() {
                let (time_s, step) = e.place();
                x.report_error(step, time_s);
            }
            signals.landings = stepper.landings().to_vec();
            signals.impacts = stepper.impacts().to_vec();
            signals.crane_impacts = stepper.crane_impacts().to_vec();
            signals.tracking = stepper.tracking();
            return Err((signals, e));
        }
        if step.is_multiple_of(per_row) {
            (options.progress)((step - first_step) as f64 / span);
            if let Some(e) = signals.stream_error() {
                let message = format!("the signals could not be written, so the run stopped: {e}");
                return Err((
                    signals,
                    SimError::Setup {
                        time_s: stepper.time_s(),
                        step: stepper.step_index(),
                        message,
                    },
                ));
            }
        }
        if last {
            signals.landings = stepper.landings().to_vec();
            signals.impacts = stepper.impacts().to_vec();
            signals.crane_impacts = stepper.crane_impacts().to_vec();
            signals.tracking = stepper.tracking();
            return Ok(signals);
        }
    }
}
