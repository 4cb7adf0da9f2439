//! Reading and writing Cassandra's `.pomdp` file format (the input format of `pomdp-solve`, used by
//! most POMDP benchmark collections) to and from a [`FiniteModel`].
//!
//! # The format
//! A document is a *preamble* followed by *entries*; `#` starts a comment that runs to the end of the
//! line, and whitespace (newlines included) only separates tokens, so rows and matrices may wrap.
//!
//! ```
//! let tiger = pomdp_core::format::parse_str(r#"
//! discount: 0.95                 # required, in (0, 1]
//! values: reward                 # required: reward, or cost (costs are negated into rewards)
//! states: tiger-left tiger-right # a count (`states: 2`) or a list of names
//! actions: listen open-left open-right
//! observations: 2
//! start: 0.5 0.5                 # optional; or `uniform` (the default), a state, `start include: s..`
//! T: listen identity             # T: a      then an |S| x |S| matrix, `uniform` or `identity`
//! T: open-left : * uniform       # T: a : s  then |S| probabilities, `uniform` or `reset` (= b0)
//! T: open-right reset            #   (an error: `reset` is for one row)
//! "#);
//! let err = tiger.unwrap_err();
//! assert!(matches!(err, pomdp_core::Error::Parse { line: 10, column: 15, .. }), "{err}");
//! let tiger = pomdp_core::format::parse_str(r#"
//! discount: 0.95 values: reward states: tiger-left tiger-right
//! actions: listen open-left open-right observations: 2
//! T: listen identity
//! T: * : * uniform
//! T: listen : 0 : 0 1            # T: a : s : s' p; later entries overwrite earlier ones
//! T: listen : 0 : 1 0
//! O: * uniform                   # O: a then |S| x |O|, or `uniform`
//! O: listen : tiger-left 0.85 0.15   # O: a : s' then |O| probabilities
//! O: listen : tiger-right : 0 0.15   # O: a : s' : o p
//! O: listen : tiger-right : 1 0.85
//! R: listen : * : * : * -1       # R: a : s : s' : o v   (`*`: every index)
//! R: open-left : tiger-left      # R: a : s then an |S| x |O| matrix over (s', o)
//! -100 -100
//! -100 -100
//! R: open-left : tiger-right : * 10 10   # R: a : s : s' then |O| values
//! R: open-right : tiger-left : * : * 10
//! R: open-right : tiger-right : * : * -100
//! "#)?;
//! use pomdp_core::Explicit;
//! assert_eq!(tiger.transition(0, 0), &[(0, 1.0)]);
//! assert_eq!(tiger.observation(0, 1), &[(0, 0.15), (1, 0.85)]);
//! assert_eq!((tiger.reward(0, 1), tiger.reward(1, 1)), (-100.0, 10.0));
//! # Ok::<(), pomdp_core::Error>(())
//! ```
//!
//! States, actions and observations are referred to by name (when they were declared by name) or by
//! 0-based index; `*` stands for all of them. Entries are applied in file order, so a later entry
//! overwrites what an earlier one set, and rewards nobody sets are 0. Once the file is read, every
//! T(s, a, .) and O(a, s', .) row must sum to one within [`ROW_TOLERANCE`](crate::ROW_TOLERANCE):
//! a row that is never given, or one that sums to anything else, is an error naming the row and the
//! entry that last wrote into it. The model keeps the expected reward
//!
//! R(s, a) = sum over s', o of T(s, a, s') O(a, s', o) R(a, s, s', o),
//!
//! computed after the whole file is read (exactly `v` when R(a, s, ., .) is the constant `v`).
//!
//! # Choices where the specification is loose
//! - **Required items.** `discount:`, `values:`, `states:`, `actions:` and `observations:` are
//!   required, as `pomdp-solve` requires them; each may appear once. `start:` is optional (uniform by
//!   default).
//! - **Order.** Preamble items (including `start`) may come in any order, except that `start` needs
//!   `states:` before it; all of them come before the first T, O or R entry.
//! - **`start: k` with an integer.** With two or more states, a single integer followed by no other
//!   number is the index of the start state; otherwise numbers are read as the |S| probabilities.
//! - **Numbers.** `1.` and `.5` are accepted although the specification asks for digits on both
//!   sides of the point; probabilities must lie in [0, 1] (1 + the row tolerance at most).
//! - **Names** follow the specification's scanner: an ASCII letter followed by letters, digits, `_`
//!   or `-`. The format's keywords (`T`, `uniform`, `reward`, ...) cannot be names.
//! - **Rows are made exact.** A row within tolerance is rescaled so that it sums to exactly 1.0 in
//!   floating point; that makes reading a written model a fixed point (see [`to_string`]).
//! - **Not supported:** the MDP-only forms (a file without observations, `R: a` followed by a matrix)
//!   give an error, since a [`FiniteModel`] always has observations.
//!
//! # Absorbing states are terminal
//! The format has no terminal states, so models end episodes with an absorbing state (`term`, `done`)
//! that every action keeps with probability 1 and reward 0. The reader marks each such state terminal
//! ([`FiniteModel::with_absorbing_terminal`]): simulations and solvers stop there instead of running
//! the whole horizon, which changes no value.
//!
//! # Size and limits
//! The reader keeps tables sparse from the first entry to the model: a T or O row is a base value
//! (unset, a constant such as `uniform`, or the start distribution for `reset`) overridden at the
//! indices single entries set, so `T: * uniform` costs O(|A| |S|) and `T: a : s : s' p` O(log k), never
//! |S|² per line; rows are materialised once, as sparse rows, when the file is read. Matrices are read
//! number by number and keep only their nonzeros.
//!
//! No input makes the reader panic or allocate without bound: [`ReadLimits`] caps the bytes read
//! (reading stops at the cap, even from an endless stream), the declared counts and the table entries
//! held; each has a generous default and the error names the limit to raise.
//!
//! # Example
//! ```
//! use pomdp_core::{format, Explicit, Pomdp};
//!
//! let text = "discount: 0.9\nvalues: reward\nstates: 2\nactions: stay\nobservations: 1\n\
//!             T: stay identity\nO: stay uniform\nR: stay : 1 : * : * 1.0\n";
//! let model = format::parse_str(text)?;
//! assert_eq!(model.state_count(), 2);
//! assert_eq!(model.reward(1, 0), 1.0);
//! let again = format::parse_str(&format::to_string(&model))?;
//! assert_eq!(model.max_difference(&again), Some(0.0));
//! # Ok::<(), pomdp_core::Error>(())
//! ```

