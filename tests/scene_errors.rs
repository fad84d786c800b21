//! Guarantees bad scene files and bad command lines are refused before anything
//! runs, with `file:line:col: message (key path)`, a non-zero exit, and no
//! output file left behind.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn base_scene() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thesis_test1.toml"))
        .expect("scene readable")
}

/// Writes `text` as a scene in a fresh folder; returns (folder, scene path).
fn scene_with(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).expect("write scene");
    (dir, path)
}

/// Runs `cranetwin run` on the scene with outputs in its folder; asserts
/// failure, no outputs, and returns stderr.
fn run_fails(text: &str) -> String {
    let (dir, path) = scene_with(text);
    let csv = dir.path().join("out.csv");
    let plots = dir.path().join("plots");
    let out = Command::new(BIN)
        .args(["run", path.to_str().expect("utf8"), "--signals"])
        .arg(&csv)
        .arg("--plots")
        .arg(&plots)
        .output()
        .expect("binary runs");
    assert!(!out.status.success(), "must fail");
    assert!(!csv.exists(), "no partial CSV");
    assert!(!plots.exists(), "no plots folder");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("read dir")
        .map(|e| e.expect("entry").file_name())
        .filter(|n| n != "bad.toml")
        .collect();
    assert!(leftovers.is_empty(), "nothing written: {leftovers:?}");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

#[test]
fn unknown_key_is_located() {
    let text = base_scene().replace("stroke_m = 3.07", "stroke_m = 3.07\nstrok_m = 3.0");
    let err = run_fails(&text);
    let line = line_of(&text, "strok_m = 3.0");
    assert!(err.contains(&format!("bad.toml:{line}:1:")), "{err}");
    assert!(err.contains("strok_m"), "{err}");
}

#[test]
fn rod_not_smaller_than_bore() {
    let text = base_scene().replace("rod_m = 0.18", "rod_m = 0.30");
    let err = run_fails(&text);
    let line = line_of(&text, "rod_m = 0.30");
    assert!(err.contains(&format!("bad.toml:{line}:9:")), "{err}");
    assert!(
        err.contains("actuators.main.rod_m") && err.contains("smaller than the bore"),
        "{err}"
    );
}

#[test]
fn nan_and_out_of_range_commands_all_reported() {
    let text = base_scene()
        .replace("y1 = 0.6", "y1 = nan")
        .replace("y3 = -0.5", "y3 = -1.5");
    let err = run_fails(&text);
    assert!(
        err.contains(&format!(":{}:6:", line_of(&text, "y1 = nan"))),
        "{err}"
    );
    assert!(
        err.contains(&format!(":{}:6:", line_of(&text, "y3 = -1.5"))),
        "{err}"
    );
    assert!(
        err.contains("actuators.main.command.y1") && err.contains("actuators.main.command.y3"),
        "{err}"
    );
    assert!(err.contains("[-1, 1]"), "{err}");
}

#[test]
fn non_positive_volume() {
    let text = base_scene().replace("stroke_m = 3.07", "stroke_m = 3.07\ndead_volume_a_m3 = 0.0");
    let err = run_fails(&text);
    assert!(
        err.contains("actuators.main.dead_volume_a_m3") && err.contains("> 0"),
        "{err}"
    );
}

#[test]
fn hydraulic_step_must_divide_the_output_interval() {
    let text = base_scene().replace("hydraulic_step_s = 1.0e-4", "hydraulic_step_s = 3.0e-4");
    let err = run_fails(&text);
    assert!(
        err.contains("solver.output_interval_s") && err.contains("whole number"),
        "{err}"
    );
}

#[test]
fn wrong_type_and_bad_enum_are_located() {
    let text = base_scene().replace("mass_kg = 5000.0", "mass_kg = \"heavy\"");
    let err = run_fails(&text);
    assert!(
        err.contains(&format!(":{}:", line_of(&text, "mass_kg = \"heavy\""))),
        "{err}"
    );
    let text = base_scene().replace("program = \"ramp\"", "program = \"rampe\"");
    let err = run_fails(&text);
    assert!(
        err.contains(&format!(":{}:", line_of(&text, "program = \"rampe\""))),
        "{err}"
    );
}

#[test]
fn keys_of_another_program_are_rejected() {
    let text = base_scene().replace("y0 = 0.0", "y0 = 0.0\nvalue = 0.3");
    let err = run_fails(&text);
    assert!(
        err.contains("`value` does not apply to program \"ramp\""),
        "{err}"
    );
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = Command::new(BIN)
        .args(["run", "no/such/scene.toml"])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no/such/scene.toml") && err.contains("cannot read scene file"),
        "{err}"
    );
}

