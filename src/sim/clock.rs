//! The fixed-step clock of an interactive run (Gaffer's "fix your timestep"):
//! wall time, scaled, accumulates; whole mechanics steps are taken from it;
//! the remainder carries to the next frame and gives the render's
//! interpolation fraction. The wall clock decides only how many steps run per
//! frame, never what a step computes.
//!
//! The physics keeps real time whatever the frame rate: a slow frame (a
//! software renderer at 3 frames/s) owes its whole wall time in steps, and
//! only what cannot be computed is dropped — a stall longer than
//! `max_frame_delta_s` (a debugger, a suspended machine), or steps beyond
//! the frame's compute budget ([`FixedStepClock::within_budget`]).
//! [`SpeedMeter`] says what speed was achieved.

/// The longest wall time one frame is owed (the viewer's setting): a stall
/// (a debugger, a suspended machine) never makes the twin jump; a slow frame
/// (a software renderer at a few frames a second) is owed in full.
pub const MAX_FRAME_DELTA_S: f64 = 1.0;

/// Accumulates wall time into whole fixed steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedStepClock {
    dt_s: f64,
    max_frame_delta_s: f64,
    accumulator_s: f64,
}

impl FixedStepClock {
    /// A clock of steps of `dt_s`; one frame never adds more than
    /// `max_frame_delta_s` of wall time (a stall does not make the twin jump).
    pub fn new(dt_s: f64, max_frame_delta_s: f64) -> Self {
        Self {
            dt_s,
            max_frame_delta_s,
            accumulator_s: 0.0,
        }
    }

    /// Adds a frame's wall time `wall_dt_s` at `time_scale` and returns how
    /// many whole steps are due. A negative or non-finite delta or scale adds nothing.
    pub fn advance(&mut self, wall_dt_s: f64, time_scale: f64) -> u64 {
        if !(wall_dt_s.is_finite() && time_scale.is_finite())
            || wall_dt_s <= 0.0
            || time_scale <= 0.0
        {
            return 0;
        }
        self.accumulator_s += wall_dt_s.min(self.max_frame_delta_s) * time_scale;
        // a hair of tolerance so 1/60 s frames of 1 ms steps do not lose a step to rounding
        let steps = ((self.accumulator_s + 1e-9 * self.dt_s) / self.dt_s)
            .floor()
            .max(0.0);
        self.accumulator_s = (self.accumulator_s - steps * self.dt_s).max(0.0);
        steps as u64
    }

    /// Time carried to the next frame, as a fraction of a step in [0, 1): how
    /// far between the last two physics states the picture is.
    pub fn alpha(&self) -> f64 {
        (self.accumulator_s / self.dt_s).clamp(0.0, 1.0)
    }

    /// Drops the carried time (after a pause, a reset or a restore).
    pub fn reset(&mut self) {
        self.accumulator_s = 0.0;
    }

    /// Of `due` steps, how many fit a frame's compute budget `budget_s` at
    /// `step_cost_s` each (at least one); the rest is dropped from the clock
    /// (the run falls behind real time rather than spiralling: every frame
    /// owing more than the last). Returns (steps to take, steps dropped).
    pub fn within_budget(&mut self, due: u64, step_cost_s: f64, budget_s: f64) -> (u64, u64) {
        let most = if step_cost_s.is_finite() && step_cost_s > 0.0 {
            ((budget_s / step_cost_s).floor() as u64).max(1)
        } else {
            due
        };
        if due <= most {
            (due, 0)
        } else {
            self.reset();
            (most, due - most)
        }
    }
}

/// The speed a run achieves: simulated over wall time across the last
/// `window_s` of wall time (what the status line shows beside the setting).
#[derive(Debug, Clone, Default)]
pub struct SpeedMeter {
    window_s: f64,
    samples: std::collections::VecDeque<(f64, f64)>,
}

impl SpeedMeter {
    /// A meter over the last `window_s` of wall time.
    pub fn new(window_s: f64) -> Self {
        Self {
            window_s,
            samples: std::collections::VecDeque::new(),
        }
    }

