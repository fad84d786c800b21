//! The twin's 3D assets, generated procedurally from the reference crane's
//! parameters (`docs/crane.md`) and written as glTF binaries with their
//! origins at the pins: `cargo run --bin make-assets` regenerates `assets/`.

pub mod glb;
pub mod mesh;

use std::path::Path;

use anyhow::Result;

use crate::mechanics::geometry::{
    REFERENCE_KNUCKLE_CYLINDER_M, REFERENCE_MAIN_CYLINDER_M, reference_crane,
};
use crate::model::structures::{CraneSolids, Link, Solid, Structure, StructuresModel};
use mesh::{Material, Mesh};

/// Every asset file name, in the order the renderer loads them.
pub const ASSET_NAMES: [&str; 15] = [
    "vessel",
    "king",
    "boom",
    "jib",
    "main_barrel",
    "main_rod",
    "knuckle_barrel",
    "knuckle_rod",
    "hook",
    "rope",
    "container",
    "supply_vessel",
    "marker",
    "path",
    "impact",
];

/// The container asset's size (a 20 ft ISO container) [m]; other payload
/// sizes scale its instance.
pub const CONTAINER_SIZE_M: [f64; 3] = [6.06, 2.44, 2.59];
/// The crane vessel's waterline length, beam and bow taper length [m] (its
/// hull's stations, [`hull_half_beam`]).
pub const VESSEL_WATERLINE_M: [f64; 3] = [90.0, 20.0, 33.0];
/// The supply vessel asset's bow taper length [m].
pub const SUPPLY_VESSEL_BOW_M: f64 = 14.0;
/// The supply vessel asset's length and beam [m]; others scale its instance.
pub const SUPPLY_VESSEL_SIZE_M: [f64; 2] = [80.0, 18.0];

/// The mesh id (index into [`ASSET_NAMES`]) of a named asset. Used in const
/// context, a name that is not an asset fails the build instead of drawing
/// a wrong or missing part.
pub const fn mesh_id(name: &str) -> usize {
    let mut i = 0;
    while i < ASSET_NAMES.len() {
        let (a, b) = (ASSET_NAMES[i].as_bytes(), name.as_bytes());
        if a.len() == b.len() {
            let mut k = 0;
            while k < a.len() && a[k] == b[k] {
                k += 1;
            }
            if k == a.len() {
                return i;
            }
        }
        i += 1;
    }
    panic!("no asset of that name in ASSET_NAMES")
}

const CRANE_YELLOW: Material = Material {
    name: "crane_yellow",
    base_colour: [0.82, 0.52, 0.02, 1.0],
    metallic: 0.1,
    roughness: 0.55,
};
const DARK_STEEL: Material = Material {
    name: "dark_steel",
    base_colour: [0.05, 0.05, 0.055, 1.0],
    metallic: 0.6,
    roughness: 0.5,
};
const CHROME: Material = Material {
    name: "chrome",
    base_colour: [0.85, 0.86, 0.88, 1.0],
    metallic: 1.0,
    roughness: 0.18,
};
const HULL: Material = Material {
    name: "hull_navy",
    base_colour: [0.02, 0.045, 0.11, 1.0],
    metallic: 0.2,
    roughness: 0.6,
};
const BOOT_TOP: Material = Material {
    name: "hull_red",
    base_colour: [0.35, 0.03, 0.02, 1.0],
    metallic: 0.1,
    roughness: 0.7,
};
const DECK: Material = Material {
    name: "deck_grey",
    base_colour: [0.16, 0.19, 0.17, 1.0],
    metallic: 0.1,
    roughness: 0.9,
};
const WHITE_PAINT: Material = Material {
    name: "white_paint",
    base_colour: [0.78, 0.79, 0.78, 1.0],
    metallic: 0.0,
    roughness: 0.6,
};
const GLASS: Material = Material {
    name: "glass",
    base_colour: [0.02, 0.04, 0.06, 1.0],
    metallic: 0.4,
    roughness: 0.1,
};

const CONTAINER_RED: Material = Material {
    name: "container_red",
    base_colour: [0.42, 0.05, 0.03, 1.0],
    metallic: 0.3,
    roughness: 0.6,
};
const CONTAINER_GREEN: Material = Material {
    name: "container_green",
    base_colour: [0.05, 0.2, 0.09, 1.0],
    metallic: 0.3,
    roughness: 0.6,
};
const SAFETY_YELLOW: Material = Material {
    name: "safety_yellow",
    base_colour: [0.75, 0.6, 0.03, 1.0],
    metallic: 0.1,
    roughness: 0.6,
};

