//! Operability sweeps end to end: shards in separate processes merge to the
//! table of one unsharded run, byte for byte; a killed shard reruns only its
//! missing cases; the Kubernetes and Slurm manifests run the shard command
//! as the schedulers would (their index variables) and merge to the same
//! table; sweep files with mistakes are refused with file:line:col.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use cranetwin::sweep::{Bound, Shard, Status, Sweep, judge};

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn smoke() -> PathBuf {
    repo().join("sweeps/smoke.toml")
}

/// Scheduler variables of the test's own environment must not leak in.
const SCHEDULER_VARS: [&str; 8] = [
    "JOB_COMPLETION_INDEX",
    "CRANETWIN_SHARDS",
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "AWS_BATCH_JOB_ARRAY_INDEX",
    "SLURM_CPUS_PER_TASK",
];

fn cranetwin(args: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args(args).current_dir(repo());
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    c
}

fn ok(out: Output, what: &str) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{what} failed:\n{text}");
    text
}

/// The smoke sweep run once, unsharded, and merged: the reference table.
fn reference() -> &'static (tempfile::TempDir, Vec<u8>) {
    static REF: OnceLock<(tempfile::TempDir, Vec<u8>)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tmp");
        let out = dir.path().to_str().expect("utf-8").to_string();
        let s = smoke();
        ok(
            cranetwin(&[
                "sweep",
                s.to_str().expect("utf-8"),
                "--jobs",
                "2",
                "--out",
                &out,
            ])
            .output()
            .expect("run"),
            "unsharded sweep",
        );
        ok(
            cranetwin(&["sweep", "merge", &out])
                .output()
                .expect("merge"),
            "merge",
        );
        let table = std::fs::read(dir.path().join("results.csv")).expect("results.csv");
        (dir, table)
    })
}

fn case_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("cases"))
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn the_reference_table_has_every_case_and_judges_it() {
    let (_, table) = reference();
    let text = String::from_utf8(table.clone()).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    // 2 Hs × 2 Tp × 2 headings
    assert_eq!(lines.len(), 1 + 8, "{text}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let ids: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().expect("id"))
        .collect();
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    assert_eq!(ids, sorted, "rows sorted by id");
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let p: f64 = f[col("max_chamber_pressure_bar")]
            .parse()
            .expect("pressure");
        let t: f64 = f[col("max_rope_tension_kn")].parse().expect("tension");
        let slack: f64 = f[col("slack_events")].parse().expect("slack");
        // the limits of the sweep file decide the status
        let pass = p <= 300.0 && t <= 70.0 && slack <= 0.0;
        assert_eq!(f[col("status")], if pass { "pass" } else { "fail" }, "{l}");
        // the container (20 ft, 2.2 t tare + cargo) and hook weigh 52 kN; a
        // lift-off in waves adds a dynamic part but not a doubling
        assert!((52.0..104.0).contains(&t), "rope tension {t} kN: {l}");
        // the supply pressure stays near its 250 bar setting (pump HPU)
        let ps: f64 = f[col("min_supply_pressure_bar")].parse().expect("supply");
        assert!((200.0..260.0).contains(&ps), "{l}");
    }
    // Hs 3 m moves the crane harder than Hs 0.5 m at the same Tp and heading:
    // the slew brake holds the king against the heel (its lines see none of it)
    let get = |hs: &str, tp: &str, dir: &str| -> f64 {
        let row = lines[1..]
            .iter()
            .map(|l| l.split(',').collect::<Vec<_>>())
            .find(|f| {
                f[col("sea.hs_m")] == hs
                    && f[col("sea.tp_s")] == tp
                    && f[col("sea.direction_deg")] == dir
            })
            .expect("case");
        row[col("max_brake_pct")].parse().expect("brake")
    };
    assert!(
        get("3.0", "9.0", "90.0") > 3.0 * get("0.5", "9.0", "90.0"),
        "brake {} % vs {} %",
        get("3.0", "9.0", "90.0"),
        get("0.5", "9.0", "90.0")
    );
}

