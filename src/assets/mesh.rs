//! Procedural triangle meshes: flat-shaded boxes, prisms, cylinders and lofts,
//! grouped by material. Pure geometry; the GLB writer turns them into files.
//! Every solid a part draws (box, cylinder, a loft's section between two
//! rings, a plate) is recorded as the convex solid the contacts use
//! (`model::structures`), named by the structure being drawn.

use crate::model::structures::{Solid, SolidShape, Structure};

/// A PBR metallic-roughness material (glTF's core model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Name in the glTF file.
    pub name: &'static str,
    /// Linear base colour, RGBA.
    pub base_colour: [f32; 4],
    /// Metallic factor [0, 1].
    pub metallic: f32,
    /// Roughness factor [0, 1].
    pub roughness: f32,
}

/// Triangles of one material, flat shaded (three vertices per triangle).
#[derive(Debug, Clone, Default)]
pub struct Primitive {
    /// Vertex positions [m].
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (unit).
    pub normals: Vec<[f32; 3]>,
    /// The last cylinder's two rings (its solid's points).
    last_rings: Vec<V3>,
}

/// A mesh: primitives with their materials, and the solids they draw.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// `(material, triangles)` in draw order.
    pub parts: Vec<(Material, Primitive)>,
    /// The convex solids drawn, in the mesh's frame.
    pub solids: Vec<Solid>,
    /// The structure being drawn (a crane link's when never set).
    structure: Option<Structure>,
}

/// A part being drawn: its triangles and the mesh's solids.
pub struct Part<'a> {
    prim: &'a mut Primitive,
    solids: &'a mut Vec<Solid>,
    structure: Structure,
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn f32s(v: V3) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

impl Primitive {
    /// Adds a triangle (counter-clockwise seen from outside); degenerate ones are skipped.
    pub fn triangle(&mut self, a: V3, b: V3, c: V3) {
        let n = cross(sub(b, a), sub(c, a));
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len < 1e-12 {
            return;
        }
        let n = f32s([n[0] / len, n[1] / len, n[2] / len]);
        for p in [a, b, c] {
            self.positions.push(f32s(p));
            self.normals.push(n);
        }
    }

    /// Adds a planar quad a-b-c-d (counter-clockwise seen from outside).
    pub fn quad(&mut self, a: V3, b: V3, c: V3, d: V3) {
        self.triangle(a, b, c);
        self.triangle(a, c, d);
    }

    /// An axis-aligned box from `min` to `max`.
    pub fn cuboid(&mut self, min: V3, max: V3) {
        let [x0, y0, z0] = min;
        let [x1, y1, z1] = max;
        self.quad([x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]); // bottom
        self.quad([x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]); // top
        self.quad([x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]); // −y
        self.quad([x0, y1, z0], [x0, y1, z1], [x1, y1, z1], [x1, y1, z0]); // +y
        self.quad([x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]); // −x
        self.quad([x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]); // +x
    }

    /// A closed loft through rings of points: each ring a closed loop
    /// (counter-clockwise seen from the +axis end); caps at both ends.
    pub fn loft(&mut self, rings: &[Vec<V3>]) {
        for w in rings.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let n = a.len();
            for i in 0..n {
                let j = (i + 1) % n;
                self.quad(a[i], a[j], b[j], b[i]);
            }
        }
        if let (Some(first), Some(last)) = (rings.first(), rings.last()) {
            let c0 = centroid(first);
            let c1 = centroid(last);
            for i in 0..first.len() {
                let j = (i + 1) % first.len();
                self.triangle(c0, first[j], first[i]);
                self.triangle(c1, last[i], last[j]);
            }
        }
    }

    /// A capped cylinder along x from `x0` to `x1`, centred at (y, z), `segments` sides.
    pub fn cylinder_x(
        &mut self,
        x0: f64,
        x1: f64,
        centre_yz: [f64; 2],
        radius: f64,
        segments: usize,
    ) {
        // ring (cos, sin) in the (y, z) plane: counter-clockwise seen from +x
        self.cylinder(x0, x1, segments, |x, c, s| {
            [x, centre_yz[0] + radius * c, centre_yz[1] + radius * s]
        });
    }

    /// A capped cylinder along y (a pin or lug) centred at (x, z).
    pub fn cylinder_y(
        &mut self,
        y0: f64,
        y1: f64,
        centre_xz: [f64; 2],
        radius: f64,
        segments: usize,
    ) {
        // ring (x = sin, z = cos): counter-clockwise seen from +y
        self.cylinder(y0, y1, segments, |y, c, s| {
            [centre_xz[0] + radius * s, y, centre_xz[1] + radius * c]
        });
    }

    /// A capped cylinder along z centred at (x, y).
    pub fn cylinder_z(
        &mut self,
        z0: f64,
        z1: f64,
        centre_xy: [f64; 2],
        radius: f64,
        segments: usize,
    ) {
        self.cylinder(z0, z1, segments, |z, c, s| {
            [centre_xy[0] + radius * c, centre_xy[1] + radius * s, z]
        });
    }

    /// A capped prism lofted between two rings; `point(t, cos a, sin a)` places a
    /// ring vertex at axial position `t`.
    fn cylinder(&mut self, t0: f64, t1: f64, segments: usize, point: impl Fn(f64, f64, f64) -> V3) {
        let ring = |t: f64| -> Vec<V3> {
            (0..segments)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / segments as f64;
                    point(t, a.cos(), a.sin())
                })
                .collect()
        };
        let rings = [ring(t0), ring(t1)];
        self.loft(&rings);
        self.last_rings = rings.concat();
    }
}