/// A deck railing along the polyline `points` (x, y at height `z` [m]): posts
/// every ~2.5 m and a top rail 1.1 m up, 8 cm members (a rail that looks
/// like one from 60 m away, a pixel or two wide at 720 p).
fn railing(m: &mut Mesh, points: &[[f64; 2]], z: f64) {
    const HEIGHT_M: f64 = 1.1;
    const MEMBER_M: f64 = 0.08;
    let mut p = m.part(SAFETY_YELLOW);
    for w in points.windows(2) {
        let ([x0, y0], [x1, y1]) = (w[0], w[1]);
        let length = (x1 - x0).hypot(y1 - y0);
        let posts = (length / 2.5).ceil().max(1.0) as usize;
        for i in 0..=posts {
            let u = i as f64 / posts as f64;
            let (x, y) = (x0 + u * (x1 - x0), y0 + u * (y1 - y0));
            let h = MEMBER_M / 2.0;
            p.cuboid([x - h, y - h, z], [x + h, y + h, z + HEIGHT_M]);
        }
        // top and knee rails: boxes along the segment (axis-aligned segments only)
        for rail_z in [z + HEIGHT_M - MEMBER_M, z + HEIGHT_M / 2.0] {
            let h = MEMBER_M / 2.0;
            p.cuboid(
                [x0.min(x1) - h, y0.min(y1) - h, rail_z],
                [x0.max(x1) + h, y0.max(y1) + h, rail_z + MEMBER_M],
            );
        }
    }
}

/// A pair of mooring bollards on a base plate at (x, y), deck height `z` [m].
fn bollards(m: &mut Mesh, x: f64, y: f64, z: f64) {
    m.part(DARK_STEEL)
        .cuboid([x - 0.9, y - 0.4, z], [x + 0.9, y + 0.4, z + 0.08]);
    let mut p = m.part(DARK_STEEL);
    for dx in [-0.5, 0.5] {
        p.cylinder_z(z, z + 0.7, [x + dx, y], 0.22, 10);
        p.cylinder_z(z + 0.7, z + 0.78, [x + dx, y], 0.3, 10);
    }
}

/// A stack of 20 ft containers, `rows × tiers` (along y, up), from the corner
/// (x, y, z) [m], end doors towards −x.
fn container_stack(m: &mut Mesh, [x, y, z]: [f64; 3], rows: usize, tiers: usize) {
    let [l, w, h] = CONTAINER_SIZE_M;
    let colours = [CONTAINER_RED, CONTAINER_BLUE, CONTAINER_GREEN, WHITE_PAINT];
    for row in 0..rows {
        for tier in 0..tiers {
            let (y0, z0) = (y + row as f64 * (w + 0.05), z + tier as f64 * h);
            let c = colours[(row * 3 + tier * 5) % colours.len()];
            m.part(c)
                .cuboid([x, y0, z0], [x + l, y0 + w, z0 + h - 0.02]);
            // door bars and corner posts read as a container, not a box
            let mut d = m.part(DARK_STEEL);
            for k in 1..4 {
                let yy = y0 + w * k as f64 / 4.0;
                d.cuboid(
                    [x - 0.03, yy - 0.04, z0 + 0.1],
                    [x, yy + 0.04, z0 + h - 0.12],
                );
            }
            for (cx, cy) in [(x, y0), (x + l, y0), (x, y0 + w), (x + l, y0 + w)] {
                d.cuboid(
                    [cx - 0.09, cy - 0.09, z0],
                    [cx + 0.09, cy + 0.09, z0 + h - 0.02],
                );
            }
        }
    }
}

/// The deck's height above the top of the hull's sides under it [m] (the
/// deck plates' drawn face is their solid's top, the hull's sides end a
/// little lower so the two never draw in the same plane).
const DECK_ABOVE_HULL_M: f64 = 0.02;
/// How deep below its face a deck plate's solid reaches into the hull [m].
const DECK_PLATE_DEPTH_M: f64 = 1.0;
/// A bulwark's thickness [m].
const BULWARK_M: f64 = 0.1;

