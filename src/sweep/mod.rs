//! Operability sweeps: one base scene run over a grid of parameters (sea
//! states, seeds, payload masses, controller modes, any scene key), each case
//! deterministic and independent, so a sweep splits into shards for a cluster
//! scheduler, resumes after a crash and merges into one table.
//!
//! A sweep file names the base scene, fixed overrides (`[set]`), the axes
//! (`[axes]`: scene keys by their dotted path, each a list or a range), the
//! metrics to record and the limits that decide pass or fail. Every case has
//! an id derived from its parameters alone (FNV-1a of their canonical text),
//! so adding a value to an axis keeps the ids of the cases already run.
//!
//! `DIR/sweep.json` describes the sweep (every case, the fingerprint of what
//! decides the results); `DIR/cases/ID.json` holds one case's result, written
//! atomically; `merge` reads them into `DIR/results.csv` and the operability
//! plots. See docs/sweeps.md.

pub mod merge;
mod metrics;
pub mod plot;
mod spec;

pub use metrics::*;
pub use spec::*;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::model::{Model, Plant};
use crate::scene::{Locator, Seg};
use crate::sim::{self, RunOptions, Signals};

/// The most cases one sweep may expand to.
pub const MAX_CASES: usize = 100_000;
/// The most values one range axis may have.
const MAX_AXIS_VALUES: usize = 10_000;
/// The largest sweep file read.
const MAX_SWEEP_BYTES: u64 = 1 << 20;
/// Version of the files in a sweep's output folder.
pub const FORMAT_VERSION: u32 = 2;

/// The description of a sweep in its output folder (`DIR/sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepManifest {
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// The sweep's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The fingerprint of what decides the results.
    pub fingerprint: String,
    /// The axes' keys, slowest first.
    pub axes: Vec<String>,
    /// The recorded metrics, in table order.
    pub metrics: Vec<String>,
    /// The limits: metric → bound.
    pub limits: IndexMap<String, Bound>,
    /// Every case: id → parameter values as text.
    pub cases: IndexMap<String, IndexMap<String, String>>,
}

impl Sweep {
    /// The manifest of this sweep.
    pub fn manifest(&self) -> Result<SweepManifest> {
        Ok(SweepManifest {
            version: FORMAT_VERSION,
            name: self.name.clone(),
            description: self.description.clone(),
            fingerprint: self.fingerprint.clone(),
            axes: self.axes.iter().map(|a| a.key.clone()).collect(),
            metrics: self
                .metrics
                .iter()
                .map(|&m| METRICS[m].name.to_string())
                .collect(),
            limits: self
                .limits
                .iter()
                .map(|&(m, b)| (METRICS[m].name.to_string(), b))
                .collect(),
            cases: self
                .cases()?
                .into_iter()
                .map(|c| {
                    let p = c
                        .params
                        .iter()
                        .map(|(k, v)| (k.clone(), value_text(v)))
                        .collect();
                    (c.id, p)
                })
                .collect(),
        })
    }
}

