//! The FMU export against an independent importer (fmpy): validation, 60 s
//! of the thesis ramp whose outputs equal `cranetwin run --replay` of the
//! same commands bit for bit, two instances in one process, state round
//! trips, bad steps; the variable table in docs/fmu.md against the signal
//! table.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The FMU library beside the test's cranetwin binary; built when missing
/// (`make test` builds it first).
fn library() -> PathBuf {
    let dir = Path::new(BIN).parent().expect("bin dir");
    let lib = dir.join("libcranetwin_fmu.so");
    if !lib.is_file() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let profile = if dir.ends_with("release") {
            vec!["--release"]
        } else {
            vec![]
        };
        let st = Command::new(cargo)
            .args(["build", "--locked", "-p", "cranetwin-fmu"])
            .args(profile)
            .current_dir(repo())
            .status()
            .expect("cargo");
        assert!(
            st.success(),
            "cannot build the FMU library (cargo build -p cranetwin-fmu)"
        );
    }
    assert!(lib.is_file(), "{} missing", lib.display());
    lib
}

/// `cranetwin fmu scenes/default.toml` into a temporary folder.
fn default_fmu() -> (tempfile::TempDir, PathBuf) {
    scene_fmu("scenes/default.toml", "crane.fmu")
}

/// `cranetwin fmu SCENE -o FILE` into a temporary folder.
fn scene_fmu(scene: &str, file: &str) -> (tempfile::TempDir, PathBuf) {
    let lib = library();
    let dir = tempfile::tempdir().expect("tmp");
    let fmu = dir.path().join(file);
    let out = Command::new(BIN)
        .args(["fmu", scene, "-o"])
        .arg(&fmu)
        .env("CRANETWIN_FMU_LIB", &lib)
        .current_dir(repo())
        .output()
        .expect("cranetwin fmu");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir, fmu)
}

/// Runs an importer's script of `tests/fmu/` on the FMU in its folder `dir`
/// and checks it succeeded and printed `done`.
fn importer(script: &str, fmu: &Path, dir: &Path, done: &str) {
    let py = Command::new("python3")
        .arg(repo().join("tests/fmu").join(script))
        .arg(fmu)
        .arg(dir)
        .current_dir(dir)
        .output()
        .expect("python3 (make python-deps installs fmpy and libcosimpy)");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&py.stdout),
        String::from_utf8_lossy(&py.stderr)
    );
    assert!(py.status.success() && text.contains(done), "{text}");
}

