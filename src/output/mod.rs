//! Files a run writes: signals CSV, plot PNGs. Every file is written to a
//! temporary name beside its target and renamed into place, so a half-written
//! file never exists under its final name.

pub mod csv;

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// The most a text input (scene, replay log) may be; larger is refused before
/// it is read.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;
/// The most a state file may be.
pub const MAX_STATE_BYTES: u64 = 256 << 20;

/// True when `path` exists and is not a regular file or folder (a device such
/// as `/dev/null`, a FIFO): such a target is written through, never replaced.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Reads at most `limit` bytes of a file; a larger (or endless) one is an error.
pub fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if bytes.len() as u64 > limit {
        anyhow::bail!(
            "{} is larger than the {} MiB this input may be",
            path.display(),
            limit >> 20
        );
    }
    Ok(bytes)
}

/// Reads a UTF-8 text file of at most `limit` bytes.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String> {
    String::from_utf8(read_bytes_limited(path, limit)?)
        .with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// Checks before a run that `path` can be written: its folder exists or can
/// be made and takes a file (or `path` is a writable device or FIFO).
pub fn probe_writable(path: &Path) -> Result<()> {
    if path.as_os_str().is_empty() {
        anyhow::bail!("an output path is empty");
    }
    if is_special(path) {
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        return Ok(());
    }
    if path.is_dir() {
        anyhow::bail!("{} is a folder, not a file", path.display());
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    tempfile::Builder::new()
        .prefix(".cranetwin-probe-")
        .tempfile_in(dir)
        .with_context(|| format!("cannot write {}: its folder takes no files", path.display()))?;
    Ok(())
}

/// Checks before a run that `dir` is (or can be made) a folder that takes files.
/// A folder made here for the check is removed again, so a failed run leaves none.
pub fn probe_folder(dir: &Path) -> Result<()> {
    if dir.as_os_str().is_empty() {
        anyhow::bail!("an output folder path is empty");
    }
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!("{} is not a folder", dir.display());
    }
    // the nearest ancestor that exists: only folders below it are made (and unmade)
    let mut keep = dir;
    while !keep.exists() {
        match keep.parent() {
            Some(p) if !p.as_os_str().is_empty() => keep = p,
            _ => break,
        }
    }
    let keep = if keep.exists() {
        Some(keep.to_path_buf())
    } else {
        None
    };
    let probe = std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))
        .and_then(|()| {
            tempfile::Builder::new()
                .prefix(".cranetwin-probe-")
                .tempfile_in(dir)
                .map(drop)
                .with_context(|| format!("cannot write into folder {}", dir.display()))
        });
    let mut d = Some(dir);
    while let Some(p) = d {
        if p.as_os_str().is_empty() || keep.as_deref() == Some(p) || std::fs::remove_dir(p).is_err()
        {
            break;
        }
        d = p.parent();
    }
    probe
}

/// Refuses outputs that would replace an input or each other (`run
/// scene.toml --signals scene.toml`, `--save-state` over the state it
/// resumes from, two outputs on one file): the same file is recognised by
/// its identity (device and inode, so links and `./` spellings are caught),
/// a file not there yet by its canonical folder and name. Devices and FIFOs
/// are written through and are never refused. Each entry is `(what, path)`,
/// `what` the flag or role named in the message.
pub fn refuse_aliases(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    let id = |p: &Path| -> Option<FileId> {
        if is_special(p) {
            return None;
        }
        #[cfg(unix)]
        if let Ok(m) = std::fs::metadata(p) {
            use std::os::unix::fs::MetadataExt;
            return Some(FileId::Inode(m.dev(), m.ino()));
        }
        let name = p.file_name()?;
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(FileId::Path(std::fs::canonicalize(dir).ok()?.join(name)))
    };
    let ins: Vec<_> = inputs.iter().map(|(w, p)| (*w, *p, id(p))).collect();
    let mut outs: Vec<(&str, &Path, Option<FileId>)> = Vec::new();
    for (what, path) in outputs {
        let me = id(path);
        if me.is_none() {
            continue;
        }
        if let Some((w, p, _)) = ins.iter().find(|(_, _, i)| *i == me) {
            anyhow::bail!(
                "{what} {} is the {w} {}: an output never replaces an input; choose another file",
                escape(&path.display().to_string()),
                escape(&p.display().to_string())
            );
        }
        if let Some((w, _, _)) = outs.iter().find(|(_, _, i)| *i == me) {
            anyhow::bail!(
                "{what} and {w} are both {}: each output needs its own file",
                escape(&path.display().to_string())
            );
        }
        outs.push((what, path, me));
    }
    Ok(())
}

/// A file's identity for [`refuse_aliases`].
#[derive(Debug, PartialEq, Eq)]
enum FileId {
    #[cfg_attr(not(unix), allow(dead_code))]
    Inode(u64, u64),
    Path(std::path::PathBuf),
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then
/// rename). A device or FIFO (`/dev/null`, `/dev/stdout`) is written through
/// instead, so it stays what it is.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use csv::RowSink;
    let mut file = StreamFile::create(path)?;
    file.write_bytes(bytes)?;
    Box::new(file).finish()
}