/// Which slice of the cases a process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// All cases.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` (0 ≤ I < N).
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || {
            anyhow::anyhow!(
                "--shard `{}` must be I/N with 0 ≤ I < N (e.g. 0/4)",
                crate::output::escape(s)
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(index, count).ok_or_else(bad)
    }

    fn new(index: usize, count: usize) -> Option<Self> {
        (count >= 1 && index < count && count <= MAX_CASES).then_some(Self { index, count })
    }

    /// The shard from a scheduler's environment, when one is set: Kubernetes
    /// Indexed Jobs (`JOB_COMPLETION_INDEX`, with `CRANETWIN_SHARDS` = the
    /// completions), Slurm job arrays (`SLURM_ARRAY_TASK_ID` −
    /// `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_COUNT`), AWS Batch array jobs
    /// (`AWS_BATCH_JOB_ARRAY_INDEX`, with `CRANETWIN_SHARDS` = the array size).
    pub fn from_env(get: &dyn Fn(&str) -> Option<String>) -> Result<Option<(Self, &'static str)>> {
        let num = |name: &str| -> Result<Option<usize>> {
            match get(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| {
                    anyhow::anyhow!(
                        "{name}=`{}` is not a whole number",
                        crate::output::escape(&v)
                    )
                }),
            }
        };
        let need_count = |who: &str| -> Result<usize> {
            num("CRANETWIN_SHARDS")?.ok_or_else(|| {
                anyhow::anyhow!("{who} is set but CRANETWIN_SHARDS (the number of shards) is not; set it to the job's completions / array size, or pass --shard I/N")
            })
        };
        let found = if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            Some((
                i,
                need_count("JOB_COMPLETION_INDEX")?,
                "Kubernetes JOB_COMPLETION_INDEX",
            ))
        } else if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            if let Some(count) = num("CRANETWIN_SHARDS")? {
                // the task id is the shard: a resubmitted subset of the tasks
                // (`--array=3,5`) runs the same shards as the first submission
                Some((id, count, "Slurm SLURM_ARRAY_TASK_ID"))
            } else {
                // the task's place in the array: `0-7`, `10-13`, `0-6:2`
                let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
                let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
                let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                    anyhow::anyhow!("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not (or set CRANETWIN_SHARDS)")
                })?;
                let from_min = id.checked_sub(min).ok_or_else(|| {
                    anyhow::anyhow!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
                })?;
                if !from_min.is_multiple_of(step) || from_min / step >= count {
                    bail!(
                        "Slurm task {id} of an array of {count} from {min} (step {step}) is not one shard of {count}: an array that is a list or a resubmitted subset needs CRANETWIN_SHARDS (the shards of the whole sweep; the task id is then the shard)"
                    );
                }
                Some((from_min / step, count, "Slurm SLURM_ARRAY_TASK_ID"))
            }
        } else if let Some(i) = num("AWS_BATCH_JOB_ARRAY_INDEX")? {
            Some((
                i,
                need_count("AWS_BATCH_JOB_ARRAY_INDEX")?,
                "AWS Batch AWS_BATCH_JOB_ARRAY_INDEX",
            ))
        } else {
            None
        };
        match found {
            None => Ok(None),
            Some((i, n, who)) => Self::new(i, n).map(|s| Some((s, who))).ok_or_else(|| {
                anyhow::anyhow!("{who}: shard {i} of {n} is not a valid slice (0 ≤ index < count)")
            }),
        }
    }

    /// True when the case at `position` (in id order) belongs to this shard.
    pub fn takes(self, position: usize) -> bool {
        position % self.count == self.index
    }
}

/// What `sweep` was asked to do.
pub struct SweepRequest<'a> {
    /// The sweep file.
    pub sweep: PathBuf,
    /// The output folder (default `out/sweeps/NAME`).
    pub out: Option<PathBuf>,
    /// Parallel cases.
    pub jobs: usize,
    /// The slice to run.
    pub shard: Shard,
    /// Set by a signal handler: no new case starts, running ones stop.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called with a line per finished case.
    pub report: &'a (dyn Fn(&str) + Sync),
}

/// What a sweep run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    /// Cases in this shard.
    pub in_shard: usize,
    /// Of those, already done before (skipped).
    pub skipped: usize,
    /// Run now.
    pub ran: usize,
    /// Of those run now: passed.
    pub passed: usize,
    /// Cases that could not run (not written; a rerun tries them again).
    pub errors: Vec<String>,
    /// True when interrupted before the shard was done.
    pub interrupted: bool,
    /// The output folder.
    pub out: PathBuf,
}

/// The result file of a case.
pub fn case_path(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.json"))
}

/// Case `id`'s result in `out` as it must be to count: `Ok(None)` when there
/// is none, `Err(why)` when the file is there but is not an intact, current
/// result of that case of the sweep `m` describes ([`CaseResult::check`]).
pub fn current_case(
    out: &Path,
    m: &SweepManifest,
    id: &str,
) -> std::result::Result<Option<CaseResult>, String> {
    let path = case_path(out, id);
    if !path.exists() {
        return Ok(None);
    }
    let bytes = crate::output::read_bytes_limited(&path, 1 << 20).map_err(|e| format!("{e:#}"))?;
    let r: CaseResult =
        serde_json::from_slice(&bytes).map_err(|e| format!("not a case result: {e}"))?;
    r.check(m, id)?;
    Ok(Some(r))
}