mod lexer;
mod parser;
mod writer;

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::{Error, FiniteModel, Result};

/// The default largest count of states, actions or observations ([`ReadLimits::max_count`], 2^20).
pub const MAX_COUNT: usize = 1 << 20;

/// The default largest number of table entries ([`ReadLimits::max_nonzeros`], 2^27: 2 GiB of sparse
/// rows).
pub const MAX_NONZEROS: usize = 1 << 27;

/// The default largest input ([`ReadLimits::max_bytes`], 1 GiB).
pub const MAX_BYTES: u64 = 1 << 30;

/// How much the reader accepts before it refuses an input. The defaults are generous (a 25 000-state
/// file of 90 MB reads well within them); raise a field to read more.
///
/// # Example
/// ```
/// use pomdp_core::format::{self, ReadLimits};
/// let text = "discount: 0.9 values: reward states: 50 actions: 1 observations: 1 T: * uniform O: * uniform";
/// let tight = ReadLimits { max_nonzeros: 1000, ..ReadLimits::default() };
/// let err = format::parse_str_with(text, &tight).unwrap_err(); // 50 x 50 entries
/// assert!(err.to_string().contains("max_nonzeros"), "{err}");
/// assert!(format::parse_str_with(text, &ReadLimits::default()).is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// The most bytes read from a file or stream; reading stops there with an error.
    pub max_bytes: u64,
    /// The largest count of states, actions or observations (declared by count or by names).
    pub max_count: usize,
    /// The most table entries: the nonzeros of T and O (and R entries) held while reading and in
    /// the finished model, and |S| |A| rows. Each costs 16 bytes.
    pub max_nonzeros: usize,
}

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits { max_bytes: MAX_BYTES, max_count: MAX_COUNT, max_nonzeros: MAX_NONZEROS }
    }
}

