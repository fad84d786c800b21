// cranetwin scene shader: shadow depth pass, lit meshes, sea surface and sky.
// Linear lighting; the render target is sRGB, so the hardware encodes.

struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,   // xyz: eye [m]
    sun_dir: vec4<f32>,      // xyz: unit vector towards the sun; w: time [s]
    sun_colour: vec4<f32>,   // rgb: irradiance scale
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    water_deep: vec4<f32>,   // rgb: deep water colour; w: shadow map texel size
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

fn shadow_factor(world: vec3<f32>, normal: vec3<f32>) -> f32 {
    let biased = world + normal * 0.05;
    let p = globals.light_view_proj * vec4<f32>(biased, 1.0);
    let ndc = p.xyz / p.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z > 1.0 {
        return 1.0;
    }
    // one bilinear comparison tap: the sampler's 2×2 PCF softens the edge
    return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, ndc.z - 0.0015);
}

fn fog(colour: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    let d = length(world - globals.camera_pos.xyz);
    let f = 1.0 - exp(-d * 0.0006);
    return mix(colour, globals.sky_horizon.rgb, clamp(f, 0.0, 1.0));
}

fn tonemap(x: vec3<f32>) -> vec3<f32> {
    // Narkowicz's ACES fit
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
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
    return out;
}

@fragment
fn fs_mesh(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let v = normalize(globals.camera_pos.xyz - in.world);
    let l = globals.sun_dir.xyz;
    let base = in.colour.rgb;
    let metallic = in.material.x;
    let roughness = in.material.y;
    let f0 = mix(vec3<f32>(0.04), base, metallic);
    let nl = max(dot(n, l), 0.0);
    let shadow = shadow_factor(in.world, n);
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
    return vec4<f32>(tonemap(fog(colour, in.world)), 1.0);
}

// ---- sea surface ----

struct SeaOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_sea(@location(0) position: vec3<f32>) -> SeaOut {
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
    return out;
}

fn ripple_normal(p: vec2<f32>, t: f32) -> vec3<f32> {
    // a few small deterministic ripples for the sun's glitter (no geometry)
    var g = vec2<f32>(0.0);
    let dirs = array<vec2<f32>, 4>(
        vec2<f32>(0.8, 0.6), vec2<f32>(-0.3, 0.95), vec2<f32>(0.99, -0.12), vec2<f32>(-0.7, -0.7)
    );
    let k = array<f32, 4>(0.35, 0.62, 1.1, 1.9);
    let a = array<f32, 4>(0.045, 0.025, 0.014, 0.008);
    for (var i = 0; i < 4; i++) {
        let w = sqrt(9.81 * k[i]);
        let phase = k[i] * dot(dirs[i], p) - w * t;
        g += dirs[i] * (a[i] * k[i] * cos(phase));
    }
    return normalize(vec3<f32>(-g.x, -g.y, 1.0));
}

@fragment
fn fs_sea(in: SeaOut) -> @location(0) vec4<f32> {
    let r = ripple_normal(in.world.xy, globals.sun_dir.w);
    let n = normalize(normalize(in.normal) + vec3<f32>(r.xy, 0.0));
    let v = normalize(globals.camera_pos.xyz - in.world);
    let l = globals.sun_dir.xyz;
    let cos_v = max(dot(n, v), 0.0);
    let m = 1.0 - cos_v;
    let m2 = m * m;
    let fresnel = 0.02 + 0.98 * (m2 * m2 * m);
    let shadow = shadow_factor(in.world, vec3<f32>(0.0, 0.0, 1.0));
    let refl = sky_colour(reflect(-v, n));
    let body = globals.water_deep.rgb * (0.35 + 0.65 * shadow) + globals.water_deep.rgb * 0.6 * max(dot(n, l), 0.0);
    var colour = mix(body, refl, fresnel);
    colour += ggx_specular(n, v, l, 0.08, vec3<f32>(0.02)) * max(dot(n, l), 0.0) * globals.sun_colour.rgb * shadow;
    return vec4<f32>(tonemap(fog(colour, in.world)), 1.0);
}

// ---- sky ----

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    // one triangle covering the screen, at the far plane
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let p = uv * 2.0 - vec2<f32>(1.0);
    var out: SkyOut;
    out.clip = vec4<f32>(p, 1.0, 1.0);
    out.ndc = p;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    let near = globals.inv_view_proj * vec4<f32>(in.ndc, 0.0, 1.0);
    let far = globals.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = normalize(far.xyz / far.w - near.xyz / near.w);
    return vec4<f32>(tonemap(sky_colour(dir)), 1.0);
}
