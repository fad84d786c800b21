//! Regenerates the glTF assets in `assets/` from the reference crane's parameters.

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let dir = std::env::args_os().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets"),
        PathBuf::from,
    );
    for path in cranetwin::assets::write_all(&dir)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