/// A parse error without a file, at a 1-based line and column.
pub(crate) fn parse_error(line: usize, column: usize, message: String) -> Error {
    Error::Parse { file: None, line, column, message }
}

/// Read a `.pomdp` document from a string.
///
/// # Example
/// ```
/// use pomdp_core::{format, Explicit};
/// let m = format::parse_str(
///     "discount: 0.95 values: cost states: a b actions: 1 observations: o1 o2
///      start include: b
///      T: 0 uniform   O: * : * : o1 1.0   R: 0 : a : * : * 2",
/// )?;
/// assert_eq!(m.initial_belief(), &[0.0, 1.0]);
/// assert_eq!(m.transition(0, 0), &[(0, 0.5), (1, 0.5)]);
/// assert_eq!(m.reward(0, 0), -2.0); // a cost of 2
/// # Ok::<(), pomdp_core::Error>(())
/// ```
///
/// # Errors
/// [`Error::Parse`] with the line and column of the offending token for anything malformed: an
/// unexpected or missing token, truncated input, a non-number where a number is due, too few or too
/// many numbers in a row or matrix, an unknown name or an index out of range, a probability outside
/// [0, 1], a missing or repeated preamble item, counts or table entries beyond the default
/// [`ReadLimits`]; and for a T or O row that does not sum to one (at the entry that last wrote into
/// it) or is never given (line and column 0, the document as a whole).
pub fn parse_str(text: &str) -> Result<FiniteModel> {
    parse_str_with(text, &ReadLimits::default())
}

/// [`parse_str`] with other limits than the defaults.
///
/// # Errors
/// Those of [`parse_str`], and [`Error::Parse`] at line 0 when the text is longer than
/// `limits.max_bytes`.
pub fn parse_str_with(text: &str, limits: &ReadLimits) -> Result<FiniteModel> {
    if text.len() as u64 > limits.max_bytes {
        return Err(too_many_bytes(limits));
    }
    parser::parse(text, limits)
}

fn too_many_bytes(limits: &ReadLimits) -> Error {
    parse_error(
        0,
        0,
        format!(
            "the input is longer than {} bytes, the limit of ReadLimits::max_bytes (raise it by reading with \
             format::read_file_with or format::parse_str_with)",
            limits.max_bytes
        ),
    )
}

/// The line and column of byte `offset` (1-based; columns count characters).
fn place_of(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = bytes.get(..offset).unwrap_or(bytes);
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
    (line, column)
}

/// An error at the first NUL byte, if any: no `.pomdp` file holds one, and refusing it early stops
/// reading binary data (or `/dev/zero`) at once.
fn nul_error(bytes: &[u8]) -> Option<Error> {
    let i = bytes.iter().position(|&b| b == 0)?;
    let (line, column) = place_of(bytes, i);
    Some(parse_error(line, column, "a NUL byte: this is not a .pomdp text file".to_string()))
}

/// Read a `.pomdp` document from bytes, which must be UTF-8 (the format itself is ASCII; comments may
/// hold any UTF-8 text).
///
/// # Example
/// ```
/// use pomdp_core::{format, Error};
/// let err = format::parse_bytes(b"discount: 0.9\nstates: \xff\n").unwrap_err();
/// assert!(matches!(err, Error::Parse { line: 2, column: 9, .. }), "{err}");
/// ```
///
/// # Errors
/// [`Error::Parse`] at the line and column of the first byte that is not valid UTF-8, and every error
/// of [`parse_str`].
pub fn parse_bytes(bytes: &[u8]) -> Result<FiniteModel> {
    parse_bytes_with(bytes, &ReadLimits::default())
}

