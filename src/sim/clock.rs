//! The fixed-step clock of an interactive run (Gaffer's "fix your timestep"):
//! wall time, clamped and scaled, accumulates; whole mechanics steps are taken
//! from it; the remainder carries to the next frame and gives the render's
//! interpolation fraction. The wall clock decides only how many steps run per
//! frame, never what a step computes.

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
