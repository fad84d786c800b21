//! The chain's inside: each luffing loop's pin geometry, the bodies' frames
//! and inertias along the chain, and Kane's mass matrix and bias terms with
//! their 3×3 solve.
#[allow(clippy::wildcard_imports)]
use super::*;

/// One luffing loop's pin geometry in the parent's plane coordinates (x, z):
/// the joint pin `P`, the base pin `B` on the parent, the rod pin `r` on the
/// child; the pin-to-pin vector is `d(a) = P + R(a)·r − B`.
#[derive(Debug, Clone, Copy)]
pub(super) struct PinLoop {
    pub(super) joint: [f64; 2],
    pub(super) rod_pin: [f64; 2],
    pub(super) base_pin: [f64; 2],
    pub(super) closed_m: f64,
}

/// A loop at one joint angle: the pin-to-pin length and the cylinder axis's
/// angle in the parent's plane, with their derivatives by the joint angle.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LoopAt {
    pub(super) length_m: f64,
    /// dL/da [m/rad].
    pub(super) dlength_m: f64,
    pub(super) angle_rad: f64,
    /// dα/da.
    pub(super) dangle: f64,
    /// d²α/da² [1/rad].
    pub(super) ddangle: f64,
}

impl PinLoop {
    pub(super) fn at(&self, a: f64) -> LoopAt {
        let rr = geometry::rotate(self.rod_pin, a);
        let d = [
            self.joint[0] + rr[0] - self.base_pin[0],
            self.joint[1] + rr[1] - self.base_pin[1],
        ];
        // d' = R(a + π/2)·r, d'' = −R(a)·r
        let d1 = [-rr[1], rr[0]];
        let d2 = [-rr[0], -rr[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        let l = l2.sqrt();
        let dot = d[0] * d1[0] + d[1] * d1[1];
        let cross = d[0] * d1[1] - d[1] * d1[0];
        let cross1 = d[0] * d2[1] - d[1] * d2[0];
        LoopAt {
            length_m: l,
            dlength_m: dot / l,
            angle_rad: d[1].atan2(d[0]),
            dangle: cross / l2,
            ddangle: cross1 / l2 - 2.0 * cross * dot / (l2 * l2),
        }
    }
}

/// A point fixed in a frame: world position, velocity, its velocity's
/// partials by q̇ (the Jacobian's columns) and the part of its acceleration
/// not proportional to q̈.
#[derive(Debug, Clone, Copy)]
pub(super) struct Point {
    pub(super) p: DVec3,
    pub(super) v: DVec3,
    pub(super) jv: [DVec3; 3],
    pub(super) a: DVec3,
}

/// A body frame's kinematics in the world: pose, angular velocity, origin
/// velocity, their partials by q̇, and the acceleration terms that do not
/// depend on q̈ (so the acceleration is `J·q̈ + bias`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    pub(super) rot: DQuat,
    pub(super) m: DMat3,
    pub(super) o: DVec3,
    pub(super) w: DVec3,
    pub(super) v: DVec3,
    pub(super) jw: [DVec3; 3],
    pub(super) jv: [DVec3; 3],
    pub(super) aw: DVec3,
    pub(super) av: DVec3,
}

impl Frame {
    pub(super) fn base(b: &BaseMotion) -> Self {
        let rot = b.pose.rotation;
        Self {
            rot,
            m: DMat3::from_quat(rot),
            o: b.pose.translation,
            w: b.angvel_rad_s,
            v: b.linvel_m_s,
            jw: [DVec3::ZERO; 3],
            jv: [DVec3::ZERO; 3],
            aw: b.angacc_rad_s2,
            av: b.linacc_m_s2,
        }
    }

    /// A child on a revolute joint at `at` (this frame), turned by `rel`
    /// relative to this frame about `axis` (this frame) at the rate
    /// `Σ partial_j·q̇_j = rate`; `acc_bias` is the part of the joint's
    /// acceleration not proportional to q̈ (`α''·θ̇²` for a cylinder axis).
    pub(super) fn revolute(
        &self,
        at: DVec3,
        rel: DQuat,
        axis: DVec3,
        partial: [f64; 3],
        rate: f64,
        acc_bias: f64,
    ) -> Frame {
        let rot = self.rot * rel;
        let rho = self.m * at;
        let u = self.m * axis;
        let spin = u * rate;
        Frame {
            rot,
            m: DMat3::from_quat(rot),
            o: self.o + rho,
            w: self.w + spin,
            v: self.v + self.w.cross(rho),
            jw: std::array::from_fn(|j| self.jw[j] + u * partial[j]),
            jv: std::array::from_fn(|j| self.jv[j] + self.jw[j].cross(rho)),
            aw: self.aw + u * acc_bias + self.w.cross(spin),
            av: self.av + self.aw.cross(rho) + self.w.cross(self.w.cross(rho)),
        }
    }

    pub(super) fn point(&self, local: DVec3) -> Point {
        let rho = self.m * local;
        Point {
            p: self.o + rho,
            v: self.v + self.w.cross(rho),
            jv: std::array::from_fn(|j| self.jv[j] + self.jw[j].cross(rho)),
            a: self.av + self.aw.cross(rho) + self.w.cross(self.w.cross(rho)),
        }
    }

