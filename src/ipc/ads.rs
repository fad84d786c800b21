//! The twin as an ADS client of a Beckhoff TwinCAT PLC (docs/plc.md): the PLC
//! program's command symbols are read and the twin's sensor symbols written
//! by name over AMS/TCP, one sum-up read and one sum-up write per PLC cycle.
//! The PLC is the controller; the twin is its plant.
//!
//! Per cycle (every `cycle_steps` mechanics steps), as a PLC's I/O runs: the
//! twin writes the state at the cycle's start (its sensors), then reads the
//! commands and the heartbeat and steps the cycle with them. In lockstep it
//! waits for the heartbeat to change before it reads, so the PLC's cycle is
//! the clock: each command is computed from the state the cycle starts at and
//! is in force over it, and the same command sequence gives the same signals.
//! In real time the twin steps at the wall clock and takes whatever the PLC
//! last wrote. A heartbeat that stops for `watchdog_s` sets the valves
//! neutral until it moves again.
//!
//! The protocol is the `ads` crate's (AMS/TCP framing, routes, sum commands);
//! what is ours is the symbol table, its type check and the pacing.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};

use super::control::Pacer;
use super::plc::{
    Dir, Inputs, PlcCycle, PlcSettings, SYMBOLS, TOOL_POINT_KEYS, Timing, output_values,
};
use super::{StateMsg, ToolPointMsg, VALVES};

/// The ADS index group of a symbol's information by name (its location,
/// size, type name): `ADSIGRP_SYM_INFOBYNAMEEX`.
const SYM_INFO_BY_NAME_EX: u32 = 0xF009;
/// Reads of several symbols in one request: `ADSIGRP_SUMUP_READ` (the
/// `ads` crate's `read_multi` uses the extended 0xF083, which TwinCAT
/// serves but not every ADS server does).
const SUMUP_READ: u32 = 0xF080;

/// What computes the hydraulics (`--ads-plant`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum AdsPlant {
    /// The twin's own hydraulics; the PLC commands the valves.
    #[default]
    Hydraulics,
    /// Forces mode (the thesis' split): the PLC computes the hydraulics and
    /// writes the drives' forces (`aForce`); the twin is the mechanics.
    Mechanics,
}

/// `--control ads` settings.
#[derive(Debug, Clone)]
pub struct AdsConfig {
    /// `HOST[:TCPPORT]/AMSNETID:AMSPORT`.
    pub route: String,
    /// `--ads-map FILE.toml`: symbol names by key (`""` leaves one out).
    pub map: Option<std::path::PathBuf>,
    /// The twin's own AMS NetID (the route's entry on the PLC); default from
    /// the local IP address with `.1.1`.
    pub local_netid: Option<String>,
    /// Pacing, cycle, watchdog.
    pub plc: PlcSettings,
    /// The twin's hydraulics, or the PLC's forces (`--ads-plant`).
    pub plant: AdsPlant,
}

/// A symbol found in the PLC's symbol table.
#[derive(Debug, Clone, Copy)]
struct Located {
    spec: usize,
    index_group: u32,
    index_offset: u32,
}

/// The twin's end of an ADS link to a PLC.
pub struct AdsLink {
    client: ads::Client,
    target: ads::AmsAddr,
    route: String,
    config: AdsConfig,
    cycle_steps: u64,
    from_plc: Vec<Located>,
    to_plc: Vec<Located>,
    /// Read buffers, one per symbol read from the PLC (reused).
    read_bufs: Vec<Vec<u8>>,
    /// The cycle's exchange (heartbeat, watchdog, checks, statistics).
    cycle: PlcCycle,
}

/// `HOST[:TCPPORT]/NETID:AMSPORT` → the socket address and the target.
fn parse_route(route: &str) -> Result<(String, ads::AmsAddr)> {
    let bad = || {
        anyhow!(
            "--ads-route `{}`: expected HOST[:TCPPORT]/AMSNETID:AMSPORT, e.g. 192.168.1.10/5.33.160.54.1.1:851",
            crate::output::escape(route)
        )
    };
    let (host, ams) = route.split_once('/').ok_or_else(bad)?;
    if host.is_empty() {
        return Err(bad());
    }
    let target: ads::AmsAddr = ams.parse().map_err(|_| bad())?;
    if ams
        .split(':')
        .next()
        .is_none_or(|n| n.split('.').count() != 6)
    {
        return Err(bad());
    }
    let host = if host.contains(':') {
        host.to_string()
    } else {
        format!("{host}:{}", ads::PORT)
    };
    Ok((host, target))
}

