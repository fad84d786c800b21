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
    #[error("{}: cannot read scene file: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, not a source: said once).
        error: std::io::Error,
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

/// The most diagnostics an error prints; the rest are counted (all stay in
/// [`SceneError::Invalid`]).
const PRINTED_DIAGNOSTICS: usize = 100;

fn render_diagnostics(path: &Path, diagnostics: &[Diagnostic]) -> String {
    let mut lines: Vec<String> = diagnostics
        .iter()
        .take(PRINTED_DIAGNOSTICS)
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
    if diagnostics.len() > PRINTED_DIAGNOSTICS {
        lines.push(format!(
            "{}: … and {} more problems (the first {PRINTED_DIAGNOSTICS} shown)",
            path.display(),
            diagnostics.len() - PRINTED_DIAGNOSTICS
        ));
    }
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
    let io = |error| SceneError::Io {
        path: path.to_path_buf(),
        error,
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
    /// Built on the first diagnostic: where each line starts, and how many
    /// characters precede every [`CHUNK`]-th byte. A lookup is then a binary
    /// search and at most one chunk's count, so a file with 100 000 errors is
    /// located in linear time (it was quadratic: 104 s for 1.5 MB).
    index: std::sync::OnceLock<TextIndex>,
}

const CHUNK: usize = 256;

struct TextIndex {
    line_starts: Vec<usize>,
    chars_before_chunk: Vec<usize>,
}

impl TextIndex {
    fn new(text: &str) -> Self {
        let bytes = text.as_bytes();
        let mut line_starts = vec![0];
        line_starts.extend(
            bytes
                .iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i + 1),
        );
        let mut chars_before_chunk = Vec::with_capacity(bytes.len() / CHUNK + 1);
        let mut n = 0;
        for chunk in bytes.chunks(CHUNK) {
            chars_before_chunk.push(n);
            n += chars_in(chunk);
        }
        chars_before_chunk.push(n);
        Self {
            line_starts,
            chars_before_chunk,
        }
    }

    fn chars_before(&self, bytes: &[u8], offset: usize) -> usize {
        let k = offset / CHUNK;
        self.chars_before_chunk[k] + chars_in(&bytes[k * CHUNK..offset])
    }
}

/// Characters in UTF-8 bytes: the bytes that are not continuation bytes.
fn chars_in(bytes: &[u8]) -> usize {
    bytes.iter().filter(|b| (**b & 0xC0) != 0x80).count()
}

impl<'a> Locator<'a> {
    /// Parses `text` once to keep the spans of its items.
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            doc: toml_edit::Document::parse(text).ok(),
            index: std::sync::OnceLock::new(),
        }
    }

    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let index = self.index.get_or_init(|| TextIndex::new(self.text));
        let line = index.line_starts.partition_point(|s| *s <= offset);
        let start = index.line_starts[line - 1];
        let bytes = self.text.as_bytes();
        let column = index.chars_before(bytes, offset) - index.chars_before(bytes, start) + 1;
        (line, column)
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
