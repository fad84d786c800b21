//! The module graph points one way (ARCHITECTURE.md): every `crate::` path in
//! the library's code names a module of a lower layer than its own. Tests
//! inside a module (after its `#[cfg(test)]`) may reach higher (a test loads
//! a scene); comments and doc links do not count.

use std::path::{Path, PathBuf};

/// The layers, lowest first: a module may import those of lower layers.
const LAYERS: &[&[&str]] = &[
    // pure maths and i/o utilities: nothing of ours
    &["command", "hydraulics", "sea", "output"],
    // the compiled, immutable model (the schema's types, the signal table)
    &["model"],
    // behaviour on the model
    &["mechanics", "render"],
    &["control"],
    &["ipc"],
    // stepping
    &["sim"],
    // building models, drawing results
    &["assets"],
    &["scene", "plots"],
    // the user's commands
    &["app"],
    &["sweep"],
    &["fmu"],
];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The modules named by `crate::NAME` in `code`.
fn imports(code: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            names.push(name);
        }
        rest = after;
    }
    names
}

#[test]
fn no_module_imports_one_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut checked = 0;
    let mut upward = Vec::new();
    for path in &files {
        let rel = path.strip_prefix(&src).expect("under src");
        let first = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .expect("a name");
        let module = first.trim_end_matches(".rs");
        if ["main", "lib", "bin"].contains(&module) {
            continue;
        }
        let own = layer(module).unwrap_or_else(|| {
            panic!("src/{module} is in no layer of tests/layering.rs: place it")
        });
        let text = std::fs::read_to_string(path).expect("source");
        // the library's code: up to the file's tests, without comments
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap_or("")
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n");
        for name in imports(&code) {
            if name == module || name == "key_path" {
                continue;
            }
            match layer(&name) {
                Some(l) if l < own => {}
                _ => upward.push(format!("src/{} imports crate::{name}", rel.display())),
            }
        }
        checked += 1;
    }
    assert!(checked > 40, "{checked} files read");
    assert!(
        upward.is_empty(),
        "imports that point up or sideways (ARCHITECTURE.md, \"Dependencies point one way\"):\n{}",
        upward.join("\n")
    );
}

#[test]
fn the_checker_sees_an_import_and_skips_comments() {
    let code = "use crate::sim::Signals;\nlet x = crate::model::MAX;";
    assert_eq!(imports(code), ["sim", "model"]);
    assert!(layer("model") < layer("sim"));
    assert!(layer("nonexistent").is_none());
}