/// The symbol names by key: the defaults, renamed or left out by `--ads-map`.
fn symbol_names(map: Option<&Path>) -> Result<Vec<Option<String>>> {
    let mut names: Vec<Option<String>> = SYMBOLS.iter().map(|s| Some(s.name.into())).collect();
    let Some(path) = map else {
        return Ok(names);
    };
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct MapFile {
        symbols: std::collections::BTreeMap<String, String>,
    }
    let text = crate::output::read_text_limited(path, 1 << 20)?;
    let file: MapFile = toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                let before = &text[..s.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                format!(":{line}:{col}")
            })
            .unwrap_or_default();
        anyhow!("{}{at}: {}", path.display(), e.message().trim())
    })?;
    for (key, name) in file.symbols {
        let Some(i) = SYMBOLS.iter().position(|s| s.key == key) else {
            let keys: Vec<&str> = SYMBOLS.iter().map(|s| s.key).collect();
            bail!(
                "{}: [symbols] `{}` is not a symbol of the twin; they are {}",
                path.display(),
                crate::output::escape(&key),
                keys.join(", ")
            );
        };
        names[i] = (!name.is_empty()).then_some(name);
    }
    Ok(names)
}

/// The link failed mid-run: the run stops with this (its signals are kept).
fn lost(route: &str, e: &ads::Error) -> anyhow::Error {
    anyhow!(
        "ADS: the link to the PLC {} failed ({e}); the signals so far are kept",
        crate::output::escape(route)
    )
}

/// `ARRAY [0..3] OF LREAL` and `array[0..3] of lreal` are one type.
fn same_type(a: &str, b: &str) -> bool {
    let norm = |s: &str| {
        s.chars()
            .filter(|c| !c.is_whitespace())
            .collect::<String>()
            .to_ascii_uppercase()
    };
    norm(a) == norm(b)
}