#[test]
fn three_shards_in_three_processes_merge_to_the_unsharded_table() {
    let (ref_dir, table) = reference();
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_str().expect("utf-8");
    let s = smoke();
    let children: Vec<_> = (0..3)
        .map(|i| {
            cranetwin(&[
                "sweep",
                s.to_str().expect("utf-8"),
                "--shard",
                &format!("{i}/3"),
                "--jobs",
                "1",
                "--out",
                out,
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn")
        })
        .collect();
    let mut taken = 0;
    for c in children {
        let text = ok(c.wait_with_output().expect("wait"), "shard");
        // "shard I/3 has K: 0 done before, K to run"
        let k: usize = text
            .split(" has ")
            .nth(1)
            .and_then(|r| r.split(':').next())
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or_else(|| panic!("no shard size in:\n{text}"));
        assert!((2..=3).contains(&k), "{text}");
        taken += k;
    }
    assert_eq!(taken, 8, "the shards split the cases without overlap");
    ok(
        cranetwin(&["sweep", "merge", out]).output().expect("merge"),
        "merge",
    );
    let merged = std::fs::read(dir.path().join("results.csv")).expect("results");
    assert_eq!(&merged, table, "sharded and unsharded tables differ");
    for name in [
        "operability_direction_deg-0.0.png",
        "operability_direction_deg-90.0.png",
    ] {
        assert_eq!(
            std::fs::read(dir.path().join(name)).expect("plot"),
            std::fs::read(ref_dir.path().join(name)).expect("reference plot"),
            "{name}"
        );
    }
}

#[test]
fn a_killed_shard_reruns_only_its_missing_cases() {
    let (ref_dir, table) = reference();
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_str().expect("utf-8");
    let s = smoke();
    let args = [
        "sweep",
        s.to_str().expect("utf-8"),
        "--jobs",
        "1",
        "--out",
        out,
    ];
    let mut child = cranetwin(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while case_files(dir.path()).len() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no case finished"
        );
        assert!(
            child.try_wait().expect("wait").is_none(),
            "finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reap");
    let done = case_files(dir.path());
    let n = done.len();
    assert!((2..8).contains(&n), "{n} cases done at the kill");
    // what was written is whole (atomic writes), and equal to the reference
    for f in &done {
        let name = f.file_name().expect("name");
        assert_eq!(
            std::fs::read(f).expect("case"),
            std::fs::read(ref_dir.path().join("cases").join(name)).expect("ref"),
            "{}",
            f.display()
        );
    }
    let text = ok(cranetwin(&args).output().expect("rerun"), "rerun");
    assert!(
        text.contains(&format!("{n} done before, {} to run", 8 - n)),
        "{text}"
    );
    assert!(text.contains(&format!("ran {} cases", 8 - n)), "{text}");
    ok(
        cranetwin(&["sweep", "merge", out]).output().expect("merge"),
        "merge",
    );
    assert_eq!(
        &std::fs::read(dir.path().join("results.csv")).expect("results"),
        table
    );
    // a third run has nothing left to do
    let text = ok(cranetwin(&args).output().expect("again"), "again");
    assert!(text.contains("8 done before, 0 to run"), "{text}");
}

#[test]
fn merge_names_the_missing_cases() {
    let (ref_dir, _) = reference();
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::create_dir_all(dir.path().join("cases")).expect("mkdir");
    std::fs::copy(
        ref_dir.path().join("sweep.json"),
        dir.path().join("sweep.json"),
    )
    .expect("cp");
    let files = case_files(ref_dir.path());
    for f in &files[..5] {
        std::fs::copy(f, dir.path().join("cases").join(f.file_name().expect("n"))).expect("cp");
    }
    let out = cranetwin(&["sweep", "merge", dir.path().to_str().expect("utf-8")])
        .output()
        .expect("merge");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("3 of 8 cases have no current result"), "{err}");
    assert!(!dir.path().join("results.csv").exists(), "no partial table");
}

/// Loads a YAML file.
fn yaml(path: &Path) -> yaml_rust2::Yaml {
    let text = std::fs::read_to_string(path).expect("manifest");
    let mut docs = yaml_rust2::YamlLoader::load_from_str(&text).expect("YAML parses");
    assert_eq!(docs.len(), 1, "{}", path.display());
    docs.remove(0)
}

/// The container of a Job manifest: (command + args with `$(VAR)` expanded,
/// env), the env overridden by `overrides`.
fn job_command(
    job: &yaml_rust2::Yaml,
    overrides: &[(&str, String)],
) -> (Vec<String>, Vec<(String, String)>) {
    let c = &job["spec"]["template"]["spec"]["containers"][0];
    assert_eq!(
        c["workingDir"].as_str(),
        Some("/opt/cranetwin"),
        "the image's repository copy"
    );
    let mut env: Vec<(String, String)> = c["env"]
        .as_vec()
        .expect("env")
        .iter()
        .map(|e| {
            (
                e["name"].as_str().expect("name").to_string(),
                e["value"].as_str().expect("a literal value").to_string(),
            )
        })
        .collect();
    for (k, v) in overrides {
        let slot = env
            .iter_mut()
            .find(|(n, _)| n == k)
            .expect("overridden var is in the manifest");
        slot.1 = v.clone();
    }
    let expand = |s: &str| {
        let mut s = s.to_string();
        for (k, v) in &env {
            s = s.replace(&format!("$({k})"), v);
        }
        assert!(!s.contains("$("), "unexpanded {s}");
        s
    };
    let mut cmd: Vec<String> = c["command"]
        .as_vec()
        .expect("command")
        .iter()
        .map(|x| expand(x.as_str().expect("str")))
        .collect();
    cmd.extend(
        c["args"]
            .as_vec()
            .expect("args")
            .iter()
            .map(|x| expand(x.as_str().expect("str"))),
    );
    (cmd, env)
}

fn run_as_container(cmd: &[String], env: &[(String, String)], extra: &[(&str, String)]) -> String {
    assert_eq!(cmd[0], "cranetwin");
    let mut c = Command::new(BIN);
    c.args(&cmd[1..]).current_dir(repo());
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    c.envs(env.iter().map(|(k, v)| (k.as_str(), v.as_str())));
    c.envs(extra.iter().map(|(k, v)| (*k, v.as_str())));
    ok(c.output().expect("run"), &cmd.join(" "))
}

#[test]
fn the_kubernetes_indexed_job_runs_its_shards_and_merges_to_the_table() {
    let (_, table) = reference();
    let job = yaml(&repo().join("deploy/kubernetes/sweep-job.yaml"));
    assert_eq!(job["kind"].as_str(), Some("Job"));
    assert_eq!(job["spec"]["completionMode"].as_str(), Some("Indexed"));
    // what a user trips on: a locally loaded image pulled Always, a failed
    // index retried without bound, Jobs kept for ever, no claim to mount
    let merge_job = yaml(&repo().join("deploy/kubernetes/merge-job.yaml"));
    for j in [&job, &merge_job] {
        let pod = &j["spec"]["template"]["spec"];
        assert_eq!(
            pod["containers"][0]["imagePullPolicy"].as_str(),
            Some("IfNotPresent")
        );
        assert!(j["spec"]["ttlSecondsAfterFinished"].as_i64().is_some());
        let claim = pod["volumes"][0]["persistentVolumeClaim"]["claimName"]
            .as_str()
            .expect("a claim");
        let pvc = yaml(&repo().join("deploy/kubernetes/results-pvc.yaml"));
        assert_eq!(pvc["kind"].as_str(), Some("PersistentVolumeClaim"));
        assert_eq!(pvc["metadata"]["name"].as_str(), Some(claim));
        assert_eq!(
            pvc["spec"]["accessModes"][0].as_str(),
            Some("ReadWriteMany")
        );
    }
    assert!(job["spec"]["backoffLimitPerIndex"].as_i64().is_some());
    // per-index backoff counts failed pods: the pods are never restarted in place
    assert_eq!(
        job["spec"]["template"]["spec"]["restartPolicy"].as_str(),
        Some("Never")
    );
    // the run script waits for completion or failure, not for one alone
    let run = std::fs::read_to_string(repo().join("deploy/kubernetes/run.sh")).expect("run.sh");
    assert!(run.contains("condition=complete") && run.contains("condition=failed"));
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(repo().join("deploy/kubernetes/run.sh"))
        .output()
        .expect("bash -n");
    assert!(syntax.status.success());
    let completions = job["spec"]["completions"].as_i64().expect("completions") as usize;
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_str().expect("utf-8").to_string();
    let overrides = [
        ("SWEEP", "sweeps/smoke.toml".to_string()),
        ("OUT", out.clone()),
        ("JOBS", "1".to_string()),
    ];
    let (cmd, env) = job_command(&job, &overrides);
    let shards = env
        .iter()
        .find(|(k, _)| k == "CRANETWIN_SHARDS")
        .map(|(_, v)| v.parse::<usize>().expect("number"))
        .expect("CRANETWIN_SHARDS in the manifest");
    assert_eq!(
        shards, completions,
        "CRANETWIN_SHARDS must equal completions"
    );
    // Kubernetes gives each pod its index; two pods at a time here
    for pair in (0..completions).collect::<Vec<_>>().chunks(2) {
        std::thread::scope(|s| {
            for &i in pair {
                let (cmd, env) = (&cmd, &env);
                s.spawn(move || {
                    let text =
                        run_as_container(cmd, env, &[("JOB_COMPLETION_INDEX", i.to_string())]);
                    assert!(
                        text.contains(&format!(
                            "shard {i}/{completions} from Kubernetes JOB_COMPLETION_INDEX"
                        )),
                        "{text}"
                    );
                });
            }
        });
    }
    let merge = yaml(&repo().join("deploy/kubernetes/merge-job.yaml"));
    let (cmd, env) = job_command(&merge, &[("OUT", out.clone())]);
    run_as_container(&cmd, &env, &[]);
    assert_eq!(
        &std::fs::read(dir.path().join("results.csv")).expect("results"),
        table
    );
}

#[test]
fn the_slurm_array_runs_its_tasks_and_merges_to_the_table() {
    let (_, table) = reference();
    let script = repo().join("deploy/slurm/sweep.sbatch");
    let text = std::fs::read_to_string(&script).expect("script");
    let directive = |name: &str| -> String {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("#SBATCH --{name}=")))
            .unwrap_or_else(|| panic!("no #SBATCH --{name}"))
            .trim()
            .to_string()
    };
    let array = directive("array");
    let (lo, hi) = array.split_once('-').expect("a range");
    let (lo, hi): (usize, usize) = (lo.parse().expect("lo"), hi.parse().expect("hi"));
    let cpus = directive("cpus-per-task");
    assert!(cpus.parse::<usize>().is_ok());
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_str().expect("utf-8").to_string();
    let common = |c: &mut Command| {
        c.current_dir(repo());
        for v in SCHEDULER_VARS {
            c.env_remove(v);
        }
        c.env("SWEEP", "sweeps/smoke.toml")
            .env("OUT", &out)
            .env("CRANETWIN", BIN)
            .env("SLURM_ARRAY_JOB_ID", "4242")
            .env("SLURM_ARRAY_TASK_MIN", lo.to_string())
            .env("SLURM_ARRAY_TASK_MAX", hi.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", (hi - lo + 1).to_string())
            // one CPU a task here (the script passes it on as --jobs)
            .env("SLURM_CPUS_PER_TASK", "1");
    };
    for pair in (lo..=hi).collect::<Vec<_>>().chunks(2) {
        std::thread::scope(|s| {
            for &i in pair {
                let common = &common;
                let script = &script;
                s.spawn(move || {
                    let mut c = Command::new("bash");
                    c.arg(script);
                    common(&mut c);
                    c.env("SLURM_ARRAY_TASK_ID", i.to_string());
                    let text = ok(c.output().expect("task"), "array task");
                    assert!(
                        text.contains(&format!("shard {}/{} from Slurm", i - lo, hi - lo + 1)),
                        "{text}"
                    );
                });
            }
        });
    }
    let mut c = Command::new("bash");
    c.arg(repo().join("deploy/slurm/merge.sbatch"));
    common(&mut c);
    ok(c.output().expect("merge"), "merge task");
    assert_eq!(
        &std::fs::read(dir.path().join("results.csv")).expect("results"),
        table
    );
    // two tasks failed (their cases lost): resubmitted by id, `--array=3,5`,
    // Slurm numbering them 3 and 5 of an array from 3 of 2 tasks
    let mine = |shard: usize| {
        case_files(dir.path())
            .into_iter()
            .enumerate()
            .filter(move |(k, _)| k % 8 == shard)
            .map(|(_, f)| f)
    };
    let lost: Vec<PathBuf> = mine(3).chain(mine(5)).collect();
    assert!(!lost.is_empty());
    for f in &lost {
        std::fs::remove_file(f).expect("rm");
    }
    for i in [3, 5] {
        let mut c = Command::new("bash");
        c.arg(&script);
        common(&mut c);
        c.env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "3")
            .env("SLURM_ARRAY_TASK_MAX", "5")
            .env("SLURM_ARRAY_TASK_COUNT", "2");
        let text = ok(c.output().expect("task"), "resubmitted task");
        assert!(text.contains(&format!("shard {i}/8 from Slurm")), "{text}");
    }
    let mut c = Command::new("bash");
    c.arg(repo().join("deploy/slurm/merge.sbatch"));
    common(&mut c);
    ok(c.output().expect("merge"), "merge after the resubmission");
    assert_eq!(
        &std::fs::read(dir.path().join("results.csv")).expect("results"),
        table
    );
    // the merge waits for every task, failed or not (afterok never ran it)
    let submit = std::fs::read_to_string(repo().join("deploy/slurm/submit.sh")).expect("submit");
    assert!(submit.contains("--dependency=\"afterany:"), "{submit}");
    // the submit script at least parses
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(repo().join("deploy/slurm/submit.sh"))
        .output()
        .expect("bash -n");
    assert!(syntax.status.success());
}

