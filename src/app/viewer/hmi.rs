//! The egui HMI: valve sliders, enable and program toggles, readouts, live
//! plots and status, drawn each frame from the session's state.
#[allow(clippy::wildcard_imports)]
use super::*;

impl Viewer {
    pub(super) fn ui(&mut self, root: &mut egui::Ui) {
        let ctx = root.ctx().clone();
        let t = self.sim.stepper.time_s();
        egui::Panel::top("status").show(root, |ui| {
            ui.horizontal(|ui| {
                let rtf = if self.paused { 0.0 } else { self.time_scale };
                // the setting and what the machine achieves (they differ when
                // the steps do not fit the frames)
                let achieved = self
                    .speed
                    .speed()
                    .map_or_else(String::new, |v| format!(" (achieved {v:.2}×)"));
                ui.label(format!(
                    "t = {t:8.3} s   {}   speed {}   step cost {:.1} µs   frame {:.1} ms",
                    if self.paused { "PAUSED" } else { "running" },
                    if self.fast {
                        format!("as fast as possible{achieved}")
                    } else {
                        format!("{rtf:.2}×{achieved}")
                    },
                    self.step_cost_us,
                    self.frame_time_ms
                ));
                if let Some(w) = &self.sim.warning {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 40), format!("⚠ {w}"));
                }
            });
        });
        egui::Panel::left("hmi").default_size(330.0).show(root, |ui| {
            ui.heading("Valves");
            let last = self.sim.last;
            let drives = self.sim.stepper.crane().drives.clone();
            for (k, drive) in drives.iter().enumerate() {
                ui.separator();
                ui.label(egui::RichText::new(&drive.name).strong());
                let v = &mut self.valves[k];
                ui.horizontal(|ui| {
                    ui.add(egui::Slider::new(&mut v.command, -1.0..=1.0).text("u"));
                    ui.add(egui::DragValue::new(&mut v.command).speed(0.01).range(-1.0..=1.0));
                });
                ui.horizontal(|ui| {
                    ui.checkbox(&mut v.enabled, "enabled");
                    ui.checkbox(&mut v.program, "program");
                    if ui.button("neutral").clicked() {
                        v.command = 0.0;
                    }
                });
                if let Some(obs) = &last {
                    let i = &obs.drives()[k];
                    let f = &i.sample;
                    let (pos, vel, force) = if drive.mechanism.is_rotary() {
                        (
                            format!("{:.2}°", i.position.to_degrees()),
                            format!("{:.3}°/s", i.velocity.to_degrees()),
                            format!("{:.1} kN·m", f.force / 1e3),
                        )
                    } else {
                        (
                            format!("{:.4} m", i.position),
                            format!("{:.4} m/s", i.velocity),
                            format!("{:.1} kN", f.force / 1e3),
                        )
                    };
                    ui.label(format!(
                        "x {pos}   v {vel}   F {force}\np_A {:.1} bar   p_B {:.1} bar\nQ_A {:.1} L/min   Q_B {:.1} L/min",
                        f.pressure_a_pa / 1e5,
                        f.pressure_b_pa / 1e5,
                        f.flow_a_m3_s * 60_000.0,
                        f.flow_b_m3_s * 60_000.0
                    ));
                }
            }
            ui.separator();
            let m = &self.sim.stepper.state().mechanics;
            ui.label(format!(
                "boom θ1 {:.2}°   jib φ {:.2}°   slew {:.2}°",
                m.boom_angle_rad().to_degrees(),
                m.jib_angle_rad().to_degrees(),
                m.slew().0.to_degrees()
            ));
            if let Some(o) = last.as_ref()
                && !self.model.sea.is_still()
            {
                let hull = |name: &str, v: &crate::sea::VesselMotion, eta: f64| {
                    format!(
                        "{name}: surge {:+.2} sway {:+.2} heave {:+.2} m   roll {:+.2}° pitch {:+.2}° yaw {:+.2}°   wave {:+.2} m",
                        v.surge_m,
                        v.sway_m,
                        v.heave_m,
                        v.roll_rad.to_degrees(),
                        v.pitch_rad.to_degrees(),
                        v.yaw_rad.to_degrees(),
                        eta
                    )
                };
                let mut text = hull("vessel", &o.vessel, o.wave_elevation_m);
                if let Some(s) = &o.supply_vessel {
                    text = format!("{text}\n{}", hull("supply", s, o.supply_wave_elevation_m));
                }
                ui.label(egui::RichText::new(text).small());
            }
            if let Some(l) = last.as_ref().and_then(|o| o.load) {
                ui.separator();
                ui.label(egui::RichText::new("hoist").strong());
                ui.label(format!(
                    "rope {:.2} m   tension {:.1} kN{}\nhook z {:.2} m (vessel {:.2} m)   {}",
                    l.rope_length_m,
                    l.rope_tension_n / 1e3,
                    if l.rope_slack { " (slack)" } else { "" },
                    l.hook_m[2],
                    l.hook_vessel_m[2],
                    if l.contact { "on a deck or structure" } else { "in the air" }
                ));
                if l.clearance_m.is_finite() {
                    ui.label(format!("clearance to structures {:.2} m", l.clearance_m));
                }
                if let Some(land) = self.sim.stepper.landings().last() {
                    ui.label(format!(
                        "landed at t = {:.2} s: {:.3} m/s onto the {} (lowest corner {:.3} m/s), peak tension {:.1} kN",
                        land.t_s,
                        land.normal_speed_m_s,
                        land.deck.name(),
                        land.corner_speed_m_s,
                        land.peak_tension_n / 1e3
                    ));
                }
            }
            // impacts: the load's on structures, the crane's links' on the vessel's
            let impacts: Vec<(f64, String)> = self
                .sim
                .stepper
                .impacts()
                .iter()
                .map(|i| (i.t_s, i.describe()))
                .chain(self.sim.stepper.crane_impacts().iter().map(|i| (i.t_s, i.describe())))
                .collect();
            if let Some(o) = last.as_ref().filter(|o| o.crane_clearance_m.is_finite()) {
                ui.label(format!(
                    "crane clearance to the vessel's structures {:.2} m",
                    o.crane_clearance_m
                ));
            }
            if !impacts.is_empty() {
                ui.separator();
                ui.label(
                    egui::RichText::new(format!("⚠ {} impact(s)", impacts.len()))
                        .strong()
                        .color(egui::Color32::from_rgb(230, 80, 40)),
                );
                for (_, text) in impacts.iter().rev().take(3) {
                    ui.label(egui::RichText::new(text).color(egui::Color32::from_rgb(230, 80, 40)));
                }
            }
            if let (Some(c), Some(o)) = (&self.model.control, last.as_ref().and_then(|o| o.control))
            {
                ui.separator();
                ui.label(egui::RichText::new("tool-point control").strong());
                ui.horizontal(|ui| {
                    ui.checkbox(&mut self.control_on, "controller on");
                    ui.checkbox(&mut self.overlays, "show the target and path");
                    ui.checkbox(
                        &mut self.jog,
                        "jog the target (arrows: x, y; PgUp/PgDn: z; 0.5 m/s in the control frame)",
                    );
                });
                let e = o.error_m;
                // the live mode and frame (the operator or a jog may have changed them)
                let (mode, frame) = self
                    .sim
                    .stepper
                    .controller()
                    .map_or((c.mode, c.frame), |k| (k.model().mode, k.model().frame));
                ui.label(format!(
                    "{:?} in the {:?} frame   error {:.1} cm (x {:.1}, y {:.1}, z {:.1})\ntarget ({:.2}, {:.2}, {:.2}) m world   command scale {:.2}{}",
                    mode,
                    frame,
                    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt() * 100.0,
                    e[0] * 100.0,
                    e[1] * 100.0,
                    e[2] * 100.0,
                    o.target_world_m[0],
                    o.target_world_m[1],
                    o.target_world_m[2],
                    o.scale,
                    if o.scale < 1.0 { " (saturated)" } else { "" }
                ));
                if let Some(t) = self.sim.stepper.tracking() {
                    ui.label(format!(
                        "so far: RMS {:.1} cm, max {:.1} cm",
                        t.rms_norm_m() * 100.0,
                        t.max_m * 100.0
                    ));
                }
                if let Some((v, h)) = live_efficiency(&self.sim) {
                    ui.label(format!(
                        "compensation efficiency so far: vertical {:.1} %, horizontal {:.1} % (against the same session with the controller off)",
                        v * 100.0,
                        h * 100.0
                    ));
                }
            }
            if self.model.hpu.pump.is_some()
                && let Some(o) = &last
            {
                ui.label(format!(
                    "supply {:.1} bar   pump {:.0} L/min   {:.0} kW",
                    o.supply.pressure_pa / 1e5,
                    o.supply.pump_flow_m3_s * 60_000.0,
                    o.supply.pressure_pa * o.supply.pump_flow_m3_s / 1e3
                ));
            }
            ui.separator();
            ui.horizontal(|ui| {
                if ui.button(if self.paused { "run" } else { "pause" }).clicked() {
                    self.paused = !self.paused;
                }
                if ui.button("step").clicked() {
                    self.single_step = true;
                }
                if ui.button("reset").clicked()
                    && let Err(e) = self.reset()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
                if ui.button("bookmark").clicked()
                    && let Err(e) = self.save_bookmark()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
                if ui
                    .add_enabled(self.sim.bookmark.is_some(), egui::Button::new("go to bookmark"))
                    .clicked()
                    && let Err(e) = self.goto_bookmark()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
            });
            ui.add(egui::Slider::new(&mut self.time_scale, 0.1..=10.0).logarithmic(true).text("time scale"));
            ui.checkbox(&mut self.fast, "as fast as possible");
            ui.checkbox(&mut self.orbit.follow_tool, "follow the tool point");
        });
        egui::Panel::bottom("plots")
            .default_size(190.0)
            .show(root, |ui| {
                let h = &self.sim.history;
                let line = |j: usize, name: &str| {
                    egui_plot::Line::new(
                        name.to_string(),
                        egui_plot::PlotPoints::from_iter(h.iter().map(|r| [r[0], r[j]])),
                    )
                };
                ui.columns(3, |cols| {
                    egui_plot::Plot::new("strokes")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[0], |p| {
                            p.line(line(1, "main x [m]"));
                            p.line(line(2, "knuckle x [m]"));
                        });
                    egui_plot::Plot::new("pressures")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[1], |p| {
                            p.line(line(4, "main p_A [bar]"));
                            p.line(line(5, "main p_B [bar]"));
                            p.line(line(6, "knuckle p_A [bar]"));
                            p.line(line(7, "knuckle p_B [bar]"));
                        });
                    egui_plot::Plot::new("flows")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[2], |p| {
                            p.line(line(8, "main Q_A [L/min]"));
                            p.line(line(9, "knuckle Q_A [L/min]"));
                            p.line(line(3, "slew [deg]"));
                        });
                });
            });
        if self.help {
            egui::Window::new("Keys").collapsible(false).show(&ctx, |ui| {
                ui.label(
                    "Q / A   main boom valve + / −\nW / S   knuckle valve + / −\nE / D   slew valve + / −\nU / J   winch haul in / pay out\n\
                     Space   pause        N   single step      R   reset\nB       bookmark     G   go to the bookmark\n+ / −   time scale   X   as fast as possible\n\
                     1–9     camera presets   F   follow the tool point\nP       screenshot       H / F1   this help\n\
                     Arrows, PgUp / PgDn   jog the tool-point target (with [control] and \"jog\" ticked)\n\
                     Mouse: left drag orbit, right drag pan, wheel zoom\n\
                     Gamepad: left stick main (y) and slew (x), right stick knuckle (y), triggers winch",
                );
            });
        }
    }
}
