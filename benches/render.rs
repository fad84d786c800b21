//! Offscreen frames per second and anti-aliasing quality.
//!
//! - render + readback alone at 1280×720 for every anti-aliasing choice and
//!   shadow map size, and at 1920×1080 for the default quality;
//! - each one's FLIP score (mean, 99th percentile) against a 3×3 supersampled
//!   reference (9 samples per pixel, box-filtered in linear light, the finest
//!   shadow map) of the same default-scene frame;
//! - the whole clip pipeline (simulation, render, readback, PNG and MP4
//!   encoding overlapped on the encoder thread and ffmpeg), with and without
//!   PNG frames.
//!
//! `CRANETWIN_BENCH_FRAMES=N` sets the frames per timing (default 60);
//! `CRANETWIN_BENCH_DUMP=DIR` writes the reference and each choice's frame
//! there as PNG.

use std::path::Path;
use std::time::Instant;

use cranetwin::app::clip::{asset_files, frame_desc};
use cranetwin::app::default_assets_dir;
use cranetwin::mechanics::{Mechanics, still_vessel_pose};
use cranetwin::model::{Model, Plant};
use cranetwin::render::{Antialiasing, FrameDesc, Quality, Renderer};

const SSAA: u32 = 3;

fn frames_per_timing() -> usize {
    std::env::var("CRANETWIN_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60)
}

/// Frames per second of `r` rendering the default scene's first camera.
fn render_fps(r: &mut Renderer, desc: &dyn Fn(f64) -> FrameDesc) -> f64 {
    r.render(&desc(0.0)).expect("warm-up");
    let n = frames_per_timing();
    let t0 = Instant::now();
    for k in 0..n {
        r.render(&desc(k as f64 / 30.0)).expect("render");
    }
    n as f64 / t0.elapsed().as_secs_f64()
}

/// RGB8 of an RGBA8 frame.
fn rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// FLIP mean and 99th percentile of `actual` against `reference` (RGB8),
/// and the error map (magma colours, RGB8).
fn flip(reference: &[u8], actual: &[u8], w: u32, h: u32) -> (f32, f32, Vec<u8>) {
    let r = nv_flip::FlipImageRgb8::with_data(w, h, reference);
    let a = nv_flip::FlipImageRgb8::with_data(w, h, actual);
    let err = nv_flip::flip(r, a, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&err);
    let map = err.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    (pool.mean(), pool.get_percentile(0.99, true), map)
}

/// The clip pipeline as `make demo` runs it: the command line in its own
/// process (a process's first renderer; later ones in the same process were
/// measured up to 25 % slower, see docs/rendering.md).
fn clip_fps(scene: &Path, frames_too: bool) -> f64 {
    let dir = tempfile::tempdir().expect("tmp");
    let seconds = 4.0;
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_cranetwin"));
    cmd.arg("run")
        .arg(scene)
        .args(["--duration", &seconds.to_string()])
        .arg("--video")
        .arg(dir.path().join("clip.mp4"))
        .args(["--fps", "30", "--size", "1280x720"])
        .stdout(std::process::Stdio::null());
    if frames_too {
        cmd.arg("--frames").arg(dir.path().join("frames"));
    }
    let t0 = Instant::now();
    let status = cmd.status().expect("cranetwin runs");
    assert!(status.success(), "the clip failed");
    (seconds * 30.0 + 1.0) / t0.elapsed().as_secs_f64()
}

fn main() {
    // SAFETY: first thing in main, before any thread exists.
    #[allow(unsafe_code)]
    unsafe {
        cranetwin::render::quiet_window_system_probe();
    }
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let model: Model = cranetwin::scene::load(&scene).expect("valid scene");
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane scene")
    };
    let mechanics = Mechanics::new(crane, 1e-3, still_vessel_pose(), model.sea.supply_pose(0.0))
        .expect("builds");
    let poses = mechanics.poses();
    let cam = &model.render.cameras[0];
    let desc = |t: f64| frame_desc(&model, &poses, t, cam);
    let files = asset_files(&default_assets_dir());
    let (w, h) = (1280, 720);

    // the reference: 3×3 supersampled, with the finest shadow map
    let best = Quality {
        antialiasing: Antialiasing::None,
        shadow_map_px: *cranetwin::render::SHADOW_MAP_PX.end(),
    };
    let (adapter, reference) = {
        let mut r = Renderer::new((SSAA * w, SSAA * h), &files, best).expect("reference renderer");
        let big = r.render(&desc(0.0)).expect("reference");
        (
            r.adapter_name(),
            cranetwin::render::downsample_srgb(&big, (w, h), SSAA),
        )
    };
    let dump = std::env::var_os("CRANETWIN_BENCH_DUMP").map(std::path::PathBuf::from);
    let save = |name: &str, rgb: &[u8]| {
        if let Some(dir) = &dump {
            std::fs::create_dir_all(dir).expect("dump folder");
            cranetwin::output::write_png_rgb(&dir.join(format!("{name}.png")), w, h, rgb)
                .expect("dump");
        }
    };
    save("reference", &reference);
    println!("on {adapter}, default scene, camera `{}`", cam.name);
    let default = Quality::default();
    let measure = |q: Quality| {
        let mut r = Renderer::new((w, h), &files, q).expect("renderer");
        let frame = rgb(&r.render(&desc(0.0)).expect("frame"));
        let name = format!("{}-{}", q.antialiasing.name(), q.shadow_map_px);
        save(&name, &frame);
        let (mean, p99, map) = flip(&reference, &frame, w, h);
        save(&format!("{name}-flip"), &map);
        let fps = render_fps(&mut r, &desc);
        let mark = if q == default { " (default)" } else { "" };
        println!(
            "render + readback {w}×{h}, {:>5}, shadow map {:>4}²{mark}: {fps:5.1} frames/s; FLIP vs {SSAA}×{SSAA} supersampled: mean {mean:.4}, p99 {p99:.3}",
            q.antialiasing.name(),
            q.shadow_map_px
        );
    };
    for antialiasing in Antialiasing::ALL {
        measure(Quality {
            antialiasing,
            ..default
        });
    }
    for shadow_map_px in [512, 2048, 4096] {
        measure(Quality {
            shadow_map_px,
            ..default
        });
    }
    let mut r = Renderer::new((1920, 1080), &files, default).expect("renderer");
    println!(
        "render + readback 1920×1080, default quality: {:.1} frames/s",
        render_fps(&mut r, &desc)
    );
    drop(r);
    println!(
        "whole clip pipeline {w}×{h} (sim + render + PNG + MP4): {:.1} frames/s",
        clip_fps(&scene, true)
    );
    println!(
        "whole clip pipeline {w}×{h} (sim + render + MP4): {:.1} frames/s",
        clip_fps(&scene, false)
    );
}