/// The deck's plates over the stations: one slab over the stations where
/// the deck is flat and full-width (a payload resting there touches one
/// solid with its four corners), a plate per station where it tapers or
/// rises (`half_beam` and `deck_at` of x, 5 cm inside the hull's side).
fn deck_plates(
    m: &mut Mesh,
    stations: &[f64],
    half_beam: impl Fn(f64) -> f64,
    deck_at: impl Fn(f64) -> f64,
) {
    m.structure(Structure::Deck);
    let (b_mid, d_mid) = (half_beam(stations[0]), deck_at(stations[0]));
    let flat = stations
        .iter()
        .take_while(|&&x| half_beam(x) == b_mid && deck_at(x) == d_mid)
        .count();
    let mut p = m.part(DECK);
    if flat >= 2 {
        let b = b_mid - 0.05;
        p.slab(
            [stations[0], -b, d_mid - DECK_PLATE_DEPTH_M],
            [stations[flat - 1], b, d_mid],
        );
    }
    for w in stations[flat.max(1) - 1..].windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let (b0, b1) = (half_beam(x0) - 0.05, half_beam(x1) - 0.05);
        let (d0, d1) = (deck_at(x0), deck_at(x1));
        p.plate(
            [[x0, -b0, d0], [x1, -b1, d1], [x1, b1, d1], [x0, b0, d0]],
            [0.0, 0.0, -1.0],
            DECK_PLATE_DEPTH_M,
        );
    }
}

fn hull_half_beam(x: f64) -> f64 {
    let [length, beam, bow] = VESSEL_WATERLINE_M;
    let bow_start = length / 2.0 - bow;
    if x <= bow_start {
        beam / 2.0
    } else {
        let u = ((x - bow_start) / bow).min(1.0);
        (beam / 2.0 * (1.0 - u * u).max(0.0).sqrt()).max(0.25)
    }
}

fn hull_keel(x: f64) -> f64 {
    if x <= 28.0 {
        -6.0
    } else {
        -6.0 + 3.5 * ((x - 28.0) / 17.0).powi(2)
    }
}

fn hull_deck(x: f64) -> f64 {
    if x <= 18.0 {
        2.0
    } else {
        2.0 + 1.8 * ((x - 18.0) / 27.0).powi(2)
    }
}