/// [`parse_bytes`] with other limits than the defaults.
///
/// # Errors
/// Those of [`parse_bytes`] and [`parse_str_with`]; a NUL byte is an error at its place.
pub fn parse_bytes_with(bytes: &[u8], limits: &ReadLimits) -> Result<FiniteModel> {
    if bytes.len() as u64 > limits.max_bytes {
        return Err(too_many_bytes(limits));
    }
    if let Some(e) = nul_error(bytes) {
        return Err(e);
    }
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_str_with(text, limits),
        Err(e) => {
            let (line, column) = place_of(bytes, e.valid_up_to());
            Err(parse_error(line, column, "invalid UTF-8".to_string()))
        }
    }
}

/// Read a `.pomdp` document from a stream (a pipe, standard input), at most `limits.max_bytes` of it.
///
/// Reading stops at the cap or at the first NUL byte, so memory stays bounded even for an endless
/// stream.
///
/// # Example
/// ```
/// use pomdp_core::format::{self, ReadLimits};
/// use std::io::Read;
/// let endless = std::io::repeat(b' ');
/// let limits = ReadLimits { max_bytes: 1 << 16, ..ReadLimits::default() };
/// let err = format::read_from(endless, &limits).unwrap_err();
/// assert!(err.to_string().contains("max_bytes"), "{err}");
/// let zeros = std::io::repeat(0).take(1 << 40); // a terabyte of NULs is refused at once
/// assert!(format::read_from(zeros, &ReadLimits::default()).unwrap_err().to_string().contains("NUL"));
/// ```
///
/// # Errors
/// [`Error::Io`] (with an empty path) when the stream fails, and those of [`parse_bytes_with`].
pub fn read_from(reader: impl std::io::Read, limits: &ReadLimits) -> Result<FiniteModel> {
    let bytes = read_capped(reader, limits, 0).map_err(|e| match e {
        Read::Io(e) => io_error(Path::new(""), &e),
        Read::Refused(e) => e,
    })?;
    parse_owned(bytes, limits)
}

/// Why [`read_capped`] stopped.
enum Read {
    Io(std::io::Error),
    Refused(Error),
}

/// Read at most `limits.max_bytes` in chunks, stopping at the first NUL byte.
fn read_capped(mut reader: impl std::io::Read, limits: &ReadLimits, size_hint: u64) -> Result<Vec<u8>, Read> {
    const CHUNK: usize = 1 << 16;
    let mut bytes = Vec::with_capacity(usize::try_from(size_hint.min(limits.max_bytes)).unwrap_or(0) + 1);
    let mut chunk = vec![0u8; CHUNK];
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => return Ok(bytes),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Read::Io(e)),
        };
        if (bytes.len() + n) as u64 > limits.max_bytes {
            return Err(Read::Refused(too_many_bytes(limits)));
        }
        let start = bytes.len();
        bytes.extend_from_slice(&chunk[..n]);
        if chunk[..n].contains(&0) {
            let i = start + chunk[..n].iter().position(|&b| b == 0).unwrap_or(0);
            let (line, column) = place_of(&bytes, i);
            return Err(Read::Refused(parse_error(
                line,
                column,
                "a NUL byte: this is not a .pomdp text file".to_string(),
            )));
        }
    }
}

/// Read a `.pomdp` file.
///
/// # Example
/// ```
/// use pomdp_core::{format, Explicit};
/// let path = std::env::temp_dir().join(format!("pomdp-core-doc-read-{}.pomdp", std::process::id()));
/// std::fs::write(&path, "discount: 1 values: reward states: 1 actions: 1 observations: 1\n\
///                        T: * identity O: * uniform")?;
/// let m = format::read_file(&path)?;
/// assert_eq!(m.state_count(), 1);
/// std::fs::remove_file(&path)?;
///
/// let missing = format::read_file("no/such/file.pomdp").unwrap_err();
/// assert!(matches!(missing, pomdp_core::Error::Io { .. }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; the errors of [`parse_bytes`], with `file` set to
/// `path`.
pub fn read_file(path: impl AsRef<Path>) -> Result<FiniteModel> {
    read_file_with(path, &ReadLimits::default())
}