/// The lock file a sweep holds (shared) while it runs in its folder.
pub(crate) const RUN_LOCK: &str = ".running.lock";
/// The lock file held (exclusive) while a sweep claims its folder or a merge
/// reads it.
pub(crate) const SETUP_LOCK: &str = ".setup.lock";

/// An advisory lock on a file of a sweep folder (flock: the OS releases it
/// when the process ends, however it ends).
pub(crate) struct FolderLock(std::fs::File, PathBuf);

impl FolderLock {
    fn open(dir: &Path, name: &str) -> Result<(std::fs::File, PathBuf)> {
        let path = dir.join(name);
        let f = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .with_context(|| format!("cannot open the lock file {}", path.display()))?;
        Ok((f, path))
    }

    /// Waits for the lock (held briefly by whoever has it).
    pub(crate) fn exclusive(dir: &Path, name: &str) -> Result<Self> {
        let (f, path) = Self::open(dir, name)?;
        f.lock()
            .with_context(|| format!("cannot lock {}", path.display()))?;
        Ok(Self(f, path))
    }

    /// The lock if nobody holds it, else `None`.
    pub(crate) fn try_exclusive(dir: &Path, name: &str) -> Result<Option<Self>> {
        let (f, path) = Self::open(dir, name)?;
        match f.try_lock() {
            Ok(()) => Ok(Some(Self(f, path))),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => {
                Err(e).with_context(|| format!("cannot lock {}", path.display()))
            }
        }
    }

    fn shared(dir: &Path, name: &str) -> Result<Self> {
        let (f, path) = Self::open(dir, name)?;
        f.lock_shared()
            .with_context(|| format!("cannot lock {}", path.display()))?;
        Ok(Self(f, path))
    }

    /// The same lock, shared (under the setup lock, so nobody slips in).
    fn into_shared(self) -> Result<Self> {
        self.0
            .lock_shared()
            .with_context(|| format!("cannot lock {}", self.1.display()))?;
        Ok(self)
    }
}

