//! A minimal, deterministic glTF 2.0 binary (GLB) writer for procedural meshes:
//! one node, one mesh, one primitive per material (positions, normals, u32
//! indices), PBR metallic-roughness materials. Same mesh → same bytes.

use super::mesh::Mesh;
use serde_json::json;

fn push_f32s(buf: &mut Vec<u8>, values: impl IntoIterator<Item = f32>) {
    for v in values {
        buf.extend_from_slice(&v.to_le_bytes());
    }
}

fn pad4(buf: &mut Vec<u8>, byte: u8) {
    while !buf.len().is_multiple_of(4) {
        buf.push(byte);
    }
}

/// Encodes `mesh` named `name` as GLB bytes.
pub fn to_glb(name: &str, mesh: &Mesh) -> Vec<u8> {
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut primitives = Vec::new();
    let mut materials = Vec::new();
    for (i, (material, prim)) in mesh.parts.iter().enumerate() {
        let count = prim.positions.len();
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &prim.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut add_view = |bytes: &mut Vec<u8>, target: u32| {
            let offset = bin.len();
            bin.append(bytes);
            pad4(&mut bin, 0);
            views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bin.len() - offset, "target": target}));
            views.len() - 1
        };
        let mut pos = Vec::new();
        push_f32s(&mut pos, prim.positions.iter().flatten().copied());
        let v_pos = add_view(&mut pos, 34962);
        let mut nrm = Vec::new();
        push_f32s(&mut nrm, prim.normals.iter().flatten().copied());
        let v_nrm = add_view(&mut nrm, 34962);
        let mut idx = Vec::new();
        for k in 0..count as u32 {
            idx.extend_from_slice(&k.to_le_bytes());
        }
        let v_idx = add_view(&mut idx, 34963);
        let a = accessors.len();
        accessors.push(json!({"bufferView": v_pos, "componentType": 5126, "count": count, "type": "VEC3", "min": lo, "max": hi}));
        accessors.push(
            json!({"bufferView": v_nrm, "componentType": 5126, "count": count, "type": "VEC3"}),
        );
        accessors.push(
            json!({"bufferView": v_idx, "componentType": 5125, "count": count, "type": "SCALAR"}),
        );
        primitives.push(json!({"attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2, "material": i, "mode": 4}));
        materials.push(json!({
            "name": material.name,
            "pbrMetallicRoughness": {
                "baseColorFactor": material.base_colour,
                "metallicFactor": material.metallic,
                "roughnessFactor": material.roughness
            }
        }));
    }
    let doc = json!({
        "asset": {"version": "2.0", "generator": "cranetwin make-assets"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": primitives}],
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}]
    });
    let mut json_bytes = serde_json::to_vec(&doc).unwrap_or_default();
    pad4(&mut json_bytes, b' ');
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}