    /// Records the simulated time `sim_s` reached at wall time `wall_s`.
    pub fn record(&mut self, wall_s: f64, sim_s: f64) {
        self.samples.push_back((wall_s, sim_s));
        while self
            .samples
            .front()
            .is_some_and(|(w, _)| wall_s - w > self.window_s)
            && self.samples.len() > 2
        {
            self.samples.pop_front();
        }
    }

    /// Simulated seconds per wall second over the window (`None` before it
    /// has a tenth of a second to judge).
    pub fn speed(&self) -> Option<f64> {
        let (w0, s0) = *self.samples.front()?;
        let (w1, s1) = *self.samples.back()?;
        (w1 - w0 >= 0.1).then(|| (s1 - s0) / (w1 - w0))
    }

    /// Forgets the past (after a pause, a reset or a restore).
    pub fn clear(&mut self) {
        self.samples.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_of_any_rate_give_the_steps_of_their_total_time() {
        for fps in [24.0, 30.0, 59.94, 60.0, 144.0] {
            let mut clock = FixedStepClock::new(1e-3, 0.1);
            let frames = (10.0 * fps) as u64;
            let steps: u64 = (0..frames).map(|_| clock.advance(1.0 / fps, 1.0)).sum();
            let expected = (frames as f64 / fps / 1e-3).floor() as u64;
            assert!(
                steps.abs_diff(expected) <= 1,
                "{fps} fps: {steps} steps, expected {expected}"
            );
            assert!((0.0..1.0).contains(&clock.alpha()));
        }
    }

    /// A slow display (lavapipe at 3.4 frames/s: 294 ms a frame) still gets
    /// real time: each frame owes its whole wall time (the viewer clamped it
    /// to 0.1 s and ran at 0.38× while showing "1.00×").
    #[test]
    fn slow_frames_keep_real_time_and_only_a_stall_is_dropped() {
        let mut clock = FixedStepClock::new(1e-3, MAX_FRAME_DELTA_S);
        let steps: u64 = (0..34).map(|_| clock.advance(0.294, 1.0)).sum();
        assert!(
            steps.abs_diff(9996) <= 1,
            "{steps} steps in 10 s of 3.4 frames/s"
        );
        // 8 µs a step: 294 steps fit any sensible budget
        assert_eq!(clock.within_budget(294, 8e-6, 0.05), (294, 0));
        // a frame owing more than its budget takes what fits and drops the rest
        clock.advance(0.0005, 1.0);
        assert_eq!(clock.within_budget(1000, 1e-4, 0.05), (500, 500));
        assert_eq!(clock.alpha(), 0.0, "the backlog is gone");
        let mut meter = SpeedMeter::new(1.0);
        for k in 0..=40 {
            let wall = k as f64 * 0.05;
            meter.record(wall, 0.38 * wall);
        }
        let v = meter.speed().expect("a speed");
        assert!((v - 0.38).abs() < 1e-9, "{v}");
    }

    #[test]
    fn a_stall_is_clamped_and_the_scale_applies() {
        let mut clock = FixedStepClock::new(1e-3, 0.1);
        assert_eq!(clock.advance(5.0, 1.0), 100, "a 5 s stall counts as 0.1 s");
        assert_eq!(clock.advance(0.05, 0.1), 5, "0.1× time scale");
        assert_eq!(clock.advance(0.01, 10.0), 100, "10× time scale");
        assert_eq!(clock.advance(-1.0, 1.0), 0);
        assert_eq!(clock.advance(f64::NAN, 1.0), 0);
        assert_eq!(clock.advance(0.01, f64::INFINITY), 0);
    }

    #[test]
    fn the_remainder_carries_and_sets_the_interpolation_fraction() {
        let mut clock = FixedStepClock::new(1e-3, 0.1);
        assert_eq!(clock.advance(0.0025, 1.0), 2);
        assert!((clock.alpha() - 0.5).abs() < 1e-9, "{}", clock.alpha());
        assert_eq!(
            clock.advance(0.0005, 1.0),
            1,
            "the half step carried completes"
        );
        assert!(clock.alpha() < 1e-6);
        clock.advance(0.0007, 1.0);
        clock.reset();
        assert_eq!(clock.alpha(), 0.0);
    }
}
