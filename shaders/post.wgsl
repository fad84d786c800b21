// cranetwin post pass: FXAA on the one-sample frame (Lottes' FXAA, the
// "console" variant: four diagonal luma taps give the edge direction, two and
// four filtered taps along it give the blend, the four-tap blend is kept only
// where its luma stays inside the neighbourhood's range). The frame holds
// sRGB-encoded values in a plain 8-bit texture: taps, blends and luma are in
// the encoded (perceptual) space FXAA was tuned for, and cost no decoding.

@group(0) @binding(0) var frame: texture_2d<f32>;
@group(0) @binding(1) var frame_sampler: sampler;

// the blend never reaches further than this many pixels along the edge
const SPAN_MAX: f32 = 1.5;
// the direction's reduction keeps flat areas and faint edges untouched
const REDUCE_MUL: f32 = 0.125;
const REDUCE_MIN: f32 = 0.0078125;

@vertex
fn vs_post(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // one triangle covering the screen
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

fn luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.299, 0.587, 0.114));
}

fn tap(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(frame, frame_sampler, uv, 0.0).rgb;
}

@fragment
fn fs_fxaa(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(frame));
    let texel = 1.0 / vec2<f32>(size);
    let p = vec2<i32>(pixel.xy);
    let hi = size - vec2<i32>(1);
    let centre = textureLoad(frame, p, 0).rgb;
    let nw = luma(textureLoad(frame, clamp(p + vec2<i32>(-1, -1), vec2<i32>(0), hi), 0).rgb);
    let ne = luma(textureLoad(frame, clamp(p + vec2<i32>(1, -1), vec2<i32>(0), hi), 0).rgb);
    let sw = luma(textureLoad(frame, clamp(p + vec2<i32>(-1, 1), vec2<i32>(0), hi), 0).rgb);
    let se = luma(textureLoad(frame, clamp(p + vec2<i32>(1, 1), vec2<i32>(0), hi), 0).rgb);
    let m = luma(centre);
    let lo_l = min(m, min(min(nw, ne), min(sw, se)));
    let hi_l = max(m, max(max(nw, ne), max(sw, se)));
    var dir = vec2<f32>(-((nw + ne) - (sw + se)), (nw + sw) - (ne + se));
    let reduce = max((nw + ne + sw + se) * (0.25 * REDUCE_MUL), REDUCE_MIN);
    let scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2<f32>(-SPAN_MAX), vec2<f32>(SPAN_MAX)) * texel;
    let uv = pixel.xy * texel;
    let two = 0.5 * (tap(uv + dir * (1.0 / 3.0 - 0.5)) + tap(uv + dir * (2.0 / 3.0 - 0.5)));
    let four = two * 0.5 + 0.25 * (tap(uv - dir * 0.5) + tap(uv + dir * 0.5));
    let l4 = luma(four);
    let keep_two = l4 < lo_l || l4 > hi_l;
    // a neighbourhood of low contrast (flat, or texture like the sea's
    // ripples rather than an edge) keeps its own pixel exactly: FXAA's edge
    // thresholds, an eighth of the brightest luma and at least 1/24
    let flat = hi_l - lo_l < max(1.0 / 24.0, hi_l / 8.0);
    return vec4<f32>(select(select(four, two, keep_two), centre, flat), 1.0);
}