impl AdsLink {
    fn device(&self) -> ads::Device<'_> {
        self.client.device(self.target)
    }

    /// Connects to the PLC, checks it is in RUN, and finds every symbol in its
    /// symbol table with the type the twin needs; any that is missing or of
    /// another type is refused by name before the run.
    pub fn open(config: AdsConfig) -> Result<Self> {
        let (host, target) = parse_route(&config.route)?;
        let route = config.route.clone();
        let cycle_steps = config.plc.cycle_steps("--ads-cycle-ms")?;
        let names = symbol_names(config.map.as_deref())?;
        for key in ["valve_cmd", "heartbeat"] {
            let i = SYMBOLS.iter().position(|s| s.key == key).unwrap_or(0);
            if names[i].is_none() {
                bail!("--ads-map leaves out `{key}`: the twin cannot run without it");
            }
        }
        let source = match &config.local_netid {
            Some(id) => ads::Source::Addr(ads::AmsAddr::new(
                id.parse().map_err(|_| {
                    anyhow!(
                        "--ads-local-netid `{}`: expected six numbers a.b.c.d.e.f",
                        crate::output::escape(id)
                    )
                })?,
                58913,
            )),
            None => ads::Source::Auto,
        };
        let timeouts = ads::Timeouts::new(Duration::from_secs(2));
        let client = ads::Client::new(host.as_str(), timeouts, source).map_err(|e| {
            anyhow!(
                "ADS: cannot connect to {host} for the route {} ({e}); is the PLC's machine reachable, TCP port {} open, and a route to this machine set up on it (docs/plc.md)?",
                crate::output::escape(&route),
                ads::PORT
            )
        })?;
        let timing = Timing {
            protocol: "ADS",
            peer: route.clone(),
            settings: config.plc.clone(),
        };
        let mut link = Self {
            client,
            target,
            route: route.clone(),
            cycle_steps,
            from_plc: Vec::new(),
            to_plc: Vec::new(),
            read_bufs: Vec::new(),
            cycle: PlcCycle::new(timing),
            config,
        };
        let (state, _) = link.device().get_state().map_err(|e| {
            anyhow!(
                "ADS: the PLC {} does not answer ({e}): no route to this machine on it, or the AMS NetID/port is wrong",
                crate::output::escape(&route)
            )
        })?;
        if state != ads::AdsState::Run {
            bail!(
                "ADS: the PLC {} is in state {state:?}, not RUN: start its PLC program (TwinCAT: Activate Configuration, then Login and Start)",
                crate::output::escape(&route)
            );
        }
        // the tool-point symbols: with a controller in the scene, all or none
        // (a PLC project without them drives the valves only)
        let tool = |i: usize| TOOL_POINT_KEYS.contains(&SYMBOLS[i].key);
        let tool_points = link.config.plc.tool_point.controller
            && {
                let declared: Vec<(&str, bool)> = names
                    .iter()
                    .enumerate()
                    .filter(|(i, n)| tool(*i) && n.is_some())
                    .map(|(_, n)| {
                        let name = n.as_deref().unwrap_or_default();
                        (name, link.declared(name))
                    })
                    .collect();
                match declared.iter().filter(|(_, d)| *d).count() {
                    0 => false,
                    k if k == declared.len() => true,
                    _ => {
                        let missing: Vec<&str> = declared
                            .iter()
                            .filter(|(_, d)| !d)
                            .map(|(n, _)| *n)
                            .collect();
                        bail!(
                            "ADS: the PLC declares some of the tool-point symbols but not {}: declare them all (docs/plc.md) or leave them out with --ads-map",
                            missing.join(", ")
                        );
                    }
                }
            };
        let forces_mode = link.config.plant == AdsPlant::Mechanics;
        let force = SYMBOLS.iter().position(|s| s.key == "force").unwrap_or(0);
        if forces_mode && names[force].is_none() {
            bail!("--ads-plant mechanics needs `force` (GVL_Twin.aForce); --ads-map leaves it out");
        }
        for (i, name) in names.iter().enumerate() {
            let Some(name) = name else { continue };
            if (tool(i) && !tool_points) || (i == force && !forces_mode) {
                continue;
            }
            let located = link
                .locate(i, name)
                .with_context(|| format!("ADS symbol `{}`", crate::output::escape(name)))?;
            match SYMBOLS[i].dir {
                Dir::FromPlc => {
                    link.from_plc.push(located);
                    link.read_bufs.push(vec![0; SYMBOLS[i].size]);
                }
                Dir::ToPlc => link.to_plc.push(located),
            }
        }
        // the heartbeat's value now: the first change after it starts the run
        let now = read_inputs(
            &link.client,
            link.target,
            &link.route,
            &link.from_plc,
            &mut link.read_bufs,
        )?;
        link.cycle.start_at(now.heartbeat);
        Ok(link)
    }

    /// Whether the PLC's symbol table has `name`.
    fn declared(&self, name: &str) -> bool {
        let mut info = vec![0u8; 1024];
        self.device()
            .write_read(SYM_INFO_BY_NAME_EX, 0, name.as_bytes(), &mut info)
            .is_ok()
    }

    /// Looks `name` up in the PLC's symbol table and checks its type and size.
    fn locate(&self, spec: usize, name: &str) -> Result<Located> {
        let s = &SYMBOLS[spec];
        let mut info = vec![0u8; 1024];
        let n = self
            .device()
            .write_read(SYM_INFO_BY_NAME_EX, 0, name.as_bytes(), &mut info)
            .map_err(|e| match e {
                ads::Error::Ads(_, _, 0x710) => anyhow!(
                    "not in the PLC's symbol table (declare it in the PLC project: docs/plc.md has the GVL)"
                ),
                e => anyhow!("the PLC did not give its symbol information: {e}"),
            })?;
        // AdsSymbolEntry: length, group, offset, size, data type, flags (u32),
        // name, type and comment lengths (u16), then the NUL-terminated texts
        if n < 30 {
            bail!("the PLC's symbol information is {n} bytes, too short");
        }
        let u32_at =
            |k: usize| u32::from_le_bytes([info[k], info[k + 1], info[k + 2], info[k + 3]]);
        let u16_at = |k: usize| usize::from(u16::from_le_bytes([info[k], info[k + 1]]));
        let (group, offset, size) = (u32_at(4), u32_at(8), u32_at(12) as usize);
        let (name_len, type_len) = (u16_at(24), u16_at(26));
        let type_at = 30 + name_len + 1;
        let plc_type = info
            .get(type_at..type_at + type_len)
            .map(|b| String::from_utf8_lossy(b).into_owned())
            .ok_or_else(|| anyhow!("the PLC's symbol information is cut short"))?;
        if !same_type(&plc_type, s.plc_type) || size != s.size {
            bail!(
                "is `{}` ({size} bytes) in the PLC; the twin needs `{}` ({} bytes)",
                crate::output::escape(&plc_type),
                s.plc_type,
                s.size
            );
        }
        Ok(Located {
            spec,
            index_group: group,
            index_offset: offset,
        })
    }
}

