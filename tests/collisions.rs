//! Collisions against independent values: every drawn part has its solid; a
//! load swung into the hull's side is stopped there, the impact reported at
//! the approach speed the signals show, the same at half the step; a
//! container lowered onto the deck cargo rests on it at the stack's height;
//! a jib unfolded into the superstructure is reported, no faster than its tip
//! moves.

mod common;

use common::{col, run_text, scene};
use cranetwin::model::structures::{Link, Solid, SolidShape, Structure};
use cranetwin::sim::Signals;
use glam::DVec3;
use parry3d_f64::shape::SharedShape;

type Pose = cranetwin::mechanics::Pose;

/// The solids as parry shapes at their poses.
fn shapes(solids: &[Solid]) -> Vec<(Pose, SharedShape)> {
    solids
        .iter()
        .map(|s| match &s.shape {
            SolidShape::Cuboid { min_m, max_m } => {
                let (a, b) = (DVec3::from_array(*min_m), DVec3::from_array(*max_m));
                let h = (b - a) / 2.0;
                (
                    Pose::from_translation((a + b) / 2.0),
                    SharedShape::cuboid(h.x, h.y, h.z),
                )
            }
            SolidShape::Convex(p) => {
                let p: Vec<DVec3> = p.iter().map(|v| DVec3::from_array(*v)).collect();
                (
                    Pose::IDENTITY,
                    SharedShape::convex_hull(&p).expect("a solid"),
                )
            }
        })
        .collect()
}

