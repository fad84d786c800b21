//! Collision geometry on parry (rapier's geometry crate): the vessels'
//! structures as compounds of convex solids (each with its bounding-volume
//! tree, the broad phase), contact manifolds between the load's shapes and
//! the solids near them (the narrow phase), distances for the clearances.
//! Built once from the model's solids (`model::structures`, recorded by the
//! drawing of the assets); stateless queries, so a restored state continues
//! bit for bit.

use glam::DVec3;
use parry3d_f64::bounding_volume::BoundingVolume;
use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use parry3d_f64::shape::{Compound, Shape, SharedShape};

use crate::model::structures::{Link, Solid, SolidShape, Structure, StructuresModel};

use super::Pose;

/// One vessel's structures.
pub struct VesselSolids {
    /// Every solid (the contacts').
    pub all: Compound,
    /// What each of `all`'s solids is part of.
    pub structures: Vec<Structure>,
    /// The solids the load's clearance counts (not the deck it rests on or
    /// the hull under it: a load over a deck is always near them; their
    /// contacts are landings and impacts), with their structures.
    pub load_clearance: Option<(Compound, Vec<Structure>)>,
    /// The solids the crane's clearance counts (not its pedestal and boom
    /// rest, which it touches by design).
    pub crane_clearance: Option<(Compound, Vec<Structure>)>,
}

fn shape_of(solid: &Solid) -> Option<(Pose, SharedShape)> {
    match &solid.shape {
        SolidShape::Cuboid { min_m, max_m } => {
            let (a, b) = (DVec3::from_array(*min_m), DVec3::from_array(*max_m));
            let h = (b - a) / 2.0;
            (h.min_element() > 0.0).then(|| {
                (
                    Pose::from_translation((a + b) / 2.0),
                    SharedShape::cuboid(h.x, h.y, h.z),
                )
            })
        }
        SolidShape::Convex(points) => {
            let points: Vec<DVec3> = points.iter().map(|p| DVec3::from_array(*p)).collect();
            SharedShape::convex_hull(&points).map(|s| (Pose::IDENTITY, s))
        }
    }
}

fn compound(
    solids: &[Solid],
    keep: impl Fn(Structure) -> bool,
) -> Option<(Compound, Vec<Structure>)> {
    let (shapes, structures): (Vec<_>, Vec<_>) = solids
        .iter()
        .filter(|s| keep(s.structure))
        .filter_map(|s| shape_of(s).map(|shape| (shape, s.structure)))
        .unzip();
    (!shapes.is_empty()).then(|| (Compound::new(shapes), structures))
}

impl VesselSolids {
    /// The compounds of `solids`; `None` when none is a solid.
    pub fn new(solids: &[Solid]) -> Option<Self> {
        let (all, structures) = compound(solids, |_| true)?;
        Some(Self {
            all,
            structures,
            load_clearance: compound(solids, |s| !matches!(s, Structure::Deck | Structure::Hull)),
            crane_clearance: compound(solids, |s| !s.supports_crane()),
        })
    }
}

/// A contact point the narrow phase found: on the load's shape `shape`
/// against the vessel's solid `solid`.
#[derive(Debug, Clone, Copy)]
pub struct Touch {
    /// The load's shape (0: the hook's sphere, 1: the payload's box).
    pub shape: usize,
    /// The vessel's solid (index into its compound).
    pub solid: u32,
    /// The point on the load's shape, world [m].
    pub point_m: DVec3,
    /// The normal from the solid into the load, world.
    pub normal: DVec3,
    /// Signed gap along the normal (negative: penetration) [m].
    pub gap_m: f64,
    /// Identifies the same contact in the next step (shape, solid and the
    /// two features), for the warm start.
    pub key: u64,
}

/// The load's shapes in their body's frame: the hook's sphere at the rope's
/// end and the payload's box (with one).
pub struct LoadShapes {
    /// `(pose in the hook frame, shape)`.
    pub shapes: Vec<(Pose, SharedShape)>,
}

impl LoadShapes {
    /// The hook's sphere of `hook_radius_m` at the origin and the payload's
    /// box of `size_m` centred `centre_z_m` below it.
    pub fn new(hook_radius_m: f64, payload: Option<([f64; 3], f64)>) -> Self {
        let mut shapes = vec![(Pose::IDENTITY, SharedShape::ball(hook_radius_m))];
        if let Some(([a, b, c], z)) = payload {
            shapes.push((
                Pose::from_translation(DVec3::new(0.0, 0.0, z)),
                SharedShape::cuboid(a / 2.0, b / 2.0, c / 2.0),
            ));
        }
        Self { shapes }
    }