#[test]
fn bad_duration_is_refused() {
    let (_dir, path) = scene_with(&base_scene());
    for d in ["-1", "NaN", "0"] {
        let out = Command::new(BIN)
            .args([
                "run",
                path.to_str().expect("utf8"),
                &format!("--duration={d}"),
            ])
            .output()
            .expect("runs");
        assert!(!out.status.success(), "--duration {d}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--duration"));
    }
}

#[test]
fn check_prints_a_summary_of_a_valid_scene() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thesis_test1.toml");
    let out = Command::new(BIN)
        .arg("check")
        .arg(&scene)
        .output()
        .expect("runs");
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("valid") && s.contains("bore 280 mm") && s.contains("5000 kg"),
        "{s}"
    );
}

#[test]
fn run_writes_signals_and_plots() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/thesis_test1.toml");
    let out = Command::new(BIN)
        .arg("run")
        .arg(&scene)
        .args(["--duration", "10", "--signals"])
        .arg(dir.path().join("s.csv"))
        .arg("--plots")
        .arg(dir.path().join("plots"))
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("s.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1002);
    for f in ["pressure", "flow", "position", "velocity", "force", "valve"] {
        let png = dir.path().join("plots").join(format!("main_{f}.png"));
        let (width, height, _) = cranetwin::output::read_png_rgb(&png).expect("png decodes");
        assert_eq!((width, height), (1200, 700));
    }
}

const CRANE_SCENE: &str = "[scene]\nname = \"c\"\nduration_s = 1.0\n[crane]\n";

/// Asserts that `text` fails, that stderr names `key` at the line of `needle`
/// (column given) and contains `message`.
fn fails_at(text: &str, needle: &str, key: &str, message: &str) {
    let err = run_fails(text);
    let line = line_of(text, needle);
    assert!(
        err.contains(&format!("bad.toml:{line}:")),
        "line {line} of `{needle}`: {err}"
    );
    assert!(err.contains(key), "key {key}: {err}");
    assert!(err.contains(message), "message `{message}`: {err}");
}

#[test]
fn crane_table_errors_are_located() {
    fails_at(
        &format!("{CRANE_SCENE}solver_iterations = 0\n"),
        "solver_iterations = 0",
        "crane.solver_iterations",
        "1..=1000",
    );
    fails_at(
        &format!("{CRANE_SCENE}initial_main_stroke_m = 9.0\n"),
        "initial_main_stroke_m = 9.0",
        "crane.initial_main_stroke_m",
        "beyond the main stroke",
    );
    fails_at(
        &format!("{CRANE_SCENE}tool_point_x_m = -3.0\n"),
        "tool_point_x_m",
        "crane.tool_point_x_m",
        "> 0",
    );
    fails_at(
        &format!("{CRANE_SCENE}[actuators.luffer]\nkind = \"motor\"\n"),
        "[actuators.luffer]",
        "actuators.luffer",
        "`main`, `knuckle`, `slew`, `winch`",
    );
    fails_at(
        &format!("{CRANE_SCENE}[actuators.winch]\nkind = \"motor\"\n"),
        "[actuators.winch]",
        "actuators.winch",
        "needs a [winch] table",
    );
    fails_at(
        &format!("{CRANE_SCENE}[payload]\nmass_kg = 100.0\n"),
        "[payload]",
        "payload",
        "add a [winch] table",
    );
    fails_at(
        &format!("{CRANE_SCENE}[winch]\nrope_length_m = 80.0\n"),
        "rope_length_m",
        "winch.rope_length_m",
        "outside the rope's limits",
    );
    fails_at(
        &format!("{CRANE_SCENE}[hpu]\nmax_flow_lpm = 100.0\n"),
        "max_flow_lpm",
        "hpu.max_flow_lpm",
        "needs model = \"pump\"",
    );
    fails_at(
        &format!("{CRANE_SCENE}[actuators.slew]\nkind = \"cylinder\"\n"),
        "kind = \"cylinder\"",
        "actuators.slew.kind",
        "motor",
    );
}

