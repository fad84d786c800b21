//! FMI 2.0 co-simulation export: the twin as a unit for FMI importers
//! (fmpy, OSP's libcosim, Simulink, TwinCAT, Dymola, OpenModelica).
//!
//! This module is the safe half: the variable table (inputs = valve commands
//! and enables, outputs = the signal table, parameters = tunable scene keys),
//! `modelDescription.xml` and the OSP description generated from it, the
//! [`Instance`] the C functions drive (the same [`Stepper`] as `cranetwin
//! run`: hydraulic task and mechanics in lockstep), and the packager. The C
//! ABI (`fmi2Instantiate`, `fmi2DoStep`, …) lives in the `cranetwin-fmu`
//! crate (`fmu/`), a thin layer that catches every panic. docs/fmu.md.

mod description;
mod instance;

pub use description::*;
pub use instance::*;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};

use crate::model::{Model, Plant};
use crate::sim::commands::{CommandSources, ReplayLog};
use crate::sim::crane::{StepIo, Stepper};

/// The shared library's name inside the FMU (`binaries/linux64/cranetwin_fmu.so`).
pub const MODEL_IDENTIFIER: &str = "cranetwin_fmu";
/// The scene's name inside `resources/`.
pub const SCENE_RESOURCE: &str = "scene.toml";

/// What a variable is to the importer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before each step.
    Input,
    /// Read by the importer.
    Output,
    /// Set before initialisation (fixed afterwards).
    Parameter,
}

/// Where a variable's value lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A drive's valve command (drive index).
    Command(usize),
    /// A drive's valve enable (drive index).
    Enable(usize),
    /// A signal-table column (index into `Model::signals`).
    Signal(usize),
    /// A tunable scene key (index into the instance's parameter list).
    Parameter(usize),
    /// The tool-point controller's mode: 0 off, 1 hold, 2 compensate.
    ControlMode,
    /// Hold the target inputs instead of the scene's path.
    ControlUseTarget,
    /// The controller's target, one axis, in the path's frame.
    ControlTarget(usize),
}

/// A variable's FMI type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// fmi2Real.
    Real,
    /// fmi2Integer (the controller's mode).
    Integer,
    /// fmi2Boolean (enables).
    Boolean,
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The name (the signal table's column, `<drive>_u`, …).
    pub name: String,
    /// The value reference.
    pub vr: u32,
    /// Input, output or parameter.
    pub causality: Causality,
    /// Its FMI type.
    pub kind: Kind,
    /// Unit as the signal table writes it (`-`: none).
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// Where it lives.
    pub source: Source,
}

/// A scene key an importer may tune: name, dotted scene key, unit, meaning.
#[derive(Debug, Clone, PartialEq)]
pub struct Tunable {
    /// The variable's name.
    pub name: String,
    /// The scene key it sets.
    pub key: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// The scene's value.
    pub start: f64,
}

/// A file of the FMU's `resources/`: its name and bytes.
type PackagedFile = (String, Vec<u8>);

/// The scene text as the FMU carries it, with the RAO tables it names: each
/// table beside the scene in `resources/` and its key pointing there (the
/// scene's own folder is not in the FMU).
fn with_packaged_tables(text: &str, model: &Model) -> Result<(String, Vec<PackagedFile>)> {
    let mut hulls = vec![("vessel.rao_table", "rao_vessel.4", &model.sea.response)];
    if let Some((response, _)) = model.sea.supply() {
        hulls.push((
            "supply_vessel.response.rao_table",
            "rao_supply_vessel.4",
            response,
        ));
    }
    let mut doc: Option<toml_edit::DocumentMut> = None;
    let mut tables = Vec::new();
    for (key, name, response) in hulls {
        let crate::sea::HullResponse::Table(t) = response else {
            continue;
        };
        let bytes = std::fs::read(&t.path)
            .with_context(|| format!("cannot read the RAO table {}", t.path.display()))?;
        let d = match doc.as_mut() {
            Some(d) => d,
            None => doc.insert(text.parse().context("scene")?),
        };
        crate::sweep::set_key(d, key, &toml::Value::String(name.to_string()))
            .map_err(|e| anyhow!("{key}: {e}"))?;
        tables.push((name.to_string(), bytes));
    }
    Ok((
        doc.map_or_else(|| text.to_string(), |d| d.to_string()),
        tables,
    ))
}