/// The vessel: hull, deck, superstructure with bridge, pedestal (vessel frame).
pub fn vessel() -> Mesh {
    let mut m = Mesh::default();
    let stations: Vec<f64> = (0..=36).map(|i| -45.0 + 2.5 * i as f64).collect();
    // hull below the boot-top line, lofted through cross-sections (y, z)
    let section = |x: f64, z_top: f64| -> Vec<[f64; 3]> {
        let b = hull_half_beam(x);
        let k = hull_keel(x);
        let bilge = (k + 1.6).min(z_top);
        vec![
            [x, 0.0, k],
            [x, 0.8 * b, k],
            [x, b, bilge],
            [x, b, z_top],
            [x, -b, z_top],
            [x, -b, bilge],
            [x, -0.8 * b, k],
        ]
    };
    let lower: Vec<_> = stations.iter().map(|&x| section(x, -0.5)).collect();
    m.structure(Structure::Hull);
    m.part(BOOT_TOP).loft(&lower);
    // topsides from the boot-top to the deck edge
    let topsides: Vec<Vec<[f64; 3]>> = stations
        .iter()
        .map(|&x| {
            let b = hull_half_beam(x);
            let d = hull_deck(x) - DECK_ABOVE_HULL_M;
            vec![
                [x, 0.0, -0.5],
                [x, b, -0.5],
                [x, b, d],
                [x, -b, d],
                [x, -b, -0.5],
            ]
        })
        .collect();
    m.part(HULL).loft(&topsides);
    // the deck 2 cm above the hull's top, and bulwarks
    deck_plates(&mut m, &stations, hull_half_beam, hull_deck);
    m.structure(Structure::Bulwark);
    for w in stations.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let (d0, d1) = (
            hull_deck(x0) - DECK_ABOVE_HULL_M,
            hull_deck(x1) - DECK_ABOVE_HULL_M,
        );
        for side in [-1.0, 1.0] {
            let (y0, y1) = (side * hull_half_beam(x0), side * hull_half_beam(x1));
            let mut p = m.part(HULL);
            // the wall's two faces: the same quad wound each way
            let q = [
                [x0, y0, d0],
                [x1, y1, d1],
                [x1, y1, d1 + 1.0],
                [x0, y0, d0 + 1.0],
            ];
            let r = [q[1], q[0], q[3], q[2]];
            let (inner, outer) = if side > 0.0 { (r, q) } else { (q, r) };
            // the wall's solid: its outer face and 10 cm inboard
            p.plate(outer, [0.0, -side, 0.0], BULWARK_M);
            let [a, b, c, d] = inner;
            p.quad(a, b, c, d);
        }
    }
    // superstructure forward: accommodation block, bridge deck, wheelhouse
    m.structure(Structure::Superstructure);
    let mut ws = m.part(WHITE_PAINT);
    ws.cuboid([14.0, -9.0, 2.0], [33.0, 9.0, 8.0]);
    ws.cuboid([18.0, -7.5, 8.0], [32.0, 7.5, 11.0]);
    ws.cuboid([25.0, -9.6, 11.0], [32.5, 9.6, 14.6]);
    ws.cylinder_z(14.6, 21.0, [29.0, 0.0], 0.25, 8); // mast
    ws.cuboid([28.0, -2.5, 18.5], [29.5, 2.5, 18.8]); // yard
    m.part(GLASS).cuboid([32.45, -9.0, 12.4], [32.6, 9.0, 13.9]);
    m.part(GLASS)
        .cuboid([25.5, -9.65, 12.4], [32.0, 9.65, 13.9]);
    m.part(GLASS).cuboid([14.5, -9.05, 5.0], [32.5, 9.05, 5.8]);
    m.part(DARK_STEEL)
        .cuboid([16.0, -1.6, 11.0], [19.0, 1.6, 16.0]); // funnel
    // crane pedestal, from the deck to the crane base frame 4 m above it
    let crane = reference_crane();
    let [px, py, pz] = crane.base_in_vessel_m;
    m.structure(Structure::Pedestal);
    m.part(CRANE_YELLOW)
        .cylinder_z(2.0, pz - 0.05, [px, py], 1.5, 32);
    m.part(DARK_STEEL)
        .cuboid([px - 2.2, py - 2.2, 2.0], [px + 2.2, py + 2.2, 2.4]);
    // boom rest, aft of the pedestal on deck
    m.structure(Structure::BoomRest);
    m.part(CRANE_YELLOW)
        .cuboid([px - 2.0, py - 0.4, 2.0], [px - 1.6, py + 0.4, 3.2]);
    // deck cargo for scale: six 20 ft containers on the port quarter, clear of
    // the crane's working area on the starboard side
    m.structure(Structure::DeckCargo);
    container_stack(&mut m, [-43.0, 2.2, 2.0], 3, 2);
    // bollards along both sides, railings on the superstructure's decks and
    // across the stern above the bulwark
    m.structure(Structure::Bollard);
    for x in [-42.0, -28.0, -12.0, 4.0] {
        for side in [-1.0, 1.0] {
            bollards(&mut m, x, side * 8.9, 2.0);
        }
    }
    m.structure(Structure::Railing);
    railing(&mut m, &[[-44.8, -9.9], [-44.8, 9.9]], 3.0);
    railing(&mut m, &[[14.0, -8.9], [14.0, 8.9]], 8.0);
    railing(&mut m, &[[14.0, 8.9], [18.0, 8.9]], 8.0);
    railing(&mut m, &[[14.0, -8.9], [18.0, -8.9]], 8.0);
    railing(&mut m, &[[18.0, -7.4], [18.0, 7.4]], 11.0);
    railing(&mut m, &[[18.0, 7.4], [25.0, 7.4]], 11.0);
    railing(&mut m, &[[18.0, -7.4], [25.0, -7.4]], 11.0);
    m
}

