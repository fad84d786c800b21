//! The plant's mechanical sections: `[crane]` (bodies, pins, cylinder pairs),
//! `[pump]` and `[load]` (rope, winch, payload, deck).

#[allow(clippy::wildcard_imports)]
use super::*;

fn body(
    c: &mut Checker<'_, '_>,
    key: &str,
    spec: &Option<BodySpec>,
    default: BodyModel,
) -> BodyModel {
    let Some(b) = spec else { return default };
    let path = |k: &str| key_path!["crane", key, k];
    let mut com_m = b.com_m.unwrap_or(default.com_m);
    for (i, v) in com_m.iter_mut().enumerate() {
        *v = c.finite(key_path!["crane", key, "com_m", i], Some(*v), 0.0);
    }
    let mut inertia_kg_m2 = b.inertia_kg_m2.unwrap_or(default.inertia_kg_m2);
    for (i, v) in inertia_kg_m2.iter_mut().enumerate() {
        *v = c.positive(key_path!["crane", key, "inertia_kg_m2", i], Some(*v), 0.0);
    }
    let [a, b_, c_] = inertia_kg_m2;
    if a + b_ < c_ || a + c_ < b_ || b_ + c_ < a {
        c.error(path("inertia_kg_m2"), "principal inertias must satisfy the triangle inequality (each ≤ the sum of the others)");
    }
    BodyModel {
        mass_kg: c.positive(path("mass_kg"), b.mass_kg, default.mass_kg),
        com_m,
        inertia_kg_m2,
    }
}

fn pair(
    c: &mut Checker<'_, '_>,
    key: &str,
    spec: &Option<PairSpec>,
    default: &mut crate::model::CylinderPairModel,
) {
    let Some(p) = spec else { return };
    let check2 = |c: &mut Checker<'_, '_>, k: &str, v: Option<[f64; 2]>, d: [f64; 2]| -> [f64; 2] {
        let mut v = v.unwrap_or(d);
        for (i, x) in v.iter_mut().enumerate() {
            *x = c.finite(key_path!["crane", key, k, i], Some(*x), 0.0);
        }
        v
    };
    default.base_pin_m = check2(c, "base_pin_m", p.base_pin_m, default.base_pin_m);
    default.rod_pin_m = check2(c, "rod_pin_m", p.rod_pin_m, default.rod_pin_m);
    default.lateral_offset_m = c.non_negative(
        key_path!["crane", key, "lateral_offset_m"],
        p.lateral_offset_m,
        default.lateral_offset_m,
    );
}