    /// The contacts of the load at `body` (its hook-frame pose, world)
    /// with the vessel's solids at `vessel` (world) closer than
    /// `prediction_m`, appended to `out` (at most `max` in all), in a fixed
    /// order: shape, then solid by index, then manifold point.
    pub fn contacts(
        &self,
        body: &Pose,
        (vessel, solids): (&Pose, &VesselSolids),
        prediction_m: f64,
        manifold: &mut ContactManifold<(), ()>,
        (out, max): (&mut Vec<Touch>, usize),
    ) {
        let in_vessel = vessel.inverse() * *body;
        let tree = solids.all.bvh();
        let parts = solids.all.shapes();
        for (k, (local, shape)) in self.shapes.iter().enumerate() {
            let pos1 = in_vessel * *local;
            let aabb = shape.compute_aabb(&pos1).loosened(prediction_m);
            let mut hits: [u32; 64] = [0; 64];
            let mut n = 0;
            for j in tree.intersect_aabb(&aabb) {
                if n < hits.len() {
                    hits[n] = j;
                    n += 1;
                }
            }
            // the tree's order is its own: contacts in solid order
            hits[..n].sort_unstable();
            for &j in &hits[..n] {
                let (pose2, shape2) = &parts[j as usize];
                let pos12 = pos1.inverse() * *pose2;
                manifold.clear();
                manifold.points.clear();
                if DefaultQueryDispatcher
                    .contact_manifold_convex_convex(
                        &pos12,
                        shape.as_ref(),
                        shape2.as_ref(),
                        None,
                        None,
                        prediction_m,
                        manifold,
                    )
                    .is_err()
                {
                    continue;
                }
                let world1 = *vessel * pos1;
                let normal = -(world1.rotation * manifold.local_n1);
                for p in &manifold.points {
                    if out.len() >= max {
                        return;
                    }
                    out.push(Touch {
                        shape: k,
                        solid: j,
                        point_m: world1.transform_point(p.local_p1),
                        normal,
                        gap_m: p.dist,
                        key: ((k as u64) << 56)
                            ^ ((j as u64) << 32)
                            ^ (u64::from(p.fid1.0) << 16).rotate_left(7)
                            ^ u64::from(p.fid2.0),
                    });
                }
            }
        }
    }

