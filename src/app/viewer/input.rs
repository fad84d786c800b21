//! The operator's input: keyboard and gamepad (gilrs) to valve commands and
//! view controls, and the `--script`/`--set` texts of scripted runs.
#[allow(clippy::wildcard_imports)]
use super::*;

impl Viewer {
    pub(super) fn key(&mut self, key: &Key, pressed: bool) {
        let valve_key = |c: &str| -> Option<(usize, f64)> {
            match c {
                "q" => Some((0, 1.0)),
                "a" => Some((0, -1.0)),
                "w" => Some((1, 1.0)),
                "s" => Some((1, -1.0)),
                "e" => Some((2, 1.0)),
                "d" => Some((2, -1.0)),
                "u" => Some((3, 1.0)),
                "j" => Some((3, -1.0)),
                _ => None,
            }
        };
        match key {
            Key::Character(c) => {
                let c = c.to_lowercase();
                if let Some((k, u)) = valve_key(&c)
                    && let Some(v) = self.key_valves.get_mut(k)
                {
                    *v = if pressed { u } else { 0.0 };
                    return;
                }
                if !pressed {
                    return;
                }
                match c.as_str() {
                    "n" => self.single_step = true,
                    "r" => {
                        if let Err(e) = self.reset() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "b" => {
                        if let Err(e) = self.save_bookmark() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "g" => {
                        if let Err(e) = self.goto_bookmark() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "f" => self.orbit.follow_tool = !self.orbit.follow_tool,
                    "h" => self.help = !self.help,
                    "p" => {
                        self.screenshot_next =
                            Some(self.req.screenshot.clone().unwrap_or_else(|| {
                                PathBuf::from(format!("cranetwin-{:06}.png", self.frames))
                            }))
                    }
                    "+" | "=" => self.time_scale = (self.time_scale * 2.0).min(10.0),
                    "-" => self.time_scale = (self.time_scale / 2.0).max(0.1),
                    "x" => self.fast = !self.fast,
                    d if d.len() == 1 && d.as_bytes()[0].is_ascii_digit() && d != "0" => {
                        self.apply_preset((d.as_bytes()[0] - b'1') as usize)
                    }
                    _ => {}
                }
            }
            Key::Named(
                n @ (NamedKey::ArrowLeft
                | NamedKey::ArrowRight
                | NamedKey::ArrowUp
                | NamedKey::ArrowDown
                | NamedKey::PageUp
                | NamedKey::PageDown),
            ) => {
                let (axis, sign) = match n {
                    NamedKey::ArrowRight => (0, 1.0),
                    NamedKey::ArrowLeft => (0, -1.0),
                    NamedKey::ArrowUp => (1, 1.0),
                    NamedKey::ArrowDown => (1, -1.0),
                    NamedKey::PageUp => (2, 1.0),
                    _ => (2, -1.0),
                };
                self.jog_keys[axis] = if pressed { sign } else { 0.0 };
            }
            Key::Named(NamedKey::Space) if pressed => self.paused = !self.paused,
            Key::Named(NamedKey::F1) if pressed => self.help = !self.help,
            _ => {}
        }
    }

    pub(super) fn poll_gamepad(&mut self) {
        let Some(g) = self.gilrs.as_mut() else { return };
        // drain events: connects and disconnects (hot-plug) update the gamepad list
        while let Some(ev) = g.next_event() {
            if let gilrs::EventType::Disconnected = ev.event {
                self.pad_valves.fill(0.0);
            }
        }
        let dead = |v: f32| if v.abs() < 0.15 { 0.0 } else { f64::from(v) };
        if let Some((_, pad)) = g.gamepads().next() {
            // the thesis' layout: left stick main boom (y) and slew (x), right
            // stick knuckle (y); the winch on the triggers (right hauls in)
            let trigger = |b: gilrs::Button| pad.button_data(b).map_or(0.0, |d| d.value());
            let axes = [
                dead(pad.value(gilrs::Axis::LeftStickY)),
                dead(pad.value(gilrs::Axis::RightStickY)),
                dead(pad.value(gilrs::Axis::LeftStickX)),
                dead(trigger(gilrs::Button::RightTrigger2) - trigger(gilrs::Button::LeftTrigger2)),
            ];
            for (v, a) in self.pad_valves.iter_mut().zip(axes) {
                *v = a;
            }
        }
    }
}

/// Slider moves at one frame: `(frame, [(actuator index, u)])`.
pub type ScriptStep = (u64, Vec<(usize, f64)>);

/// Parses `10:main=0.8;25:main=0,slew=-1` into slider moves by frame.
pub fn parse_script(text: &str) -> Result<Vec<ScriptStep>> {
    let mut out = Vec::new();
    for item in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
        let (frame, valves) = item.split_once(':').ok_or_else(|| {
            anyhow!(
                "--script `{}` must look like 10:main=0.5",
                crate::output::escape(item)
            )
        })?;
        let frame: u64 = frame.trim().parse().map_err(|_| {
            anyhow!(
                "--script `{}`: `{}` is not a frame number",
                crate::output::escape(item),
                crate::output::escape(frame.trim())
            )
        })?;
        out.push((frame, parse_valves(valves)?));
    }
    Ok(out)
}

/// Parses `main=0.8,slew=-0.5` into (actuator index, command) pairs.
pub fn parse_valves(text: &str) -> Result<Vec<(usize, f64)>> {
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| anyhow!("--set `{item}` must look like main=0.5"))?;
        let names: Vec<&str> = crate::model::CRANE_DRIVES.iter().map(|d| d.name).collect();
        let index = names
            .iter()
            .position(|a| *a == name.trim())
            .ok_or_else(|| {
                anyhow!(
                    "--set: no actuator `{}` ({})",
                    crate::output::escape(name.trim()),
                    names.join(", ")
                )
            })?;
        let u: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("--set `{item}`: `{value}` is not a number"))?;
        if !(u.is_finite() && (-1.0..=1.0).contains(&u)) {
            return Err(anyhow!(
                "--set `{item}`: a valve command must be in [-1, 1]"
            ));
        }
        out.push((index, u));
    }
    Ok(out)
}