/// The king: slew ring, column, main-pin lugs, cylinder-base lugs, cabin (base frame).
pub fn king() -> Mesh {
    let c = reference_crane();
    let mut m = Mesh::default();
    let [ps, pz] = c.main_pin_m;
    let [bs, bz] = c.main_cylinders.base_pin_m;
    let half = c.main_cylinders.lateral_offset_m;
    m.part(DARK_STEEL)
        .cylinder_z(0.0, 0.45, [0.0, 0.0], 1.35, 40);
    let mut y = m.part(CRANE_YELLOW);
    y.cylinder_z(0.45, 1.2, [0.0, 0.0], 1.2, 32);
    y.loft(&[
        vec![
            [-1.0, -0.42, 1.2],
            [0.9, -0.42, 1.2],
            [0.9, 0.42, 1.2],
            [-1.0, 0.42, 1.2],
        ],
        vec![
            [-0.55, -0.42, pz - 0.2],
            [0.55, -0.42, pz - 0.2],
            [0.55, 0.42, pz - 0.2],
            [-0.55, 0.42, pz - 0.2],
        ],
    ]);
    y.cylinder_y(-0.45, 0.45, [ps, pz], 0.55, 24);
    y.cuboid(
        [bs - 0.35, -half - 0.25, bz - 0.35],
        [bs + 0.5, half + 0.25, bz + 0.25],
    );
    m.part(DARK_STEEL)
        .cylinder_y(-half - 0.3, half + 0.3, [bs, bz], 0.16, 16);
    m.part(DARK_STEEL).cylinder_y(-0.6, 0.6, [ps, pz], 0.2, 16);
    // operator cabin on the side of the king
    m.part(WHITE_PAINT)
        .cuboid([-1.6, 0.45, 2.4], [-0.2, 1.7, 4.3]);
    m.part(GLASS).cuboid([-0.25, 0.55, 3.3], [-0.15, 1.6, 4.1]);
    m
}

/// The main boom: box girder with lugs at its pins (boom frame).
pub fn boom() -> Mesh {
    let c = reference_crane();
    let mut m = Mesh::default();
    let [rx, rz] = c.main_cylinders.rod_pin_m;
    let [kx, kz] = c.knuckle_cylinders.base_pin_m;
    let (mo, ko) = (
        c.main_cylinders.lateral_offset_m,
        c.knuckle_cylinders.lateral_offset_m,
    );
    let end = c.knuckle_pin_x_m;
    let mut y = m.part(CRANE_YELLOW);
    // tapered box girder: taller at the root
    y.loft(&[
        vec![
            [-0.6, -0.36, -0.6],
            [-0.6, 0.36, -0.6],
            [-0.6, 0.36, 0.6],
            [-0.6, -0.36, 0.6],
        ],
        vec![
            [end + 0.2, -0.3, -0.45],
            [end + 0.2, 0.3, -0.45],
            [end + 0.2, 0.3, 0.45],
            [end + 0.2, -0.3, 0.45],
        ],
    ]);
    y.cylinder_y(-0.38, 0.38, [0.0, 0.0], 0.6, 24);
    y.cylinder_y(-0.32, 0.32, [end, 0.0], 0.46, 24);
    // main cylinder rod-end lug below the boom
    y.cuboid([rx - 0.45, -0.36, rz], [rx + 0.45, 0.36, -0.45]);
    y.cylinder_y(-0.36, 0.36, [rx, rz], 0.3, 20);
    // knuckle cylinder base lug on top
    y.cuboid([kx - 0.4, -0.3, kz - 0.3], [kx + 0.4, 0.3, 0.55]);
    let mut d = m.part(DARK_STEEL);
    d.cylinder_y(-mo - 0.25, mo + 0.25, [rx, rz], 0.12, 16);
    d.cylinder_y(-ko - 0.2, ko + 0.2, [kx, kz], 0.11, 16);
    d.cylinder_y(-0.42, 0.42, [0.0, 0.0], 0.18, 16);
    m
}

/// The knuckle jib with its rod-end lug and a hook block at the tool point (jib frame).
pub fn jib() -> Mesh {
    let c = reference_crane();
    let mut m = Mesh::default();
    let [rx, rz] = c.knuckle_cylinders.rod_pin_m;
    let ko = c.knuckle_cylinders.lateral_offset_m;
    let tip = c.tool_point_x_m;
    let mut y = m.part(CRANE_YELLOW);
    y.loft(&[
        vec![
            [-0.45, -0.3, -0.45],
            [-0.45, 0.3, -0.45],
            [-0.45, 0.3, 0.45],
            [-0.45, -0.3, 0.45],
        ],
        vec![
            [tip + 0.3, -0.24, -0.32],
            [tip + 0.3, 0.24, -0.32],
            [tip + 0.3, 0.24, 0.32],
            [tip + 0.3, -0.24, 0.32],
        ],
    ]);
    y.cylinder_y(-0.3, 0.3, [0.0, 0.0], 0.45, 24);
    y.cuboid([rx - 0.4, -0.3, rz], [rx + 0.4, 0.3, -0.4]);
    y.cylinder_y(-0.3, 0.3, [rx, rz], 0.26, 20);
    let mut d = m.part(DARK_STEEL);
    d.cylinder_y(-ko - 0.2, ko + 0.2, [rx, rz], 0.1, 16);
    // tool point: sheave and hook block hanging below the tip
    d.cylinder_y(-0.12, 0.12, [tip, 0.0], 0.35, 20);
    d.cuboid([tip - 0.25, -0.2, -1.9], [tip + 0.25, 0.2, -1.2]);
    d.cylinder_z(-1.2, 0.0, [tip, 0.0], 0.03, 6);
    m.part(CRANE_YELLOW)
        .cuboid([tip - 0.08, -0.08, -2.4], [tip + 0.08, 0.08, -1.9]);
    m
}