/// `cranetwin run SCENE --replay LOG --duration T` in `dir`: its signals.
fn replayed_run(
    scene: &Path,
    log: &str,
    duration_s: f64,
    dir: &Path,
) -> (Vec<String>, Vec<Vec<f64>>) {
    let log_path = dir.join("commands.csv");
    std::fs::write(&log_path, log).expect("log");
    let run_csv = dir.join("run.csv");
    let out = Command::new(BIN)
        .arg("run")
        .arg(scene)
        .arg("--duration")
        .arg(duration_s.to_string())
        .arg("--replay")
        .arg(&log_path)
        .arg("--signals")
        .arg(&run_csv)
        .args(["--csv-digits", "exact"])
        .current_dir(repo())
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    read_csv(&run_csv)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn fmpy_validates_simulates_and_matches_a_replayed_run_bit_for_bit() {
    let (dir, fmu) = default_fmu();
    // named after the model (libcosim's lookup), not the FMU file
    assert!(dir.path().join("default_OspModelDescription.xml").is_file());
    assert!(!dir.path().join("crane_OspModelDescription.xml").exists());
    osp_description_follows_the_schema(
        &std::fs::read_to_string(dir.path().join("default_OspModelDescription.xml"))
            .expect("OSP description"),
    );
    importer("check_fmu.py", &fmu, dir.path(), "all FMU checks passed");

    // the commands fmpy applied: the FMU's `<drive>_u_cmd` after each 10 ms step
    // is the command held over it
    let (fh, frows) = read_csv(&dir.path().join("fmu.csv"));
    let fcol = |n: &str| {
        fh.iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let drives = ["main", "knuckle", "slew", "winch"];
    let mut log = format!("step,{}\n", drives.join(","));
    for k in 0..frows.len() - 1 {
        let next = &frows[k + 1];
        let u: Vec<String> = drives
            .iter()
            .map(|d| format!("{}", next[fcol(&format!("{d}_u_cmd"))]))
            .collect();
        log.push_str(&format!("{},{}\n", k * 10, u.join(",")));
    }
    let (rh, rrows) = replayed_run(&repo().join("scenes/default.toml"), &log, 60.0, dir.path());
    assert_eq!(rrows.len(), frows.len(), "one row per 10 ms in both");
    let mut compared = 0;
    for (k, (r, f)) in rrows.iter().zip(&frows).enumerate() {
        assert_eq!(r[0], f[fcol("time")], "row {k}: time");
        for (j, name) in rh.iter().enumerate().skip(1) {
            // fmpy samples after a step, before the next input: the command
            // column shows the one held over the step just done
            let fv = if name.ends_with("_u_cmd") {
                match frows.get(k + 1) {
                    Some(n) => n[fcol(name)],
                    None => continue,
                }
            } else {
                f[fcol(name)]
            };
            assert!(
                r[j].to_bits() == fv.to_bits() || (r[j] == 0.0 && fv == 0.0),
                "t = {} s, `{name}`: run {} vs FMU {}",
                r[0],
                r[j],
                fv
            );
            compared += 1;
        }
    }
    // the ramp moved the boom: the comparison saw a moving crane
    let x = rh.iter().position(|h| h == "main_x").expect("main_x");
    let moved = rrows.iter().map(|r| r[x]).fold(f64::NEG_INFINITY, f64::max)
        - rrows.iter().map(|r| r[x]).fold(f64::INFINITY, f64::min);
    assert!(moved > 0.05, "main moved {moved} m");
    assert!(compared > 6000 * 60, "{compared} values compared");
}

/// The OSP-IS VariableGroups sequence (OspModelDescription schema): only
/// its element names, in its order, and a port holds its two parts.
fn osp_description_follows_the_schema(xml: &str) {
    const ORDER: [&str; 21] = [
        "Generic",
        "Force",
        "Torque",
        "Voltage",
        "Pressure",
        "LinearVelocity",
        "AngularVelocity",
        "Current",
        "VolumeFlowRate",
        "LinearDisplacement",
        "AngularDisplacement",
        "Charge",
        "Volume",
        "LinearMechanicalPort",
        "AngularMechanicalPort",
        "ElectromagneticPort",
        "HydraulicPort",
        "LinearMechanicalQuasiPort",
        "AngularMechanicalQuasiPort",
        "ElectromagneticQuasiPort",
        "HydraulicQuasiPort",
    ];
    let groups = xml
        .split("<VariableGroups>")
        .nth(1)
        .and_then(|g| g.split("</VariableGroups>").next())
        .expect("VariableGroups");
    // the top-level groups: lines indented by four spaces
    let tops: Vec<&str> = groups
        .lines()
        .filter(|l| l.starts_with("    <") && !l.starts_with("     ") && !l.starts_with("    </"))
        .map(|l| {
            l.trim_start_matches("    <")
                .split([' ', '>'])
                .next()
                .unwrap_or("")
        })
        .collect();
    assert!(tops.len() >= 3, "{tops:?}");
    let mut last = 0;
    for t in &tops {
        let at = ORDER
            .iter()
            .position(|o| o == t)
            .unwrap_or_else(|| panic!("`{t}` is not an OSP-IS variable group"));
        assert!(at >= last, "`{t}` out of the schema's order: {tops:?}");
        last = at;
    }
    assert!(
        !xml.contains("<Position"),
        "Position is not an OSP-IS element"
    );
}

#[test]
fn the_variable_table_in_the_docs_is_the_signal_tables() {
    let model = cranetwin::scene::load(&repo().join("scenes/default.toml")).expect("scene");
    let table = cranetwin::fmu::variable_table_markdown(&model).expect("table");
    let doc = std::fs::read_to_string(repo().join("docs/fmu.md")).expect("docs/fmu.md");
    let start = "<!-- variables: generated by cranetwin::fmu::variable_table_markdown for scenes/default.toml -->\n";
    let body = doc
        .split(start)
        .nth(1)
        .and_then(|r| r.split("<!-- end of variables -->").next())
        .expect("the generated block in docs/fmu.md");
    assert_eq!(
        body, table,
        "docs/fmu.md's variable table is stale: paste cranetwin::fmu::variable_table_markdown's output"
    );
}

#[test]
fn the_model_description_is_consistent() {
    let model =
        cranetwin::scene::load(&repo().join("scenes/lift_compensated.toml")).expect("scene");
    let text = std::fs::read_to_string(repo().join("scenes/lift_compensated.toml")).expect("text");
    let xml = cranetwin::fmu::model_description(&model, &text).expect("xml");
    let vars = cranetwin::fmu::variables(&model).expect("vars");
    // value references are unique and dense; names unique
    let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), vars.len());
    for (i, v) in vars.iter().enumerate() {
        assert_eq!(v.vr as usize, i);
        assert!(xml.contains(&format!("name=\"{}\" valueReference=\"{i}\"", v.name)));
    }
    // the parameters start at the scene's values
    assert!(xml.contains("name=\"payload_mass_kg\""));
    // every variable with a physical unit declares it (N.m torques had none),
    // and the valve commands their range (refused outside it)
    for v in &vars {
        let declared = xml
            .split(&format!("name=\"{}\" valueReference", v.name))
            .nth(1)
            .and_then(|r| r.split("</ScalarVariable>").next())
            .expect("the variable's XML");
        if !matches!(v.unit, "" | "-") {
            assert!(
                declared.contains(&format!("unit=\"{}\"", v.unit)),
                "`{}` [{}] has no unit: {declared}",
                v.name,
                v.unit
            );
        }
        if v.name.ends_with("_command") {
            assert!(declared.contains(r#"min="-1" max="1""#), "{declared}");
        }
    }
    // a GUID changes with the scene
    assert_ne!(
        cranetwin::fmu::guid(&text),
        cranetwin::fmu::guid(&format!("{text}\n"))
    );
    // a bench scene has no FMU
    let bench = cranetwin::scene::load(&repo().join("scenes/thesis_test1.toml")).expect("bench");
    assert!(cranetwin::fmu::variables(&bench).is_err());
}

/// Every crane scene's FMU has unique variable names (FMI 2.0 §2.2.7): the
/// hanging-rope scenes had `rope_length_m` twice (the output and the
/// parameter), and fmpy refused the model. fmpy reads one of them.
#[test]
fn every_crane_scene_s_variables_have_unique_names_and_fmpy_reads_a_hanging_rope_s() {
    let mut checked = 0;
    for entry in std::fs::read_dir(repo().join("scenes")).expect("scenes") {
        let path = entry.expect("entry").path();
        let model = cranetwin::scene::load(&path).expect("scene");
        if !matches!(model.plant, cranetwin::model::Plant::Crane(_)) {
            continue;
        }
        let vars = cranetwin::fmu::variables(&model)
            .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "{}", path.display());
        checked += 1;
    }
    assert!(checked >= 12, "{checked} crane scenes");

    let (_dir, fmu) = scene_fmu("scenes/compensation.toml", "compensation.fmu");
    let py = Command::new("python3")
        .args([
            "-c",
            "import sys; from fmpy import read_model_description as r; \
             m = r(sys.argv[1]); \
             print(sorted(v.causality for v in m.modelVariables if v.name.endswith('rope_length_m')))",
        ])
        .arg(&fmu)
        .output()
        .expect("python3 (make python-deps installs fmpy)");
    let text = String::from_utf8_lossy(&py.stdout);
    assert!(
        py.status.success() && text.trim() == "['output', 'parameter']",
        "{text}{}",
        String::from_utf8_lossy(&py.stderr)
    );
}

#[test]
fn an_instance_refuses_bad_calls_with_messages() {
    let path = repo().join("scenes/lift.toml");
    let text = std::fs::read_to_string(&path).expect("scene");
    let mut i = cranetwin::fmu::Instance::new(&text, &path).expect("instance");
    let vars: Vec<(String, u32)> = i
        .variables()
        .iter()
        .map(|v| (v.name.clone(), v.vr))
        .collect();
    let vr = |name: &str| vars.iter().find(|v| v.0 == name).map(|v| v.1).expect(name);
    let (cmd, mass, tension) = (
        vr("main_command"),
        vr("payload_mass_kg"),
        vr("rope_tension_n"),
    );
    let e = i.set_real(cmd, 1.5).expect_err("outside [-1, 1]");
    assert!(format!("{e}").contains("within [-1, 1]"), "{e}");
    let e = i.set_real(tension, 1.0).expect_err("an output");
    assert!(format!("{e}").contains("output"), "{e}");
    assert!(i.set_real(9999, 1.0).is_err());
    let e = i.do_step(0.0, 0.01).expect_err("not initialised");
    assert!(format!("{e}").contains("initialisation"), "{e}");
    // a heavier payload: the parameter reaches the model (the hanging tension
    // after lift-off follows the mass)
    i.set_real(mass, 6000.0).expect("parameter");
    i.initialise().expect("init");
    // in initialisation mode a parameter may still change (importers set
    // initial values after reading outputs there): the twin is built again
    i.set_real(mass, 7000.0).expect("still settable");
    i.exit_initialisation().expect("exit init");
    // after it the parameter is fixed (FMI 2.0): refused, and the instance
    // goes on with the value it had (it used to drop the twin: every later
    // call failed)
    let e = i
        .set_real(mass, 3000.0)
        .expect_err("fixed after initialisation");
    assert!(format!("{e}").contains("fixed parameter"), "{e}");
    assert_eq!(i.get_real(mass).expect("mass"), 7000.0);
    let e = i.do_step(0.0, 0.0015).expect_err("1.5 steps");
    assert!(format!("{e}").contains("whole number"), "{e}");
    let e = i.do_step(1.0, 0.01).expect_err("wrong time");
    assert!(format!("{e}").contains("but the FMU is at t = 0"), "{e}");
    // haul in: the rope takes the container (7 t + hook) off the deck
    i.set_real(vr("winch_command"), 0.6).expect("winch");
    i.do_step(0.0, 15.0).expect("15 s");
    let e = i.set_real(mass, 3000.0).expect_err("fixed once stepped");
    assert!(format!("{e}").contains("fixed parameter"), "{e}");
    let t = i.get_real(tension).expect("tension");
    let hook = vr("hook_mass_kg");
    let w = (7000.0 + i.get_real(hook).expect("hook mass")) * 9.81;
    assert!((t - w).abs() < 0.1 * w, "tension {t} N vs weight {w} N");
}

#[test]
fn osp_libcosim_runs_it_from_a_system_structure_and_matches_a_run() {
    let (dir, fmu) = default_fmu();
    importer(
        "check_osp.py",
        &fmu,
        dir.path(),
        "Boolean outputs after 300 steps",
    );
    // the same: payload 6000 kg (the structure's initial value), main 0.6 from t = 0
    let scene_text = std::fs::read_to_string(repo().join("scenes/default.toml")).expect("scene");
    let mut doc: toml_edit::DocumentMut = scene_text.parse().expect("toml");
    cranetwin::sweep::set_key(&mut doc, "payload.mass_kg", &toml::Value::Float(6000.0))
        .expect("set");
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, doc.to_string()).expect("write");
    let (rh, rrows) = replayed_run(
        &scene,
        "step,main,knuckle,slew,winch\n0,0.6,0,0,0\n",
        3.0,
        dir.path(),
    );
    let last = rrows.last().expect("rows");
    assert_eq!(last[0], 3.0);
    let osp = std::fs::read_to_string(dir.path().join("osp.csv")).expect("osp.csv");
    let mut n = 0;
    for line in osp.lines() {
        let (name, v) = line.split_once(',').expect("name,value");
        let v: f64 = v.parse().expect("number");
        let j = rh
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name}"));
        assert!(
            last[j].to_bits() == v.to_bits() || (last[j] == 0.0 && v == 0.0),
            "`{name}` at 3 s: run {} vs libcosim {v}",
            last[j]
        );
        n += 1;
    }
    assert_eq!(n, rh.len() - 1, "every output compared");
}