fn centroid(ring: &[V3]) -> V3 {
    let n = ring.len().max(1) as f64;
    let s = ring.iter().fold([0.0; 3], |acc, p| {
        [acc[0] + p[0], acc[1] + p[1], acc[2] + p[2]]
    });
    [s[0] / n, s[1] / n, s[2] / n]
}

impl Mesh {
    /// The part drawn in `material`, created on first use.
    pub fn part(&mut self, material: Material) -> Part<'_> {
        let i = match self.parts.iter().position(|(m, _)| m.name == material.name) {
            Some(i) => i,
            None => {
                self.parts.push((material, Primitive::default()));
                self.parts.len() - 1
            }
        };
        Part {
            prim: &mut self.parts[i].1,
            solids: &mut self.solids,
            structure: self.structure.unwrap_or(Structure::Crane),
        }
    }

    /// What the following parts' solids are part of.
    pub fn structure(&mut self, structure: Structure) -> &mut Self {
        self.structure = Some(structure);
        self
    }

    /// Every drawn vertex [m].
    pub fn vertices(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        self.parts
            .iter()
            .flat_map(|(_, p)| &p.positions)
            .map(|v| v.map(f64::from))
    }
}

impl Part<'_> {
    fn solid(&mut self, shape: SolidShape) {
        self.solids.push(Solid {
            structure: self.structure,
            shape,
        });
    }

    /// A triangle, drawn only (a surface of a solid recorded otherwise).
    pub fn triangle(&mut self, a: V3, b: V3, c: V3) {
        self.prim.triangle(a, b, c);
    }

    /// A quad, drawn only (a surface of a solid recorded otherwise).
    pub fn quad(&mut self, a: V3, b: V3, c: V3, d: V3) {
        self.prim.quad(a, b, c, d);
    }

    /// A plate: the quad a-b-c-d drawn (its visible face), the solid the
    /// quad and its copy `depth` behind it along `back` (a unit vector).
    pub fn plate(&mut self, [a, b, c, d]: [V3; 4], back: V3, depth: f64) {
        self.prim.quad(a, b, c, d);
        let shift = |p: V3| [0, 1, 2].map(|k| p[k] + depth * back[k]);
        self.solid(SolidShape::Convex(vec![
            a,
            b,
            c,
            d,
            shift(a),
            shift(b),
            shift(c),
            shift(d),
        ]));
    }

    /// The top face of the box from `min` to `max` drawn, the box the solid
    /// (a deck plate: its sides and bottom are inside the hull).
    pub fn slab(&mut self, min: V3, max: V3) {
        let ([x0, y0, _], [x1, y1, z1]) = (min, max);
        self.prim
            .quad([x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]);
        self.solid(SolidShape::Cuboid {
            min_m: min,
            max_m: max,
        });
    }

    /// An axis-aligned box from `min` to `max`.
    pub fn cuboid(&mut self, min: V3, max: V3) {
        self.prim.cuboid(min, max);
        self.solid(SolidShape::Cuboid {
            min_m: min,
            max_m: max,
        });
    }

    /// A closed loft through rings (each convex): the solids are the convex
    /// hulls of each ring and the next.
    pub fn loft(&mut self, rings: &[Vec<V3>]) {
        self.prim.loft(rings);
        for w in rings.windows(2) {
            self.solid(SolidShape::Convex([&w[0][..], &w[1][..]].concat()));
        }
    }

    /// A capped cylinder along x (see [`Primitive::cylinder_x`]).
    pub fn cylinder_x(&mut self, x0: f64, x1: f64, centre_yz: [f64; 2], radius: f64, n: usize) {
        self.prim.cylinder_x(x0, x1, centre_yz, radius, n);
        self.last_loft_solid();
    }

    /// A capped cylinder along y (see [`Primitive::cylinder_y`]).
    pub fn cylinder_y(&mut self, y0: f64, y1: f64, centre_xz: [f64; 2], radius: f64, n: usize) {
        self.prim.cylinder_y(y0, y1, centre_xz, radius, n);
        self.last_loft_solid();
    }

    /// A capped cylinder along z (see [`Primitive::cylinder_z`]).
    pub fn cylinder_z(&mut self, z0: f64, z1: f64, centre_xy: [f64; 2], radius: f64, n: usize) {
        self.prim.cylinder_z(z0, z1, centre_xy, radius, n);
        self.last_loft_solid();
    }

    /// The solid of the cylinder just drawn: the hull of its two rings, the
    /// primitive's last ring pair.
    fn last_loft_solid(&mut self) {
        let rings = std::mem::take(&mut self.prim.last_rings);
        self.solid(SolidShape::Convex(rings));
    }
}