    /// A frame turning with `turning` whose origin is the point `at` of another body.
    pub(super) fn riding(turning: &Frame, at: &Point) -> Frame {
        Frame {
            o: at.p,
            v: at.v,
            jv: at.jv,
            av: at.a,
            ..*turning
        }
    }

    pub(super) fn pose(&self) -> Pose {
        Pose::from_parts(self.o, self.rot)
    }
}

/// Mass properties of one body in its frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Inertia {
    pub(super) mass_kg: f64,
    pub(super) com_m: DVec3,
    pub(super) principal_kg_m2: DVec3,
}

impl Inertia {
    pub(super) fn of(b: &BodyModel) -> Self {
        Self {
            mass_kg: b.mass_kg,
            com_m: DVec3::from_array(b.com_m),
            principal_kg_m2: DVec3::from_array(b.inertia_kg_m2),
        }
    }

    pub(super) fn axial(b: &AxialBodyModel, com_sign: f64) -> Self {
        Self {
            mass_kg: b.mass_kg,
            com_m: DVec3::new(com_sign * b.com_from_pin_m, 0.0, 0.0),
            principal_kg_m2: DVec3::new(
                b.axial_inertia_kg_m2,
                b.transverse_inertia_kg_m2,
                b.transverse_inertia_kg_m2,
            ),
        }
    }

    /// World inertia tensor about the CoM in a frame with rotation `m`.
    pub(super) fn world(&self, m: &DMat3) -> DMat3 {
        *m * DMat3::from_diagonal(self.principal_kg_m2) * m.transpose()
    }
}

/// One cylinder pair: its loop, the cylinders' lateral positions and bodies.
#[derive(Debug, Clone)]
/// The pair's cylinders move alike, offset along the pin axis and symmetric
/// about the luffing plane, so their barrels (and their rods) are one body in
/// the plane: n times the mass, n times the inertia plus `m·Σy²` about the two
/// axes across the pin axis (the offsets' first moments cancel). Exact for the
/// dynamics; [`Mechanics::poses`] places each cylinder at its own offset.
pub(super) struct PairGeometry {
    pub(super) pin_loop: PinLoop,
    pub(super) lateral_m: Vec<f64>,
    pub(super) barrel: Inertia,
    pub(super) rod: Inertia,
}

impl Inertia {
    /// `count` copies of this body at the lateral offsets `y` along the frame's y.
    pub(super) fn spread(&self, y: &[f64]) -> Self {
        let n = y.len() as f64;
        let second = self.mass_kg * y.iter().map(|y| y * y).sum::<f64>();
        Self {
            mass_kg: n * self.mass_kg,
            com_m: self.com_m,
            principal_kg_m2: n * self.principal_kg_m2 + DVec3::new(second, 0.0, second),
        }
    }
}

impl PairGeometry {
    pub(super) fn new(joint: [f64; 2], model: &CylinderPairModel, count: usize) -> Self {
        // one cylinder lies in the luffing plane; several spread evenly over ±offset
        let side = |i: usize| {
            if count == 1 {
                0.0
            } else {
                -1.0 + 2.0 * i as f64 / (count - 1) as f64
            }
        };
        let lateral: Vec<f64> = (0..count)
            .map(|i| side(i) * model.lateral_offset_m)
            .collect();
        Self {
            pin_loop: PinLoop {
                joint,
                rod_pin: model.rod_pin_m,
                base_pin: model.base_pin_m,
                closed_m: model.closed_length_m,
            },
            barrel: Inertia::axial(&model.barrel, 1.0).spread(&lateral),
            rod: Inertia::axial(&model.rod, -1.0).spread(&lateral),
            lateral_m: lateral,
        }
    }

    /// The barrel and rod frames of the pair (in the luffing plane), whose
    /// parent is `parent` and child `child`, for the loop at joint angle state
    /// `at`, the joint being q's `joint` component moving at `rate`.
    pub(super) fn frames(
        &self,
        parent: &Frame,
        child: &Frame,
        at: &LoopAt,
        joint: usize,
        rate: f64,
    ) -> (Frame, Frame) {
        let mut partial = [0.0; 3];
        partial[joint] = at.dangle;
        let (b, r) = (self.pin_loop.base_pin, self.pin_loop.rod_pin);
        let barrel = parent.revolute(
            DVec3::new(b[0], 0.0, b[1]),
            elevation(at.angle_rad),
            -DVec3::Y,
            partial,
            at.dangle * rate,
            at.ddangle * rate * rate,
        );
        let pin = child.point(DVec3::new(r[0], 0.0, r[1]));
        let rod = Frame::riding(&barrel, &pin);
        (barrel, rod)
    }

    /// Each cylinder's (barrel, rod) poses, at its offset along the pin axis.
    pub(super) fn poses(
        &self,
        (barrel, rod): &(Frame, Frame),
    ) -> [(Pose, Pose); MAX_PAIR_CYLINDERS] {
        let across = barrel.m * DVec3::Y;
        std::array::from_fn(|i| match self.lateral_m.get(i) {
            Some(&y) => (
                Pose::from_parts(barrel.o + across * y, barrel.rot),
                Pose::from_parts(rod.o + across * y, rod.rot),
            ),
            None => (Pose::IDENTITY, Pose::IDENTITY),
        })
    }
}