pub(super) fn crane(
    c: &mut Checker<'_, '_>,
    s: &CraneSpec,
    actuators: &[ActuatorModel],
) -> Option<CraneModel> {
    let mut m = geometry::reference_crane();
    let k = |key: &str| key_path!["crane", key];
    if let Some(v) = s.base_in_vessel_m {
        for (i, x) in v.iter().enumerate() {
            m.base_in_vessel_m[i] =
                c.finite(key_path!["crane", "base_in_vessel_m", i], Some(*x), 0.0);
        }
    }
    if let Some(v) = s.main_pin_m {
        for (i, x) in v.iter().enumerate() {
            m.main_pin_m[i] = c.finite(key_path!["crane", "main_pin_m", i], Some(*x), 0.0);
        }
    }
    m.knuckle_pin_x_m = c.positive(k("knuckle_pin_x_m"), s.knuckle_pin_x_m, m.knuckle_pin_x_m);
    m.tool_point_x_m = c.positive(k("tool_point_x_m"), s.tool_point_x_m, m.tool_point_x_m);
    m.parked_boom_angle_rad = c
        .finite(
            k("parked_boom_angle_deg"),
            s.parked_boom_angle_deg,
            m.parked_boom_angle_rad.to_degrees(),
        )
        .to_radians();
    m.parked_jib_angle_rad = c
        .finite(
            k("parked_jib_angle_deg"),
            s.parked_jib_angle_deg,
            m.parked_jib_angle_rad.to_degrees(),
        )
        .to_radians();
    m.initial_slew_rad = c
        .finite(k("initial_slew_deg"), s.initial_slew_deg, 0.0)
        .to_radians();
    m.solver_iterations = s
        .solver_iterations
        .map_or(m.solver_iterations, |n| n as usize);
    if m.solver_iterations == 0 || m.solver_iterations > 1000 {
        c.error(
            k("solver_iterations"),
            "solver_iterations must be in 1..=1000",
        );
    }
    m.king = body(c, "king", &s.king, m.king);
    m.boom = body(c, "boom", &s.boom, m.boom);
    m.jib = body(c, "jib", &s.jib, m.jib);
    pair(
        c,
        "main_cylinders",
        &s.main_cylinders,
        &mut m.main_cylinders,
    );
    pair(
        c,
        "knuckle_cylinders",
        &s.knuckle_cylinders,
        &mut m.knuckle_cylinders,
    );
    geometry::update_closed_lengths(&mut m);

    let mut drives = Vec::with_capacity(CRANE_DRIVES.len());
    for role in CRANE_DRIVES {
        let Some(actuator) = actuators.iter().position(|a| a.name == role.name) else {
            if role.optional {
                continue;
            }
            return None;
        };
        drives.push(DriveModel {
            name: role.name.to_string(),
            actuator,
            mechanism: role.mechanism,
            count: actuators[actuator].count,
            brake: actuators[actuator].brake,
        });
    }
    m.drives = drives;
    let index_of = |p: Pair| {
        m.drive(Mechanism::Cylinders(p))
            .map(|d| d.actuator)
            .unwrap_or_default()
    };
    let (main, knuckle) = (index_of(Pair::Main), index_of(Pair::Knuckle));
    let stroke_of = |i: usize| match &actuators[i].params {
        ActuatorParams::Cylinder(cyl) => cyl.stroke_m,
        ActuatorParams::Motor(_) => 0.0,
    };
    m.initial_main_stroke_m =
        c.non_negative(k("initial_main_stroke_m"), s.initial_main_stroke_m, 0.0);
    m.initial_knuckle_stroke_m = c.non_negative(
        k("initial_knuckle_stroke_m"),
        s.initial_knuckle_stroke_m,
        0.0,
    );
    if m.initial_main_stroke_m > stroke_of(main) {
        c.error(
            k("initial_main_stroke_m"),
            format!("beyond the main stroke of {} m", stroke_of(main)),
        );
    }
    if m.initial_knuckle_stroke_m > stroke_of(knuckle) {
        c.error(
            k("initial_knuckle_stroke_m"),
            format!("beyond the knuckle stroke of {} m", stroke_of(knuckle)),
        );
    }
    for (pair, key, actuator) in [
        (Pair::Main, "main_cylinders", main),
        (Pair::Knuckle, "knuckle_cylinders", knuckle),
    ] {
        if let Err(why) = geometry::check_mechanism(&m, pair, stroke_of(actuator)) {
            c.error(key_path!["crane", key], why);
        }
    }
    if geometry::boom_angle_for_stroke(&m, m.initial_main_stroke_m).is_none() {
        c.error(
            k("initial_main_stroke_m"),
            "the main cylinder pins cannot reach this stroke",
        );
    }
    if geometry::jib_angle_for_stroke(&m, m.initial_knuckle_stroke_m).is_none() {
        c.error(
            k("initial_knuckle_stroke_m"),
            "the knuckle cylinder pins cannot reach this stroke",
        );
    }
    Some(m)
}

/// `[hpu] model = "pump"` and its keys (which an ideal HPU refuses).
pub(super) fn pump(c: &mut Checker<'_, '_>, file: &SceneFile, p_comp: f64) -> Option<PumpParams> {
    let h = &file.hpu;
    let hp = |k: &str| key_path!["hpu", k];
    let keys = [
        ("max_flow_lpm", h.max_flow_lpm.is_some()),
        ("regulation_band_pa", h.regulation_band_pa.is_some()),
        ("supply_volume_m3", h.supply_volume_m3.is_some()),
        (
            "main_relief_pressure_pa",
            h.main_relief_pressure_pa.is_some(),
        ),
    ];
    if h.model != Some(HpuModelSpec::Pump) {
        for (k, present) in keys {
            if present {
                c.error(hp(k), format!("`{k}` needs model = \"pump\""));
            }
        }
        return None;
    }
    let d = PumpParams::operations(p_comp);
    let max_lpm = c.positive(hp("max_flow_lpm"), h.max_flow_lpm, 1500.0);
    let relief_pa = c.positive(
        hp("main_relief_pressure_pa"),
        h.main_relief_pressure_pa,
        d.relief.relief_pressure_pa,
    );
    if relief_pa <= p_comp {
        c.error(
            hp("main_relief_pressure_pa"),
            format!(
                "the main relief ({relief_pa} Pa) must be set above the compensator ({p_comp} Pa)"
            ),
        );
    }
    Some(PumpParams {
        max_flow_m3_s: max_lpm / 60_000.0,
        regulation_band_pa: c.positive(
            hp("regulation_band_pa"),
            h.regulation_band_pa,
            d.regulation_band_pa,
        ),
        supply_volume_m3: c.positive(
            hp("supply_volume_m3"),
            h.supply_volume_m3,
            d.supply_volume_m3,
        ),
        bulk_modulus_pa: d.bulk_modulus_pa,
        relief: PortLimits::new(relief_pa, max_lpm, 0.0),
    })
}