/// A container build's context as its build stage sees it: the files it
/// copies into the source folder, copied into a fresh folder, must load the
/// whole workspace (`cargo metadata`, offline) — the Dockerfile once forgot
/// the `fmu` member and the cluster path could not start. The Dockerfile and
/// the Apptainer definition, each without a container runtime.
#[test]
fn the_container_builds_copy_a_workspace_that_loads() {
    let docker = std::fs::read_to_string(repo().join("Dockerfile")).expect("Dockerfile");
    let build_stage = docker.split("\nFROM ").nth(1).expect("the build stage");
    let docker_sources: Vec<String> = build_stage
        .lines()
        .filter(|l| l.starts_with("COPY ") && !l.contains("--from"))
        .flat_map(|l| {
            let parts: Vec<&str> = l.split_whitespace().collect();
            parts[1..parts.len() - 1]
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    let def = std::fs::read_to_string(repo().join("deploy/apptainer/cranetwin.def"))
        .expect("the Apptainer definition");
    let build = def.split("Stage: final").next().expect("the build stage");
    let files = build
        .split("%files")
        .nth(1)
        .and_then(|f| f.split("\n%").next())
        .expect("%files");
    let apptainer_sources: Vec<String> = files
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect();
    for (what, sources) in [
        ("Dockerfile", docker_sources),
        ("Apptainer", apptainer_sources),
    ] {
        assert!(sources.iter().any(|s| s == "src"), "{what}: {sources:?}");
        let ctx = tempfile::tempdir().expect("tmp");
        for src in &sources {
            let from = repo().join(src);
            assert!(from.exists(), "{what}: {src} is not in the repository");
            let st = Command::new("cp")
                .arg("-r")
                .arg(&from)
                .arg(ctx.path().join(src))
                .status()
                .expect("cp");
            assert!(st.success());
        }
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let out = Command::new(cargo)
            .args([
                "metadata",
                "--offline",
                "--locked",
                "--no-deps",
                "--format-version",
                "1",
            ])
            .arg("--manifest-path")
            .arg(ctx.path().join("Cargo.toml"))
            .output()
            .expect("cargo metadata");
        assert!(
            out.status.success(),
            "{what}'s build context does not load the workspace:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(docker.contains("mesa-vulkan-drivers") && docker.contains("ffmpeg"));
    assert!(def.contains("mesa-vulkan-drivers") && def.contains("ffmpeg"));
}

#[test]
fn scheduler_indices_map_to_shards() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let k8s = Shard::from_env(&env(&[
        ("JOB_COMPLETION_INDEX", "3"),
        ("CRANETWIN_SHARDS", "8"),
    ]))
    .expect("ok")
    .expect("some");
    assert_eq!(k8s.0, Shard { index: 3, count: 8 });
    let slurm = Shard::from_env(&env(&[
        ("SLURM_ARRAY_TASK_ID", "12"),
        ("SLURM_ARRAY_TASK_MIN", "10"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]))
    .expect("ok")
    .expect("some");
    assert_eq!(slurm.0, Shard { index: 2, count: 4 });
    let aws = Shard::from_env(&env(&[
        ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
        ("CRANETWIN_SHARDS", "2"),
    ]))
    .expect("ok")
    .expect("some");
    assert_eq!(aws.0, Shard { index: 0, count: 2 });
    // Slurm, the failed tasks resubmitted by id (`--array=3,5`): Slurm sets
    // MIN 3 and COUNT 2, the shards are still those of the whole sweep
    let resubmitted = Shard::from_env(&env(&[
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
        ("CRANETWIN_SHARDS", "8"),
    ]))
    .expect("ok")
    .expect("some");
    assert_eq!(resubmitted.0, Shard { index: 5, count: 8 });
    // a stepped array `0-6:2`: four tasks, four shards
    let stepped = Shard::from_env(&env(&[
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_STEP", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]))
    .expect("ok")
    .expect("some");
    assert_eq!(stepped.0, Shard { index: 2, count: 4 });
    // a list without CRANETWIN_SHARDS cannot be placed: said so
    let e = Shard::from_env(&env(&[
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ]))
    .expect_err("a list");
    assert!(format!("{e}").contains("CRANETWIN_SHARDS"), "{e}");
    assert!(Shard::from_env(&env(&[])).expect("ok").is_none());
    // mistakes are errors that say what to set
    let e = Shard::from_env(&env(&[("JOB_COMPLETION_INDEX", "1")])).expect_err("no count");
    assert!(format!("{e}").contains("CRANETWIN_SHARDS"), "{e}");
    let e = Shard::from_env(&env(&[
        ("JOB_COMPLETION_INDEX", "8"),
        ("CRANETWIN_SHARDS", "8"),
    ]))
    .expect_err("out of range");
    assert!(format!("{e}").contains("shard 8 of 8"), "{e}");
    let e = Shard::from_env(&env(&[
        ("SLURM_ARRAY_TASK_ID", "x"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ]))
    .expect_err("not a number");
    assert!(format!("{e}").contains("SLURM_ARRAY_TASK_ID"), "{e}");
    for bad in ["3/3", "1", "a/b", "0/0", "-1/2"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    // a slice is every N-th case: the shards cover the cases once
    let n = 3;
    for pos in 0..20 {
        let owners = (0..n)
            .filter(|&i| Shard { index: i, count: n }.takes(pos))
            .count();
        assert_eq!(owners, 1);
    }
}

fn write_sweep(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("s.toml");
    let scene = repo().join("scenes/lift_sea.toml");
    std::fs::write(&path, text.replace("SCENE", scene.to_str().expect("utf-8"))).expect("write");
    path
}

#[test]
fn sweep_files_with_mistakes_are_refused_with_file_line_col() {
    let dir = tempfile::tempdir().expect("tmp");
    let cases: &[(&str, &str)] = &[
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\nmetrics = [\"peak_pressure\"]\n",
            "s.toml:4:12: unknown metric `peak_pressure`",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.hs_m\" = { from = 1.0, to = 0.5, step = 0.5 }\n",
            "s.toml:5:14: axis `sea.hs_m`: a range needs finite from ≤ to",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.hs_m\" = []\n",
            "s.toml:5:14: axis `sea.hs_m` has no values",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[limits]\nslack_events = { below = 1 }\n",
            "s.toml:5:16: limit `slack_events` must be { max = NUMBER } or { min = NUMBER }",
        ),
        (
            "[sweep]\nname = \"x y\"\nscene = \"SCENE\"\n",
            "s.toml:2:8: `name` must be 1–64 letters",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.hs_m\" = { from = 0.0, to = 1.0e9, step = 1.0e-3 }\n",
            "at most 10000",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\nsea.hs_m = [1.0, 1.0]\n",
            "s.toml:5:12: axis `sea.hs_m` repeats the value 1.0",
        ),
        (
            "[sweep]\nname = \"x\"\nscene = \"no_such_scene.toml\"\n",
            "s.toml:3:9:",
        ),
        ("[sweep\nname = 1\n", "s.toml:1:7:"),
    ];
    for (text, want) in cases {
        let path = write_sweep(dir.path(), text);
        let e = format!("{:#}", Sweep::load(&path).expect_err(text));
        assert!(e.contains(want), "{text}\nwant `{want}` in:\n{e}");
    }
    // a value the scene refuses names the case and the scene's own message
    let path = write_sweep(
        dir.path(),
        "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.hs_m\" = [1.0, -2.0]\n",
    );
    let e = format!("{:#}", Sweep::load(&path).expect_err("negative Hs"));
    assert!(e.contains("sea.hs_m=-2.0") && e.contains("hs_m"), "{e}");
    // an unknown scene key too
    let path = write_sweep(
        dir.path(),
        "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.wave_height\" = [1.0]\n",
    );
    let e = format!("{:#}", Sweep::load(&path).expect_err("unknown key"));
    assert!(e.contains("wave_height"), "{e}");
}

#[test]
fn ranges_ids_and_limits() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = write_sweep(
        dir.path(),
        "[sweep]\nname = \"x\"\nscene = \"SCENE\"\n[axes]\n\"sea.hs_m\" = { from = 0.1, to = 0.5, step = 0.1 }\n\"sea.seed\" = { from = 1, to = 3, step = 1 }\n\"sea.tp_s\" = { from = 5.0, to = 6.0, count = 3 }\n",
    );
    let s = Sweep::load(&path).expect("valid");
    let values: Vec<String> = s.axes[0]
        .values
        .iter()
        .map(cranetwin::sweep::value_text)
        .collect();
    assert_eq!(values, ["0.1", "0.2", "0.3", "0.4", "0.5"]);
    let seeds: Vec<String> = s.axes[1].values.iter().map(|v| v.to_string()).collect();
    assert_eq!(
        seeds,
        ["1", "2", "3"],
        "an integer range stays integer (the seed)"
    );
    let tp: Vec<String> = s.axes[2]
        .values
        .iter()
        .map(cranetwin::sweep::value_text)
        .collect();
    assert_eq!(tp, ["5.0", "5.5", "6.0"]);
    let cases = s.cases().expect("cases");
    assert_eq!(cases.len(), 45);
    // ids: FNV-1a 64 of `key=value` lines (reference vector: FNV-1a("a") = af63dc4c8601ec8c)
    let one = cases
        .iter()
        .find(|c| c.label() == "sea.hs_m=0.3, sea.seed=2, sea.tp_s=5.5")
        .expect("case");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in b"sea.hs_m=0.3\nsea.seed=2\nsea.tp_s=5.5\n" {
        h = (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
    }
    assert_eq!(one.id, format!("{h:016x}"));
    let mut a: u64 = 0xcbf2_9ce4_8422_2325;
    a = (a ^ u64::from(b'a')).wrapping_mul(0x0100_0000_01b3);
    assert_eq!(format!("{a:016x}"), "af63dc4c8601ec8c");
    // the case's scene is the base with its values
    let text = s.scene_text(one).expect("text");
    let model = cranetwin::scene::load_str(&text, &s.scene_path).expect("compiles");
    let base = cranetwin::scene::load(&s.scene_path).expect("base");
    assert_ne!(format!("{:?}", model.sea), format!("{:?}", base.sea));
    assert!(
        text.contains("hs_m = 0.3") && text.contains("seed = 2") && text.contains("tp_s = 5.5")
    );

    // limits: the furthest-used limit is the limiting one; a missing value fails
    let mut s = s;
    let idx = |n: &str| {
        cranetwin::sweep::METRICS
            .iter()
            .position(|m| m.name == n)
            .expect(n)
    };
    s.metrics = vec![idx("max_rope_tension_kn"), idx("landing_speed_m_s")];
    s.limits = vec![
        (idx("max_rope_tension_kn"), Bound::Max(80.0)),
        (idx("landing_speed_m_s"), Bound::Max(0.5)),
    ];
    let (st, lim, u) = judge(&s, &[Some(60.0), Some(0.45)], false);
    assert_eq!((st, lim.as_str()), (Status::Pass, "landing_speed_m_s"));
    assert!((u.expect("u") - 0.9).abs() < 1e-12);
    let (st, lim, _) = judge(&s, &[Some(90.0), Some(0.1)], false);
    assert_eq!((st, lim.as_str()), (Status::Fail, "max_rope_tension_kn"));
    let (st, lim, u) = judge(&s, &[Some(60.0), None], false);
    assert_eq!(
        (st, lim.as_str(), u),
        (Status::Fail, "landing_speed_m_s", None),
        "no landing fails"
    );
    let (st, lim, _) = judge(&s, &[Some(60.0), Some(0.1)], true);
    assert_eq!((st, lim.as_str()), (Status::Fail, "diverged"));
    assert!(Bound::Min(90.0).holds(Some(95.0)) && !Bound::Min(90.0).holds(Some(85.0)));
}

/// A case's metrics are those `cranetwin run` reports for the case's scene.
#[test]
fn a_case_records_what_the_run_summary_says() {
    let (ref_dir, _) = reference();
    let s = Sweep::load(&smoke()).expect("smoke");
    let case = s.cases().expect("cases").into_iter().next().expect("one");
    let dir = tempfile::tempdir().expect("tmp");
    let scene = dir.path().join("case.toml");
    std::fs::write(&scene, s.scene_text(&case).expect("text")).expect("write");
    // the base's relative paths (none in lift_sea) would resolve from its folder
    let text = ok(
        cranetwin(&["run", scene.to_str().expect("utf-8")])
            .output()
            .expect("run"),
        "run",
    );
    let result: serde_json::Value = serde_json::from_slice(
        &std::fs::read(
            ref_dir
                .path()
                .join("cases")
                .join(format!("{}.json", case.id)),
        )
        .expect("case"),
    )
    .expect("json");
    let metric = |n: &str| -> f64 {
        result["metrics"][n]
            .as_str()
            .expect(n)
            .parse()
            .expect("num")
    };
    let after = |marker: &str| -> f64 {
        let rest = text
            .split(marker)
            .nth(1)
            .unwrap_or_else(|| panic!("`{marker}` in\n{text}"));
        rest.split_whitespace()
            .next()
            .expect("n")
            .trim_end_matches([',', ';'])
            .parse()
            .expect("number")
    };
    assert!(
        (after("tension max ") - metric("max_rope_tension_kn")).abs() < 0.051,
        "{text}"
    );
    let supply_min: f64 = text
        .split("supply pressure ")
        .nth(1)
        .and_then(|r| r.split("..").next())
        .and_then(|v| v.parse().ok())
        .expect("supply pressure");
    assert!(
        (supply_min - metric("min_supply_pressure_bar")).abs() < 0.051,
        "{text}"
    );
    assert_eq!(after("in the air ") as u64, metric("slack_events") as u64);
    // the largest chamber pressure of the summary's actuator lines
    let peak = ["p_A max ", "p_B max "]
        .iter()
        .flat_map(|m| text.split(m).skip(1))
        .filter_map(|r| r.split_whitespace().next()?.parse::<f64>().ok())
        .fold(0.0_f64, f64::max);
    assert!(
        (peak - metric("max_chamber_pressure_bar")).abs() < 0.051,
        "{peak} vs {}",
        metric("max_chamber_pressure_bar")
    );
}

/// Copies a sweep output folder (its description and case files).
fn copy_sweep_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("cases")).expect("mkdir");
    std::fs::copy(from.join("sweep.json"), to.join("sweep.json")).expect("cp");
    for f in case_files(from) {
        std::fs::copy(&f, to.join("cases").join(f.file_name().expect("n"))).expect("cp");
    }
}

/// Hardening II row 8: a case file copied over another's name, edited, or
/// forged consistently (its checksum recomputed) is not merged and not
/// skipped by a rerun: merge wrote case A twice and B never, and a `pass`
/// with 1e308 bar went into the table.
#[test]
fn copied_edited_or_forged_case_files_are_refused_and_rerun() {
    let (ref_dir, table) = reference();
    let manifest = cranetwin::sweep::merge::read_manifest(ref_dir.path()).expect("manifest");
    let files = case_files(ref_dir.path());
    let dir = tempfile::tempdir().expect("tmp");
    copy_sweep_dir(ref_dir.path(), dir.path());
    let (a, b) = (&files[0], &files[1]);
    let b_name = b.file_name().expect("n");
    std::fs::copy(a, dir.path().join("cases").join(b_name)).expect("cp");
    let merge = |d: &Path| {
        cranetwin(&["sweep", "merge", d.to_str().expect("utf-8")])
            .output()
            .expect("merge")
    };
    let out = merge(dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("holds case"), "{err}");
    assert!(!dir.path().join("results.csv").exists(), "no table");

    // edited: a failing case made to pass with an absurd pressure
    let dir2 = tempfile::tempdir().expect("tmp");
    copy_sweep_dir(ref_dir.path(), dir2.path());
    let target = dir2.path().join("cases").join(b_name);
    let text = std::fs::read_to_string(&target).expect("case");
    let mut r: cranetwin::sweep::CaseResult = serde_json::from_str(&text).expect("json");
    r.status = Status::Pass;
    r.metrics
        .insert("max_chamber_pressure_bar".into(), "1e308".into());
    std::fs::write(&target, serde_json::to_string_pretty(&r).expect("json")).expect("write");
    let out = merge(dir2.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("checksum"), "{err}");
    // forged with the checksum recomputed: the status does not follow
    let id = b_name
        .to_string_lossy()
        .trim_end_matches(".json")
        .to_string();
    let e = r.clone().seal().check(&manifest, &id).expect_err("forged");
    assert!(e.contains("does not follow"), "{e}");
    // the reference's own files pass the same check
    for f in &files {
        let id = f.file_stem().expect("stem").to_string_lossy().into_owned();
        let r: cranetwin::sweep::CaseResult =
            serde_json::from_slice(&std::fs::read(f).expect("case")).expect("json");
        r.check(&manifest, &id).expect("an honest case file");
    }
    // a rerun runs the refused case again, and the merge is the reference's
    let s = smoke();
    let text = ok(
        cranetwin(&[
            "sweep",
            s.to_str().expect("utf-8"),
            "--jobs",
            "1",
            "--out",
            dir2.path().to_str().expect("utf-8"),
        ])
        .output()
        .expect("rerun"),
        "rerun",
    );
    assert!(text.contains("7 done before, 1 to run"), "{text}");
    assert!(text.contains("not current results and run again"), "{text}");
    ok(merge(dir2.path()), "merge");
    assert_eq!(
        &std::fs::read(dir2.path().join("results.csv")).expect("results"),
        table
    );
}

/// Hardening II row 9: a second, different sweep on an output folder a sweep
/// is running in is refused at once (both ran and the second overwrote the
/// first's description); shards of the same sweep share it (the shard tests).
/// And `sweep merge DIR | head -1` (row 2) ends quietly.
#[test]
fn a_second_sweep_on_a_busy_folder_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let o = out.to_str().expect("utf-8");
    let s = smoke();
    let mut first = cranetwin(&[
        "sweep",
        s.to_str().expect("utf-8"),
        "--jobs",
        "1",
        "--out",
        o,
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("spawn");
    let start = Instant::now();
    while !out.join("cases").is_dir() {
        assert!(start.elapsed() < Duration::from_secs(60), "no start");
        std::thread::sleep(Duration::from_millis(5));
    }
    // the same sweep with another limit: another fingerprint
    let text = std::fs::read_to_string(&s)
        .expect("smoke")
        .replace("max = 70.0", "max = 71.0")
        .replace("../scenes/", &format!("{}/scenes/", repo().display()));
    let other = dir.path().join("other.toml");
    std::fs::write(&other, text).expect("write");
    let started = Instant::now();
    let second = cranetwin(&[
        "sweep",
        other.to_str().expect("utf-8"),
        "--jobs",
        "1",
        "--out",
        o,
    ])
    .output()
    .expect("second");
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "{err}");
    assert!(err.contains("another sweep is running"), "{err}");
    assert!(started.elapsed() < Duration::from_secs(5));
    // a merge waits for nobody: refused while the sweep runs
    let m = cranetwin(&["sweep", "merge", o]).output().expect("merge");
    assert!(!m.status.success());
    assert!(String::from_utf8_lossy(&m.stderr).contains("still running"));
    assert!(first.wait().expect("first").success());
    // and after it, a merge into a closed stdout ends quietly
    let mut child = cranetwin(&["sweep", "merge", o])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("merge");
    drop(child.stdout.take());
    let done = child.wait_with_output().expect("ends");
    let e = String::from_utf8_lossy(&done.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(done.status.code(), Some(0), "{e}");
    assert!(out.join("results.csv").is_file());
}