/// [`write_atomic`] without flushing the data to the disk before the rename:
/// for the thousands of frames of a clip, where a flush per frame cost more
/// than encoding it. A frame is still never seen half-written under its name;
/// only a machine crash can lose frames the kernel had not written yet.
pub fn write_atomic_unsynced(path: &Path, bytes: &[u8]) -> Result<()> {
    use csv::RowSink;
    let mut file = StreamFile::create(path)?;
    file.sync = false;
    file.write_bytes(bytes)?;
    Box::new(file).finish()
}

/// The temporary files of the outputs being written, so that a process ended
/// at once by a signal removes them ([`remove_unfinished`]).
static UNFINISHED: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

fn unfinished() -> std::sync::MutexGuard<'static, Vec<std::path::PathBuf>> {
    UNFINISHED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes the temporary files of every output not finished yet (a process
/// about to end at once: nothing half-written stays behind; finished files
/// are untouched).
pub fn remove_unfinished() {
    for p in unfinished().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// A file written as a run goes: to a temporary file beside its target,
/// renamed into place by [`csv::RowSink::finish`] (a device or
/// FIFO is written directly). Dropped unfinished, the temporary file goes.
#[derive(Debug)]
pub struct StreamFile {
    path: std::path::PathBuf,
    writer: std::io::BufWriter<std::fs::File>,
    temp: Option<tempfile::TempPath>,
    /// Flush the data to the disk before the rename.
    sync: bool,
    /// How the signal rows written to it write their numbers.
    precision: csv::CsvPrecision,
}

impl StreamFile {
    /// Starts the file for `path`.
    pub fn create(path: &Path) -> Result<Self> {
        if is_special(path) {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            return Ok(Self {
                path: path.to_path_buf(),
                writer: std::io::BufWriter::with_capacity(1 << 16, f),
                temp: None,
                sync: false,
                precision: Default::default(),
            });
        }
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
        let tmp = tempfile::Builder::new()
            .prefix(".cranetwin-")
            .suffix(".part")
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
        // a finished file gets ordinary permissions (the temporary one is private)
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            tmp.as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644))
                .with_context(|| format!("cannot set permissions of {}", path.display()))?;
        }
        let (file, temp) = tmp.into_parts();
        unfinished().push(temp.to_path_buf());
        Ok(Self {
            path: path.to_path_buf(),
            writer: std::io::BufWriter::with_capacity(1 << 16, file),
            temp: Some(temp),
            sync: true,
            precision: Default::default(),
        })
    }

    /// The same file with signal rows written at `precision`.
    pub fn with_precision(self, precision: csv::CsvPrecision) -> Self {
        Self { precision, ..self }
    }
}

impl StreamFile {
    /// Appends bytes.
    pub fn write_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        self.writer
            .write_all(bytes)
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

impl csv::RowSink for StreamFile {
    fn write_line(&mut self, line: &str) -> Result<()> {
        self.write_bytes(line.as_bytes())
    }

    fn precision(&self) -> csv::CsvPrecision {
        self.precision
    }

    fn flush(&mut self) -> Result<()> {
        self.writer
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }

    fn finish(self: Box<Self>) -> Result<()> {
        (*self).finish_file()
    }
}

/// A recording's writer (the MCAP crate's) writes through it like any file.
impl std::io::Write for StreamFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

/// For writers that ask for `Seek` (the MCAP crate's); seeking a device or
/// FIFO fails as it would on the file itself.
impl std::io::Seek for StreamFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.writer.seek(pos)
    }
}

impl StreamFile {
    /// Completes the file: flushed, synced and renamed into place (a device
    /// or FIFO: flushed). On failure the temporary file goes.
    pub fn finish_file(self) -> Result<()> {
        let Self {
            path,
            writer,
            temp,
            sync,
            precision: _,
        } = self;
        let temp_path = temp.as_ref().map(|t| t.to_path_buf());
        let done = (|| {
            let file = writer
                .into_inner()
                .map_err(|e| anyhow::anyhow!("cannot write {}: {}", path.display(), e.error()))?;
            if let Some(temp) = temp {
                if sync {
                    file.sync_data()
                        .with_context(|| format!("cannot write {}", path.display()))?;
                }
                temp.persist(&path).map_err(|e| e.error).with_context(|| {
                    format!("cannot move the finished file to {}", path.display())
                })?;
            }
            Ok(())
        })();
        // finished (renamed) or failed (the temporary file dropped): not ours
        if let Some(p) = temp_path {
            unfinished().retain(|q| *q != p);
        }
        done
    }
}

