//! What the model says of rendering: the renderer's quality settings (the
//! renderer itself is `crate::render`'s, wgpu only).

/// Shadow map sizes a renderer accepts [px per side].
pub const SHADOW_MAP_PX: std::ops::RangeInclusive<u32> = 256..=4096;

/// How the frame's edges are anti-aliased: chosen by measured cost for equal
/// quality (docs/rendering.md gives the FLIP scores against a supersampled
/// reference and the frame rates on lavapipe).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Antialiasing {
    /// One sample per pixel: geometric edges are stair-stepped, while the
    /// shading is prefiltered (the sea's ripples fade below a pixel) and ropes
    /// are drawn at least a pixel wide. FLIP rates it as close to the
    /// supersampled frame as four-sample MSAA at half the cost: the default.
    #[default]
    None,
    /// One sample per pixel, then FXAA's edge-directed blend (`shaders/post.wgsl`).
    Fxaa,
    /// Four samples per pixel, resolved.
    Msaa4,
}

/// The renderer's quality settings: what they cost and what they look like
/// is measured by `cargo bench --bench render` (docs/rendering.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quality {
    /// Anti-aliasing.
    pub antialiasing: Antialiasing,
    /// The sun's shadow map, pixels per side (a power of two in
    /// [`SHADOW_MAP_PX`]); it covers ±62 m around the crane.
    pub shadow_map_px: u32,
}

impl Default for Quality {
    fn default() -> Self {
        Self {
            antialiasing: Antialiasing::default(),
            shadow_map_px: 1024,
        }
    }
}

impl Antialiasing {
    /// Every choice, in the order the scene key documents them.
    pub const ALL: [Antialiasing; 3] = [Self::None, Self::Fxaa, Self::Msaa4];

    /// The scene key's value.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Fxaa => "fxaa",
            Self::Msaa4 => "msaa4",
        }
    }
}
