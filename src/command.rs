//! Valve command programs: what a scene's actuator is told to do over time.
//! Evaluated from the simulated time only, so they are deterministic.

/// A valve command as a function of simulated time; values in [−1, 1].
#[derive(Debug, Clone, PartialEq)]
pub enum CommandProgram {
    /// A constant command.
    Constant {
        /// Command value [-].
        value: f64,
    },
    /// `before` until `time_s`, then `after`.
    Step {
        /// Value before the step [-].
        before: f64,
        /// Value from the step on [-].
        after: f64,
        /// Step time [s].
        time_s: f64,
    },
    /// The thesis' ramp (listing B.15): hold y0, ramp to y1, hold, ramp to y3,
    /// hold, ramp back to y0, hold; breakpoints t0…t5.
    Ramp {
        /// Start and end value [-].
        y0: f64,
        /// First plateau [-].
        y1: f64,
        /// Second plateau [-].
        y3: f64,
        /// Breakpoints t0…t5 [s], non-decreasing.
        times_s: [f64; 6],
    },
    /// Piecewise-linear through `(t, u)` points, held constant outside them.
    Table {
        /// Points sorted by time, at least one.
        points: Vec<(f64, f64)>,
    },
}

impl CommandProgram {
    /// The command at simulated time `t_s`.
    pub fn value_at(&self, t_s: f64) -> f64 {
        match self {
            CommandProgram::Constant { value } => *value,
            CommandProgram::Step {
                before,
                after,
                time_s,
            } => {
                if t_s < *time_s {
                    *before
                } else {
                    *after
                }
            }
            CommandProgram::Ramp {
                y0,
                y1,
                y3,
                times_s: t,
            } => {
                // Listing B.15, comparison by comparison.
                if t_s < t[0] {
                    *y0
                } else if t_s < t[1] {
                    y0 + (y1 - y0) * (t_s - t[0]) / (t[1] - t[0])
                } else if t_s < t[2] {
                    *y1
                } else if t_s < t[3] {
                    y1 + (y3 - y1) * (t_s - t[2]) / (t[3] - t[2])
                } else if t_s < t[4] {
                    *y3
                } else if t_s < t[5] {
                    y3 + (y0 - y3) * (t_s - t[4]) / (t[5] - t[4])
                } else {
                    *y0
                }
            }
            CommandProgram::Table { points } => table_value(points, t_s),
        }
    }
}

fn table_value(points: &[(f64, f64)], t_s: f64) -> f64 {
    let Some(&(t_first, u_first)) = points.first() else {
        return 0.0;
    };
    if t_s <= t_first {
        return u_first;
    }
    for pair in points.windows(2) {
        let ((ta, ua), (tb, ub)) = (pair[0], pair[1]);
        if t_s < tb {
            // ta < tb here: equal times are a jump, skipped by the `t_s < tb` test.
            return ua + (ub - ua) * (t_s - ta) / (tb - ta);
        }
    }
    points[points.len() - 1].1
}

/// One actuator's command source: its program and its valve enable.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveCommand {
    /// The program.
    pub program: CommandProgram,
    /// The thesis' `uDcvEnable`: a disabled valve is driven with 0.
    pub enabled: bool,
}

impl ValveCommand {
    /// The command sent to the spool at `t_s`, clamped to [−1, 1].
    pub fn at(&self, t_s: f64) -> f64 {
        if self.enabled {
            self.program.value_at(t_s).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_ramp() -> CommandProgram {
        CommandProgram::Ramp {
            y0: 0.0,
            y1: 0.6,
            y3: -0.5,
            times_s: [5.0, 15.0, 55.0, 65.0, 95.0, 105.0],
        }
    }

    #[test]
    fn ramp_follows_listing_b15() {
        let r = thesis_ramp();
        let cases = [
            (0.0, 0.0),
            (4.999, 0.0),
            (5.0, 0.0),
            (10.0, 0.3),
            (15.0, 0.6),
            (30.0, 0.6),
            (60.0, 0.05),
            (65.0, -0.5),
            (80.0, -0.5),
            (100.0, -0.25),
            (105.0, 0.0),
            (120.0, 0.0),
        ];
        for (t, u) in cases {
            assert!(
                (r.value_at(t) - u).abs() < 1e-12,
                "t = {t}: {} ≠ {u}",
                r.value_at(t)
            );
        }
    }

    #[test]
    fn table_interpolates_and_holds() {
        let p = CommandProgram::Table {
            points: vec![(1.0, 0.0), (2.0, 1.0), (2.0, -1.0), (4.0, 0.0)],
        };
        assert_eq!(p.value_at(0.0), 0.0);
        assert!((p.value_at(1.5) - 0.5).abs() < 1e-12);
        assert_eq!(p.value_at(2.0), -1.0);
        assert!((p.value_at(3.0) + 0.5).abs() < 1e-12);
        assert_eq!(p.value_at(10.0), 0.0);
    }

    #[test]
    fn step_and_enable() {
        let c = ValveCommand {
            program: CommandProgram::Step {
                before: 0.0,
                after: 1.0,
                time_s: 1.0,
            },
            enabled: true,
        };
        assert_eq!((c.at(0.999), c.at(1.0)), (0.0, 1.0));
        let off = ValveCommand {
            enabled: false,
            ..c
        };
        assert_eq!(off.at(2.0), 0.0);
    }
}
