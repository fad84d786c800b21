//! Guarantees the rendered crane and vessel look as reviewed: four views
//! rendered offscreen are compared with the references in `tests/golden/`
//! using NVIDIA FLIP. On failure `NAME-actual.png` and `NAME-difference.png`
//! are written beside the reference. `UPDATE_GOLDEN=1 cargo test --test golden`
//! rewrites the references (look at each picture before committing it).
//! A missing Vulkan adapter fails these tests; `make test` installs lavapipe.

use std::path::{Path, PathBuf};

use cranetwin::app::clip::render_still;
use cranetwin::app::default_assets_dir;
use cranetwin::model::Model;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 360;

// Thresholds, bounded by lavapipe (Mesa llvmpipe, 2-core CI) against itself,
// where the same input renders the same bytes. A GPU's rasteriser differs in
// edge and shadow sampling: we have not calibrated one yet, so a GPU run may
// need the looser bound noted in the README's testing section.
const MEAN_MAX: f32 = 0.01;
const P99_MAX: f32 = 0.2;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn scene(crane: &str, cameras: &str) -> Model {
    let text = format!("[scene]\nname = \"golden\"\nduration_s = 1.0\n[crane]\n{crane}\n{cameras}");
    match cranetwin::scene::load_str(&text, Path::new("golden.toml")) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// FLIP mean and 99th percentile of `actual` against `reference` (RGB8).
fn flip_stats(reference: &[u8], actual: &[u8]) -> (f32, f32, Vec<u8>) {
    let r = nv_flip::FlipImageRgb8::with_data(WIDTH, HEIGHT, reference);
    let a = nv_flip::FlipImageRgb8::with_data(WIDTH, HEIGHT, actual);
    let err = nv_flip::flip(r, a, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&err);
    let vis = err.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    (pool.mean(), pool.get_percentile(0.99, true), vis)
}

fn save(path: &Path, rgb: &[u8]) {
    cranetwin::output::write_png_rgb(path, WIDTH, HEIGHT, rgb).expect("save png");
}

fn check(name: &str, model: &Model, camera: &str) {
    let actual = match render_still(model, camera, WIDTH, HEIGHT, &default_assets_dir()) {
        Ok(px) => rgb(&px),
        Err(e) => panic!("cannot render `{name}`: {e:#}"),
    };
    let reference_path = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        save(&reference_path, &actual);
        return;
    }
    let (_, _, reference) = cranetwin::output::read_png_rgb(&reference_path).unwrap_or_else(|e| {
        panic!(
            "no reference {}: {e:#} (run with UPDATE_GOLDEN=1)",
            reference_path.display()
        )
    });
    let (mean, p99, vis) = flip_stats(&reference, &actual);
    if mean > MEAN_MAX || p99 > P99_MAX {
        save(&golden_dir().join(format!("{name}-actual.png")), &actual);
        save(&golden_dir().join(format!("{name}-difference.png")), &vis);
        panic!(
            "`{name}` differs from its reference: FLIP mean {mean:.4} (max {MEAN_MAX}), p99 {p99:.4} (max {P99_MAX})"
        );
    }
}

const CLOSE_UP: &str = "[cameras.cylinders]\nkind = \"fixed\"\neye_m = [-19.0, -17.0, 10.0]\ntarget_m = [-21.0, -6.0, 10.5]";

#[test]
fn parked_crane() {
    check("parked", &scene("", ""), "overview");
}

#[test]
fn boom_raised() {
    check(
        "boom_raised",
        &scene("initial_main_stroke_m = 2.6", ""),
        "side",
    );
}

#[test]
fn jib_unfolded() {
    check(
        "jib_unfolded",
        &scene(
            "initial_main_stroke_m = 1.6\ninitial_knuckle_stroke_m = 2.1",
            "",
        ),
        "overview",
    );
}

#[test]
fn cylinders_close_up() {
    check(
        "cylinders",
        &scene("initial_main_stroke_m = 1.0", CLOSE_UP),
        "cylinders",
    );
}

#[test]
fn the_comparison_fails_when_the_geometry_changes() {
    // the parked reference against the crane with its boom 0.3 m of stroke up
    let (_, _, reference) =
        cranetwin::output::read_png_rgb(&golden_dir().join("parked.png")).expect("reference");
    let moved = rgb(&render_still(
        &scene("initial_main_stroke_m = 0.3", ""),
        "overview",
        WIDTH,
        HEIGHT,
        &default_assets_dir(),
    )
    .expect("renders"));
    let (mean, p99, _) = flip_stats(&reference, &moved);
    assert!(
        mean > MEAN_MAX || p99 > P99_MAX,
        "a moved boom must fail: mean {mean}, p99 {p99}"
    );
}

#[test]
fn the_same_scene_renders_the_same_bytes() {
    let model = scene("initial_main_stroke_m = 0.7", "");
    let a = render_still(&model, "orbit", WIDTH, HEIGHT, &default_assets_dir()).expect("renders");
    let b = render_still(&model, "orbit", WIDTH, HEIGHT, &default_assets_dir()).expect("renders");
    assert!(a == b, "two renders differ");
}

const LOAD_VIEW: &str = "[cameras.load]\nkind = \"fixed\"\neye_m = [-62.0, -52.0, 24.0]\ntarget_m = [-18.0, -16.0, 8.0]";