/// [`read_file`] with other limits than the defaults: at most `limits.max_bytes` are read, however
/// long the file (or device, or pipe) is.
///
/// # Example
/// ```
/// use pomdp_core::format::{self, ReadLimits};
/// let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tiger.95.pomdp");
/// let tiny = ReadLimits { max_bytes: 100, ..ReadLimits::default() };
/// let err = format::read_file_with(fixture, &tiny).unwrap_err();
/// assert!(err.to_string().contains("tiger.95.pomdp") && err.to_string().contains("max_bytes"), "{err}");
/// assert!(format::read_file_with(fixture, &ReadLimits::default()).is_ok());
/// ```
///
/// # Errors
/// Those of [`read_file`] and [`parse_bytes_with`], with `file` set to `path`.
pub fn read_file_with(path: impl AsRef<Path>, limits: &ReadLimits) -> Result<FiniteModel> {
    let path = path.as_ref();
    let with_path = |e: Error| match e {
        Error::Parse { line, column, message, .. } => {
            Error::Parse { file: Some(path.to_path_buf()), line, column, message }
        }
        other => other,
    };
    let file = std::fs::File::open(path).map_err(|e| io_error(path, &e))?;
    let hint = file.metadata().map(|m| m.len()).unwrap_or(0);
    let bytes = read_capped(file, limits, hint).map_err(|e| match e {
        Read::Io(e) => io_error(path, &e),
        Read::Refused(e) => with_path(e),
    })?;
    parse_owned(bytes, limits).map_err(with_path)
}

/// [`parse_bytes_with`] that frees the text once the entries are read, before the model is built.
fn parse_owned(bytes: Vec<u8>, limits: &ReadLimits) -> Result<FiniteModel> {
    if let Some(e) = nul_error(&bytes) {
        return Err(e);
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let (line, column) = place_of(e.as_bytes(), e.utf8_error().valid_up_to());
        parse_error(line, column, "invalid UTF-8".to_string())
    })?;
    let entries = parser::read_entries(&text, limits)?;
    drop(text);
    entries.finish()
}

fn io_error(path: &Path, e: &std::io::Error) -> Error {
    Error::Io { path: path.to_path_buf(), message: e.to_string() }
}

/// Write a model as a `.pomdp` document.
///
/// Reading the text back with [`parse_str`] gives the same model: T, O, b0, R(s, a), the discount and
/// the names agree to the last bit when the model itself came from the reader, and within a few ulps
/// (rows are rescaled to sum to exactly one) for a model built in code. Two things the format cannot
/// carry are reported in comments at the top instead: names that are not valid `.pomdp` names (the
/// list is then written as a count) and terminal states that are not absorbing (absorbing ones are
/// terminal again when read back). Use [`try_to_string`] to get an error
/// instead.
///
/// # Example
/// ```
/// use pomdp_core::{format, FiniteModel, Names};
/// let t = vec![vec![vec![0.9, 0.1], vec![0.0, 1.0]]];
/// let o = vec![vec![vec![1.0], vec![1.0]]];
/// let m = FiniteModel::from_dense(&t, &o, &[vec![0.0], vec![-1.5]], vec![1.0, 0.0], 0.99)?
///     .with_names(Names { states: Some(vec!["ok".into(), "broken".into()]), ..Names::default() })?;
/// let text = format::to_string(&m);
/// assert!(text.contains("states: ok broken"));
/// assert!(text.contains("R: 0 : broken : * : * -1.5"));
/// let back = format::parse_str(&text)?;
/// assert!(m.max_difference(&back).unwrap() < 1e-12);
/// assert_eq!(back.names(), m.names());
/// # Ok::<(), pomdp_core::Error>(())
/// ```
pub fn to_string(model: &FiniteModel) -> String {
    writer::lenient(model)
}

