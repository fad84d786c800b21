//! `cranetwin sweep merge DIR`: the case results of every shard into one
//! table (`DIR/results.csv`, one row per case sorted by id) and the
//! operability plots.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::{CaseResult, FORMAT_VERSION, Status, SweepManifest, current_case};

/// What a merge wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeOutcome {
    /// Cases in the table.
    pub cases: usize,
    /// Of those, passed.
    pub passed: usize,
    /// Files written (the table first).
    pub files: Vec<PathBuf>,
}

/// Reads a sweep folder's description.
pub fn read_manifest(dir: &Path) -> Result<SweepManifest> {
    let path = dir.join("sweep.json");
    let bytes = crate::output::read_bytes_limited(&path, 64 << 20).with_context(|| {
        format!(
            "{} is not a sweep output folder (no sweep.json)",
            dir.display()
        )
    })?;
    let m: SweepManifest = serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: not a sweep description", path.display()))?;
    if m.version != FORMAT_VERSION {
        bail!(
            "{}: format version {} (this cranetwin reads {FORMAT_VERSION})",
            path.display(),
            m.version
        );
    }
    Ok(m)
}

/// Every case's result, in id order; an error names the missing or stale ones.
pub fn read_results(dir: &Path, m: &SweepManifest) -> Result<Vec<CaseResult>> {
    let mut results = Vec::with_capacity(m.cases.len());
    let mut missing = Vec::new();
    let mut refused = Vec::new();
    let mut ids: Vec<&String> = m.cases.keys().collect();
    ids.sort();
    for id in ids {
        match current_case(dir, m, id) {
            Ok(Some(r)) => results.push(r),
            Ok(None) => missing.push(id.as_str()),
            Err(why) => refused.push(format!("{id}: {why}")),
        }
    }
    if !refused.is_empty() {
        bail!(
            "{} of {} case files in {} are not current results of their cases, so nothing was merged:\n  {}\nrun the sweep again: it reruns them",
            refused.len(),
            m.cases.len(),
            dir.join("cases").display(),
            first(&refused, 10, "\n  ")
        );
    }
    if !missing.is_empty() {
        bail!(
            "{} of {} cases have no current result in {} (e.g. {}); run the sweep (or its missing shards) again: it runs only those",
            missing.len(),
            m.cases.len(),
            dir.join("cases").display(),
            first(&missing, 5, ", ")
        );
    }
    Ok(results)
}

/// The first `n` of `items`, joined by `sep` (for a message).
fn first(items: &[impl AsRef<str>], n: usize, sep: &str) -> String {
    items
        .iter()
        .take(n)
        .map(AsRef::as_ref)
        .collect::<Vec<&str>>()
        .join(sep)
}

/// Quotes a CSV field when it needs it.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The results table: `id, <axes>, status, limiting, utilisation, <metrics>`.
pub fn table(m: &SweepManifest, results: &[CaseResult]) -> String {
    let mut out = String::new();
    let mut header: Vec<String> = vec!["id".into()];
    header.extend(m.axes.iter().cloned());
    header.extend(["status", "limiting", "utilisation"].map(String::from));
    header.extend(m.metrics.iter().cloned());
    header.push("message".into());
    out.push_str(
        &header
            .iter()
            .map(|h| field(h))
            .collect::<Vec<_>>()
            .join(","),
    );
    out.push('\n');
    for r in results {
        let mut row = vec![r.id.clone()];
        row.extend(
            m.axes
                .iter()
                .map(|a| r.params.get(a).cloned().unwrap_or_default()),
        );
        row.push(r.status.word().into());
        row.push(r.limiting.clone());
        row.push(r.utilisation.clone());
        row.extend(
            m.metrics
                .iter()
                .map(|k| r.metrics.get(k).cloned().unwrap_or_default()),
        );
        row.push(r.message.clone());
        out.push_str(&row.iter().map(|f| field(f)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// Merges `dir`: writes `results.csv` and the operability plots.
pub fn merge(dir: &Path) -> Result<MergeOutcome> {
    let m = read_manifest(dir)?;
    // not while a sweep still writes its cases here
    let _setup = super::FolderLock::exclusive(dir, super::SETUP_LOCK)?;
    if super::FolderLock::try_exclusive(dir, super::RUN_LOCK)?.is_none() {
        bail!(
            "a sweep is still running on {}: merge when it has finished",
            dir.display()
        );
    }
    let results = read_results(dir, &m)?;
    let csv = table(&m, &results);
    let path = dir.join("results.csv");
    crate::output::write_atomic(&path, csv.as_bytes())?;
    let mut files = vec![path];
    files.extend(super::plot::write_operability_plots(dir, &m, &results)?);
    Ok(MergeOutcome {
        cases: results.len(),
        passed: results.iter().filter(|r| r.status == Status::Pass).count(),
        files,
    })
}
