//! The solid geometry the load and the crane collide with: the vessels'
//! structures and the crane's links as convex solids, each named for the
//! summaries. Recorded by the very calls that draw the assets
//! (`assets::mesh`), so what is drawn and what is hit cannot disagree.

/// What a solid is part of (its name in impacts and clearances).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Structure {
    /// The hull below the deck (its sides, bow and stern).
    Hull,
    /// The deck's top: a payload on it has landed, not struck.
    Deck,
    /// The bulwark along the deck's edge.
    Bulwark,
    /// Accommodation, bridge, wheelhouse, funnel, mast.
    Superstructure,
    /// The container stack on the crane vessel's deck.
    DeckCargo,
    /// Mooring bollards.
    Bollard,
    /// Deck railings.
    Railing,
    /// The crane's pedestal (the king stands on it).
    Pedestal,
    /// The boom rest (the parked boom lies on it).
    BoomRest,
    /// The supply vessel's cargo rails along its open deck.
    CargoRail,
    /// A link of the crane (king, boom, jib, cylinders).
    Crane,
}

impl Structure {
    /// Its name in summaries and events.
    pub fn name(self) -> &'static str {
        match self {
            Structure::Hull => "hull",
            Structure::Deck => "deck",
            Structure::Bulwark => "bulwark",
            Structure::Superstructure => "superstructure",
            Structure::DeckCargo => "deck cargo",
            Structure::Bollard => "bollards",
            Structure::Railing => "railing",
            Structure::Pedestal => "crane pedestal",
            Structure::BoomRest => "boom rest",
            Structure::CargoRail => "cargo rail",
            Structure::Crane => "crane",
        }
    }

    /// The crane's own supports: its links touch them by design, so they
    /// do not count against the crane's clearance.
    pub fn supports_crane(self) -> bool {
        matches!(self, Structure::Pedestal | Structure::BoomRest)
    }
}

/// A convex solid in its body's frame [m].
#[derive(Debug, Clone, PartialEq)]
pub enum SolidShape {
    /// An axis-aligned box.
    Cuboid {
        /// Lower corner.
        min_m: [f64; 3],
        /// Upper corner.
        max_m: [f64; 3],
    },
    /// The convex hull of these points.
    Convex(Vec<[f64; 3]>),
}

impl SolidShape {
    /// The shape with every point mapped by `f` (an affine map that keeps a
    /// box axis-aligned: a scale along the axes and a shift).
    pub fn map(&self, f: impl Fn([f64; 3]) -> [f64; 3]) -> SolidShape {
        match self {
            SolidShape::Cuboid { min_m, max_m } => {
                let (a, b) = (f(*min_m), f(*max_m));
                SolidShape::Cuboid {
                    min_m: [0, 1, 2].map(|k| a[k].min(b[k])),
                    max_m: [0, 1, 2].map(|k| a[k].max(b[k])),
                }
            }
            SolidShape::Convex(points) => {
                SolidShape::Convex(points.iter().map(|p| f(*p)).collect())
            }
        }
    }
}

/// One convex solid of a structure.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// What it is part of.
    pub structure: Structure,
    /// Its shape in the body's frame.
    pub shape: SolidShape,
}

/// The crane's links that collide, in the order of [`CraneSolids::links`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Link {
    /// The king.
    King,
    /// The main boom.
    Boom,
    /// The knuckle jib (with the sheave and hook block at its tip).
    Jib,
    /// A main cylinder's barrel.
    MainBarrel,
    /// A main cylinder's rod.
    MainRod,
    /// A knuckle cylinder's barrel.
    KnuckleBarrel,
    /// A knuckle cylinder's rod.
    KnuckleRod,
}

impl Link {
    /// Every link.
    pub const ALL: [Link; 7] = [
        Link::King,
        Link::Boom,
        Link::Jib,
        Link::MainBarrel,
        Link::MainRod,
        Link::KnuckleBarrel,
        Link::KnuckleRod,
    ];

    /// Its name in summaries and events.
    pub fn name(self) -> &'static str {
        match self {
            Link::King => "king",
            Link::Boom => "boom",
            Link::Jib => "jib",
            Link::MainBarrel => "main cylinder",
            Link::MainRod => "main cylinder rod",
            Link::KnuckleBarrel => "knuckle cylinder",
            Link::KnuckleRod => "knuckle cylinder rod",
        }
    }
}

/// The crane's links as convex solids, each the convex hull of its drawn
/// mesh in the link's frame (the frames of `mechanics::CranePoses`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CraneSolids {
    /// Per link (in [`Link::ALL`]'s order) the hull's points [m].
    pub links: Vec<(Link, Vec<[f64; 3]>)>,
}

/// Everything that collides: the crane vessel's structures (vessel frame),
/// the supply vessel's (its hull frame, scaled and lifted as it is drawn),
/// the crane's links.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StructuresModel {
    /// The crane vessel's solids.
    pub crane_vessel: Vec<Solid>,
    /// The supply vessel's solids, with one.
    pub supply_vessel: Vec<Solid>,
    /// The crane's links.
    pub crane: CraneSolids,
}