/// Where the FMU's shared library is: `CRANETWIN_FMU_LIB`, else beside the
/// running executable (`target/release/libcranetwin_fmu.so` next to
/// `target/release/cranetwin`).
pub fn library_path() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("CRANETWIN_FMU_LIB") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().context("cannot find the running executable")?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    for d in [dir, dir.parent().unwrap_or(dir)] {
        let p = d.join(format!("lib{MODEL_IDENTIFIER}.so"));
        if p.is_file() {
            return Ok(p);
        }
    }
    bail!(
        "the FMU library lib{MODEL_IDENTIFIER}.so is not beside {}: build it with `cargo build --release -p cranetwin-fmu` (or set CRANETWIN_FMU_LIB)",
        exe.display()
    )
}

/// The FMU library's Windows build, when there is one: `CRANETWIN_FMU_WIN64_LIB`,
/// else the cross build beside the running executable's target folder
/// (`target/x86_64-pc-windows-gnu/release/cranetwin_fmu.dll` for
/// `target/release/cranetwin`; `make fmu-win64` builds it). `None`: a
/// Linux-only FMU.
pub fn win64_library_path() -> Result<Option<PathBuf>> {
    if let Some(p) = std::env::var_os("CRANETWIN_FMU_WIN64_LIB") {
        let p = PathBuf::from(p);
        if !p.is_file() {
            bail!("CRANETWIN_FMU_WIN64_LIB: no file {}", p.display());
        }
        return Ok(Some(p));
    }
    let exe = std::env::current_exe().context("cannot find the running executable")?;
    let Some(profile_dir) = exe.parent() else {
        return Ok(None);
    };
    let (Some(profile), Some(target)) = (profile_dir.file_name(), profile_dir.parent()) else {
        return Ok(None);
    };
    let p = target
        .join("x86_64-pc-windows-gnu")
        .join(profile)
        .join(format!("{MODEL_IDENTIFIER}.dll"));
    Ok(p.is_file().then_some(p))
}

/// `cranetwin fmu SCENE -o FILE.fmu`: packages the scene with the library;
/// writes `MODELNAME_OspModelDescription.xml` (the scene's name, as libcosim
/// looks for it) beside it. Returns the files written.
pub fn package(scene: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let text = crate::output::read_text_limited(scene, crate::scene::MAX_SCENE_BYTES)?;
    let model = crate::scene::load_str(&text, scene)?;
    let (text, tables) = with_packaged_tables(&text, &model)?;
    if out.extension().is_none_or(|e| e != "fmu") {
        bail!("{}: an FMU file ends in .fmu", out.display());
    }
    crate::output::refuse_aliases(&[("scene", scene)], &[("-o", out)])?;
    crate::output::probe_writable(out)?;
    let lib = library_path()?;
    let lib_bytes =
        std::fs::read(&lib).with_context(|| format!("cannot read {}", lib.display()))?;
    let win64 = match win64_library_path()? {
        Some(p) => Some(std::fs::read(&p).with_context(|| format!("cannot read {}", p.display()))?),
        None => None,
    };
    let description = model_description(&model, &text)?;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // fixed times and permissions: the same scene and library give the same bytes
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut add = |name: &str, bytes: &[u8], mode: u32| -> Result<()> {
        use std::io::Write;
        zip.start_file(name, opts.unix_permissions(mode))
            .with_context(|| format!("zip {name}"))?;
        zip.write_all(bytes)
            .with_context(|| format!("zip {name}"))?;
        Ok(())
    };
    add("modelDescription.xml", description.as_bytes(), 0o644)?;
    add(
        &format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
        &lib_bytes,
        0o755,
    )?;
    if let Some(dll) = &win64 {
        add(
            &format!("binaries/win64/{MODEL_IDENTIFIER}.dll"),
            dll,
            0o755,
        )?;
    }
    add(
        &format!("resources/{SCENE_RESOURCE}"),
        text.as_bytes(),
        0o644,
    )?;
    for (name, bytes) in &tables {
        add(&format!("resources/{name}"), bytes, 0o644)?;
    }
    add(
        "documentation/index.html",
        format!(
            "<html><body><h1>{}</h1><p>{}</p><p>cranetwin {} FMI 2.0 co-simulation unit; see docs/fmu.md of the cranetwin repository.</p></body></html>\n",
            xml(&model.name),
            xml(model.description.trim()),
            env!("CARGO_PKG_VERSION")
        )
        .as_bytes(),
        0o644,
    )?;
    let bytes = zip.finish().context("zip")?.into_inner();
    crate::output::write_atomic(out, &bytes)?;
    // libcosim looks for `<modelName>_OspModelDescription.xml` beside the FMU
    // (modelName: the scene's name), whatever the FMU file is called
    let osp = out.with_file_name(format!("{}_OspModelDescription.xml", model.name));
    crate::output::write_atomic(&osp, osp_model_description(&model)?.as_bytes())?;
    Ok(vec![out.to_path_buf(), osp])
}
