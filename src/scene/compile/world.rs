//! The world around the crane: `[supply_vessel]`, `[render]` and its cameras,
//! `[sea]` (the wave field and the hulls' responses).

#[allow(clippy::wildcard_imports)]
use super::*;

/// `[supply_vessel]`: its deck, response and placement. By default it lies
/// alongside the crane vessel's starboard side, 5 m off, parallel.
pub(super) fn supply_vessel(
    c: &mut Checker<'_, '_>,
    file: &SceneFile,
) -> Option<(
    DeckModel,
    crate::sea::HullResponse,
    crate::sea::HullPlacement,
)> {
    use crate::sea::{DofResponse, VesselResponse};
    let v = file.supply_vessel.as_ref()?;
    let sp = |k: &str| key_path!["supply_vessel", k];
    let length_m = c.positive(sp("length_m"), v.length_m, 80.0);
    let beam_m = c.positive(sp("beam_m"), v.beam_m, 18.0);
    let own = geometry::REFERENCE_DECK;
    let mut position = [0.0, -(own.beam_m / 2.0 + 5.0 + beam_m / 2.0)];
    if let Some(p) = v.position_m {
        for (i, x) in p.iter().enumerate() {
            position[i] = c.finite(key_path!["supply_vessel", "position_m", i], Some(*x), 0.0);
        }
    }
    // a smaller hull: shorter natural periods than the crane vessel's
    let defaults = VesselResponse {
        heave: DofResponse {
            natural_period_s: 6.5,
            damping_ratio: 0.25,
        },
        roll: DofResponse {
            natural_period_s: 9.0,
            damping_ratio: 0.1,
        },
        pitch: DofResponse {
            natural_period_s: 6.0,
            damping_ratio: 0.3,
        },
        length_m,
        beam_m,
    };
    let response = response(
        c,
        v.response.as_ref(),
        &["supply_vessel", "response"],
        defaults,
    );
    let deck = DeckModel {
        length_m,
        beam_m,
        height_m: c.positive(sp("freeboard_m"), v.freeboard_m, 1.5),
        friction: own.friction,
    };
    let placement = crate::sea::HullPlacement {
        position_m: position,
        heading_rad: c.finite(sp("heading_deg"), v.heading_deg, 0.0).to_radians(),
    };
    Some((deck, response, placement))
}

/// The cameras every scene has unless it names its own: an overview from aft
/// starboard, a slow orbit, a side view, a close-up of the cylinders and one
/// following the tool point.
pub fn default_cameras() -> Vec<CameraModel> {
    let deg = f64::to_radians;
    let cam = |name: &str, kind| CameraModel {
        name: name.to_string(),
        kind,
        fov_rad: deg(45.0),
    };
    vec![
        cam(
            "overview",
            CameraKind::Fixed {
                eye_m: [-68.0, -48.0, 24.0],
                target_m: [-16.0, -4.0, 7.0],
            },
        ),
        cam(
            "orbit",
            CameraKind::Orbit {
                target_m: [-20.0, -6.0, 9.0],
                distance_m: 60.0,
                azimuth_rad: deg(-135.0),
                elevation_rad: deg(16.0),
                rate_rad_s: deg(3.0),
            },
        ),
        cam(
            "side",
            CameraKind::Fixed {
                eye_m: [-16.0, -52.0, 11.0],
                target_m: [-16.0, -6.0, 10.0],
            },
        ),
        cam(
            "cylinders",
            CameraKind::Fixed {
                eye_m: [-19.0, -17.0, 10.0],
                target_m: [-21.0, -6.0, 10.5],
            },
        ),
        cam(
            "tool",
            CameraKind::Follow {
                offset_m: [-16.0, -24.0, 12.0],
                target: FollowTarget::Tool,
            },
        ),
        cam(
            "hook",
            CameraKind::Follow {
                offset_m: [-9.0, -13.0, 4.0],
                target: FollowTarget::Hook,
            },
        ),
        cam(
            "supply_deck",
            CameraKind::Follow {
                offset_m: [-30.0, -38.0, 20.0],
                target: FollowTarget::SupplyDeck,
            },
        ),
        cam("cabin", CameraKind::Cabin),
    ]
}

