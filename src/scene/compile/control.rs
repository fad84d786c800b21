//! `[control]`: the tool-point controller and compensation, and the MRU it reads.

#[allow(clippy::wildcard_imports)]
use super::*;

/// `[control]`.
pub(super) fn control(
    c: &mut Checker<'_, '_>,
    file: &SceneFile,
    ramp_s: f64,
) -> Option<crate::control::ControlModel> {
    use crate::control::{ControlModel, Frame, Mode, Vertical, Waypoint};
    use crate::scene::schema::{ControlModeSpec, FrameSpec, VerticalSpec};
    let s = file.control.as_ref()?;
    let cp = |k: &str| key_path!["control", k];
    if file.crane.is_none() {
        c.error(key_path!["control"], "[control] needs a crane scene");
    }
    let mode = match s.mode {
        ControlModeSpec::Off => Mode::Off,
        ControlModeSpec::Hold => Mode::Hold,
        ControlModeSpec::Compensate => Mode::Compensate,
    };
    let of = |f: FrameSpec| match f {
        FrameSpec::Vessel => Frame::Vessel,
        FrameSpec::World => Frame::World,
        FrameSpec::SupplyDeck => Frame::SupplyDeck,
        FrameSpec::SupplyHeave => Frame::SupplyHeave,
    };
    let frame = match (s.frame, mode) {
        (Some(f), _) => of(f),
        (None, Mode::Compensate) => Frame::World,
        (None, _) => Frame::Vessel,
    };
    if mode == Mode::Hold && frame != Frame::Vessel {
        c.error(
            cp("frame"),
            "hold keeps the tool point in the vessel frame; use mode = \"compensate\" for the world or the supply deck",
        );
    }
    let needs_supply = |f: Frame| matches!(f, Frame::SupplyDeck | Frame::SupplyHeave);
    if needs_supply(frame) && file.supply_vessel.is_none() {
        c.error(
            cp("frame"),
            "frame = \"supply_deck\" or \"supply_heave\" needs a [supply_vessel]",
        );
    }
    let switch = match (s.switch_s, s.switch_frame) {
        (None, None) => None,
        (Some(_), None) => {
            c.error(
                cp("switch_s"),
                "switch_s needs switch_frame (the frame from then on)",
            );
            None
        }
        (None, Some(_)) => {
            c.error(cp("switch_frame"), "switch_frame needs switch_s (when)");
            None
        }
        (Some(t), Some(f)) => {
            let f = of(f);
            if mode != Mode::Compensate || f == Frame::Vessel {
                c.error(
                    cp("switch_frame"),
                    "a frame switch is for mode = \"compensate\", to the world, the supply deck or its heave",
                );
            }
            if needs_supply(f) && file.supply_vessel.is_none() {
                c.error(cp("switch_frame"), "this frame needs a [supply_vessel]");
            }
            Some(crate::control::FrameSwitch {
                t_s: c.non_negative(cp("switch_s"), Some(t), 0.0),
                frame: f,
            })
        }
    };
    let vertical = match s.vertical {
        None | Some(VerticalSpec::Arms) => Vertical::Arms,
        Some(VerticalSpec::Winch) => {
            if file.winch.is_none() {
                c.error(
                    cp("vertical"),
                    "vertical = \"winch\" needs a [winch] (the rope it pays out)",
                );
            }
            if mode != Mode::Compensate {
                c.error(
                    cp("vertical"),
                    "vertical = \"winch\" is for mode = \"compensate\" (hold keeps the tool point in the vessel)",
                );
            }
            Vertical::Winch
        }
    };
    if s.rope_gain_per_s.is_some() && vertical != Vertical::Winch {
        c.error(
            cp("rope_gain_per_s"),
            "rope_gain_per_s is the winch's gain under vertical = \"winch\"; without it nothing reads it",
        );
    }
    let mut path = Vec::new();
    if let Some(rows) = &s.path {
        if rows.len() > MAX_TABLE_POINTS {
            c.error(cp("path"), format!("at most {MAX_TABLE_POINTS} points"));
        }
        for (i, r) in rows.iter().take(MAX_TABLE_POINTS).enumerate() {
            let t = c.non_negative(key_path!["control", "path", i, 0], Some(r[0]), 0.0);
            let pos: [f64; 3] = std::array::from_fn(|k| {
                c.finite(key_path!["control", "path", i, k + 1], Some(r[k + 1]), 0.0)
            });
            if let Some(last) = path.last().map(|w: &Waypoint| w.t_s)
                && last >= t
            {
                c.error(
                    key_path!["control", "path", i],
                    format!(
                        "path times must increase: this waypoint's t = {t} s is not after the previous one's ({last} s)"
                    ),
                );
            }
            path.push(Waypoint {
                t_s: t,
                position_m: pos,
            });
        }
    }
    let path_accel_m_s2 = s
        .path_accel_m_s2
        .map(|a| c.positive(cp("path_accel_m_s2"), Some(a), 1.0));
    if let Some(a) = path_accel_m_s2 {
        for (i, w) in path.windows(2).enumerate() {
            let d: f64 = (0..3)
                .map(|k| (w[1].position_m[k] - w[0].position_m[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let span = w[1].t_s - w[0].t_s;
            let need = crate::control::segment_min_accel_m_s2(d, span);
            if d > 0.0 && span > 0.0 && need > a {
                c.error(
                    key_path!["control", "path", i + 1],
                    format!(
                        "this segment ({d:.3} m in {span} s) needs an acceleration of at least {need:.3} m/s² to go rest to rest; path_accel_m_s2 is {a}"
                    ),
                );
            }
        }
    }
    let measure_from_s = c.non_negative(cp("measure_from_s"), s.measure_from_s, ramp_s);
    let measure_until_s = match s.measure_until_s {
        None => f64::INFINITY,
        Some(v) => {
            let v = c.non_negative(cp("measure_until_s"), Some(v), f64::INFINITY);
            if v <= measure_from_s {
                c.error(
                    cp("measure_until_s"),
                    format!("must be later than measure_from_s ({measure_from_s} s)"),
                );
            }
            v
        }
    };
    Some(ControlModel {
        mode,
        frame,
        path,
        path_accel_m_s2,
        position_gain_per_s: c.non_negative(cp("position_gain_per_s"), s.position_gain_per_s, 0.8),
        damping_m: c.positive(cp("damping_m"), s.damping_m, 0.05),
        mru_latency_s: c.non_negative(cp("mru_latency_s"), s.mru_latency_s, 0.01),
        mru_noise_m: c.non_negative(cp("mru_noise_m"), s.mru_noise_m, 0.0),
        mru_noise_rad: c
            .non_negative(cp("mru_noise_deg"), s.mru_noise_deg, 0.0)
            .to_radians(),
        measure_from_s,
        measure_until_s,
        switch,
        engage_s: c.non_negative(cp("engage_s"), s.engage_s, 0.0),
        engage_ramp_s: c.non_negative(cp("engage_ramp_s"), s.engage_ramp_s, 0.0),
        pressure_feedback: c.non_negative(cp("pressure_feedback"), s.pressure_feedback, 0.02),
        slew_compression_feedforward: c.non_negative(
            cp("slew_compression_feedforward"),
            s.slew_compression_feedforward,
            0.0,
        ),
        slew_weight_model: c.non_negative(cp("slew_weight_model"), s.slew_weight_model, 0.0),
        pump_flow_share: c.non_negative(cp("pump_flow_share"), s.pump_flow_share, 0.9),
        vertical,
        rope_gain_per_s: c.non_negative(cp("rope_gain_per_s"), s.rope_gain_per_s, 8.0),
    })
}
