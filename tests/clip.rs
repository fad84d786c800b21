//! Guarantees offscreen clips are deterministic and honest: the same scene
//! gives the same PNG bytes and MP4 in two runs; rendering, and the frame rate,
//! change no signal; frame k shows t = k/fps; a missing ffmpeg is a clear
//! error that still leaves the frames; bench scenes refuse to render.

use std::path::{Path, PathBuf};
use std::process::Command;

use cranetwin::app::{RunRequest, run};
use cranetwin::sim::{FrameHook, RunOptions};

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn default_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml")
}

fn clip(dir: &Path, fps: u32, video: bool) -> cranetwin::sim::Signals {
    let req = RunRequest {
        scene: default_scene(),
        duration_s: Some(0.5),
        frames: Some(dir.join("frames")),
        video: video.then(|| dir.join("clip.mp4")),
        fps: Some(fps),
        size: Some((320, 180)),
        camera: Some("cylinders".into()),
        ..RunRequest::default()
    };
    match run(&req) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    }
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| {
            let p = e.expect("entry").path();
            (
                p.file_name().expect("name").to_string_lossy().into_owned(),
                std::fs::read(&p).expect("read"),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn same_scene_same_bytes_and_signals_independent_of_rendering() {
    let (a, b) = (
        tempfile::tempdir().expect("tmp"),
        tempfile::tempdir().expect("tmp"),
    );
    let sa = clip(a.path(), 10, true);
    let sb = clip(b.path(), 10, true);
    let (fa, fb) = (
        files(&a.path().join("frames")),
        files(&b.path().join("frames")),
    );
    assert_eq!(fa.len(), 6, "frames at t = 0, 0.1, …, 0.5");
    assert!(fa == fb, "PNG frames differ between runs");
    assert_eq!(fa[0].0, "frame_000000.png");
    let (va, vb) = (
        std::fs::read(a.path().join("clip.mp4")).expect("mp4"),
        std::fs::read(b.path().join("clip.mp4")).expect("mp4"),
    );
    assert!(va.len() > 1000 && &va[4..8] == b"ftyp", "an MP4 file");
    assert!(va == vb, "MP4 bytes differ between runs");
    assert!(!a.path().join("clip.mp4.part").exists());
    // signals: with and without rendering, and at another frame rate, bit-identical
    let plain = match run(&RunRequest {
        scene: default_scene(),
        duration_s: Some(0.5),
        ..RunRequest::default()
    }) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    };
    let c = tempfile::tempdir().expect("tmp");
    let sc = clip(c.path(), 60, false);
    assert_eq!(sa.to_csv(), plain.to_csv());
    assert_eq!(sb.to_csv(), plain.to_csv());
    assert_eq!(sc.to_csv(), plain.to_csv());
}

#[test]
fn frame_k_shows_the_crane_as_it_is_at_t_equal_k_over_fps() {
    // a moving deck (regular wave, no ramp) and a slewing king: the tool point
    // moves every step, so a frame from the wrong time shows the wrong pose
    let text = "[scene]\nname = \"frames\"\nduration_s = 0.3\n\
        [solver]\noutput_interval_s = 0.001\n[crane]\n\
        [actuators.slew.command]\nprogram = \"constant\"\nvalue = 1.0\n\
        [sea]\nkind = \"regular\"\nheight_m = 4.0\nperiod_s = 9.0\ndirection_deg = 60.0\nramp_s = 0.0\n";
    let model = cranetwin::scene::load_str(text, Path::new("frames.toml")).expect("valid");
    let mut seen = Vec::new();
    let mut on_frame = |k: u64, t: f64, p: &cranetwin::mechanics::CranePoses| {
        seen.push((k, t, p.tool_point_m.to_array()));
        Ok(())
    };
    let mut progress = |_f: f64| {};
    let mut options = RunOptions {
        duration_s: 0.3,
        progress: &mut progress,
        frames: Some(FrameHook {
            fps: 30,
            on_frame: &mut on_frame,
        }),
        external: None,
        replay: None,
        state: Default::default(),
        interrupt: None,
        sink: None,
        stream_only: false,
        placement: None,
    };
    let signals = cranetwin::sim::run(&model, &mut options)
        .map_err(|(_, e)| e)
        .expect("runs");
    // the physics state every 1 ms step, from the signals
    let tool: Vec<[f64; 3]> = (0..signals.len())
        .map(|i| {
            let r = signals.row(i);
            let c = |n: &str| r[signals.column_index(n).expect("column")];
            [c("tool_x_m"), c("tool_y_m"), c("tool_z_m")]
        })
        .collect();
    assert_eq!(seen.len(), 10, "t = 0 … 0.3 s at 30 fps");
    let mut moved = 0.0f64;
    for (i, (k, t, p)) in seen.iter().enumerate() {
        assert_eq!(*k, i as u64);
        assert_eq!(*t, *k as f64 / 30.0);
        // between the steps around t the frame is their linear interpolation
        let s = t / 1e-3;
        let i0 = (s.floor() as usize).min(tool.len() - 2);
        let alpha = s - i0 as f64;
        for d in 0..3 {
            let want = tool[i0][d] + alpha * (tool[i0 + 1][d] - tool[i0][d]);
            assert!(
                (p[d] - want).abs() < 1e-9,
                "frame {k} (t = {t}): tool {d} = {} vs the state at t {want}",
                p[d]
            );
        }
        moved = moved.max((p[2] - seen[0].2[2]).abs());
        // one step earlier or later would be visibly different
        let step_change = (tool[i0 + 1][2] - tool[i0][2]).abs();
        assert!(
            i == 0 || step_change > 1e-7,
            "the tool point moves each step"
        );
    }
    assert!(moved > 1e-3, "the tool point moved {moved} m over the clip");
}

#[test]
fn missing_ffmpeg_is_a_clear_error_and_frames_are_kept() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = Command::new(BIN)
        .arg("run")
        .arg(default_scene())
        .args([
            "--duration",
            "0.1",
            "--fps",
            "10",
            "--size",
            "160x90",
            "--frames",
        ])
        .arg(dir.path().join("frames"))
        .arg("--video")
        .arg(dir.path().join("clip.mp4"))
        .env("PATH", "/nonexistent")
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ffmpeg is not installed") && err.contains("PNG frames were"),
        "{err}"
    );
    assert_eq!(files(&dir.path().join("frames")).len(), 2);
    assert!(!dir.path().join("clip.mp4").exists());
}