/// `cranetwin sweep`: runs this shard's cases not yet done, `jobs` at a time,
/// each result written atomically as it finishes.
pub fn run(req: &SweepRequest<'_>) -> Result<SweepOutcome> {
    let sweep = Sweep::load(&req.sweep)?;
    if !(1..=256).contains(&req.jobs) {
        bail!("--jobs {} must be 1..=256", req.jobs);
    }
    let out = req
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join("sweeps").join(&sweep.name));
    let manifest = sweep.manifest()?;
    let manifest_path = out.join("sweep.json");
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    // held to the end of the run: the folder is this sweep's (shards of the
    // same sweep share it)
    let setup = FolderLock::exclusive(&out, SETUP_LOCK)?;
    let running = match FolderLock::try_exclusive(&out, RUN_LOCK)? {
        Some(alone) => alone.into_shared()?,
        None => {
            // another process is running a sweep here: join it only if it
            // is this sweep (another shard), never replace its description
            let same = crate::output::read_bytes_limited(&manifest_path, 64 << 20)
                .ok()
                .and_then(|b| serde_json::from_slice::<SweepManifest>(&b).ok())
                .is_some_and(|m| m.name == manifest.name && m.fingerprint == manifest.fingerprint);
            if !same {
                bail!(
                    "another sweep is running on {} (its sweep.json is not this sweep's); wait for it or choose another --out",
                    out.display()
                );
            }
            FolderLock::shared(&out, RUN_LOCK)?
        }
    };
    if let Ok(bytes) = crate::output::read_bytes_limited(&manifest_path, 64 << 20) {
        let old: SweepManifest = serde_json::from_slice(&bytes).with_context(|| {
            format!(
                "{} is not a sweep description; choose another --out",
                manifest_path.display()
            )
        })?;
        if old.name != manifest.name {
            bail!(
                "{} holds the results of sweep `{}`, not `{}`; choose another --out",
                out.display(),
                crate::output::escape(&old.name),
                manifest.name
            );
        }
    }
    let json = serde_json::to_string_pretty(&manifest)? + "\n";
    crate::output::write_atomic(&manifest_path, json.as_bytes())?;
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create {}", out.join("cases").display()))?;
    drop(setup);

    let cases = sweep.cases()?;
    let mine: Vec<&Case> = cases
        .iter()
        .enumerate()
        .filter(|(i, _)| req.shard.takes(*i))
        .map(|(_, c)| c)
        .collect();
    let mut not_current = Vec::new();
    let todo: Vec<&Case> = mine
        .iter()
        .copied()
        .filter(|c| match current_case(&out, &manifest, &c.id) {
            Ok(Some(_)) => false,
            Ok(None) => true,
            Err(why) => {
                not_current.push(format!("{}: {why}", c.id));
                true
            }
        })
        .collect();
    if let Some(first) = not_current.first() {
        (req.report)(&format!(
            "{} case file(s) are not current results and run again (e.g. {first})",
            not_current.len()
        ));
    }
    let skipped = mine.len() - todo.len();
    (req.report)(&format!(
        "sweep `{}`: {} cases, shard {}/{} has {}: {} done before, {} to run on {} job(s)",
        sweep.name,
        cases.len(),
        req.shard.index,
        req.shard.count,
        mine.len(),
        skipped,
        todo.len(),
        req.jobs.min(todo.len().max(1))
    ));
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let passed = AtomicUsize::new(0);
    let errors = std::sync::Mutex::new(Vec::new());
    let stop = || req.interrupt.is_some_and(|f| f.load(Ordering::Relaxed));
    std::thread::scope(|scope| {
        for _ in 0..req.jobs.min(todo.len()) {
            scope.spawn(|| {
                loop {
                    if stop() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(k) else { break };
                    match run_one(&sweep, case, &out, req.interrupt) {
                        Ok(Some(r)) => {
                            if r.status == Status::Pass {
                                passed.fetch_add(1, Ordering::Relaxed);
                            }
                            let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                            (req.report)(&format!(
                                "[{n}/{}] {} {}{}: {}",
                                todo.len(),
                                r.id,
                                r.status.word(),
                                limiting_text(&manifest, &r),
                                case.label()
                            ));
                        }
                        Ok(None) => break, // interrupted
                        Err(e) => {
                            (req.report)(&format!("case {} failed to run: {e:#}", case.id));
                            if let Ok(mut v) = errors.lock() {
                                v.push(format!("{}: {e:#}", case.id));
                            }
                        }
                    }
                }
            });
        }
    });
    let ran = finished.load(Ordering::Relaxed);
    drop(running);
    Ok(SweepOutcome {
        in_shard: mine.len(),
        skipped,
        ran,
        passed: passed.load(Ordering::Relaxed),
        errors: errors.into_inner().unwrap_or_default(),
        interrupted: stop() && skipped + ran < mine.len(),
        out,
    })
}

/// Runs one case and writes its result; `None` when interrupted.
fn run_one(
    sweep: &Sweep,
    case: &Case,
    out: &Path,
    interrupt: Option<&AtomicBool>,
) -> Result<Option<CaseResult>> {
    let model = sweep.model(case)?;
    let (values, message) = match run_case(sweep, &model, interrupt) {
        Ok(v) => v,
        Err(_) if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) => return Ok(None),
        Err(e) => return Err(e),
    };
    let diverged = !message.is_empty();
    let (status, limiting, utilisation) = judge(sweep, &values, diverged);
    let result = CaseResult {
        version: FORMAT_VERSION,
        sweep: sweep.name.clone(),
        fingerprint: sweep.fingerprint.clone(),
        id: case.id.clone(),
        params: case
            .params
            .iter()
            .map(|(k, v)| (k.clone(), value_text(v)))
            .collect(),
        status,
        limiting,
        utilisation: num_text(utilisation),
        metrics: sweep
            .metrics
            .iter()
            .zip(&values)
            .map(|(&m, v)| (METRICS[m].name.to_string(), num_text(*v)))
            .collect(),
        message,
        checksum: String::new(),
    }
    .seal();
    let json = serde_json::to_string_pretty(&result)? + "\n";
    crate::output::write_atomic(&case_path(out, &case.id), json.as_bytes())?;
    Ok(Some(result))
}
