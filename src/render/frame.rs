//! The plain frame description the renderer draws: what to draw where, seen
//! from where, lit from where. Built by the application from simulation poses.

use glam::{Mat4, Vec3};

/// One mesh instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Index of the mesh in the renderer's mesh list.
    pub mesh: usize,
    /// world_from_mesh transform. It must keep the mesh's handedness (a
    /// positive determinant: rotations, translations, positive scales): back
    /// faces are culled, so a mirrored mesh would show its inside.
    pub world_from_mesh: Mat4,
    /// A line along the mesh's x axis (a rope): the renderer widens its
    /// cross-section (y, z) so that it is at least one pixel wide on screen,
    /// as a thinner one would break up into dots or vanish between pixels.
    pub line: bool,
}

/// A perspective camera, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraDesc {
    /// Eye position [m].
    pub eye_m: Vec3,
    /// Point looked at [m].
    pub target_m: Vec3,
    /// Vertical field of view [rad].
    pub vertical_fov_rad: f32,
}

/// Where a hull meets the water, for the foam band drawn around it: a
/// rounded rectangle on the sea plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waterline {
    /// Centre [m] (world x, y).
    pub centre_m: glam::Vec2,
    /// Heading: the hull's x axis from world x towards world y [rad].
    pub heading_rad: f32,
    /// Half length and half beam at the waterline [m].
    pub half_size_m: glam::Vec2,
    /// Length of the bow's elliptical taper [m] (the stern is square).
    pub bow_length_m: f32,
}

/// Everything one frame shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameDesc {
    /// Simulated time [s] (animates the sea's ripples).
    pub time_s: f64,
    /// The camera.
    pub camera: CameraDesc,
    /// Unit vector towards the sun.
    pub sun_direction: Vec3,
    /// Centre of the shadow map's coverage [m].
    pub shadow_focus_m: Vec3,
    /// Half-size of the shadow map's coverage [m].
    pub shadow_radius_m: f32,
    /// Meshes to draw.
    pub instances: Vec<Instance>,
    /// Sea surface waves, largest first: `[k_x, k_y, ω, amplitude, phase]`
    /// (1/m, 1/m, rad/s, m, rad); the renderer displaces the sea with the
    /// first [`MAX_WAVES`](super::MAX_WAVES).
    pub waves: Vec<[f32; 5]>,
    /// Hulls in the water (the first [`MAX_WATERLINES`](super::MAX_WATERLINES)
    /// get a foam band).
    pub waterlines: Vec<Waterline>,
}