#[test]
fn camera_and_render_table_errors_are_located() {
    fails_at(
        &format!("{CRANE_SCENE}[render]\nfps = 0\n"),
        "fps = 0",
        "render.fps",
        "1..=240",
    );
    fails_at(
        &format!("{CRANE_SCENE}[render]\nwidth = 8\n"),
        "width = 8",
        "render.width",
        "16..=8192",
    );
    fails_at(
        &format!("{CRANE_SCENE}[render]\nantialiasing = \"msaa8\"\n"),
        "antialiasing",
        "antialiasing",
        "expected one of `none`, `fxaa`, `msaa4`",
    );
    fails_at(
        &format!("{CRANE_SCENE}[render]\nshadow_map_px = 1000\n"),
        "shadow_map_px",
        "render.shadow_map_px",
        "power of two in 256..=4096",
    );
    fails_at(
        &format!(
            "{CRANE_SCENE}[cameras.wide]\nkind = \"orbit\"\ntarget_m = [0.0, 0.0, 5.0]\ndistance_m = -5.0\n"
        ),
        "distance_m = -5.0",
        "distance_m",
        "> 0",
    );
    fails_at(
        &format!(
            "{CRANE_SCENE}[cameras.fish]\nkind = \"fixed\"\neye_m = [50.0, 0.0, 5.0]\ntarget_m = [0.0, 0.0, 5.0]\nfov_deg = 175.0\n"
        ),
        "fov_deg = 175.0",
        "fov_deg",
        "out of range: 1° to 170°",
    );
}

#[test]
fn sea_table_errors_are_located() {
    fails_at(
        &format!("{CRANE_SCENE}[sea]\nkind = \"jonswap\"\nhs_m = 2.0\ntp_s = 8.0\ngamma = 20.0\n"),
        "gamma = 20.0",
        "sea.gamma",
        "out of range: 1 to 10",
    );
    fails_at(
        &format!(
            "{CRANE_SCENE}[sea]\nkind = \"jonswap\"\nhs_m = 2.0\ntp_s = 8.0\ncomponents = 0\n"
        ),
        "components = 0",
        "sea.components",
        "1..=4096",
    );
    fails_at(
        &format!("{CRANE_SCENE}[sea]\nkind = \"jonswap\"\ntp_s = 8.0\n"),
        "[sea]",
        "sea.hs_m",
        "missing",
    );
    fails_at(
        &format!(
            "{CRANE_SCENE}[sea]\nkind = \"regular\"\nheight_m = 2.0\nperiod_s = 8.0\nhs_m = 2.0\n"
        ),
        "hs_m = 2.0",
        "sea.hs_m",
        "does not apply",
    );
    fails_at(
        &format!("{CRANE_SCENE}[vessel]\nroll_period_s = 0.0\n"),
        "roll_period_s = 0.0",
        "vessel.roll_period_s",
        "> 0",
    );
}

#[test]
fn a_path_too_fast_for_its_acceleration_limit_is_located() {
    let scene = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tool_point_square.toml"),
    )
    .expect("scene readable");
    // the second edge in 5 s instead of 22.5: 10 m needs 4·10/5² = 1.6 m/s²
    let text = scene.replace(
        "  [50.0, -20.0, -27.5, 24.0],",
        "  [32.5, -20.0, -27.5, 24.0],",
    );
    assert_ne!(text, scene, "the edge was changed");
    let err = run_fails(&text);
    let line = line_of(&text, "[32.5, -20.0");
    assert!(
        err.contains(&format!("bad.toml:{line}:"))
            && err.contains("needs an acceleration of at least 1.600 m/s²")
            && err.contains("path_accel_m_s2 is 0.2"),
        "{err}"
    );
}

#[test]
fn control_frame_switch_and_window_errors_are_located() {
    let control = "[control]\nmode = \"compensate\"\n";
    fails_at(
        &format!("{CRANE_SCENE}{control}switch_s = 10.0\n"),
        "switch_s = 10.0",
        "control.switch_s",
        "needs switch_frame",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}switch_frame = \"world\"\n"),
        "switch_frame",
        "control.switch_frame",
        "needs switch_s",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}switch_s = 10.0\nswitch_frame = \"supply_heave\"\n"),
        "switch_frame",
        "control.switch_frame",
        "needs a [supply_vessel]",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}frame = \"supply_heave\"\n"),
        "frame = \"supply_heave\"",
        "control.frame",
        "needs a [supply_vessel]",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}measure_from_s = 20.0\nmeasure_until_s = 15.0\n"),
        "measure_until_s",
        "control.measure_until_s",
        "later than measure_from_s",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}slew_compression_feedforward = 1.5\n"),
        "slew_compression_feedforward",
        "control.slew_compression_feedforward",
        "0 to 1",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}slew_weight_model = 2.0\n"),
        "slew_weight_model",
        "control.slew_weight_model",
        "0 to 1.5",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}vertical = \"winch\"\n"),
        "vertical = \"winch\"",
        "control.vertical",
        "needs a [winch]",
    );
    fails_at(
        &format!("{CRANE_SCENE}{control}vertical = \"rope\"\n"),
        "vertical = \"rope\"",
        "control.vertical",
        "arms",
    );
}