/// Encodes an RGB8 buffer as a clip frame's PNG and writes it atomically
/// (unsynced: [`write_atomic_unsynced`]).
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let mut png = Vec::new();
    // fast deflate and the Sub filter: clips write thousands of frames (a
    // 1280×720 frame in ~4 ms, the adaptive filter's size for 3/4 of its
    // time); the bytes stay deterministic
    let mut encoder = png::Encoder::new(&mut png, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Sub);
    let writer = encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(rgb).map(|()| w))
        .with_context(|| format!("cannot encode {}", path.display()))?;
    writer
        .finish()
        .with_context(|| format!("cannot encode {}", path.display()))?;
    write_atomic_unsynced(path, &png)
}

/// Reads an 8-bit RGB or RGBA PNG (the twin's frames, screenshots and golden
/// images) as `(width, height, rgb)`, alpha dropped.
pub fn read_png_rgb(path: &Path) -> Result<(u32, u32, Vec<u8>)> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder
        .read_info()
        .with_context(|| format!("{} is not a PNG", path.display()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| anyhow::anyhow!("{}: image too large", path.display()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .with_context(|| format!("cannot decode {}", path.display()))?;
    buf.truncate(info.buffer_size());
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf,
        png::ColorType::Rgba => buf
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g]).collect(),
        png::ColorType::GrayscaleAlpha => buf
            .chunks_exact(2)
            .flat_map(|p| [p[0], p[0], p[0]])
            .collect(),
        png::ColorType::Indexed => {
            anyhow::bail!("{}: an indexed PNG after expansion", path.display())
        }
    };
    Ok((info.width, info.height, rgb))
}

/// Prints a line on standard output for the user; a closed stdout (`… | head
/// -1`) ends the process quietly with status 0, as a Unix tool ends on
/// SIGPIPE, instead of panicking as `println!` does; any other write error is
/// one line on stderr and status 1. The command line's `out!` is the same.
pub fn say(line: &str) {
    if let Err(e) = writeln!(std::io::stdout().lock(), "{}", escape_lines(line)) {
        stdout_failed(&e);
    }
}

/// What a failed write to standard output does (see [`say`]).
pub fn stdout_failed(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to standard output: {e}");
    std::process::exit(1);
}

/// Text from a file or the command line made safe to print: control
/// characters (Unicode Cc: ESC, NUL, CR, tab, …), format characters (Cf:
/// bidirectional marks and overrides, the Arabic letter mark, zero-width
/// spaces and joiners, the BOM, tags) and the line and paragraph separators
/// (Zl, Zp) are shown as escapes, so a name can neither clear the screen,
/// nor reorder or hide what the terminal shows, nor start a line of its own.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() || is_format_or_separator(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

/// A number for a message, as the signals CSV writes it ([`csv::write_number`]:
/// plain decimals, exponent form for huge or tiny ones — `1e300`, not 301
/// digits).
pub fn number(v: f64) -> String {
    let mut s = String::new();
    csv::write_number(&mut s, v);
    s
}

/// A simulated time for a message, to the step's resolution (`23.4`, not
/// `23.400000000000002`).
pub fn time_text(t_s: f64, step_s: f64) -> String {
    let decimals = (-step_s.log10()).ceil().clamp(0.0, 9.0) as usize;
    let s = format!("{t_s:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// [`escape`] for text of several lines: each line escaped, the line breaks
/// kept (what every message the command line prints goes through).
pub fn escape_lines(s: &str) -> String {
    s.split('\n').map(escape).collect::<Vec<_>>().join("\n")
}

/// Unicode's format characters (general category Cf, Unicode 15.1) and the
/// line and paragraph separators (Zl, Zp).
fn is_format_or_separator(c: char) -> bool {
    matches!(
        c,
        '\u{00ad}'
            | '\u{0600}'..='\u{0605}'
            | '\u{061c}'
            | '\u{06dd}'
            | '\u{070f}'
            | '\u{0890}'..='\u{0891}'
            | '\u{08e2}'
            | '\u{180e}'
            | '\u{200b}'..='\u{200f}'
            | '\u{2028}'..='\u{202e}'
            | '\u{2060}'..='\u{2064}'
            | '\u{2066}'..='\u{206f}'
            | '\u{feff}'
            | '\u{fff9}'..='\u{fffb}'
            | '\u{110bd}'
            | '\u{110cd}'
            | '\u{13430}'..='\u{1343f}'
            | '\u{1bca0}'..='\u{1bca3}'
            | '\u{1d173}'..='\u{1d17a}'
            | '\u{e0001}'
            | '\u{e0020}'..='\u{e007f}'
    )
}

/// FNV-1a's 64-bit offset basis: [`fnv1a`]'s seed for a fresh hash.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bit, from `seed` ([`FNV_OFFSET`] for a fresh hash, or a hash so
/// far to continue it): stable across runs, platforms and Rust releases (the
/// standard library's hash is not), for what is written to files and compared
/// later — state-file fingerprints, sweep case ids, FMU GUIDs.
pub fn fnv1a(bytes: &[u8], seed: u64) -> u64 {
    bytes.iter().fold(seed, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