/// One sum-up read of the PLC's symbols (`ADSIGRP_SUMUP_READ`: the
/// requests' group, offset and length, answered by one result code per
/// request and the data in their order) into `read_bufs`, as the cycle's inputs.
fn read_inputs(
    client: &ads::Client,
    target: ads::AmsAddr,
    route: &str,
    from_plc: &[Located],
    read_bufs: &mut [Vec<u8>],
) -> Result<Inputs> {
    let n = from_plc.len();
    let mut request = Vec::with_capacity(12 * n);
    for (l, b) in from_plc.iter().zip(read_bufs.iter()) {
        for w in [l.index_group, l.index_offset, b.len() as u32] {
            request.extend_from_slice(&w.to_le_bytes());
        }
    }
    let total: usize = read_bufs.iter().map(Vec::len).sum();
    let mut reply = vec![0u8; 4 * n + total];
    let got = client
        .device(target)
        .write_read(SUMUP_READ, n as u32, &request, &mut reply)
        .map_err(|e| lost(route, &e))?;
    if got != reply.len() {
        bail!(
            "ADS: the PLC {} answered the sum-up read with {got} bytes, not {}",
            crate::output::escape(route),
            reply.len()
        );
    }
    let mut at = 4 * n;
    for (k, (l, b)) in from_plc.iter().zip(read_bufs.iter_mut()).enumerate() {
        let code = u32::from_le_bytes([
            reply[4 * k],
            reply[4 * k + 1],
            reply[4 * k + 2],
            reply[4 * k + 3],
        ]);
        if code != 0 {
            bail!(
                "ADS: reading `{}` failed with ADS error {code:#x}",
                SYMBOLS[l.spec].name
            );
        }
        let len = b.len();
        b.copy_from_slice(&reply[at..at + len]);
        at += len;
    }
    let mut inputs = Inputs {
        enables: [true; VALVES],
        ..Inputs::default()
    };
    let mut tool = ToolPointMsg {
        layout_version: super::LAYOUT_VERSION,
        ..ToolPointMsg::default()
    };
    let mut any_tool = false;
    let lreals = |data: &[u8], out: &mut [f64]| {
        for (k, v) in out.iter_mut().enumerate() {
            let mut b = [0u8; 8];
            b.copy_from_slice(&data[8 * k..8 * k + 8]);
            *v = f64::from_le_bytes(b);
        }
    };
    let udint = |data: &[u8]| u32::from_le_bytes([data[0], data[1], data[2], data[3]]);
    for (l, data) in from_plc.iter().zip(read_bufs.iter()) {
        match SYMBOLS[l.spec].key {
            "valve_cmd" => lreals(data, &mut inputs.valves),
            "valve_enable" => {
                for (k, e) in inputs.enables.iter_mut().enumerate() {
                    *e = data[k] != 0;
                }
            }
            "heartbeat" => inputs.heartbeat = Some(udint(data)),
            "force" => {
                let mut f = [0.0; VALVES];
                lreals(data, &mut f);
                inputs.forces = Some(f);
            }
            "tool_mode" => {
                tool.mode = udint(data);
                any_tool = true;
            }
            "tool_frame" => tool.frame = udint(data),
            "tool_target" => lreals(data, &mut tool.position_m),
            "tool_target_vel" => lreals(data, &mut tool.velocity_m_s),
            _ => {}
        }
    }
    inputs.tool = any_tool.then_some(tool);
    Ok(inputs)
}

impl super::Link for AdsLink {
    fn state_first(&self) -> bool {
        true
    }

    fn state_due(&self, step: u64) -> bool {
        step.is_multiple_of(self.cycle_steps)
    }

