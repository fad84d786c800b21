//! The meshes the renderer draws: the twin's GLB assets as vertices, and the
//! sea's screen-space grid.
#[allow(clippy::wildcard_imports)]
use super::*;

/// Loads a `.glb` into vertices (base colour and metallic-roughness per vertex).
pub fn load_glb(path: &Path) -> Result<Vec<[f32; 12]>> {
    // the twin's own GLBs (src/assets/glb.rs): one binary chunk holds every
    // buffer, so no external files, images or data URIs to resolve
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let gltf::Gltf {
        document: doc,
        blob,
    } = gltf::Gltf::from_slice(&bytes)
        .with_context(|| format!("cannot load glTF {}", path.display()))?;
    let blob = blob.ok_or_else(|| anyhow!("{}: a GLB without its binary chunk", path.display()))?;
    let mut out = Vec::new();
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            let pbr = prim.material().pbr_metallic_roughness();
            let c = pbr.base_color_factor();
            let (metal, rough) = (pbr.metallic_factor(), pbr.roughness_factor());
            let reader = prim.reader(|b| match b.source() {
                gltf::buffer::Source::Bin => Some(&blob[..]),
                gltf::buffer::Source::Uri(_) => None,
            });
            let positions: Vec<[f32; 3]> = reader
                .read_positions()
                .ok_or_else(|| anyhow!("{}: a primitive has no positions", path.display()))?
                .collect();
            let normals: Vec<[f32; 3]> = reader
                .read_normals()
                .ok_or_else(|| anyhow!("{}: a primitive has no normals", path.display()))?
                .collect();
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            for i in indices {
                let (p, n) = (
                    positions.get(i as usize).copied().unwrap_or_default(),
                    normals.get(i as usize).copied().unwrap_or_default(),
                );
                out.push([
                    p[0], p[1], p[2], n[0], n[1], n[2], c[0], c[1], c[2], c[3], metal, rough,
                ]);
            }
        }
    }
    Ok(out)
}

/// Columns and rows of the sea's screen-space grid.
const SEA_GRID: (u32, u32) = (64, 40);

/// The sea grid, in screen space (a projected grid): vertices at normalised
/// device coordinates a little beyond the screen (waves near the bottom edge
/// are not cut), which the vertex shader casts onto the sea plane and
/// displaces. Triangles of even size on screen: a software rasteriser shades
/// each 4×4 block once per triangle touching it, so the world-space grid's
/// slivers near the horizon cost more than all the rest of the sea.
pub(super) fn sea_grid() -> (Vec<[f32; 3]>, Vec<u32>) {
    let (nx, ny) = SEA_GRID;
    let (x_range, y_range) = ((-1.15_f32, 1.15_f32), (-1.4_f32, 1.0_f32));
    let mut v = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            let x = x_range.0 + (x_range.1 - x_range.0) * i as f32 / nx as f32;
            let y = y_range.0 + (y_range.1 - y_range.0) * j as f32 / ny as f32;
            v.push([x, y, 0.0]);
        }
    }
    let side = nx + 1;
    let mut idx = Vec::with_capacity((nx * ny * 6) as usize);
    for j in 0..ny {
        for i in 0..nx {
            let a = j * side + i;
            let (b, cc, d) = (a + 1, a + side + 1, a + side);
            idx.extend_from_slice(&[a, b, cc, a, cc, d]);
        }
    }
    (v, idx)
}