/// The controller's inputs: a target set through the FMU is reached; off
/// does not follow it; a mode that does not fit the frame is refused.
/// libcosim with the FMU's OSP description as written: a pythonfmu controller
/// FMU drives it through a `VariableGroupConnection` of the valve commands
/// (libcosim could not find the description when it was named after the FMU
/// file: "Cannot find extended model description").
#[test]
fn osp_libcosim_connects_a_controller_fmu_through_the_variable_groups() {
    let (dir, fmu) = default_fmu();
    importer(
        "check_osp_groups.py",
        &fmu,
        dir.path(),
        "OSP group checks passed",
    );
}

#[test]
fn the_controller_follows_its_fmu_target_and_mode() {
    let path = repo().join("scenes/tool_point_square.toml");
    let text = std::fs::read_to_string(&path).expect("scene");
    let run = |mode: i32, lift_m: f64| -> ([f64; 3], [f64; 3]) {
        let mut i = cranetwin::fmu::Instance::new(&text, &path).expect("instance");
        let vars: Vec<(String, u32)> = i
            .variables()
            .iter()
            .map(|v| (v.name.clone(), v.vr))
            .collect();
        let vr = |name: &str| vars.iter().find(|v| v.0 == name).map(|v| v.1).expect(name);
        i.exit_initialisation().expect("init");
        let tool = |i: &mut cranetwin::fmu::Instance| {
            ["tool_x_m", "tool_y_m", "tool_z_m"].map(|n| i.get_real(vr(n)).expect(n))
        };
        let start = tool(&mut i);
        let e = i
            .set_integer(vr("control_mode"), 2)
            .expect_err("compensate in the vessel frame");
        assert!(format!("{e}").contains("Vessel"), "{e}");
        i.set_integer(vr("control_mode"), mode).expect("mode");
        // calm water: the vessel frame is the world's
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let target = start[k] + if k == 2 { lift_m } else { 0.0 };
            i.set_real(vr(&format!("control_target_{axis}_m")), target)
                .expect("target");
        }
        i.set_boolean(vr("control_use_target"), true).expect("use");
        i.do_step(0.0, 12.0).expect("12 s");
        (start, tool(&mut i))
    };
    let (start, held) = run(1, 1.0);
    let err = ((held[0] - start[0]).powi(2)
        + (held[1] - start[1]).powi(2)
        + (held[2] - start[2] - 1.0).powi(2))
    .sqrt();
    // the controller's known accuracy (docs/control.md: cm-level, an
    // undamped oil column); ignoring the target would leave it 1 m off
    assert!(
        err < 0.15,
        "tool point {held:?}, target 1 m above {start:?}: {err} m off"
    );
    assert!(
        held[2] - start[2] > 0.85,
        "rose {} m of 1",
        held[2] - start[2]
    );
    let (start, off) = run(0, 1.0);
    // off: the valves stay neutral and the boom only settles on its oil (the
    // scene's initial pressures are not its equilibrium: it moves ~0.2 m);
    // nothing takes it to the target
    assert!(
        off[2] - start[2] < 0.5,
        "the controller off still rose {} m",
        off[2] - start[2]
    );
}

