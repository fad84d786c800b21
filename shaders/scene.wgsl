// cranetwin scene shader: shadow depth pass, lit meshes, sea surface and sky.
// Linear lighting, tone-mapped and sRGB-encoded here: the targets are plain
// 8-bit (the post pass then reads and blends encoded values, as FXAA expects).

struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,   // xyz: eye [m]; w: one pixel's angle [rad]
    sun_dir: vec4<f32>,      // xyz: unit vector towards the sun; w: time [s]
    sun_colour: vec4<f32>,   // rgb: irradiance scale
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    water_deep: vec4<f32>,   // rgb: deep water colour; w: unused
    // per hull: (centre x, y, cos heading, sin heading), (half length, half beam, bow length, 0)
    waterlines: array<vec4<f32>, 4>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(0) @binding(1) var<storage, read> models: array<mat4x4<f32>>;
@group(0) @binding(2) var shadow_map: texture_depth_2d;
@group(0) @binding(3) var shadow_sampler: sampler_comparison;

struct Waves {
    count: vec4<u32>,                 // x: waves in use
    data: array<vec4<f32>, 64>,       // per wave: (k_x, k_y, ω, a), (φ, 0, 0, 0)
};
@group(0) @binding(4) var<uniform> waves: Waves;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
    @location(3) material: vec2<f32>, // metallic, roughness
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
    @location(3) material: vec2<f32>,
    @location(4) shadow: vec3<f32>,
    @location(5) fog: f32,
};

// ---- shadow pass ----

@vertex
fn vs_shadow(v: VertexIn, @builtin(instance_index) instance: u32) -> @builtin(position) vec4<f32> {
    let world = models[instance] * vec4<f32>(v.position, 1.0);
    return globals.light_view_proj * world;
}

// ---- shared lighting ----

fn sky_colour(dir: vec3<f32>) -> vec3<f32> {
    let up = clamp(dir.z, 0.0, 1.0);
    var c = mix(globals.sky_horizon.rgb, globals.sky_zenith.rgb, sqrt(up));
    // below the horizon: a hazy sea-coloured ground
    if dir.z < 0.0 {
        c = mix(globals.sky_horizon.rgb, globals.water_deep.rgb * 2.0, clamp(-dir.z * 4.0, 0.0, 1.0));
    }
    // sun glow and disc by repeated squaring (pow is slow on software rasterisers)
    let s1 = max(dot(dir, globals.sun_dir.xyz), 0.0);
    let s2 = s1 * s1;
    let s8 = s2 * s2 * s2 * s2;
    let s64 = s8 * s8 * s8 * s8 * s8 * s8 * s8 * s8;
    let s256 = s64 * s64 * s64 * s64;
    c += globals.sun_colour.rgb * (0.06 * s8 + 0.25 * s256);
    return c;
}

// The shadow map's coordinates (u, v, depth) of a point pushed 5 cm along its
// normal. The sun's projection is orthographic, hence affine: computed per
// vertex, it interpolates exactly across a triangle.
fn shadow_coords(world: vec3<f32>, normal: vec3<f32>) -> vec3<f32> {
    let p = globals.light_view_proj * vec4<f32>(world + normal * 0.05, 1.0);
    return vec3<f32>(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5, p.z);
}

fn shadow_factor(c: vec3<f32>) -> f32 {
    // outside the map (and beyond its depth) nothing casts a shadow: the
    // clamp-to-edge sampler then compares against the border's cleared depth
    let inside = all(c.xy >= vec2<f32>(0.0)) && all(c.xy <= vec2<f32>(1.0)) && c.z <= 1.0;
    // one bilinear comparison tap: the sampler's 2×2 PCF softens the edge
    let lit = textureSampleCompareLevel(shadow_map, shadow_sampler, c.xy, c.z - 0.0015);
    return select(1.0, lit, inside);
}

// The haze's share of a point's colour (per vertex: smooth over a triangle).
fn fog_amount(world: vec3<f32>) -> f32 {
    let d = length(world - globals.camera_pos.xyz);
    return clamp(1.0 - exp(-d * 0.0006), 0.0, 1.0);
}

fn fog(colour: vec3<f32>, amount: f32) -> vec3<f32> {
    return mix(colour, globals.sky_horizon.rgb, amount);
}

