//! Where a crane's valve commands come from, composed in one documented order,
//! and the replay log (written by the viewer, read by `run --replay`).
//!
//! Each step the command vector (one value per drive, in the order of
//! [`crate::model::CRANE_DRIVES`]) is built by these sources, each later one
//! replacing what the earlier ones gave:
//!
//! 1. **scene programs**: every drive's `[actuators.NAME.command]` at t
//!    (disabled valves give 0);
//! 2. **replay log**: the recorded commands in force at the step (all drives);
//! 3. **external control** (iceoryx2, `--control external`): the controller's
//!    command in force (all drives; neutral while the watchdog is tripped);
//! 4. **operator overrides** (the viewer's HMI, keys, gamepad): per drive, a
//!    value where the operator drives that valve, nothing where it follows the
//!    program.
//!
//! Between 3 and 4 the tool-point controller (`[control]`, [`crate::control`])
//! replaces the commands of the drives it moves (main, knuckle, slew) when its
//! mode is not off, so an operator can always override it.

use anyhow::{Result, anyhow};

use crate::ipc::Link;
use crate::model::CraneModel;
use crate::model::Model;

/// The most drives a command vector holds.
pub const MAX_COMMANDS: usize = crate::sim::signals::MAX_DRIVES;

/// One valve command per drive (the first `CraneModel::drives.len()` are used).
pub type Commands = [f64; MAX_COMMANDS];

/// The command sources of a run, in the order they apply (module docs).
#[derive(Default)]
pub struct CommandSources<'a> {
    /// 2: a recorded session.
    pub replay: Option<&'a ReplayLog>,
    /// 3: an external controller (iceoryx2, a PLC over ADS).
    pub external: Option<&'a mut (dyn Link + 'static)>,
    /// 4: operator overrides per drive (`None`: follow the sources before).
    pub overrides: Option<&'a [Option<f64>]>,
}

impl CommandSources<'_> {
    /// The command vector for `step` (time `t_s`). `last` marks the final row
    /// of a run, which starts no step: an external controller is then not
    /// waited for.
    pub fn commands(
        &mut self,
        model: &Model,
        crane: &CraneModel,
        step: u64,
        t_s: f64,
        last: bool,
        controller: impl FnOnce(&mut [f64], Option<crate::control::Remote>),
    ) -> Result<Commands> {
        let n = crane.drives.len();
        let mut u = [0.0; MAX_COMMANDS];
        for (u, d) in u.iter_mut().zip(&crane.drives) {
            *u = model.actuators[d.actuator].command.at(t_s);
        }
        if let Some(log) = self.replay {
            u[..n].copy_from_slice(log.at(step));
        }
        if let Some(x) = self.external.as_mut() {
            let c = if last {
                x.in_force()
            } else {
                x.commands(step, t_s)?
            };
            u[..c.len().min(n)].copy_from_slice(&c[..c.len().min(n)]);
        }
        let remote = self.external.as_mut().and_then(|x| x.take_tool_point());
        controller(&mut u[..n], remote);
        if let Some(o) = self.overrides {
            for (u, o) in u.iter_mut().zip(o.iter().take(n)) {
                if let Some(v) = o {
                    *u = *v;
                }
            }
        }
        Ok(u)
    }
}

/// A command log by step: which commands took effect at which step, each in
/// force until the next entry (neutral before the first). The one owner of the
/// replay format: `step,NAME,NAME,…` with one column per drive.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayLog {
    names: Vec<String>,
    entries: Vec<(u64, Vec<f64>)>,
    neutral: Vec<f64>,
}

impl ReplayLog {
    /// An empty log for drives with these names.
    pub fn new(names: Vec<String>) -> Self {
        let neutral = vec![0.0; names.len()];
        Self {
            names,
            entries: Vec::new(),
            neutral,
        }
    }

    /// An empty log for a crane's drives.
    pub fn for_crane(crane: &CraneModel) -> Self {
        Self::new(crane.drives.iter().map(|d| d.name.clone()).collect())
    }

    /// Records the commands of `step` when they differ from those in force.
    pub fn record(&mut self, step: u64, commands: &[f64]) {
        let c = &commands[..self.names.len()];
        if self.entries.last().is_none_or(|(_, last)| last != c) {
            self.entries.push((step, c.to_vec()));
        }
    }

