//! Guarantees the committed glTF assets are exactly what `make-assets`
//! generates from the reference parameters, that they load with their pins at
//! the origins, and that every WGSL shader parses and validates without a GPU.

use std::path::Path;

use cranetwin::assets::{ASSET_NAMES, all, glb};

fn assets_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets"))
}

#[test]
fn committed_assets_match_a_regeneration() {
    for (name, mesh) in all() {
        let committed =
            std::fs::read(assets_dir().join(format!("{name}.glb"))).expect("asset committed");
        assert!(
            glb::to_glb(name, &mesh) == committed,
            "assets/{name}.glb differs from its regeneration: run `cargo run --bin make-assets` and review"
        );
    }
}

#[test]
fn assets_load_with_materials_and_pins_at_the_origin() {
    for name in ASSET_NAMES {
        let verts =
            cranetwin::render::load_glb(&assets_dir().join(format!("{name}.glb"))).expect("loads");
        assert!(
            verts.len() > 36 && verts.len().is_multiple_of(3),
            "{name}: {} vertices",
            verts.len()
        );
        // a pin-origin part has geometry around its origin (vessel: the waterline amidships)
        let (lo, hi) = verts
            .iter()
            .fold(([f32::MAX; 3], [f32::MIN; 3]), |(mut lo, mut hi), v| {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
                (lo, hi)
            });
        for k in 0..3 {
            assert!(
                lo[k] <= 0.0 && hi[k] >= 0.0,
                "{name}: origin outside its bounds on axis {k}: {lo:?}..{hi:?}"
            );
        }
        assert!(
            verts
                .iter()
                .all(|v| v[6..10].iter().all(|c| (0.0..=1.0).contains(c))),
            "{name}: base colour"
        );
    }
    // the vessel is 90 m long, 20 m in beam, keel 6 m below the waterline
    let v = cranetwin::render::load_glb(&assets_dir().join("vessel.glb")).expect("loads");
    let x: Vec<f32> = v.iter().map(|v| v[0]).collect();
    let (xmin, xmax) = x
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(
        (xmin + 45.0).abs() < 1e-3 && (xmax - 45.0).abs() < 1e-3,
        "length {xmin}..{xmax}"
    );
    let zmin = v.iter().map(|v| v[2]).fold(f32::MAX, f32::min);
    assert!((zmin + 6.0).abs() < 1e-3, "keel at {zmin}");
}

#[test]
fn every_wgsl_shader_validates_on_the_device_the_renderer_opens() {
    // validated by the device itself, with the features, limits and downlevel
    // capabilities the renderer really opens it with (lavapipe without a GPU)
    let (_adapter, device, _queue) =
        cranetwin::render::open_device(&cranetwin::render::headless_instance(), None)
            .expect("the renderer's device opens");
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let mut count = 0;
    for entry in std::fs::read_dir(dir).expect("shaders/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        let source = std::fs::read_to_string(&path).expect("readable");
        // naga's parser first, for a readable message on a syntax error
        naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let _module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: path.file_name().and_then(|n| n.to_str()),
            source: wgpu::ShaderSource::Wgsl(source.as_str().into()),
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            panic!("{}: {e}", path.display());
        }
        count += 1;
    }
    assert!(count >= 1, "no shader found");
}

/// Positions of `verts` quantised to 0.1 mm, so that coincident corners of
/// neighbouring triangles compare equal.
fn corner_keys(verts: &[[f32; 12]]) -> Vec<[i64; 3]> {
    verts
        .iter()
        .map(|v| [0, 1, 2].map(|k| (f64::from(v[k]) * 1e4).round() as i64))
        .collect()
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

#[test]
fn every_mesh_is_wound_outward_so_back_faces_can_be_culled() {
    // The renderer culls back faces. That is invisible only if every
    // triangle is counter-clockwise seen from outside: where two triangles
    // share an edge they run it in opposite directions, and no connected
    // piece encloses a negative volume (an inside-out box would; a two-sided
    // sheet — a bulwark of two opposite quads — encloses none). Open edges are allowed only on the hulls' deck plates,
    // whose undersides lie inside the hull.
    use std::collections::BTreeMap;
    for name in ASSET_NAMES {
        let verts =
            cranetwin::render::load_glb(&assets_dir().join(format!("{name}.glb"))).expect("loads");
        let keys = corner_keys(&verts);
        let mut ids: BTreeMap<[i64; 3], usize> = BTreeMap::new();
        for k in &keys {
            let n = ids.len();
            ids.entry(*k).or_insert(n);
        }
        let mut parent: Vec<usize> = (0..ids.len()).collect();
        // per directed edge: how many triangles run it, and the lowest
        // upward component of their normals
        let mut edges: BTreeMap<(usize, usize), (u32, f32)> = BTreeMap::new();
        for (tri, v) in keys.chunks_exact(3).zip(verts.chunks_exact(3)) {
            let c = [ids[&tri[0]], ids[&tri[1]], ids[&tri[2]]];
            for (a, b) in [(c[0], c[1]), (c[1], c[2]), (c[2], c[0])] {
                let e = edges.entry((a, b)).or_insert((0, 1.0));
                e.0 += 1;
                e.1 = e.1.min(v[0][5]);
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
        }
        let hull = name == "vessel" || name == "supply_vessel";
        for (&(a, b), &(n, up)) in &edges {
            let back = edges.get(&(b, a)).map_or(0, |e| e.0);
            assert!(
                n == 1 || n <= back,
                "{name}: the edge {a}->{b} is run the same way by {n} triangles (one is wound inside out)"
            );
            // an open edge shows a culled inside through the hole, except at
            // a hull's deck plate: it faces up and its underside is inside the hull
            assert!(
                n == back || (hull && up > 0.9),
                "{name}: the edge {a}->{b} is open (run {n} times, back {back} times)"
            );
        }
        // signed volume per connected piece (divergence theorem about the origin)
        let mut volume: BTreeMap<usize, f64> = BTreeMap::new();
        for tri in verts.chunks_exact(3) {
            let p = |v: &[f32; 12]| glam::DVec3::new(v[0].into(), v[1].into(), v[2].into());
            let (a, b, c) = (p(&tri[0]), p(&tri[1]), p(&tri[2]));
            let root = find(&mut parent, ids[&corner_keys(&tri[..1])[0]]);
            *volume.entry(root).or_default() += a.dot(b.cross(c)) / 6.0;
        }
        for (piece, v) in &volume {
            assert!(
                *v > -1e-9,
                "{name}: a piece (corner {piece}) encloses {v} m³: wound inside out"
            );
        }
    }
}