fn tonemap(x: vec3<f32>) -> vec3<f32> {
    // Narkowicz's ACES fit
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

// Linear light to sRGB's encoding to within a quarter of an 8-bit step: the
// power 1/2.4 fitted by three square roots (after Ian Taylor), the linear
// segment near black exact.
fn encode_srgb(c: vec3<f32>) -> vec3<f32> {
    let s1 = sqrt(c);
    let s2 = sqrt(s1);
    let s3 = sqrt(s2);
    let curve = 0.662002687 * s1 + 0.684122060 * s2 - 0.323583601 * s3 - 0.0225411470 * c;
    return select(curve, 12.92 * c, c < vec3<f32>(0.0031308));
}

// A lit colour as the target stores it: tone-mapped, encoded, opaque.
fn output(c: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(encode_srgb(tonemap(c)), 1.0);
}

fn ggx_specular(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, roughness: f32, f0: vec3<f32>) -> vec3<f32> {
    let h = normalize(v + l);
    let a = max(roughness * roughness, 0.002);
    let nh = max(dot(n, h), 0.0);
    let nl = max(dot(n, l), 0.0);
    let nv = max(dot(n, v), 0.001);
    let q = nh * nh * (a * a - 1.0) + 1.0;
    let d = a * a / (3.14159265 * q * q);
    let k = a / 2.0;
    let g = (nl / (nl * (1.0 - k) + k)) * (nv / (nv * (1.0 - k) + k));
    let m = 1.0 - max(dot(h, v), 0.0);
    let m2 = m * m;
    let f = f0 + (vec3<f32>(1.0) - f0) * (m2 * m2 * m);
    return d * g * f / max(4.0 * nl * nv, 0.001);
}

// One texel, one comparison: hard-edged, for the sea, whose own ripples hide
// the edge (a filtered comparison costs four fetches and a blend per pixel).
fn shadow_factor_hard(c: vec3<f32>) -> f32 {
    let size = vec2<i32>(textureDimensions(shadow_map));
    let texel = clamp(vec2<i32>(c.xy * vec2<f32>(size)), vec2<i32>(0), size - vec2<i32>(1));
    let inside = all(c.xy >= vec2<f32>(0.0)) && all(c.xy <= vec2<f32>(1.0)) && c.z <= 1.0;
    let lit = select(0.0, 1.0, c.z - 0.0015 <= textureLoad(shadow_map, texel, 0));
    return select(1.0, lit, inside);
}

// ---- lit meshes ----

@vertex
fn vs_mesh(v: VertexIn, @builtin(instance_index) instance: u32) -> VertexOut {
    let m = models[instance];
    let world = m * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // rigid transforms: the upper 3×3 rotates normals
    out.normal = (m * vec4<f32>(v.normal, 0.0)).xyz;
    out.colour = v.colour;
    out.material = v.material;
    out.shadow = shadow_coords(world.xyz, normalize(out.normal));
    out.fog = fog_amount(world.xyz);
    return out;
}

@fragment
fn fs_mesh(in: VertexOut) -> @location(0) vec4<f32> {
    // front faces only: the pipeline culls back faces
    let n = normalize(in.normal);
    let v = normalize(globals.camera_pos.xyz - in.world);
    let l = globals.sun_dir.xyz;
    let base = in.colour.rgb;
    let metallic = in.material.x;
    let roughness = in.material.y;
    let f0 = mix(vec3<f32>(0.04), base, metallic);
    let nl = max(dot(n, l), 0.0);
    let shadow = shadow_factor(in.shadow);
    let diffuse = base * (1.0 - metallic) * nl;
    let spec = ggx_specular(n, v, l, roughness, f0) * nl;
    var colour = (diffuse + spec) * globals.sun_colour.rgb * shadow;
    // sky ambient: hemisphere light plus a sky reflection for glossy surfaces
    let hemi = mix(globals.water_deep.rgb * 3.0, globals.sky_zenith.rgb, n.z * 0.5 + 0.5);
    colour += base * (1.0 - metallic) * hemi * 0.42;
    let r = reflect(-v, n);
    let m = 1.0 - max(dot(n, v), 0.0);
    let m2 = m * m;
    let fres = f0 + (vec3<f32>(1.0) - f0) * (m2 * m2 * m);
    colour += sky_colour(r) * fres * (1.0 - roughness) * (1.0 - roughness) * 0.9;
    return output(fog(colour, in.fog));
}

// ---- sea surface ----

struct SeaOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) shadow: vec3<f32>,
    @location(3) fog: f32,
    @location(4) ripples: vec4<f32>,
    @location(5) foam: f32,
};