    /// Drops the entries from `step` on (a return to an earlier state).
    pub fn truncate_from(&mut self, step: u64) {
        let keep = self.entries.partition_point(|(s, _)| *s < step);
        self.entries.truncate(keep);
    }

    /// Entries recorded.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The commands in force at `step`.
    pub fn at(&self, step: u64) -> &[f64] {
        let i = self.entries.partition_point(|(s, _)| *s <= step);
        if i == 0 {
            &self.neutral
        } else {
            &self.entries[i - 1].1
        }
    }

    /// The log as CSV text.
    pub fn to_csv(&self) -> String {
        let mut csv = format!("step,{}\n", self.names.join(","));
        for (step, u) in &self.entries {
            csv.push_str(&step.to_string());
            for v in u {
                csv.push(',');
                csv.push_str(&v.to_string());
            }
            csv.push('\n');
        }
        csv
    }

    /// Reads a log written by [`ReplayLog::to_csv`] for a crane with these
    /// drive names: the header must name them in order; each command finite and
    /// in [−1, 1]; steps must not decrease.
    pub fn parse(text: &str, names: Vec<String>) -> Result<Self> {
        let mut log = Self::new(names);
        let header = format!("step,{}", log.names.join(","));
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, h)) if h.trim() == header => {}
            Some((_, h)) => {
                return Err(anyhow!(
                    "line 1: expected the header `{header}`, got `{}`",
                    crate::output::escape(h.trim())
                ));
            }
            None => return Err(anyhow!("line 1: the log is empty (expected `{header}`)")),
        }
        let width = log.names.len() + 1;
        for (n, line) in lines {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let bad = || {
                anyhow!(
                    "line {}: expected {header}, got `{}`",
                    n + 1,
                    crate::output::escape(line)
                )
            };
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            if f.len() != width {
                return Err(bad());
            }
            let step: u64 = f[0].parse().map_err(|_| bad())?;
            let mut u = Vec::with_capacity(width - 1);
            for v in &f[1..] {
                let v: f64 = v.parse().map_err(|_| bad())?;
                if !(v.is_finite() && (-1.0..=1.0).contains(&v)) {
                    return Err(anyhow!("line {}: command {v} outside [-1, 1]", n + 1));
                }
                u.push(v);
            }
            if log.entries.last().is_some_and(|(s, _)| *s > step) {
                return Err(anyhow!("line {}: steps must not decrease", n + 1));
            }
            log.entries.push((step, u));
        }
        Ok(log)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        crate::model::CRANE_DRIVES
            .iter()
            .filter(|d| !d.optional)
            .map(|d| d.name.to_string())
            .collect()
    }

    #[test]
    fn a_log_round_trips_and_holds_each_entry_until_the_next() {
        let mut log = ReplayLog::new(names());
        log.record(0, &[0.0, 0.0, 0.0, 9.0]);
        log.record(5, &[0.5, 0.0, -0.25]);
        log.record(6, &[0.5, 0.0, -0.25]); // unchanged: not recorded
        log.record(9, &[0.0, 1.0, 0.0]);
        assert_eq!(log.len(), 3);
        let back = ReplayLog::parse(&log.to_csv(), names()).expect("parses");
        assert_eq!(back, log);
        assert_eq!(back.at(4), &[0.0, 0.0, 0.0]);
        assert_eq!(back.at(5), &[0.5, 0.0, -0.25]);
        assert_eq!(back.at(8), &[0.5, 0.0, -0.25]);
        assert_eq!(back.at(1000), &[0.0, 1.0, 0.0]);
    }

    #[test]
    fn bad_logs_say_which_line() {
        let e = |t: &str| format!("{:#}", ReplayLog::parse(t, names()).expect_err("bad"));
        assert!(e("").contains("line 1"));
        assert!(e("step,a,b,c\n").contains("expected the header"));
        assert!(e("step,main,knuckle,slew\n1,0,0\n").contains("line 2"));
        assert!(e("step,main,knuckle,slew\n1,0,0,2\n").contains("outside [-1, 1]"));
        assert!(e("step,main,knuckle,slew\n5,0,0,0\n4,0,0,0\n").contains("line 3"));
        assert!(e("step,main,knuckle,slew\n1,NaN,0,0\n").contains("outside"));
    }
}