/// The names of an ELF64 little-endian file's sections (its section header
/// table and section-name string table), for the checks of what a shipped
/// library carries.
fn elf_section_names(elf: &[u8]) -> Vec<String> {
    let u16_at = |o: usize| u16::from_le_bytes([elf[o], elf[o + 1]]) as usize;
    let u64_at = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&elf[o..o + 8]);
        u64::from_le_bytes(b) as usize
    };
    assert!(
        elf.len() > 64 && elf[..4] == *b"\x7fELF" && elf[4] == 2 && elf[5] == 1,
        "not an ELF64 little-endian file"
    );
    let (shoff, shentsize, shnum, shstrndx) =
        (u64_at(0x28), u16_at(0x3a), u16_at(0x3c), u16_at(0x3e));
    let header = |i: usize| shoff + i * shentsize;
    let strtab = u64_at(header(shstrndx) + 0x18);
    (0..shnum)
        .map(|i| {
            let name = strtab
                + u32::from_le_bytes(elf[header(i)..header(i) + 4].try_into().expect("4 bytes"))
                    as usize;
            let end = elf[name..]
                .iter()
                .position(|&b| b == 0)
                .map_or(elf.len(), |n| name + n);
            String::from_utf8_lossy(&elf[name..end]).into_owned()
        })
        .collect()
}

#[test]
fn the_packaged_library_carries_no_debug_sections() {
    let (_dir, fmu) = default_fmu();
    let file = std::fs::File::open(&fmu).expect("the FMU");
    let mut zip = zip::ZipArchive::new(file).expect("a zip");
    let mut entry = zip
        .by_name("binaries/linux64/cranetwin_fmu.so")
        .expect("the library in the FMU");
    let mut so = Vec::new();
    std::io::Read::read_to_end(&mut entry, &mut so).expect("read the library");
    let names = elf_section_names(&so);
    // the exported functions and the symbol table stay; the debug sections go
    for kept in [".dynsym", ".text", ".symtab"] {
        assert!(names.iter().any(|n| n == kept), "no {kept} in {names:?}");
    }
    let debug: Vec<&String> = names.iter().filter(|n| n.starts_with(".debug")).collect();
    assert!(
        debug.is_empty(),
        "debug sections in the FMU's library: {debug:?}"
    );
    // with them, this build's library was 26 MB (the release one 123 MB)
    assert!(
        so.len() < 16 << 20,
        "the library is {:.1} MB",
        so.len() as f64 / 1048576.0
    );
}