// The sea reaches this far from the camera [m]; beyond it (and above the
// horizon) the grid's vertices gather on this circle.
const SEA_REACH_M: f32 = 5000.0;

// Where the camera ray through `ndc` meets the calm sea plane z = 0.
fn sea_plane_point(ndc: vec2<f32>) -> vec2<f32> {
    let n = globals.inv_view_proj * vec4<f32>(ndc, 0.0, 1.0);
    let f = globals.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    let near = n.xyz / n.w;
    let d = f.xyz / f.w - near;
    let eye = globals.camera_pos.xyz;
    let across = normalize(d.xy + vec2<f32>(1e-9, 0.0));
    let far_point = eye.xy + across * SEA_REACH_M;
    if d.z >= 0.0 {
        return far_point;
    }
    let hit = near.xy - d.xy * (near.z / d.z);
    return select(hit, far_point, length(hit - eye.xy) > SEA_REACH_M);
}

// Distance [m] from `p` to a hull's waterline: straight sides and a square
// stern up to where the bow starts, then an elliptical bow (mapped onto a
// circle of the half beam). `size`: half length, half beam, bow length.
fn waterline_distance(p: vec2<f32>, pose: vec4<f32>, size: vec4<f32>) -> f32 {
    let d = p - pose.xy;
    let lx = dot(d, pose.zw);
    let ly = abs(dot(d, vec2<f32>(-pose.w, pose.z)));
    let hb = size.y;
    let bow_start = size.x - size.z;
    let bow = length(vec2<f32>((lx - bow_start) * hb / max(size.z, 1e-3), ly)) - hb;
    let centre = 0.5 * (bow_start - size.x);
    let q = abs(vec2<f32>(lx - centre, ly)) - vec2<f32>(0.5 * (bow_start + size.x), hb);
    let body = length(max(q, vec2<f32>(0.0))) + min(max(q.x, q.y), 0.0);
    return select(select(body, bow, lx > bow_start), 1e6, size.x <= 0.0);
}

// Foam where a hull meets the water: strongest at the hull, gone 2.5 m out.
fn foam_amount(p: vec2<f32>) -> f32 {
    let d = min(
        waterline_distance(p, globals.waterlines[0], globals.waterlines[1]),
        waterline_distance(p, globals.waterlines[2], globals.waterlines[3]),
    );
    return 1.0 - smoothstep(0.0, 2.5, d);
}

@vertex
fn vs_sea(@location(0) ndc: vec3<f32>) -> SeaOut {
    let position = sea_plane_point(ndc.xy);
    // the same Airy components as the simulation, faded out far from the vessel
    let t = globals.sun_dir.w;
    let fade = 1.0 - smoothstep(600.0, 1800.0, length(position.xy));
    var h = 0.0;
    var grad = vec2<f32>(0.0);
    for (var i = 0u; i < waves.count.x; i++) {
        let w = waves.data[2u * i];
        let phase = w.x * position.x + w.y * position.y - w.z * t + waves.data[2u * i + 1u].x;
        h += w.w * cos(phase);
        grad -= w.w * sin(phase) * w.xy;
    }
    let p = vec3<f32>(position.xy, h * fade);
    var out: SeaOut;
    out.clip = globals.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    out.normal = normalize(vec3<f32>(-grad * fade, 1.0));
    out.shadow = shadow_coords(p, vec3<f32>(0.0, 0.0, 1.0));
    out.fog = fog_amount(p);
    out.ripples = ripple_detail(p);
    out.foam = foam_amount(p.xy);
    return out;
}

// cos(x) to within 0.03: the period folded onto t ∈ [0, 1] and half a
// period's cosine replaced by a smoothstep. A software rasteriser's cos costs
// several times this, and ripples need their shape, not their digits.
fn cos_approx(x: f32) -> f32 {
    let t = abs(2.0 * fract(x * 0.15915494) - 1.0);
    return 2.0 * t * t * (3.0 - 2.0 * t) - 1.0;
}