    fn commands(&mut self, step: u64, t: f64) -> Result<[f64; VALVES]> {
        if step.is_multiple_of(self.cycle_steps) {
            let (client, target, route) = (&self.client, self.target, &self.route);
            let (from_plc, read_bufs) = (&self.from_plc, &mut self.read_bufs);
            self.cycle.take(t, || {
                read_inputs(client, target, route, from_plc, read_bufs)
            })?;
        }
        Ok(self.cycle.in_force())
    }

    fn plant_forces(&self) -> Option<[f64; VALVES]> {
        // a silent PLC's forces stay as they were: without its hydraulics
        // there is nothing else to hold the crane (the watchdog says so)
        (self.config.plant == AdsPlant::Mechanics).then(|| self.cycle.forces())
    }

    fn take_tool_point(&mut self) -> Option<crate::control::Remote> {
        self.cycle.take_tool_point()
    }

    fn rejected(&self) -> u64 {
        self.cycle.rejected()
    }

    fn in_force(&self) -> [f64; VALVES] {
        self.cycle.in_force()
    }

    fn publish_state(&mut self, msg: StateMsg) -> Result<()> {
        if !msg.step.is_multiple_of(self.cycle_steps) {
            return Ok(());
        }
        let began = Instant::now();
        let mut blocks: Vec<Vec<u8>> = Vec::with_capacity(self.to_plc.len());
        for l in &self.to_plc {
            let values = output_values(SYMBOLS[l.spec].key, &msg);
            blocks.push(values.iter().flat_map(|v| v.to_le_bytes()).collect());
        }
        let device = self.client.device(self.target);
        let mut requests: Vec<ads::client::WriteRequest<'_>> = self
            .to_plc
            .iter()
            .zip(&blocks)
            .map(|(l, b)| ads::client::WriteRequest::new(l.index_group, l.index_offset, b))
            .collect();
        if !requests.is_empty() {
            device
                .write_multi(&mut requests)
                .map_err(|e| lost(&self.route, &e))?;
            for (l, r) in self.to_plc.iter().zip(&requests) {
                r.ensure()
                    .map_err(|e| anyhow!("ADS: writing `{}` failed: {e}", SYMBOLS[l.spec].name))?;
            }
        }
        self.cycle.wrote(began);
        Ok(())
    }

    fn pace(&mut self, step: u64) {
        self.cycle.pace(step);
    }

    fn is_realtime(&self) -> bool {
        self.cycle.is_realtime()
    }

    fn pacer(&self) -> &Pacer {
        self.cycle.pacer()
    }

    fn report(&self) -> Vec<String> {
        let tool_points = if !self.config.plc.tool_point.controller {
            String::new()
        } else if self
            .to_plc
            .iter()
            .any(|l| SYMBOLS[l.spec].key == "tool_point")
        {
            format!(
                "; tool-point symbols in use, {} request(s) refused",
                self.cycle.rejected()
            )
        } else {
            "; the PLC declares no tool-point symbols: the scene's controller runs its own program"
                .to_string()
        };
        let plant = match self.config.plant {
            AdsPlant::Hydraulics => "",
            AdsPlant::Mechanics => {
                "; forces mode: the PLC's aForce drove the drives (the twin's hydraulics not computed)"
            }
        };
        vec![format!(
            "{}{tool_points}{plant}",
            self.cycle.report(self.cycle_steps, "sum-up write + read")
        )]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn routes_parse_and_bad_ones_are_refused() {
        let (host, target) = parse_route("192.168.1.10/5.33.160.54.1.1:851").expect("route");
        assert_eq!(host, "192.168.1.10:48898");
        assert_eq!(target.port(), 851);
        let (host, _) = parse_route("localhost:4000/127.0.0.1.1.1:851").expect("route");
        assert_eq!(host, "localhost:4000");
        for bad in [
            "",
            "host",
            "/1.2.3.4.5.6:851",
            "h/1.2.3:851",
            "h/1.2.3.4.5.6",
            "h/a.b.c.d.e.f:1",
        ] {
            assert!(parse_route(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn type_names_compare_as_twincat_writes_them() {
        assert!(same_type("ARRAY [0..3] OF LREAL", "array[0..3] of lreal"));
        assert!(!same_type("ARRAY [0..2] OF LREAL", "ARRAY [0..3] OF LREAL"));
        assert!(!same_type("UINT", "UDINT"));
    }
}