    /// How deep the load at `body` is inside the vessel's solids at
    /// `vessel` [m] (the deepest of its shapes), with what it is inside;
    /// `None` clear of them (or just touching).
    pub fn penetration(
        &self,
        body: &Pose,
        vessel: &Pose,
        solids: &VesselSolids,
    ) -> Option<(f64, Structure)> {
        let mut deepest: Option<(f64, Structure)> = None;
        for (local, s) in &self.shapes {
            let pos = *body * *local;
            let Ok(Some(c)) =
                parry3d_f64::query::contact(&pos, s.as_ref(), vessel, &solids.all, 0.0)
            else {
                continue;
            };
            if c.dist < 0.0 && deepest.is_none_or(|(d, _)| -c.dist > d) {
                // the solid it is in: the nearest to the contact's point
                let inside = solids
                    .all
                    .shapes()
                    .iter()
                    .zip(&solids.structures)
                    .map(|((p, sh), st)| {
                        (sh.distance_to_point(&(*vessel * *p), c.point2, true), *st)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(Structure::Hull, |x| x.1);
                deepest = Some((-c.dist, inside));
            }
        }
        deepest
    }

    /// The load's distance to `compound` at `vessel` (0 overlapping) [m].
    pub fn distance(&self, body: &Pose, vessel: &Pose, compound: &Compound) -> f64 {
        self.shapes
            .iter()
            .filter_map(|(local, s)| {
                parry3d_f64::query::distance(&(*body * *local), s.as_ref(), vessel, compound).ok()
            })
            .map(|d| d.distance)
            .fold(f64::INFINITY, f64::min)
    }

    /// The load's distance to the nearest of `solids` (a compound at
    /// `vessel`, with its structures) and what that is [m].
    pub fn clearance(
        &self,
        body: &Pose,
        vessel: &Pose,
        solids: &(Compound, Vec<Structure>),
    ) -> Option<(f64, Structure)> {
        nearest(
            self.shapes
                .iter()
                .map(|(local, s)| (*body * *local, s.as_ref())),
            vessel,
            solids,
        )
    }
}

/// The nearest of `solids` (at `vessel`) to any of `shapes` (world poses):
/// its distance (0 when they overlap) and its structure.
fn nearest<'a>(
    shapes: impl Iterator<Item = (Pose, &'a dyn Shape)>,
    vessel: &Pose,
    (compound, structures): &(Compound, Vec<Structure>),
) -> Option<(f64, Structure)> {
    let mut best: Option<(f64, Structure)> = None;
    for (pose, shape) in shapes {
        let Ok(d) = parry3d_f64::query::distance(&pose, shape, vessel, compound) else {
            continue;
        };
        let structure = structures
            .get(d.subshape2 as usize)
            .copied()
            .unwrap_or(Structure::Hull);
        if best.is_none_or(|(b, _)| d.distance < b) {
            best = Some((d.distance, structure));
        }
    }
    best
}

/// Everything the mechanics collide: both vessels' structures and the
/// crane's links.
pub struct World {
    /// The crane vessel's structures (vessel frame).
    pub crane_vessel: Option<VesselSolids>,
    /// The supply vessel's (its hull frame).
    pub supply_vessel: Option<VesselSolids>,
    /// The crane's links as convex shapes in their frames.
    pub links: Vec<(Link, SharedShape)>,
    /// The farthest point of any link from the crane's base origin, with
    /// the links at their widest (a bound on how fast a link point moves:
    /// this times the sum of the joint rates) [m].
    pub reach_m: f64,
}

impl World {
    /// The collision world of `model`'s solids; `chain_reach_m` how far the
    /// link frames' origins can be from the crane's base origin.
    pub fn new(model: &StructuresModel, chain_reach_m: f64) -> Self {
        let links: Vec<(Link, SharedShape)> = model
            .crane
            .links
            .iter()
            .filter_map(|(link, points)| {
                let points: Vec<DVec3> = points.iter().map(|p| DVec3::from_array(*p)).collect();
                SharedShape::convex_hull(&points).map(|s| (*link, s))
            })
            .collect();
        let extent = model
            .crane
            .links
            .iter()
            .flat_map(|(_, p)| p)
            .map(|p| DVec3::from_array(*p).length())
            .fold(0.0, f64::max);
        Self {
            crane_vessel: VesselSolids::new(&model.crane_vessel),
            supply_vessel: VesselSolids::new(&model.supply_vessel),
            links,
            reach_m: chain_reach_m + extent,
        }
    }

    /// The structures of a deck's vessel.
    pub fn vessel(&self, deck: super::load::Deck) -> Option<&VesselSolids> {
        match deck {
            super::load::Deck::Own => self.crane_vessel.as_ref(),
            super::load::Deck::Supply => self.supply_vessel.as_ref(),
        }
    }

    /// The shape of `link`.
    pub fn link(&self, link: Link) -> Option<&SharedShape> {
        self.links.iter().find(|(l, _)| *l == link).map(|(_, s)| s)
    }

    /// The approach speed of `link` into the crane vessel's structures over
    /// a step of `dt_s` from pose `p0` to `p1` (vessel frame): the deepest
    /// contact point's motion along the contact's normal [m/s], and that
    /// point (vessel frame) [m].
    pub fn approach_m_s(
        &self,
        link: Link,
        (p0, p1): (&Pose, &Pose),
        dt_s: f64,
    ) -> Option<(f64, DVec3)> {
        let (solids, _) = self.crane_vessel.as_ref()?.crane_clearance.as_ref()?;
        let shape = self.link(link)?;
        let c = parry3d_f64::query::contact(p1, shape.as_ref(), &Pose::IDENTITY, solids, 0.0)
            .ok()??;
        let local = p1.inverse_transform_point(c.point1);
        let moved = c.point1 - p0.transform_point(local);
        Some((moved.dot(c.normal1) / dt_s, c.point1))
    }

    /// The crane's clearance to the crane vessel's structures (not its
    /// supports): the nearest distance of the links at `links` (vessel-frame
    /// poses) [m], the link and the structure; `None` without structures.
    pub fn crane_clearance(&self, links: &[(Link, Pose)]) -> Option<(f64, Link, Structure)> {
        let solids = self.crane_vessel.as_ref()?.crane_clearance.as_ref()?;
        let mut best: Option<(f64, Link, Structure)> = None;
        for (link, pose) in links {
            let Some(shape) = self.link(*link) else {
                continue;
            };
            if let Some((d, s)) = nearest(
                std::iter::once((*pose, shape.as_ref())),
                &Pose::IDENTITY,
                solids,
            ) && best.is_none_or(|(b, ..)| d < b)
            {
                best = Some((d, *link, s));
            }
        }
        best
    }
}
