//! Guarantees the interactive viewer starts in a real window (under Xvfb,
//! which `make test` installs), runs scripted frames with a valve command set
//! from the command line, writes a screenshot and exits; the screenshot shows
//! the crane scene and the HMI, not a blank window; a session records to MP4
//! and its logged commands replay headless to the same signals.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

#[test]
fn the_viewer_runs_scripted_frames_under_xvfb_and_shows_crane_and_hmi() {
    let dir = tempfile::tempdir().expect("tmp");
    let shot = dir.path().join("view.png");
    view_under_xvfb(
        "1280x800",
        &[
            "--frames".as_ref(),
            "25".as_ref(),
            "--fast".as_ref(),
            "--set".as_ref(),
            "main=1.0,slew=0.8".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    let (width, height, rgb) = cranetwin::output::read_png_rgb(&shot).expect("screenshot written");
    assert_eq!((width, height), (1280, 800));
    let pixel = |x: u32, y: u32| -> [u8; 3] {
        let i = ((y * width + x) * 3) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    let pixels = || rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]);
    // the HMI: egui's dark side panel on the left, with light text on it
    let panel: Vec<_> = (100..700)
        .step_by(7)
        .flat_map(|y| (2..250).step_by(7).map(move |x| (x, y)))
        .collect();
    let dark = panel
        .iter()
        .filter(|&&(x, y)| pixel(x, y).iter().all(|&c| c < 60))
        .count();
    let light = panel
        .iter()
        .filter(|&&(x, y)| pixel(x, y).iter().all(|&c| c > 140))
        .count();
    assert!(
        dark * 10 > panel.len() * 6,
        "a dark HMI panel on the left ({dark}/{})",
        panel.len()
    );
    assert!(light > 5, "text on the HMI panel ({light})");
    // the scene: sky at the top of the 3D view and the crane's yellow somewhere in it
    let sky = pixel(900, 40);
    assert!(
        sky[2] > 150 && sky[2] >= sky[0],
        "sky-coloured top of the 3D view: {sky:?}"
    );
    let yellow = pixels()
        .filter(|p| p[0] > 150 && p[1] > 100 && p[2] < 70 && p[0] > p[2] + 100)
        .count();
    assert!(
        yellow > 200,
        "the crane's yellow is on screen ({yellow} pixels)"
    );
    // and it is a picture, not a blank window
    let mut colours: Vec<[u8; 3]> = pixels().step_by(37).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 500, "{} distinct colours", colours.len());
}

#[test]
fn a_viewer_session_replayed_headless_gives_the_same_signals() {
    let dir = tempfile::tempdir().expect("tmp");
    let (viewer_csv, log, replay_csv) = (
        dir.path().join("v.csv"),
        dir.path().join("log.csv"),
        dir.path().join("r.csv"),
    );
    let video = dir.path().join("session.mp4");
    let scene = view_under_xvfb(
        "800x600",
        &[
            "--frames".as_ref(),
            "12".as_ref(),
            "--fast".as_ref(),
            "--set".as_ref(),
            "main=0.7,knuckle=-0.4,slew=1".as_ref(),
            "--signals".as_ref(),
            viewer_csv.as_os_str(),
            "--log-commands".as_ref(),
            log.as_os_str(),
            "--record".as_ref(),
            video.as_os_str(),
        ],
    );
    let mp4 = std::fs::read(dir.path().join("session.mp4")).expect("the session was recorded");
    assert!(mp4.len() > 1000 && &mp4[4..8] == b"ftyp", "an MP4");
    let last_t = assert_replays(&scene, &log, &viewer_csv, &replay_csv);
    assert!(last_t > 1.0, "the session ran: t = {last_t}");
}

#[test]
fn a_real_time_session_with_commands_changed_mid_way_replays_bit_for_bit() {
    // real-time pacing: how many steps each frame takes depends on the wall
    // clock; the operator moves the sliders at frames 8 and 20. Whatever the
    // timing was, the logged session replays headless to the same bytes.
    let dir = tempfile::tempdir().expect("tmp");
    let (viewer_csv, log, replay_csv) = (
        dir.path().join("v.csv"),
        dir.path().join("log.csv"),
        dir.path().join("r.csv"),
    );
    let scene = view_under_xvfb(
        "640x480",
        &[
            "--frames".as_ref(),
            "36".as_ref(),
            "--script".as_ref(),
            "8:main=0.8,slew=1;20:main=-0.5,knuckle=1,slew=0".as_ref(),
            "--signals".as_ref(),
            viewer_csv.as_os_str(),
            "--log-commands".as_ref(),
            log.as_os_str(),
        ],
    );
    let log_text = std::fs::read_to_string(&log).expect("log");
    assert!(
        log_text.lines().count() >= 3,
        "the commands changed during the session: {log_text}"
    );
    assert_replays(&scene, &log, &viewer_csv, &replay_csv);
}

/// Runs `cranetwin view` on the default scene in an Xvfb screen of `size`
/// (also the window size) with `args`; asserts it succeeded; returns the scene.
fn view_under_xvfb(size: &str, args: &[&OsStr]) -> PathBuf {
    let have = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output();
    assert!(
        have.is_ok_and(|o| o.status.success()),
        "xvfb-run is needed for the viewer tests (Debian: apt-get install xvfb xauth; make test installs it)"
    );
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", &format!("-screen 0 {size}x24")])
        .arg(env!("CARGO_BIN_EXE_cranetwin"))
        .arg("view")
        .arg(&scene)
        .args(["--size", size])
        .args(args)
        .output()
        .expect("xvfb-run runs");
    assert!(
        out.status.success(),
        "viewer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    scene
}

/// Replays a viewer's command log headless to the viewer's last signal row and
/// asserts the same bytes; returns that row's time.
fn assert_replays(scene: &Path, log: &Path, viewer_csv: &Path, replay_csv: &Path) -> f64 {
    let viewer = std::fs::read_to_string(viewer_csv).expect("viewer signals");
    let last_t: f64 = viewer
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .expect("a last row");
    let out = Command::new(env!("CARGO_BIN_EXE_cranetwin"))
        .arg("run")
        .arg(scene)
        .arg("--replay")
        .arg(log)
        .args(["--duration", &format!("{last_t}"), "--signals"])
        .arg(replay_csv)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let replay = std::fs::read_to_string(replay_csv).expect("replay signals");
    assert!(
        viewer == replay,
        "the viewer and the headless replay differ"
    );
    last_t
}