fn vec3(c: &mut Checker<'_, '_>, path: &[&str], v: Option<[f64; 3]>, what: &str) -> [f64; 3] {
    let Some(v) = v else {
        let mut p: Vec<Seg> = path.iter().map(|s| Seg::from(*s)).collect();
        p.pop();
        c.error(p, format!("missing: {what}"));
        return [0.0; 3];
    };
    for (i, x) in v.iter().enumerate() {
        let mut p: Vec<Seg> = path.iter().map(|s| Seg::from(*s)).collect();
        p.push(Seg::Index(i));
        c.finite(p, Some(*x), 0.0);
    }
    v
}

pub(super) fn render(c: &mut Checker<'_, '_>, file: &SceneFile) -> RenderModel {
    let r = &file.render;
    let rp = |k: &str| key_path!["render", k];
    let fps = r.fps.unwrap_or(30);
    if !(1..=240).contains(&fps) {
        c.error(rp("fps"), format!("fps must be in 1..=240, got {fps}"));
    }
    let (width, height) = (r.width.unwrap_or(1280), r.height.unwrap_or(720));
    for (k, v) in [("width", width), ("height", height)] {
        if !(16..=8192).contains(&v) {
            c.error(rp(k), format!("{k} must be in 16..=8192 pixels, got {v}"));
        }
    }
    let shadow_map_px = r
        .shadow_map_px
        .unwrap_or(crate::render::Quality::default().shadow_map_px);
    let range = crate::render::SHADOW_MAP_PX;
    if !range.contains(&shadow_map_px) || !shadow_map_px.is_power_of_two() {
        c.error(
            rp("shadow_map_px"),
            format!(
                "shadow_map_px must be a power of two in {}..={}, got {shadow_map_px}",
                range.start(),
                range.end()
            ),
        );
    }
    let quality = crate::render::Quality {
        antialiasing: match r.antialiasing {
            None => crate::render::Antialiasing::default(),
            Some(crate::scene::schema::AntialiasingSpec::None) => crate::render::Antialiasing::None,
            Some(crate::scene::schema::AntialiasingSpec::Fxaa) => crate::render::Antialiasing::Fxaa,
            Some(crate::scene::schema::AntialiasingSpec::Msaa4) => {
                crate::render::Antialiasing::Msaa4
            }
        },
        shadow_map_px,
    };
    let elevation = c
        .finite(rp("sun_elevation_deg"), r.sun_elevation_deg, 35.0)
        .to_radians();
    let azimuth = c
        .finite(rp("sun_azimuth_deg"), r.sun_azimuth_deg, 220.0)
        .to_radians();
    if !(0.0..=90.0f64.to_radians()).contains(&elevation) {
        c.error(
            rp("sun_elevation_deg"),
            "the sun's elevation must be in 0..=90 degrees",
        );
    }
    let sun_direction = [
        elevation.cos() * azimuth.cos(),
        elevation.cos() * azimuth.sin(),
        elevation.sin(),
    ];
    let mut cameras = Vec::new();
    for (name, spec) in &file.cameras {
        let p = |k: &'static str| key_path!["cameras", name.as_str(), k];
        let key = |k: &'static str| ["cameras", name.as_str(), k];
        let allowed: &[&str] = match spec.kind {
            CameraKindSpec::Fixed => &["eye_m", "target_m"],
            CameraKindSpec::Orbit => &[
                "target_m",
                "distance_m",
                "azimuth_deg",
                "elevation_deg",
                "rate_deg_s",
            ],
            CameraKindSpec::Follow => &["offset_m", "follow"],
            CameraKindSpec::Cabin => &[],
        };
        for (k, present) in [
            ("eye_m", spec.eye_m.is_some()),
            ("target_m", spec.target_m.is_some()),
            ("distance_m", spec.distance_m.is_some()),
            ("azimuth_deg", spec.azimuth_deg.is_some()),
            ("elevation_deg", spec.elevation_deg.is_some()),
            ("rate_deg_s", spec.rate_deg_s.is_some()),
            ("offset_m", spec.offset_m.is_some()),
            ("follow", spec.follow.is_some()),
        ] {
            if present && !allowed.contains(&k) {
                c.error(
                    p(k),
                    format!("`{k}` does not apply to a {:?} camera", spec.kind).to_lowercase(),
                );
            }
        }
        let kind = match spec.kind {
            CameraKindSpec::Fixed => CameraKind::Fixed {
                eye_m: vec3(c, &key("eye_m"), spec.eye_m, "eye_m = [x, y, z]"),
                target_m: vec3(c, &key("target_m"), spec.target_m, "target_m = [x, y, z]"),
            },
            CameraKindSpec::Orbit => CameraKind::Orbit {
                target_m: vec3(c, &key("target_m"), spec.target_m, "target_m = [x, y, z]"),
                distance_m: c.positive(p("distance_m"), spec.distance_m, 60.0),
                azimuth_rad: c
                    .finite(p("azimuth_deg"), spec.azimuth_deg, -135.0)
                    .to_radians(),
                elevation_rad: c
                    .finite(p("elevation_deg"), spec.elevation_deg, 15.0)
                    .to_radians(),
                rate_rad_s: c.finite(p("rate_deg_s"), spec.rate_deg_s, 0.0).to_radians(),
            },
            CameraKindSpec::Follow => CameraKind::Follow {
                offset_m: vec3(c, &key("offset_m"), spec.offset_m, "offset_m = [x, y, z]"),
                target: match spec.follow {
                    None | Some(FollowTargetSpec::Tool) => FollowTarget::Tool,
                    Some(FollowTargetSpec::Hook) => FollowTarget::Hook,
                    Some(FollowTargetSpec::SupplyDeck) => FollowTarget::SupplyDeck,
                },
            },
            CameraKindSpec::Cabin => CameraKind::Cabin,
        };
        let fov = c.positive(p("fov_deg"), spec.fov_deg, 45.0);
        // a view must be defined: an eye away from its target, not looking
        // straight up or down (the up vector is world z)
        let view = |d: [f64; 3]| {
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len < 0.1 {
                Err("the eye is less than 0.1 m from what it looks at")
            } else if d[2].abs() / len > 0.999 {
                Err("it looks straight up or down, so its picture has no defined orientation")
            } else {
                Ok(())
            }
        };
        let (view_key, check) = match kind {
            CameraKind::Fixed { eye_m, target_m } => (
                "eye_m",
                view([
                    eye_m[0] - target_m[0],
                    eye_m[1] - target_m[1],
                    eye_m[2] - target_m[2],
                ]),
            ),
            CameraKind::Follow { offset_m, .. } => ("offset_m", view(offset_m)),
            CameraKind::Cabin => ("kind", Ok(())),
            CameraKind::Orbit { .. } => ("distance_m", Ok(())),
        };
        if let Err(why) = check {
            c.error(p(view_key), format!("this camera has no view: {why}"));
        }
        cameras.push(CameraModel {
            name: name.clone(),
            kind,
            fov_rad: fov.to_radians(),
        });
    }
    // the built-in cameras stay available after the scene's own, unless one
    // of those takes their name
    let builtin: Vec<CameraModel> = default_cameras()
        .into_iter()
        .filter(|d| !cameras.iter().any(|c: &CameraModel| c.name == d.name))
        .collect();
    cameras.extend(builtin);
    if cameras.is_empty() {
        cameras = default_cameras();
    }
    if let Some(name) = &r.camera {
        match cameras.iter().position(|cam| &cam.name == name) {
            Some(i) => {
                let cam = cameras.remove(i);
                cameras.insert(0, cam);
            }
            None => c.error(
                rp("camera"),
                format!(
                    "no camera `{name}`; cameras: {}",
                    cameras
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ),
        }
    }
    RenderModel {
        fps,
        width,
        height,
        cameras,
        sun_direction,
        overlays: file.render.overlays.unwrap_or(true),
        quality,
    }
}

/// A hull's RAO from `[vessel]` or `[supply_vessel.response]` (`root` is the
/// table's path), each key defaulting to `d`'s.
/// A hull's response: its `rao_table` (WAMIT `.4`, relative to the scene
/// file) or the parametric RAO from its keys over `d`'s defaults.
fn response(
    c: &mut Checker<'_, '_>,
    v: Option<&crate::scene::schema::VesselSpec>,
    root: &[&str],
    d: crate::sea::VesselResponse,
) -> crate::sea::HullResponse {
    use crate::sea::{DofResponse, HullResponse, RaoTable};
    let path = |k: &str| -> Vec<Seg> {
        root.iter()
            .map(|r| Seg::from(*r))
            .chain(std::iter::once(Seg::from(k)))
            .collect()
    };
    if let Some(v) = v
        && let Some(table) = v.rao_table.as_deref()
    {
        for (k, present) in [
            ("heave_period_s", v.heave_period_s.is_some()),
            ("heave_damping", v.heave_damping.is_some()),
            ("roll_period_s", v.roll_period_s.is_some()),
            ("roll_damping", v.roll_damping.is_some()),
            ("pitch_period_s", v.pitch_period_s.is_some()),
            ("pitch_damping", v.pitch_damping.is_some()),
        ] {
            if present {
                c.error(
                    path(k),
                    format!("`{k}` is a key of the parametric RAO: with `rao_table` the table gives the response"),
                );
            }
        }
        let ulen = c.positive(path("rao_ulen_m"), v.rao_ulen_m, 1.0);
        // beside the scene file, else in the asset folder (a scene copied
        // elsewhere still finds the default hulls' tables)
        let beside = c.base_dir.join(table);
        let in_assets = crate::model::default_assets_dir().join(table);
        let file = if beside.exists()
            || std::path::Path::new(table).is_absolute()
            || !in_assets.exists()
        {
            beside
        } else {
            in_assets
        };
        return match RaoTable::read(&file, ulen) {
            Ok(t) => HullResponse::Table(std::sync::Arc::new(t)),
            Err(e) => {
                c.error(path("rao_table"), format!("RAO table {e}"));
                HullResponse::Parametric(d)
            }
        };
    }
    if v.is_some_and(|v| v.rao_ulen_m.is_some()) {
        c.error(path("rao_ulen_m"), "`rao_ulen_m` applies to a `rao_table`");
    }
    let mut dof =
        |pk: &str, dk: &str, p: Option<f64>, z: Option<f64>, def: DofResponse| DofResponse {
            natural_period_s: c.positive(path(pk), p, def.natural_period_s),
            damping_ratio: c.positive(path(dk), z, def.damping_ratio),
        };
    HullResponse::Parametric(crate::sea::VesselResponse {
        heave: dof(
            "heave_period_s",
            "heave_damping",
            v.and_then(|v| v.heave_period_s),
            v.and_then(|v| v.heave_damping),
            d.heave,
        ),
        roll: dof(
            "roll_period_s",
            "roll_damping",
            v.and_then(|v| v.roll_period_s),
            v.and_then(|v| v.roll_damping),
            d.roll,
        ),
        pitch: dof(
            "pitch_period_s",
            "pitch_damping",
            v.and_then(|v| v.pitch_period_s),
            v.and_then(|v| v.pitch_damping),
            d.pitch,
        ),
        ..d
    })
}

pub(super) fn sea(c: &mut Checker<'_, '_>, file: &SceneFile) -> crate::sea::SeaModel {
    use crate::sea::{JonswapParams, SeaModel, VesselResponse, WaveField};
    let response = response(
        c,
        file.vessel.as_ref(),
        &["vessel"],
        VesselResponse::default(),
    );
    let Some(s) = &file.sea else {
        return SeaModel::new(WaveField::still(), response, 0.0);
    };
    if file.bench.is_some() {
        c.error(
            key_path!["sea"],
            "a hydraulics bench has no vessel: [sea] needs a crane scene",
        );
    }
    let sp = |k: &str| key_path!["sea", k];
    let allowed: &[&str] = match s.kind {
        SeaKindSpec::Still => &[],
        SeaKindSpec::Regular => &[
            "height_m",
            "period_s",
            "phase_deg",
            "direction_deg",
            "ramp_s",
        ],
        SeaKindSpec::Jonswap => &[
            "hs_m",
            "tp_s",
            "gamma",
            "spreading_s",
            "components",
            "seed",
            "direction_deg",
            "ramp_s",
        ],
    };
    for (k, present) in [
        ("height_m", s.height_m.is_some()),
        ("period_s", s.period_s.is_some()),
        ("phase_deg", s.phase_deg.is_some()),
        ("hs_m", s.hs_m.is_some()),
        ("tp_s", s.tp_s.is_some()),
        ("gamma", s.gamma.is_some()),
        ("spreading_s", s.spreading_s.is_some()),
        ("components", s.components.is_some()),
        ("seed", s.seed.is_some()),
        ("direction_deg", s.direction_deg.is_some()),
        ("ramp_s", s.ramp_s.is_some()),
    ] {
        if present && !allowed.contains(&k) {
            c.error(
                sp(k),
                format!("`{k}` does not apply to a {:?} sea", s.kind).to_lowercase(),
            );
        }
    }
    let direction_rad = c
        .finite(sp("direction_deg"), s.direction_deg, 0.0)
        .to_radians();
    let ramp_s = c.non_negative(sp("ramp_s"), s.ramp_s, 10.0);
    let field = match s.kind {
        SeaKindSpec::Still => WaveField::still(),
        SeaKindSpec::Regular => {
            let h = c.required(sp("height_m"), s.height_m, "height_m (crest to trough, m)");
            let t = c.required(sp("period_s"), s.period_s, "period_s");
            let (Some(h), Some(t)) = (h, t) else {
                return SeaModel::still();
            };
            let h = c.non_negative(sp("height_m"), Some(h), 0.0);
            let t = c.positive(sp("period_s"), Some(t), 0.0);
            WaveField::regular(
                h,
                t,
                direction_rad,
                c.finite(sp("phase_deg"), s.phase_deg, 0.0).to_radians(),
            )
        }
        SeaKindSpec::Jonswap => {
            let hs = c.required(sp("hs_m"), s.hs_m, "hs_m (significant wave height, m)");
            let tp = c.required(sp("tp_s"), s.tp_s, "tp_s (peak period, s)");
            let (Some(hs), Some(tp)) = (hs, tp) else {
                return SeaModel::still();
            };
            let gamma = c.positive(sp("gamma"), s.gamma, 3.3);
            if !(1.0..=10.0).contains(&gamma) {
                c.error(sp("gamma"), format!("gamma must be in 1..=10, got {gamma}"));
            }
            let mut components = s.components.unwrap_or(128);
            if !(1..=4096).contains(&components) {
                c.error(sp("components"), "components must be in 1..=4096");
                components = 128;
            }
            WaveField::jonswap(&JonswapParams {
                hs_m: c.non_negative(sp("hs_m"), Some(hs), 0.0),
                tp_s: c.positive(sp("tp_s"), Some(tp), 0.0),
                gamma,
                direction_rad,
                spreading_s: c.non_negative(sp("spreading_s"), s.spreading_s, 0.0),
                components: components as usize,
                seed: s.seed.unwrap_or(1),
            })
        }
    };
    SeaModel::new(field, response, ramp_s)
}
