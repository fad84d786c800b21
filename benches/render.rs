//! Offscreen frames per second: render + readback alone at 1280×720 and
//! 1920×1080, and the whole clip pipeline (simulation, render, readback, PNG
//! and MP4 encoding overlapped on the encoder thread and ffmpeg).

use std::path::Path;
use std::time::Instant;

use cranetwin::app::clip::{asset_files, frame_desc};
use cranetwin::app::{RunRequest, default_assets_dir, run};
use cranetwin::mechanics::{Mechanics, still_vessel_pose};
use cranetwin::model::Plant;
use cranetwin::render::Renderer;

fn main() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let model = cranetwin::scene::load(&scene).expect("valid scene");
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane scene")
    };
    let mechanics = Mechanics::new(crane, 1e-3, still_vessel_pose(), model.sea.supply_pose(0.0))
        .expect("builds");
    let poses = mechanics.poses();
    for (w, h) in [(1280, 720), (1920, 1080)] {
        let mut r = Renderer::new(w, h, &asset_files(&default_assets_dir())).expect("renderer");
        let cam = &model.render.cameras[0];
        let n = 30;
        r.render(&frame_desc(&model, &poses, 0.0, cam))
            .expect("warm-up");
        let t0 = Instant::now();
        for k in 0..n {
            r.render(&frame_desc(&model, &poses, k as f64 / 30.0, cam))
                .expect("render");
        }
        let fps = n as f64 / t0.elapsed().as_secs_f64();
        println!(
            "render + readback {w}×{h} on {}: {fps:.1} frames/s",
            r.adapter_name()
        );
    }
    {
        let (w, h) = (1280, 720);
        let dir = tempfile::tempdir().expect("tmp");
        let seconds = 2.0;
        let t0 = Instant::now();
        run(&RunRequest {
            scene: scene.clone(),
            duration_s: Some(seconds),
            frames: Some(dir.path().join("frames")),
            video: Some(dir.path().join("clip.mp4")),
            fps: Some(30),
            size: Some((w, h)),
            ..RunRequest::default()
        })
        .expect("clip");
        let frames = seconds * 30.0 + 1.0;
        println!(
            "whole clip pipeline {w}×{h} (sim + render + PNG + MP4): {:.1} frames/s",
            frames / t0.elapsed().as_secs_f64()
        );
    }
}