/// Write a model as a `.pomdp` document, refusing what the format cannot carry.
///
/// # Example
/// ```
/// use pomdp_core::{format, FiniteModel, Names};
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![2.0]], vec![1.0], 0.9)?;
/// assert!(format::try_to_string(&m).is_ok());
/// let named = m.clone().with_names(Names { states: Some(vec!["two words".into()]), ..Names::default() })?;
/// assert!(format::try_to_string(&named).is_err());
/// let terminal = m.with_terminal_states(&[0])?; // earns 2 per step: not absorbing
/// assert!(format::try_to_string(&terminal).is_err());
/// // An absorbing state (kept with probability 1, reward 0) is terminal in the file as read back.
/// let done = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![0.0]], vec![1.0], 0.9)?
///     .with_terminal_states(&[0])?;
/// assert_eq!(format::parse_str(&format::try_to_string(&done)?)?, done);
/// # Ok::<(), pomdp_core::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidSetting`] when a list of names holds a name the format cannot carry (not an ASCII
/// letter followed by letters, digits, `_` or `-`, a keyword, or a duplicate), or when the model has
/// terminal states that are not absorbing.
pub fn try_to_string(model: &FiniteModel) -> Result<String> {
    writer::strict(model)
}

/// What [`write_file`] does when the file already exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WriteMode {
    /// Refuse to touch an existing file (the default): nothing the user had is lost.
    #[default]
    CreateNew,
    /// Replace an existing file. The model is written to a temporary file beside it first and then
    /// renamed over it, so a failure leaves the old file intact.
    Overwrite,
}

/// Write a model to a `.pomdp` file, as [`try_to_string`] writes it.
///
/// # Example
/// ```
/// use pomdp_core::format::{self, WriteMode};
/// use pomdp_core::FiniteModel;
/// let m = FiniteModel::from_dense(&[vec![vec![1.0]]], &[vec![vec![1.0]]], &[vec![2.0]], vec![1.0], 0.9)?;
/// let path = std::env::temp_dir().join(format!("pomdp-core-doc-write-{}.pomdp", std::process::id()));
/// # let _ = std::fs::remove_file(&path);
/// format::write_file(&path, &m, WriteMode::CreateNew)?;
/// assert!(format::write_file(&path, &m, WriteMode::CreateNew).is_err()); // exists: refused
/// format::write_file(&path, &m, WriteMode::Overwrite)?;
/// assert_eq!(format::read_file(&path)?.max_difference(&m), Some(0.0));
/// std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// The errors of [`try_to_string`]; [`Error::Io`] when the file exists and `mode` is
/// [`WriteMode::CreateNew`], or when it cannot be created, written or renamed.
pub fn write_file(path: impl AsRef<Path>, model: &FiniteModel, mode: WriteMode) -> Result<()> {
    let path = path.as_ref();
    let text = try_to_string(model)?;
    match mode {
        WriteMode::CreateNew => {
            let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| {
                if e.kind() == std::io::ErrorKind::AlreadyExists {
                    Error::Io {
                        path: path.to_path_buf(),
                        message: "the file exists; pass WriteMode::Overwrite to replace it".to_string(),
                    }
                } else {
                    io_error(path, &e)
                }
            })?;
            let written = file.write_all(text.as_bytes()).and_then(|()| file.sync_all());
            if let Err(e) = written {
                // The file is ours (created just now): do not leave half a model behind.
                drop(file);
                let _ = std::fs::remove_file(path);
                return Err(io_error(path, &e));
            }
            Ok(())
        }
        WriteMode::Overwrite => {
            let temp = temporary_sibling(path);
            let written = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
                .and_then(|mut file| file.write_all(text.as_bytes()).and_then(|()| file.sync_all()))
                .map_err(|e| io_error(&temp, &e));
            let renamed = written.and_then(|()| std::fs::rename(&temp, path).map_err(|e| io_error(path, &e)));
            if renamed.is_err() {
                let _ = std::fs::remove_file(&temp);
            }
            renamed
        }
    }
}

/// `dir/.name.tmp-<pid>` beside `path`.
fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests;
