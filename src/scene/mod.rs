//! Scene files: reading TOML, mapping every problem to `file:line:col`, and
//! compiling a valid scene into the immutable [`Model`](crate::model::Model).

pub mod compile;
pub mod schema;

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::model::Model;

/// One problem in a scene file, located in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What is wrong and what to do about it.
    pub message: String,
    /// Dotted key path, e.g. `actuators.main.rod_m`.
    pub key_path: String,
}

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{}: cannot read scene file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file has one or more problems.
    #[error("{}", render_diagnostics(path, diagnostics))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every problem found, in file order.
        diagnostics: Vec<Diagnostic>,
    },
}

fn render_diagnostics(path: &Path, diagnostics: &[Diagnostic]) -> String {
    let lines: Vec<String> = diagnostics
        .iter()
        .map(|d| {
            let key = if d.key_path.is_empty() {
                String::new()
            } else {
                format!(" ({})", d.key_path)
            };
            format!(
                "{}:{}:{}: {}{}",
                path.display(),
                d.line,
                d.column,
                d.message,
                key
            )
        })
        .collect();
    lines.join("\n")
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {} ({})",
            self.line, self.column, self.message, self.key_path
        )
    }
}

/// Reads and compiles a scene file.
pub fn load(path: &Path) -> Result<Model, SceneError> {
    use std::io::Read;
    let io = |source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    };
    // read at most the limit: `check /dev/zero` or a huge file is refused, not swallowed
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than the {} MiB a scene file may be",
                MAX_SCENE_BYTES >> 20
            ),
        )));
    }
    let text = String::from_utf8(bytes).map_err(|_| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not UTF-8 text",
        ))
    })?;
    load_str(&text, path)
}

/// The largest scene file read.
pub const MAX_SCENE_BYTES: u64 = 4 << 20;

/// Compiles scene text; `path` is used for messages and to resolve relative files.
pub fn load_str(text: &str, path: &Path) -> Result<Model, SceneError> {
    let invalid = |diagnostics| SceneError::Invalid {
        path: path.to_path_buf(),
        diagnostics,
    };
    let locator = Locator::new(text);
    let file: schema::SceneFile = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        invalid(vec![
            locator.diagnostic_at(span, e.message().trim().to_string()),
        ])
    })?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    compile::compile(&file, &locator, base_dir).map_err(invalid)
}

/// A path segment into the TOML document.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

impl From<&str> for Seg {
    fn from(s: &str) -> Self {
        Seg::Key(s.to_string())
    }
}

impl From<usize> for Seg {
    fn from(i: usize) -> Self {
        Seg::Index(i)
    }
}

/// Builds a key path from segments: `key_path!["actuators", name, "rod_m"]`.
#[macro_export]
macro_rules! key_path {
    ($($seg:expr),* $(,)?) => { vec![$($crate::scene::Seg::from($seg)),*] };
}

/// Maps byte offsets and key paths of a scene's text to lines and columns.
pub struct Locator<'a> {
    text: &'a str,
    doc: Option<toml_edit::Document<&'a str>>,
}

impl<'a> Locator<'a> {
    /// Parses `text` once to keep the spans of its items.
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            doc: toml_edit::Document::parse(text).ok(),
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[line_start..].chars().count() + 1)
    }

    /// A diagnostic at a byte span; the key path is the innermost item there.
    pub fn diagnostic_at(&self, span: Range<usize>, message: String) -> Diagnostic {
        let (line, column) = self.line_col(span.start);
        let key_path = self
            .doc
            .as_ref()
            .map(|d| path_at(d.as_table(), span.start, &mut Vec::new()).join("."))
            .unwrap_or_default();
        Diagnostic {
            line,
            column,
            message,
            key_path,
        }
    }

    /// A diagnostic at the item a key path names, or at its nearest ancestor
    /// present in the file (a missing key is reported at its table).
    pub fn diagnostic(&self, path: &[Seg], message: impl Into<String>) -> Diagnostic {
        let span = self
            .doc
            .as_ref()
            .and_then(|d| span_of(d.as_table(), path))
            .unwrap_or(0..0);
        let (line, column) = self.line_col(span.start);
        Diagnostic {
            line,
            column,
            message: message.into(),
            key_path: render_path(path),
        }
    }
}

fn render_path(path: &[Seg]) -> String {
    let mut out = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Seg::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// Span of the deepest item along `path` that exists.
fn span_of(root: &toml_edit::Table, path: &[Seg]) -> Option<Range<usize>> {
    let mut best = root.span();
    let mut item: Option<&toml_edit::Item> = None;
    for seg in path {
        let next = match (item, seg) {
            (None, Seg::Key(k)) => root.get_key_value(k).map(|(key, it)| (key.span(), it)),
            (Some(it), Seg::Key(k)) => it
                .as_table_like()
                .and_then(|t| t.get_key_value(k))
                .map(|(key, it)| (key.span(), it)),
            (Some(it), Seg::Index(i)) => {
                let value = it.as_array().and_then(|a| a.get(*i));
                match value {
                    Some(v) => {
                        best = v.span().or(best);
                        break;
                    }
                    None => None,
                }
            }
            (None, Seg::Index(_)) => None,
        };
        let Some((key_span, it)) = next else { break };
        // a value points at the value; a table points at its header/key
        best = match it {
            toml_edit::Item::Value(v) => v.span().or(key_span).or(best),
            _ => key_span.or(it.span()).or(best),
        };
        item = Some(it);
    }
    best
}

/// Key names from the root to the innermost item whose span holds `offset`.
fn path_at(table: &dyn toml_edit::TableLike, offset: usize, acc: &mut Vec<String>) -> Vec<String> {
    for (key, item) in table.iter() {
        let key_span = table.key(key).and_then(|k| k.span());
        let holds = |s: &Option<Range<usize>>| {
            s.as_ref()
                .is_some_and(|s| s.start <= offset && offset < s.end.max(s.start + 1))
        };
        let in_table = item.as_table_like().is_some();
        if holds(&item.span()) || holds(&key_span) || in_table {
            acc.push(key.to_string());
            if let Some(inner) = item.as_table_like() {
                let before = acc.len();
                let found = path_at(inner, offset, acc);
                if found.len() > before || holds(&item.span()) || holds(&key_span) {
                    return found;
                }
                acc.truncate(before - 1);
                continue;
            }
            return acc.clone();
        }
    }
    acc.clone()
}