/// A barrel along +x from its base pin, `length_m` long.
pub fn barrel(bore_m: f64, length_m: f64) -> Mesh {
    let mut m = Mesh::default();
    let r = bore_m / 2.0 + 0.035;
    m.part(CRANE_YELLOW)
        .cylinder_x(0.15, length_m, [0.0, 0.0], r, 28);
    let mut d = m.part(DARK_STEEL);
    d.cylinder_x(length_m - 0.12, length_m + 0.05, [0.0, 0.0], r + 0.02, 28);
    d.cylinder_x(0.05, 0.25, [0.0, 0.0], r + 0.015, 28);
    d.cylinder_y(-0.12, 0.12, [0.0, 0.0], r * 0.9, 20);
    m
}

/// A piston rod along −x from its rod pin (the axis points from base to rod).
pub fn rod(rod_m: f64, length_m: f64) -> Mesh {
    let mut m = Mesh::default();
    m.part(CHROME)
        .cylinder_x(-length_m, -0.12, [0.0, 0.0], rod_m / 2.0, 24);
    m.part(DARK_STEEL)
        .cylinder_y(-0.1, 0.1, [0.0, 0.0], rod_m / 2.0 + 0.07, 20);
    m
}

const CONTAINER_BLUE: Material = Material {
    name: "container_blue",
    base_colour: [0.03, 0.12, 0.35, 1.0],
    metallic: 0.3,
    roughness: 0.6,
};
const SUPPLY_ORANGE: Material = Material {
    name: "supply_orange",
    base_colour: [0.55, 0.12, 0.02, 1.0],
    metallic: 0.2,
    roughness: 0.6,
};

/// The hook block, frame at the rope's end: sheave block, shank and hook.
pub fn hook() -> Mesh {
    let mut m = Mesh::default();
    m.part(CRANE_YELLOW)
        .cuboid([-0.25, -0.18, -0.55], [0.25, 0.18, 0.0]);
    let mut d = m.part(DARK_STEEL);
    d.cylinder_y(-0.2, 0.2, [0.0, -0.2], 0.16, 16);
    d.cylinder_z(-0.85, -0.55, [0.0, 0.0], 0.06, 12);
    d.cylinder_y(-0.05, 0.05, [0.0, -1.0], 0.16, 16);
    m
}

/// One metre of rope along +x from the origin (the instance scales x by the
/// sheave-to-hook distance; the side normals stay right).
pub fn rope() -> Mesh {
    let mut m = Mesh::default();
    m.part(DARK_STEEL)
        .cylinder_x(0.0, 1.0, [0.0, 0.0], 0.022, 10);
    m
}

/// A 20 ft container centred at the origin, with corner castings and door
/// bars, and its four-leg sling to the hook above it (frame at the box's centre).
pub fn container() -> Mesh {
    let mut m = Mesh::default();
    let [a, b, c] = CONTAINER_SIZE_M.map(|v| v / 2.0);
    m.part(CONTAINER_BLUE).cuboid([-a, -b, -c], [a, b, c]);
    let mut d = m.part(DARK_STEEL);
    for x in [-a, a] {
        for y in [-b, b] {
            for z in [-c, c] {
                let e = 0.09;
                d.cuboid([x - e, y - e, z - e], [x + e, y + e, z + e]);
            }
        }
    }
    // corrugation ribs on the long sides
    let mut w = m.part(CONTAINER_BLUE);
    let ribs = 18;
    for i in 0..ribs {
        let x = -a + 0.25 + (2.0 * a - 0.5) * i as f64 / (ribs - 1) as f64;
        for side in [-1.0, 1.0] {
            let y = side * (b + 0.02);
            w.cuboid(
                [x - 0.06, y - 0.02, -c + 0.15],
                [x + 0.06, y + 0.02, c - 0.15],
            );
        }
    }
    m
}