/// `[winch]` and `[payload]`.
pub(super) fn load(c: &mut Checker<'_, '_>, file: &SceneFile) -> Option<LoadModel> {
    let Some(w) = &file.winch else {
        if file.payload.is_some() {
            c.error(
                key_path!["payload"],
                "a payload hangs on the hook: add a [winch] table",
            );
        }
        return None;
    };
    let wp = |k: &str| key_path!["winch", k];
    let min = c.positive(wp("min_rope_length_m"), w.min_rope_length_m, 0.5);
    let max = c.positive(wp("max_rope_length_m"), w.max_rope_length_m, 60.0);
    let length = c.positive(
        wp("rope_length_m"),
        w.rope_length_m,
        10.0_f64.clamp(min, max.max(min)),
    );
    if min >= max {
        c.error(
            wp("max_rope_length_m"),
            format!("the longest rope ({max} m) must exceed the shortest ({min} m)"),
        );
    }
    if !(min..=max).contains(&length) {
        c.error(
            wp("rope_length_m"),
            format!("{length} m is outside the rope's limits {min}..{max} m"),
        );
    }
    let start = match w.start {
        None | Some(LoadStartSpec::Hanging) => {
            for (k, present) in [
                ("clearance_m", w.clearance_m.is_some()),
                ("slack_m", w.slack_m.is_some()),
            ] {
                if present {
                    c.error(wp(k), format!("`{k}` applies to start = \"on_deck\""));
                }
            }
            LoadStart::Hanging
        }
        Some(LoadStartSpec::OnDeck) => {
            if w.rope_length_m.is_some() {
                c.error(
                    wp("rope_length_m"),
                    "on_deck: the rope's length follows from the tool point's height (use slack_m)",
                );
            }
            LoadStart::UnderToolPoint {
                clearance_m: c.non_negative(wp("clearance_m"), w.clearance_m, 0.0),
                slack_m: c.non_negative(wp("slack_m"), w.slack_m, 0.2),
            }
        }
    };
    let payload = file.payload.as_ref().map(|p| {
        let pp = |k: &str| key_path!["payload", k];
        let mut size = [6.06, 2.44, 2.59];
        if let Some(v) = p.size_m {
            for (i, x) in v.iter().enumerate() {
                size[i] = c.positive(key_path!["payload", "size_m", i], Some(*x), size[i]);
            }
        }
        PayloadModel {
            size_m: size,
            mass_kg: c.positive(pp("mass_kg"), p.mass_kg, 5000.0),
            sling_length_m: c.non_negative(pp("sling_length_m"), p.sling_length_m, 2.5),
        }
    });
    Some(LoadModel {
        winch: WinchModel {
            drum_radius_m: c.positive(wp("drum_radius_m"), w.drum_radius_m, 0.40),
            drum_inertia_kg_m2: c.positive(wp("drum_inertia_kg_m2"), w.drum_inertia_kg_m2, 400.0),
            initial_rope_length_m: length,
            min_rope_length_m: min,
            max_rope_length_m: max,
        },
        rope: RopeModel {
            axial_stiffness_n: c.positive(wp("rope_stiffness_n"), w.rope_stiffness_n, 5.0e7),
            damping_ratio: c.non_negative(wp("rope_damping_ratio"), w.rope_damping_ratio, 0.05),
        },
        hook_mass_kg: c.positive(wp("hook_mass_kg"), w.hook_mass_kg, 300.0),
        payload,
        start,
    })
}