// One ripple's slope: direction (unit) times a·k·cos(k·(d·p) − ω·t), with ω = √(g·k).
fn ripple(d: vec2<f32>, k: f32, a: f32, p: vec2<f32>, t: f32) -> vec2<f32> {
    return d * (a * k * cos_approx(k * dot(d, p) - sqrt(9.81 * k) * t));
}

// The ripples' wavenumbers [1/m].
const RIPPLE_K = vec4<f32>(0.35, 0.62, 1.1, 1.9);

// How much of each ripple a pixel at `p` resolves: a ripple fades out as the
// pixel's footprint on the water (stretched at grazing angles) grows from a
// quarter to half its wavelength, instead of aliasing into moiré.
fn ripple_detail(p: vec3<f32>) -> vec4<f32> {
    let to_eye = globals.camera_pos.xyz - p;
    let d = length(to_eye);
    let footprint_m = d * globals.camera_pos.w / max(to_eye.z / d, 0.02);
    let cycles = footprint_m * RIPPLE_K * 0.15915494;
    return vec4<f32>(1.0) - smoothstep(vec4<f32>(0.25), vec4<f32>(0.5), cycles);
}

fn ripple_normal(p: vec2<f32>, t: f32, detail: vec4<f32>) -> vec3<f32> {
    // a few small deterministic ripples for the sun's glitter (no geometry),
    // written out with constants: a software rasteriser runs loops over local
    // arrays through memory
    let g = ripple(vec2<f32>(0.8, 0.6), RIPPLE_K.x, 0.045 * detail.x, p, t)
        + ripple(vec2<f32>(-0.3, 0.95), RIPPLE_K.y, 0.025 * detail.y, p, t)
        + ripple(vec2<f32>(0.99, -0.12), RIPPLE_K.z, 0.014 * detail.z, p, t)
        + ripple(vec2<f32>(-0.7, -0.7), RIPPLE_K.w, 0.008 * detail.w, p, t);
    return normalize(vec3<f32>(-g.x, -g.y, 1.0));
}

@fragment
fn fs_sea(in: SeaOut) -> @location(0) vec4<f32> {
    let r = ripple_normal(in.world.xy, globals.sun_dir.w, in.ripples);
    let n = normalize(normalize(in.normal) + vec3<f32>(r.xy, 0.0));
    let v = normalize(globals.camera_pos.xyz - in.world);
    let l = globals.sun_dir.xyz;
    let cos_v = max(dot(n, v), 0.0);
    let m = 1.0 - cos_v;
    let m2 = m * m;
    let fresnel = 0.02 + 0.98 * (m2 * m2 * m);
    let shadow = shadow_factor_hard(in.shadow);
    let refl = sky_colour(reflect(-v, n));
    let body = globals.water_deep.rgb * (0.35 + 0.65 * shadow) + globals.water_deep.rgb * 0.6 * max(dot(n, l), 0.0);
    var colour = mix(body, refl, fresnel);
    colour += ggx_specular(n, v, l, 0.08, vec3<f32>(0.02)) * max(dot(n, l), 0.0) * globals.sun_colour.rgb * shadow;
    // foam: a rough white film, broken into patches that drift with time
    let q = in.world.xy;
    let t = globals.sun_dir.w;
    let patches = cos_approx(1.3 * q.x + 0.7 * q.y + 0.9 * t) * cos_approx(-0.6 * q.x + 1.7 * q.y - 0.6 * t);
    let streaks = clamp((in.foam - 0.45 + 0.4 * patches) * 2.5, 0.0, 1.0);
    let lit = (0.35 + 0.65 * shadow) * max(dot(n, l), 0.0) * globals.sun_colour.rgb + globals.sky_zenith.rgb * 0.6;
    colour = mix(colour, vec3<f32>(0.72, 0.76, 0.78) * lit, streaks * 0.85);
    return output(fog(colour, in.fog));
}

// ---- sky ----

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ray: vec3<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    // one triangle covering the screen, at the far plane; a pinhole camera's
    // ray is affine in screen position, so it is computed per vertex
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let p = uv * 2.0 - vec2<f32>(1.0);
    let near = globals.inv_view_proj * vec4<f32>(p, 0.0, 1.0);
    let far = globals.inv_view_proj * vec4<f32>(p, 1.0, 1.0);
    var out: SkyOut;
    out.clip = vec4<f32>(p, 1.0, 1.0);
    out.ray = far.xyz / far.w - near.xyz / near.w;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    return output(sky_colour(normalize(in.ray)));
}