/// The overlay marking the tool-point controller's target: three crossed
/// bars, 1.2 m across, in a signal magenta no part of the scene has.
pub fn marker() -> Mesh {
    let mut m = Mesh::default();
    let mut p = m.part(MARKER);
    let (l, w) = (0.6, 0.06);
    p.cuboid([-l, -w, -w], [l, w, w]);
    p.cuboid([-w, -l, -w], [w, l, w]);
    p.cuboid([-w, -w, -l], [w, w, l]);
    m
}

/// The overlay marking an impact where it struck: three crossed bars, 2 m
/// across, in a warning red-orange.
pub fn impact() -> Mesh {
    let mut m = Mesh::default();
    let mut p = m.part(IMPACT_RED);
    let (l, w) = (1.0, 0.1);
    p.cuboid([-l, -w, -w], [l, w, w]);
    p.cuboid([-w, -l, -w], [w, l, w]);
    p.cuboid([-w, -w, -l], [w, w, l]);
    m
}

const IMPACT_RED: Material = Material {
    name: "overlay_impact",
    base_colour: [1.0, 0.18, 0.02, 1.0],
    metallic: 0.0,
    roughness: 0.4,
};

/// One metre of the controller's path overlay along +x (a line instance,
/// like the rope).
pub fn path() -> Mesh {
    let mut m = Mesh::default();
    m.part(MARKER).cylinder_x(0.0, 1.0, [0.0, 0.0], 0.05, 6);
    m
}

const MARKER: Material = Material {
    name: "overlay_magenta",
    base_colour: [0.9, 0.02, 0.55, 1.0],
    metallic: 0.0,
    roughness: 0.4,
};

/// A platform supply vessel (80 × 18 m, deck 1.5 m above the waterline):
/// bridge and accommodation forward, long open cargo deck aft (vessel frame).
pub fn supply_vessel() -> Mesh {
    let mut m = Mesh::default();
    let [length, beam] = SUPPLY_VESSEL_SIZE_M;
    let (half, b) = (length / 2.0, beam / 2.0);
    let deck = SUPPLY_VESSEL_DECK_M;
    let stations: Vec<f64> = (0..=32).map(|i| -half + length * i as f64 / 32.0).collect();
    let half_beam = |x: f64| {
        let bow = half - SUPPLY_VESSEL_BOW_M;
        if x <= bow {
            b
        } else {
            let u = ((x - bow) / SUPPLY_VESSEL_BOW_M).min(1.0);
            (b * (1.0 - u * u).max(0.0).sqrt()).max(0.25)
        }
    };
    let deck_at = |x: f64| {
        if x <= half - 24.0 {
            deck
        } else {
            deck + 2.5 * ((x - (half - 24.0)) / 24.0).powi(2)
        }
    };
    let hull: Vec<Vec<[f64; 3]>> = stations
        .iter()
        .map(|&x| {
            let hb = half_beam(x);
            let d = deck_at(x) - DECK_ABOVE_HULL_M;
            vec![
                [x, 0.0, -5.0],
                [x, hb * 0.85, -5.0],
                [x, hb, -3.8],
                [x, hb, d],
                [x, -hb, d],
                [x, -hb, -3.8],
                [x, -hb * 0.85, -5.0],
            ]
        })
        .collect();
    m.structure(Structure::Hull);
    m.part(SUPPLY_ORANGE).loft(&hull);
    deck_plates(&mut m, &stations, half_beam, deck_at);
    // cargo rails along the open deck, superstructure forward
    m.structure(Structure::CargoRail);
    let mut ws = m.part(WHITE_PAINT);
    for side in [-1.0, 1.0] {
        let y = side * (b - 0.3);
        ws.cuboid(
            [-half + 1.0, y - 0.15, deck],
            [half - 26.0, y + 0.15, deck + 1.2],
        );
    }
    m.structure(Structure::Superstructure);
    let mut ws = m.part(WHITE_PAINT);
    ws.cuboid(
        [half - 26.0, -b + 0.5, deck],
        [half - 10.0, b - 0.5, deck + 6.0],
    );
    ws.cuboid(
        [half - 24.0, -b + 1.5, deck + 6.0],
        [half - 12.0, b - 1.5, deck + 9.0],
    );
    ws.cylinder_z(deck + 9.0, deck + 15.0, [half - 18.0, 0.0], 0.2, 8);
    m.structure(Structure::Bollard);
    for x in [-half + 3.0, -half + 25.0, half - 30.0] {
        for side in [-1.0, 1.0] {
            bollards(&mut m, x, side * (b - 1.2), deck);
        }
    }
    m.structure(Structure::Railing);
    railing(
        &mut m,
        &[[half - 26.0, -b + 0.6], [half - 26.0, b - 0.6]],
        deck + 6.0,
    );
    m.structure(Structure::Superstructure);
    m.part(GLASS).cuboid(
        [half - 12.1, -b + 1.6, deck + 7.0],
        [half - 11.9, b - 1.6, deck + 8.5],
    );
    m.part(GLASS).cuboid(
        [half - 24.1, -b + 1.6, deck + 7.0],
        [half - 23.9, b - 1.6, deck + 8.5],
    );
    m
}