/// The farthest any drawn vertex of `mesh` is from the nearest of `solids` [m].
fn worst_uncovered_m(mesh: &cranetwin::assets::mesh::Mesh, solids: &[Solid]) -> f64 {
    let shapes = shapes(solids);
    mesh.vertices()
        .map(|v| {
            let p = DVec3::from_array(v);
            shapes
                .iter()
                .map(|(pose, s)| s.distance_to_point(pose, p, true))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn every_drawn_part_has_its_solid() {
    // every vertex the renderer draws lies in (or on) a solid the contacts
    // use, within the f32 rounding of the drawn vertices
    for (name, mesh) in [
        ("vessel", cranetwin::assets::vessel()),
        ("supply_vessel", cranetwin::assets::supply_vessel()),
    ] {
        let worst = worst_uncovered_m(&mesh, &mesh.solids);
        assert!(
            worst < 1e-5,
            "{name}: a drawn vertex {worst} m outside every solid"
        );
        // and every solid belongs to a structure of the vessel
        assert!(
            mesh.solids.iter().all(|s| s.structure != Structure::Crane),
            "{name}: a solid without its structure"
        );
    }
    // the structures a user would name are all there
    let vessel = cranetwin::assets::vessel();
    for s in [
        Structure::Hull,
        Structure::Deck,
        Structure::Bulwark,
        Structure::Superstructure,
        Structure::DeckCargo,
        Structure::Bollard,
        Structure::Railing,
        Structure::Pedestal,
        Structure::BoomRest,
    ] {
        assert!(
            vessel.solids.iter().any(|x| x.structure == s),
            "the crane vessel has its {}",
            s.name()
        );
    }
    // the crane's links: every drawn vertex inside its link's convex hull
    let structures = cranetwin::assets::structures(None);
    for (link, name) in [
        (Link::King, "king"),
        (Link::Boom, "boom"),
        (Link::Jib, "jib"),
        (Link::MainBarrel, "main_barrel"),
        (Link::MainRod, "main_rod"),
        (Link::KnuckleBarrel, "knuckle_barrel"),
        (Link::KnuckleRod, "knuckle_rod"),
    ] {
        let points = &structures
            .crane
            .links
            .iter()
            .find(|(l, _)| *l == link)
            .expect("link")
            .1;
        let hull = [Solid {
            structure: Structure::Crane,
            shape: SolidShape::Convex(points.clone()),
        }];
        let mesh = cranetwin::assets::all()
            .into_iter()
            .find(|(n, _)| *n == name)
            .expect("asset")
            .1;
        let worst = worst_uncovered_m(&mesh, &hull);
        assert!(worst < 1e-5, "{name}: a vertex {worst} m outside its hull");
    }
}

/// The first row at or after `t_s`.
fn row_at(t: &[f64], t_s: f64) -> usize {
    t.iter().position(|&x| x >= t_s - 1e-9).expect("row")
}

/// The hook's speed along `axis` (0 x, 1 y, 2 z) in the crane vessel's
/// frame over the last output interval before `t_s` [m/s].
fn approach_before(s: &Signals, axis: usize, t_s: f64) -> f64 {
    let t = col(s, "t");
    let name = ["hook_vessel_x_m", "hook_vessel_y_m", "hook_vessel_z_m"][axis];
    let v = col(s, name);
    let i = row_at(&t, t_s).saturating_sub(1);
    (v[i] - v[i - 1]) / (t[i] - t[i - 1])
}

fn hull_swing(halved: bool) -> Signals {
    let mut text = std::fs::read_to_string(scene("swing_into_hull.toml")).expect("scene");
    if halved {
        text = text
            .replace("hydraulic_step_s = 5.0e-4", "hydraulic_step_s = 2.5e-4")
            .replace("mechanics_step_s = 1.0e-3", "mechanics_step_s = 5.0e-4");
    }
    run_text(&text, 12.0).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_load_swung_into_the_hull_side_is_stopped_and_reported() {
    let s = hull_swing(false);
    // the container's top half strikes the bulwark, its bottom half the
    // hull's side below it; it rebounds and touches again (each contact
    // after 0.5 s clear is an impact of its own)
    assert!(
        s.impacts
            .iter()
            .all(|i| matches!(i.structure, Structure::Hull | Structure::Bulwark)),
        "{:?}",
        s.impacts
    );
    assert!(
        s.impacts.iter().any(|i| i.structure == Structure::Hull),
        "{:?}",
        s.impacts
    );
    let hit = s.impacts[0];
    // the container's approach, seen by the hook: inboard (+y) at the side
    let approach = approach_before(&s, 1, hit.t_s);
    eprintln!("impact {hit:?}; the hook approached at {approach:.3} m/s");
    assert!(approach > 1.0, "a real swing: {approach} m/s");
    assert!(
        (hit.speed_m_s - approach).abs() < 0.1 * approach,
        "impact {} m/s vs the signals' approach {approach} m/s",
        hit.speed_m_s
    );
    // stopped outside: the hook (the container's centre line) never gets
    // within half the container's half width of the hull's side, and nothing
    // lands on the crane vessel's deck (before, it passed through the hull
    // and was reported landing there)
    let y = col(&s, "hook_vessel_y_m");
    let most = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        most < -10.0 + 1.22 / 2.0,
        "stopped at the side: hook at y = {most} m"
    );
    assert!(
        s.landings
            .iter()
            .all(|l| l.deck != cranetwin::mechanics::load::Deck::Own),
        "no landing on the crane vessel's deck: {:?}",
        s.landings
    );
    // physical, not numerical: half the step gives the same impact
    let h = hull_swing(true);
    let half = h.impacts[0];
    assert_eq!(half.structure, hit.structure);
    for (what, a, b) in [
        ("speed", hit.speed_m_s, half.speed_m_s),
        ("impulse", hit.impulse_n_s, half.impulse_n_s),
        ("peak force", hit.peak_force_n, half.peak_force_n),
    ] {
        assert!(
            (a - b).abs() < 0.03 * a,
            "{what}: {a} at 1 ms vs {b} at 0.5 ms"
        );
    }
    assert!(
        (hit.t_s - half.t_s).abs() < 2e-3,
        "{} vs {} s",
        hit.t_s,
        half.t_s
    );
}

#[test]
fn a_container_lowered_onto_the_stack_rests_on_it() {
    // the crane over the container stack on the port quarter (slewed to
    // 141.34°, the tool point over its middle row), the container 1 m above
    // it, lowered by the winch at about 0.3 m/s
    let text = std::fs::read_to_string(scene("swing_into_hull.toml"))
        .expect("scene")
        .replace("initial_slew_deg = -25.0", "initial_slew_deg = 141.34")
        .replace("rope_length_m = 17.4", "rope_length_m = 9.55")
        .replace(
            "points = [[0.0, 0.0], [1.0, 0.0], [1.5, 0.5], [4.5, 0.5], [5.0, 0.0]]",
            "points = [[0.0, 0.0]]\n[actuators.winch.command]\nprogram = \"table\"\npoints = [[0.0, 0.0], [1.0, 0.0], [1.5, -0.12], [14.0, -0.12], [14.5, 0.0]]",
        );
    let s = run_text(&text, 20.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.impacts.len(), 1, "{:?}", s.impacts);
    let hit = s.impacts[0];
    assert_eq!(hit.structure, Structure::DeckCargo, "{hit:?}");
    let approach = -approach_before(&s, 2, hit.t_s);
    eprintln!("impact {hit:?}; the hook approached at {approach:.3} m/s");
    assert!(
        (hit.speed_m_s - approach).abs() < 0.1 * approach,
        "impact {} m/s vs the signals' approach {approach} m/s",
        hit.speed_m_s
    );
    // at rest on the top tier: two 2.59 m containers on the 2.0 m deck, each
    // 2 cm short of its pitch (assets), the hook 2.5 m of sling and 2.59 m
    // of container above the payload's bottom
    let stack_top_m = 2.0 + 2.0 * 2.59 - 0.02;
    let z = col(&s, "hook_z_m");
    let bottom = z[z.len() - 1] - 2.5 - 2.59;
    assert!(
        (bottom - stack_top_m).abs() < 5e-3,
        "rests on the stack: bottom at {bottom} m, top at {stack_top_m} m"
    );
    let vz = (z[z.len() - 1] - z[z.len() - 101]) / 1.0;
    assert!(vz.abs() < 1e-3, "at rest: {vz} m/s");
    // resting on cargo with the rope slack is not "slack in the air"
    assert_eq!(s.slack_in_air, 0, "slack while carried by the stack");
    assert!(s.landings.is_empty(), "{:?}", s.landings);
}

#[test]
fn a_jib_unfolded_into_the_superstructure_is_reported() {
    // the crane moved to 10 m aft of midships on the centre line, the boom
    // towards the bow: unfolding the jib swings it into the railing of the
    // superstructure's first deck and then into its front (x = 14 m)
    let text = std::fs::read_to_string(scene("swing_into_hull.toml"))
        .expect("scene")
        .replace(
            "initial_slew_deg = -25.0",
            "initial_slew_deg = 0.0\nbase_in_vessel_m = [-10.0, 0.0, 6.0]",
        )
        .replace("initial_main_stroke_m = 2.5", "initial_main_stroke_m = 1.0")
        .replace(
            "[actuators.slew.command]\nprogram = \"table\"\npoints = [[0.0, 0.0], [1.0, 0.0], [1.5, 0.5], [4.5, 0.5], [5.0, 0.0]]",
            "[actuators.knuckle.command]\nprogram = \"table\"\npoints = [[0.0, 0.0], [1.0, 0.0], [1.5, 0.5], [11.0, 0.5], [11.5, 0.0]]",
        );
    let s = run_text(&text, 12.0).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{:?}", s.crane_impacts);
    let hit = s
        .crane_impacts
        .iter()
        .find(|i| i.structure == Structure::Superstructure)
        .unwrap_or_else(|| panic!("the jib strikes the superstructure: {:?}", s.crane_impacts));
    assert_eq!(hit.link, Link::Jib);
    // the clearance signal: positive before, zero from the contact on
    let t = col(&s, "t");
    let c = col(&s, "crane_clearance_m");
    let first = s.crane_impacts[0];
    let i = row_at(&t, first.t_s);
    assert!(
        c[..i.saturating_sub(1)].iter().all(|&d| d > 0.0),
        "clear before"
    );
    assert!(c[0] > 1.0, "parked 1 m clear at least: {} m", c[0]);
    assert!(c[i + 1] == 0.0, "touching after: {} m", c[i + 1]);
    // no faster than the jib's fastest point, its tip with the hook block
    // below it (the sheave's 9.55 m from the knuckle pin, the block's
    // bottom 9.85 m): at most 1.04 × the tool point's speed
    let (x, z) = (col(&s, "tool_x_m"), col(&s, "tool_z_m"));
    let k = row_at(&t, hit.t_s);
    let tip = (x[k] - x[k - 1]).hypot(z[k] - z[k - 1]) / (t[k] - t[k - 1]);
    eprintln!("jib {hit:?}; the tip moved at {tip:.3} m/s");
    assert!(
        hit.speed_m_s > 0.2 * tip && hit.speed_m_s <= 1.04 * tip,
        "{} m/s vs the tip's {tip} m/s",
        hit.speed_m_s
    );
}