/// Every frame of the crane at one state.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frames {
    pub(super) king: Frame,
    pub(super) boom: Frame,
    pub(super) jib: Frame,
    pub(super) main: (Frame, Frame),
    pub(super) knuckle: (Frame, Frame),
    pub(super) main_loop: LoopAt,
    pub(super) knuckle_loop: LoopAt,
}

/// The crane chain's fixed geometry and masses (from the model).
#[derive(Debug, Clone)]
pub(super) struct Chain {
    pub(super) base_in_vessel_m: DVec3,
    pub(super) main_pin_m: DVec3,
    pub(super) knuckle_pin_m: DVec3,
    pub(super) tool_point_m: DVec3,
    pub(super) king: Inertia,
    pub(super) boom: Inertia,
    pub(super) jib: Inertia,
    pub(super) main: PairGeometry,
    pub(super) knuckle: PairGeometry,
}

/// Rotation of a frame whose x axis is elevated by `angle_rad` in the x–z plane.
pub(super) fn elevation(angle_rad: f64) -> DQuat {
    DQuat::from_rotation_y(-angle_rad)
}

impl Chain {
    pub(super) fn frames(&self, base: &BaseMotion, q: &[f64; 3], qd: &[f64; 3]) -> Frames {
        let vessel = Frame::base(base);
        let king = vessel.revolute(
            self.base_in_vessel_m,
            DQuat::from_rotation_z(q[0]),
            DVec3::Z,
            [1.0, 0.0, 0.0],
            qd[0],
            0.0,
        );
        let boom = king.revolute(
            self.main_pin_m,
            elevation(q[1]),
            -DVec3::Y,
            [0.0, 1.0, 0.0],
            qd[1],
            0.0,
        );
        let jib = boom.revolute(
            self.knuckle_pin_m,
            elevation(q[2]),
            -DVec3::Y,
            [0.0, 0.0, 1.0],
            qd[2],
            0.0,
        );
        let main_loop = self.main.pin_loop.at(q[1]);
        let knuckle_loop = self.knuckle.pin_loop.at(q[2]);
        Frames {
            main: self.main.frames(&king, &boom, &main_loop, 1, qd[1]),
            knuckle: self.knuckle.frames(&boom, &jib, &knuckle_loop, 2, qd[2]),
            king,
            boom,
            jib,
            main_loop,
            knuckle_loop,
        }
    }

    /// Every body with its frame.
    pub(super) fn bodies<'a>(
        &'a self,
        f: &'a Frames,
    ) -> impl Iterator<Item = (&'a Frame, &'a Inertia)> {
        [
            (&f.king, &self.king),
            (&f.boom, &self.boom),
            (&f.jib, &self.jib),
            (&f.main.0, &self.main.barrel),
            (&f.main.1, &self.main.rod),
            (&f.knuckle.0, &self.knuckle.barrel),
            (&f.knuckle.1, &self.knuckle.rod),
        ]
        .into_iter()
    }

    /// The mass matrix `M` and the bias `h` (everything but `M·q̈`: vessel
    /// motion, Coriolis and centrifugal terms, gravity) of Kane's equations.
    pub(super) fn equations(&self, f: &Frames) -> ([[f64; 3]; 3], [f64; 3]) {
        let g = DVec3::new(0.0, 0.0, -G);
        let mut m = [[0.0; 3]; 3];
        let mut h = [0.0; 3];
        for (frame, body) in self.bodies(f) {
            let c = frame.point(body.com_m);
            let iw = body.world(&frame.m);
            let lin = (c.a - g) * body.mass_kg;
            let ang = iw * frame.aw + frame.w.cross(iw * frame.w);
            let ijw: [DVec3; 3] = std::array::from_fn(|k| iw * frame.jw[k]);
            for j in 0..3 {
                h[j] += c.jv[j].dot(lin) + frame.jw[j].dot(ang);
                for k in j..3 {
                    m[j][k] += body.mass_kg * c.jv[j].dot(c.jv[k]) + frame.jw[j].dot(ijw[k]);
                }
            }
        }
        // the lower triangle mirrors the upper
        (m[1][0], m[2][0], m[2][1]) = (m[0][1], m[0][2], m[1][2]);
        (m, h)
    }
}

/// Solves the symmetric positive definite 3×3 system `m·x = b` (Cholesky).
pub(super) fn solve3(m: &[[f64; 3]; 3], b: &[f64; 3]) -> [f64; 3] {
    let l00 = m[0][0].sqrt();
    let l10 = m[1][0] / l00;
    let l20 = m[2][0] / l00;
    let l11 = (m[1][1] - l10 * l10).sqrt();
    let l21 = (m[2][1] - l20 * l10) / l11;
    let l22 = (m[2][2] - l20 * l20 - l21 * l21).sqrt();
    let y0 = b[0] / l00;
    let y1 = (b[1] - l10 * y0) / l11;
    let y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}