/// The supply vessel asset's deck height above its waterline [m].
pub const SUPPLY_VESSEL_DECK_M: f64 = 1.5;

/// How the supply vessel asset is placed for a deck of `deck`'s size: its
/// scale along x, y, z and its lift along its hull's z [m] (the asset's deck
/// to the deck's freeboard). The drawing and the solids use it alike.
pub fn supply_vessel_placement(deck: &crate::model::DeckModel) -> ([f64; 3], f64) {
    let [l, b] = SUPPLY_VESSEL_SIZE_M;
    (
        [deck.length_m / l, deck.beam_m / b, 1.0],
        deck.height_m - SUPPLY_VESSEL_DECK_M,
    )
}

/// Everything that collides, from the drawn assets: the crane vessel's
/// solids, the supply vessel's placed as it is drawn for `supply` (its
/// deck), the crane's links as the convex hulls of their meshes.
pub fn structures(supply: Option<&crate::model::DeckModel>) -> StructuresModel {
    let supply_vessel = supply.map_or_else(Vec::new, |deck| {
        let ([sx, sy, sz], lift) = supply_vessel_placement(deck);
        supply_vessel()
            .solids
            .into_iter()
            .map(|s| Solid {
                structure: s.structure,
                shape: s.shape.map(|[x, y, z]| [sx * x, sy * y, sz * z + lift]),
            })
            .collect()
    });
    let meshes = all();
    let mesh = |name: &str| {
        meshes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, m)| m.vertices().collect::<Vec<_>>())
            .unwrap_or_default()
    };
    let links = Link::ALL
        .into_iter()
        .map(|link| {
            let name = match link {
                Link::King => "king",
                Link::Boom => "boom",
                Link::Jib => "jib",
                Link::MainBarrel => "main_barrel",
                Link::MainRod => "main_rod",
                Link::KnuckleBarrel => "knuckle_barrel",
                Link::KnuckleRod => "knuckle_rod",
            };
            (link, mesh(name))
        })
        .collect();
    StructuresModel {
        crane_vessel: vessel().solids,
        supply_vessel,
        crane: CraneSolids { links },
    }
}

/// Every asset as `(name, mesh)`, from the reference parameters.
pub fn all() -> Vec<(&'static str, Mesh)> {
    let c = reference_crane();
    let (mb, mr, ms) = REFERENCE_MAIN_CYLINDER_M;
    let (kb, kr, ks) = REFERENCE_KNUCKLE_CYLINDER_M;
    vec![
        ("vessel", vessel()),
        ("king", king()),
        ("boom", boom()),
        ("jib", jib()),
        (
            "main_barrel",
            barrel(mb, c.main_cylinders.closed_length_m - 0.3),
        ),
        ("main_rod", rod(mr, ms + 0.4)),
        (
            "knuckle_barrel",
            barrel(kb, c.knuckle_cylinders.closed_length_m - 0.3),
        ),
        ("knuckle_rod", rod(kr, ks + 0.4)),
        ("hook", hook()),
        ("rope", rope()),
        ("container", container()),
        ("supply_vessel", supply_vessel()),
        ("marker", marker()),
        ("path", path()),
        ("impact", impact()),
    ]
}

/// Writes every asset as `NAME.glb` into `dir` (atomically, each).
pub fn write_all(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for (name, mesh) in all() {
        let path = dir.join(format!("{name}.glb"));
        crate::output::write_atomic(&path, &glb::to_glb(name, &mesh))?;
        written.push(path);
    }
    Ok(written)
}