#[test]
fn bench_scenes_and_bad_clip_options_are_refused() {
    let bench = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thesis_test1.toml");
    for args in [
        vec![
            "run",
            bench.to_str().expect("utf8"),
            "--frames",
            "/tmp/cranetwin-never",
        ],
        vec![
            "run",
            default_scene().to_str().expect("utf8"),
            "--size",
            "12x9",
            "--frames",
            "/tmp/cranetwin-never",
        ],
        vec![
            "run",
            default_scene().to_str().expect("utf8"),
            "--camera",
            "nope",
            "--frames",
            "/tmp/cranetwin-never",
        ],
    ] {
        let out = Command::new(BIN).args(&args).output().expect("runs");
        assert!(!out.status.success(), "{args:?}");
        assert!(!Path::new("/tmp/cranetwin-never").exists());
    }
}

#[test]
fn a_headless_render_prints_no_errors() {
    // without XDG_RUNTIME_DIR (a headless shell, CI) Mesa's device-selection
    // layer used to print `error: XDG_RUNTIME_DIR is invalid or not set` twice;
    // the command line itself must keep it quiet, so no NODEVICE_SELECT is given
    let dir = tempfile::tempdir().expect("tmp");
    let out = Command::new(BIN)
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("NODEVICE_SELECT")
        .args([
            "run",
            default_scene().to_str().expect("utf8"),
            "--duration",
            "0.1",
            "--fps",
            "10",
            "--size",
            "160x90",
            "--frames",
        ])
        .arg(dir.path().join("frames"))
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.to_lowercase().contains("error"),
        "a successful headless render printed: {stderr}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path().join("frames"))
            .expect("frames")
            .count(),
        2
    );
}