#[test]
fn payload_hanging_beside_the_supply_vessel() {
    // hook block, rope and a 20 ft container hanging on 8 m of rope, the
    // supply vessel alongside
    check(
        "payload_hanging",
        &scene(
            &format!(
                "initial_main_stroke_m = 2.5\ninitial_knuckle_stroke_m = 0.5\ninitial_slew_deg = -60.0\n[winch]\nrope_length_m = 8.0\n[payload]\n[supply_vessel]\n{LOAD_VIEW}"
            ),
            "",
        ),
        "load",
    );
}

#[test]
fn container_on_deck_with_a_slack_rope() {
    check(
        "container_on_deck",
        &scene(
            &format!(
                "initial_main_stroke_m = 2.5\ninitial_knuckle_stroke_m = 0.5\n[winch]\nstart = \"on_deck\"\nslack_m = 1.0\n[payload]\n{LOAD_VIEW}"
            ),
            "",
        ),
        "load",
    );
}

const HANGING: &str = "initial_main_stroke_m = 2.5\ninitial_knuckle_stroke_m = 0.5\ninitial_slew_deg = -60.0\n[winch]\nrope_length_m = 8.0\n[payload]\n[supply_vessel]";

#[test]
fn the_hook_camera_follows_the_hook() {
    // the built-in `hook` preset: the hook block and container close up
    check("hook_camera", &scene(HANGING, ""), "hook");
}

#[test]
fn the_supply_deck_camera_looks_at_the_supply_vessel() {
    // the built-in `supply_deck` preset: the supply vessel's deck with the
    // crane and its load beyond
    check("supply_deck_camera", &scene(HANGING, ""), "supply_deck");
}

#[test]
fn the_controller_target_is_drawn_as_an_overlay() {
    // a hold target 3 m towards the camera and 2 m below the tool point: the
    // magenta marker stands apart from the jib tip
    check(
        "control_overlay",
        &scene(
            "initial_main_stroke_m = 1.6\ninitial_knuckle_stroke_m = 2.1\n[control]\nmode = \"hold\"\npath = [[0.0, -2.8, -9.0, 21.5]]",
            "",
        ),
        "tool",
    );
}

#[test]
fn the_tool_point_path_is_drawn_as_an_overlay() {
    // the square scene at t = 0: the 10 m square in the vessel frame as a
    // magenta polyline, the target marker at its first corner
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tool_point_square.toml");
    let model = cranetwin::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    check("tool_point_path", &model, "square");
}

/// The still of `model` at `SSAA`× the golden size with one sample per
/// pixel, box-filtered in linear light down to the golden size (RGB8).
fn supersampled(model: &Model, camera: &str) -> Vec<u8> {
    const SSAA: usize = 3;
    let big = render_still(
        model,
        camera,
        WIDTH * SSAA as u32,
        HEIGHT * SSAA as u32,
        &default_assets_dir(),
    )
    .expect("renders");
    cranetwin::render::downsample_srgb(&big, (WIDTH, HEIGHT), SSAA as u32)
}

#[test]
fn each_antialiasing_choice_does_its_job() {
    let with = |aa: &str| scene("", &format!("[render]\nantialiasing = \"{aa}\""));
    let still = |aa: &str| {
        rgb(
            &render_still(&with(aa), "overview", WIDTH, HEIGHT, &default_assets_dir())
                .expect("renders"),
        )
    };
    let (none, fxaa, msaa) = (still("none"), still("fxaa"), still("msaa4"));
    let reference = supersampled(&with("none"), "overview");
    // four samples per pixel bring the edges closer to the supersampled frame
    let (_, p99_none, _) = flip_stats(&reference, &none);
    let (_, p99_msaa, _) = flip_stats(&reference, &msaa);
    assert!(
        p99_msaa < 0.95 * p99_none,
        "MSAA's edges are no closer to the 3×3 supersampled frame: FLIP p99 {p99_msaa:.3} vs {p99_none:.3} with one sample"
    );
    // FXAA blends edges and leaves flat neighbourhoods exactly as they were
    let luma = |p: &[u8], x: usize, y: usize| {
        let i = (y * WIDTH as usize + x) * 3;
        (0.299 * f32::from(p[i]) + 0.587 * f32::from(p[i + 1]) + 0.114 * f32::from(p[i + 2]))
            / 255.0
    };
    let (mut flat_changed, mut edges_changed) = (0, 0);
    for y in 1..HEIGHT as usize - 1 {
        for x in 1..WIDTH as usize - 1 {
            let around = [(0, 0), (-1, -1), (1, -1), (-1, 1), (1, 1)]
                .map(|(dx, dy)| luma(&none, (x as i64 + dx) as usize, (y as i64 + dy) as usize));
            let range = around.iter().copied().fold(f32::MIN, f32::max)
                - around.iter().copied().fold(f32::MAX, f32::min);
            let i = (y * WIDTH as usize + x) * 3;
            let changed = none[i..i + 3] != fxaa[i..i + 3];
            if range < 0.02 && changed {
                flat_changed += 1;
            }
            if range > 0.25 && changed {
                edges_changed += 1;
            }
        }
    }
    assert_eq!(
        flat_changed, 0,
        "FXAA changed pixels of flat neighbourhoods"
    );
    assert!(
        edges_changed > 500,
        "FXAA blended only {edges_changed} edge pixels"
    );
}
