//! The on-disk table cache.
//!
//! One file per table: a 64-byte header (magic, format version, table name,
//! entry count, payload length, CRC-32 of the payload), then the payload.
//! A file whose header or checksum does not match is rebuilt; so is one
//! whose values are not counted as the committed depth histogram says, or
//! whose payload's CRC-32 is not the committed table's (a file altered
//! under a recomputed checksum). A table path that is not a
//! regular file (a FIFO, a device, a folder) is refused, never read.
//!
//! A table is written to a temporary file in the same folder, which is
//! created (so the folder is known to be writable) before the build starts,
//! locked while its writer lives, and renamed when complete: a reader never
//! sees half a file. Temporary files left by writers that died are removed.

use super::{Poller, Progress};
use crate::error::CubeError;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// Bump whenever a table's content or layout changes.
pub const FORMAT_VERSION: u32 = 2;
const MAGIC: &[u8; 8] = b"MNPLCUBE";
const HEADER_LEN: usize = 64;

/// A table that can be stored as bytes.
pub trait Cached: Sized {
    fn to_bytes(&self) -> Vec<u8>;
    /// None when the payload cannot be this table.
    fn from_bytes(bytes: &[u8], entries: usize) -> Option<Self>;
    /// The table from a payload as read; the default copies its bytes
    /// ([`Cached::from_bytes`]), a table of words takes them as they are
    /// (no second copy of a large table).
    fn from_payload(payload: Payload, entries: usize) -> Option<Self> {
        Self::from_bytes(payload.bytes(), entries)
    }
}

/// A payload as read: the file's bytes in 8-byte words (the last one padded
/// with zeros), so that a table of words can keep the memory it was read into.
pub struct Payload {
    words: Vec<u64>,
    len: usize,
}

impl Payload {
    /// The payload's bytes, as stored.
    pub fn bytes(&self) -> &[u8] {
        &as_bytes(&self.words)[..self.len]
    }

    /// The payload as little-endian words (as tables store them), in the
    /// machine's order; the last one padded with zeros.
    pub fn into_words(mut self) -> Vec<u64> {
        if cfg!(target_endian = "big") {
            self.words.iter_mut().for_each(|w| *w = u64::from_le(*w));
        }
        self.words
    }
}

fn as_bytes(words: &[u64]) -> &[u8] {
    // SAFETY: the same memory, whose alignment suits bytes and whose every byte is initialized.
    unsafe { std::slice::from_raw_parts(words.as_ptr().cast::<u8>(), std::mem::size_of_val(words)) }
}

fn as_bytes_mut(words: &mut [u64]) -> &mut [u8] {
    // SAFETY: as `as_bytes`; and every byte pattern is a valid u64.
    unsafe { std::slice::from_raw_parts_mut(words.as_mut_ptr().cast::<u8>(), std::mem::size_of_val(words)) }
}

/// How many entries a valid table holds at each distance (the committed
/// depth histogram), in the layout its payload stores them.
#[derive(Debug, Clone, Copy)]
pub enum Golden {
    /// Nothing to count (unit tests).
    None,
    /// Two bits per entry, the distance mod 3; the histogram is by distance.
    Mod3(&'static [u64]),
    /// Four bits per entry, the distance (15: 15 or more).
    Depth4(&'static [u64]),
    /// One byte per entry, the distance.
    Depth8(&'static [u64]),
    /// Four bytes per entry, each move's change of distance (`phase1_moves`):
    /// how many (entry, move) pairs bring the state closer, keep it, take it farther.
    MoveChanges([u64; 3]),
}

/// Name, size and depth histogram of one cached table.
#[derive(Debug, Clone, Copy)]
pub struct TableFile {
    pub name: &'static str,
    pub entries: usize,
    pub golden: Golden,
}

impl TableFile {
    pub fn path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("{}.v{}.bin", self.name, FORMAT_VERSION))
    }
}

/// What a cache file holds, as `manipla cube tables` reports it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FileState {
    Valid,
    Missing,
    Invalid(String),
    /// Something other than a regular file is at the table's path.
    NotAFile(String),
}

fn header(file: &TableFile, payload: &[u8]) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    h[..8].copy_from_slice(MAGIC);
    h[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    let name = file.name.as_bytes();
    h[12..12 + name.len()].copy_from_slice(name);
    h[44..52].copy_from_slice(&(file.entries as u64).to_le_bytes());
    h[52..60].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    h[60..64].copy_from_slice(&crc32fast::hash(payload).to_le_bytes());
    h
}

/// How many of the first `entries` entries of a packed payload (`bits` bits
/// each, little-endian) hold each value.
pub fn value_counts(payload: &[u8], entries: usize, bits: usize) -> Vec<u64> {
    let mut counts = vec![0u64; 1 << bits];
    let per_byte = 8 / bits;
    let full = (entries / per_byte).min(payload.len());
    let body = &payload[..full];
    match bits {
        2 => {
            let words = body.chunks_exact(8);
            let rest = words.remainder();
            let [ones, twos, threes] = mod3_popcounts(&body[..body.len() - rest.len()]);
            let n = (body.len() - rest.len()) as u64 * 4;
            counts[0] += n - ones - twos - threes;
            counts[1] += ones;
            counts[2] += twos;
            counts[3] += threes;
            for &b in rest {
                for k in 0..4 {
                    counts[((b >> (2 * k)) & 3) as usize] += 1;
                }
            }
        }
        _ => {
            // A byte histogram (eight of them, so that runs of equal bytes
            // do not wait on one counter), then its values split.
            let mut by_byte = vec![[0u64; 256]; 8];
            let words = body.chunks_exact(8);
            let rest = words.remainder();
            for w in words {
                let w = u64::from_le_bytes(w.try_into().unwrap());
                for (k, h) in by_byte.iter_mut().enumerate() {
                    h[((w >> (8 * k)) & 0xff) as usize] += 1;
                }
            }
            for &b in rest {
                by_byte[0][b as usize] += 1;
            }
            let mask = (1usize << bits) - 1;
            for h in &by_byte {
                for (b, &n) in h.iter().enumerate() {
                    for k in 0..per_byte {
                        counts[(b >> (bits * k)) & mask] += n;
                    }
                }
            }
        }
    }
    // The entries of a last, partly used byte.
    if let Some(&b) = payload.get(full) {
        for k in 0..entries - full * per_byte {
            counts[((b as usize) >> (bits * k)) & ((1 << bits) - 1)] += 1;
        }
    }
    counts
}

/// How many 2-bit values are 1, 2 and 3 in whole little-endian words:
/// three popcounts a word of 32 values.
#[inline(always)]
fn mod3_popcounts_portable(words: &[u8]) -> [u64; 3] {
    const LOW: u64 = 0x5555_5555_5555_5555;
    let (mut ones, mut twos, mut threes) = (0u64, 0u64, 0u64);
    for w in words.chunks_exact(8) {
        let w = u64::from_le_bytes(w.try_into().unwrap());
        let (lo, hi) = (w & LOW, (w >> 1) & LOW);
        ones += lo.count_ones() as u64;
        twos += hi.count_ones() as u64;
        threes += (lo & hi).count_ones() as u64;
    }
    [ones - threes, twos - threes, threes]
}

fn mod3_popcounts(words: &[u8]) -> [u64; 3] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("popcnt") {
        #[target_feature(enable = "popcnt")]
        unsafe fn with_popcnt(words: &[u8]) -> [u64; 3] {
            mod3_popcounts_portable(words)
        }
        // SAFETY: the CPU has the instruction (checked just above).
        return unsafe { with_popcnt(words) };
    }
    mod3_popcounts_portable(words)
}

/// Counts a payload's values piece by piece as it is read, for the check
/// against the committed depth histogram (or move changes): each piece is
/// counted while it is still in the CPU's cache.
struct Counter {
    file: TableFile,
    /// Bits per entry of a histogram (0: nothing to count).
    bits: usize,
    counts: Vec<u64>,
    moves: [u64; 3],
    /// Entries of the pieces counted so far.
    seen: usize,
}

impl Counter {
    fn new(file: &TableFile) -> Counter {
        let bits = match file.golden {
            Golden::None | Golden::MoveChanges(_) => 0,
            Golden::Mod3(_) => 2,
            Golden::Depth4(_) => 4,
            Golden::Depth8(_) => 8,
        };
        Counter { file: *file, bits, counts: vec![0; 1 << bits], moves: [0; 3], seen: 0 }
    }

    /// Count the next piece; every piece but the last is a whole number of
    /// words, so that each starts at an entry.
    fn add(&mut self, piece: &[u8]) {
        if let Golden::MoveChanges(_) = self.file.golden {
            let found = super::phase1_moves::move_counts_of_payload(piece);
            self.moves.iter_mut().zip(found).for_each(|(total, n)| *total += n);
        } else if let Some(per_byte) = 8usize.checked_div(self.bits) {
            let entries = (piece.len() * per_byte).min(self.file.entries.saturating_sub(self.seen));
            let found = value_counts(piece, entries, self.bits);
            self.counts.iter_mut().zip(found).for_each(|(total, n)| *total += n);
            self.seen += piece.len() * per_byte;
        }
    }

    /// Whether the payload held as many entries at each value as the
    /// committed histogram says; the first disagreement when not.
    fn check(&self) -> Result<(), String> {
        let expected: Vec<u64> = match self.file.golden {
            Golden::None => return Ok(()),
            Golden::MoveChanges(expected) => {
                let found = self.moves;
                return if found == expected {
                    Ok(())
                } else {
                    Err(format!(
                        "move changes {found:?} differ from the committed {expected:?}: altered or built wrong"
                    ))
                };
            }
            Golden::Mod3(depths) => {
                let c = super::pruning::mod3_counts(depths);
                vec![c[0], c[1], c[2], 0]
            }
            Golden::Depth4(depths) | Golden::Depth8(depths) => depths.to_vec(),
        };
        let found = &self.counts;
        let at = |v: &Vec<u64>, i: usize| v.get(i).copied().unwrap_or(0);
        match (0..found.len()).find(|&i| at(found, i) != at(&expected, i)) {
            None => Ok(()),
            Some(i) => Err(format!(
                "depth histogram differs from the committed one ({} entries hold {i}, {} should): altered or built wrong",
                at(found, i),
                at(&expected, i)
            )),
        }
    }
}

/// The CRC-32 of each table's payload as this format version's builders
/// make it. A build is deterministic (a distance per entry, whatever the
/// threads do; little-endian words), so a payload with another checksum,
/// even under a header written to match it, is not the table: this sees
/// what the histogram cannot, such as two entries swapped, and costs
/// nothing (the header's checksum is computed anyway). Keyed by name, not
/// kept in [`TableFile`], so that the builders' file stays as it is; a unit
/// test checks every table has one. When a table's layout changes (and
/// `FORMAT_VERSION` with it), take the new values from
/// `cargo run --release --example table_check_cost`.
const GOLDEN_CRC: &[(&str, u32)] = &[
    ("phase1_prune", 0xf3d8_4b85),
    ("phase2_prune", 0x1c89_7d49),
    ("cornslice_prune", 0x0fcc_df29),
    ("corners_pdb", 0xcdfa_33d3),
    ("optimal_large_prune", 0x0605_b532),
    ("phase1_moves", 0xe429_15e6),
];

/// The committed payload checksum of a table (None for tables outside the
/// list, as the unit tests' are).
pub fn golden_crc(file: &TableFile) -> Option<u32> {
    GOLDEN_CRC.iter().find(|(name, _)| *name == file.name).map(|&(_, crc)| crc)
}

/// Whether a payload whose CRC-32 is `crc` is the committed table.
fn check_golden_crc(file: &TableFile, crc: u32) -> Result<(), String> {
    match golden_crc(file) {
        Some(golden) if golden != crc => Err(format!(
            "contents differ from the committed table's (CRC-32 {crc:08x}, not {golden:08x}): altered or built wrong"
        )),
        _ => Ok(()),
    }
}

/// Open a table path for reading without blocking (a FIFO at the path would
/// block a plain open) and refuse anything but a regular file.
fn open_regular(path: &Path) -> Result<fs::File, FileState> {
    let mut options = fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let f = match options.open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(FileState::Missing),
        Err(e) => return Err(FileState::Invalid(format!("unreadable: {e}"))),
    };
    let meta = f.metadata().map_err(|e| FileState::Invalid(format!("unreadable: {e}")))?;
    if !meta.is_file() {
        return Err(FileState::NotAFile(format!("{} is {}, not a regular file", path.display(), kind_of(&meta))));
    }
    Ok(f)
}

fn kind_of(meta: &fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    "a special file"
}

/// Files are read in pieces this large: each is checksummed and counted
/// while it is in the CPU's cache, and a stop is heard between two.
const PIECE: usize = 4 << 20;

/// Why a file was not read: it is not a valid table, or `progress` said to stop.
pub enum Unread {
    Bad(FileState),
    Stopped,
}

impl From<FileState> for Unread {
    fn from(state: FileState) -> Unread {
        Unread::Bad(state)
    }
}

fn unreadable(e: std::io::Error) -> FileState {
    FileState::Invalid(format!("unreadable: {e}"))
}

/// Read up to `buf.len()` bytes (fewer only at the end of the file).
fn read_full(f: &mut fs::File, buf: &mut [u8]) -> Result<usize, FileState> {
    let mut n = 0;
    while n < buf.len() {
        match std::io::Read::read(f, &mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(unreadable(e)),
        }
    }
    Ok(n)
}

/// Read and check a cache file; the payload when every check passes. The
/// payload is read once, piece by piece, into the memory the table will
/// keep, its checksum and value counts taken as it comes; `poller` is asked
/// between pieces whether to stop (a Ctrl-C is heard within a few tens of
/// milliseconds, even while 795 MiB are read).
pub fn read_payload(dir: &Path, file: &TableFile, poller: &mut Poller) -> Result<Payload, Unread> {
    let path = file.path(dir);
    let mut f = open_regular(&path)?;
    // No table stores more than a byte an entry (four for the phase-1 move table), and a last
    // word's padding: a larger file is refused before it is read, not read whole into memory (a
    // stray huge or sparse file).
    let size = f.metadata().map_or(0, |m| m.len());
    let per_entry = if matches!(file.golden, Golden::MoveChanges(_)) { 4 } else { 1 };
    let most = (HEADER_LEN + per_entry * file.entries + 8) as u64;
    if size > most {
        return Err(FileState::Invalid(format!("{size} bytes, more than the table can be ({most})")).into());
    }
    let mut head = [0u8; HEADER_LEN];
    if read_full(&mut f, &mut head)? < HEADER_LEN {
        return Err(FileState::Invalid("truncated header".into()).into());
    }
    // What this table's header says, but for the payload's length and checksum, checked below.
    let expected = header(file, &[]);
    if head[..8] != expected[..8] {
        return Err(FileState::Invalid("not a manipla table file".into()).into());
    }
    if head[8..12] != expected[8..12] {
        return Err(FileState::Invalid("other format version".into()).into());
    }
    if head[12..52] != expected[12..52] {
        return Err(FileState::Invalid("header names another table".into()).into());
    }
    let len = u64::from_le_bytes(head[52..60].try_into().unwrap());
    let truncated = || FileState::Invalid("truncated payload".into());
    if size.checked_sub(HEADER_LEN as u64) != Some(len) {
        return Err(truncated().into());
    }
    let len = len as usize;
    let mut words: Vec<u64> = super::memory::table_vec(len.div_ceil(8));
    let (mut crc, mut counter) = (crc32fast::Hasher::new(), Counter::new(file));
    while words.len() * 8 < len {
        if poller.check().is_break() {
            return Err(Unread::Stopped);
        }
        let start = words.len() * 8;
        let piece = PIECE.min(len - start);
        words.resize(words.len() + piece.div_ceil(8), 0);
        let buf = &mut as_bytes_mut(&mut words)[start..start + piece];
        if read_full(&mut f, buf)? < piece {
            return Err(truncated().into()); // the file shrank while read
        }
        crc.update(buf);
        counter.add(buf);
    }
    if read_full(&mut f, &mut [0u8; 1])? > 0 {
        return Err(truncated().into()); // the file grew while read
    }
    let crc = crc.finalize();
    if head[60..64] != crc.to_le_bytes() {
        return Err(FileState::Invalid("checksum mismatch".into()).into());
    }
    counter.check().map_err(FileState::Invalid)?;
    check_golden_crc(file, crc).map_err(FileState::Invalid)?;
    Ok(Payload { words, len })
}

/// Read and check a cache file (with no way to stop); the payload's bytes
/// when every check passes.
pub fn read(dir: &Path, file: &TableFile) -> Result<Vec<u8>, FileState> {
    match read_payload(dir, file, &mut Poller::new(&super::no_progress)) {
        Ok(payload) => Ok(payload.bytes().to_vec()),
        Err(Unread::Bad(state)) => Err(state),
        Err(Unread::Stopped) => unreachable!("no_progress never stops"),
    }
}

pub fn state(dir: &Path, file: &TableFile) -> FileState {
    match read_payload(dir, file, &mut Poller::new(&super::no_progress)) {
        Ok(_) => FileState::Valid,
        Err(Unread::Bad(state)) => state,
        Err(Unread::Stopped) => unreachable!("no_progress never stops"),
    }
}

fn cache_error(what: &str, dir: &Path, e: impl std::fmt::Display) -> CubeError {
    CubeError::Cache { reason: format!("{what} {}: {e} (set MANIPLA_CACHE to a writable folder)", dir.display()) }
}

/// A temporary file in the cache folder for one table: created before the
/// table is built, locked while its writer lives, renamed into place when
/// complete and removed otherwise.
pub struct TempFile {
    path: PathBuf,
    file: fs::File,
    done: bool,
}

/// The temporary files of one process are told apart by a sequence number.
static TEMP_SEQ: AtomicU64 = AtomicU64::new(0);

impl TempFile {
    /// `.NAME.PID-SEQ.tmp` in `dir` (created if needed), new and locked.
    pub fn create(dir: &Path, file: &TableFile) -> Result<TempFile, CubeError> {
        fs::create_dir_all(dir).map_err(|e| match fs::metadata(dir) {
            // "File exists" would not say that the folder is the problem.
            Ok(meta) if !meta.is_dir() => {
                let kind = if meta.is_file() { "a file" } else { kind_of(&meta) };
                CubeError::Cache {
                    reason: format!(
                        "{} is {kind}, not a folder (set MANIPLA_CACHE to a writable folder)",
                        dir.display()
                    ),
                }
            }
            _ => cache_error("cannot create", dir, e),
        })?;
        loop {
            let seq = TEMP_SEQ.fetch_add(1, Relaxed);
            let path = dir.join(format!(".{}.{}-{seq}.tmp", file.name, std::process::id()));
            match fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    // The lock tells cleaners in other process namespaces that the
                    // writer lives. Where locks are not offered (some network file
                    // systems), the process id in the name still does.
                    let _ = file.try_lock();
                    return Ok(TempFile { path, file, done: false });
                }
                // Left by an earlier process of the same id: take the next name.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && seq < 1000 => continue,
                Err(e) => return Err(cache_error("cannot write a table in", dir, e)),
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write the header and payload, flush them to disk and rename the file
    /// to the table's own name.
    pub fn commit(mut self, dir: &Path, file: &TableFile, payload: &[u8]) -> Result<(), CubeError> {
        let result = (|| {
            self.file.write_all(&header(file, payload))?;
            self.file.write_all(payload)?;
            self.file.sync_all()?;
            fs::rename(&self.path, file.path(dir))
        })();
        result.map_err(|e| cache_error("cannot write a table in", dir, e))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Whether process `pid` may still be running (on this machine's process
/// table); true when that cannot be told.
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        // SAFETY: signal 0 only asks whether the process exists.
        let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// A temporary file this old is a dead writer's whatever process has its id
/// now: no build takes a day (the largest takes minutes).
const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Remove the temporary files of `file` in `dir` whose writers are gone.
/// Nobody may hold the file's lock (a live writer does, in whatever process
/// namespace), and either the process named in the file name is not running,
/// or it is this process (a writer of an earlier run that had the same id,
/// as a container's process often does; this process's own live temporaries
/// are locked), or the file is older than a day (its id since taken by an
/// unrelated process). A file whose lock cannot be taken at all (a file
/// system without locks) is kept. Returns the files removed.
pub fn remove_stale_temporaries(dir: &Path, file: &TableFile) -> Vec<PathBuf> {
    let prefix = format!(".{}.", file.name);
    let mut removed = Vec::new();
    let Ok(entries) = fs::read_dir(dir) else { return removed };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(middle) = name.strip_prefix(&prefix).and_then(|n| n.strip_suffix(".tmp")) else { continue };
        // `PID-SEQ` (or `PID`, as earlier versions named them).
        let Ok(pid) = middle.split('-').next().unwrap_or("").parse::<u32>() else { continue };
        let path = entry.path();
        let Ok(meta) = fs::symlink_metadata(&path) else { continue };
        if !meta.is_file() {
            continue;
        }
        let old = meta.modified().ok().and_then(|t| t.elapsed().ok()).is_some_and(|age| age > STALE_AFTER);
        if pid != std::process::id() && process_alive(pid) && !old {
            continue;
        }
        let Ok(f) = fs::OpenOptions::new().read(true).open(&path) else { continue };
        if f.try_lock().is_ok() && fs::remove_file(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// Why a table build stopped early: the progress callback asked it to.
pub fn interrupted(file: &TableFile) -> CubeError {
    CubeError::Interrupted { table: file.name.to_string() }
}

/// The table from the cache, or built (with progress) and cached. The
/// folder is checked writable before the build; a build that the progress
/// callback stops leaves nothing behind.
pub fn load_or_build<T: Cached>(
    dir: &Path,
    file: &TableFile,
    progress: Progress,
    build: impl FnOnce(Progress) -> Option<T>,
) -> Result<T, CubeError> {
    remove_stale_temporaries(dir, file);
    match read_payload(dir, file, &mut Poller::new(progress)) {
        Ok(payload) => {
            if let Some(table) = T::from_payload(payload, file.entries) {
                return Ok(table);
            }
        }
        Err(Unread::Stopped) => return Err(interrupted(file)),
        Err(Unread::Bad(FileState::NotAFile(why))) => {
            return Err(CubeError::Cache {
                reason: format!("{why}: remove it, or set MANIPLA_CACHE to another folder"),
            })
        }
        Err(_) => {}
    }
    let temp = TempFile::create(dir, file)?;
    let table = build(progress).ok_or_else(|| interrupted(file))?;
    let payload = table.to_bytes();
    // As the builders check their depth histograms: a table that is not
    // the committed one is a bug, and caching it would rebuild it on every load.
    if let Err(why) = check_golden_crc(file, crc32fast::hash(&payload)) {
        panic!("{}: the table just built is not the committed one: {why}", file.name);
    }
    temp.commit(dir, file, &payload)?;
    Ok(table)
}

/// Write a payload as a table file (atomically, through a temporary file).
pub fn write(dir: &Path, file: &TableFile, payload: &[u8]) -> Result<(), CubeError> {
    TempFile::create(dir, file)?.commit(dir, file, payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("manipla-cache-test-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    const FILE: TableFile = TableFile { name: "unit", entries: 5, golden: Golden::None };

    #[test]
    fn round_trip_and_damage_detection() {
        let dir = temp_dir("damage");
        assert_eq!(state(&dir, &FILE), FileState::Missing);
        write(&dir, &FILE, b"hello").unwrap();
        assert_eq!(read(&dir, &FILE).unwrap(), b"hello");
        let path = FILE.path(&dir);
        let good = fs::read(&path).unwrap();

        let mut flipped = good.clone();
        *flipped.last_mut().unwrap() ^= 1;
        fs::write(&path, &flipped).unwrap();
        assert_eq!(state(&dir, &FILE), FileState::Invalid("checksum mismatch".into()));

        fs::write(&path, &good[..good.len() - 1]).unwrap();
        assert_eq!(state(&dir, &FILE), FileState::Invalid("truncated payload".into()));

        let mut other_version = good.clone();
        other_version[8] ^= 0xff;
        fs::write(&path, &other_version).unwrap();
        assert_eq!(state(&dir, &FILE), FileState::Invalid("other format version".into()));

        fs::write(&path, &good[..10]).unwrap();
        assert_eq!(state(&dir, &FILE), FileState::Invalid("truncated header".into()));

        let mut longer = good.clone();
        longer.resize(HEADER_LEN + 5 + 9, 0);
        fs::write(&path, &longer).unwrap();
        assert_eq!(state(&dir, &FILE), FileState::Invalid("78 bytes, more than the table can be (77)".into()));
        fs::remove_dir_all(&dir).unwrap();
    }

    /// Entry by entry, the slow way.
    fn naive_counts(payload: &[u8], entries: usize, bits: usize) -> Vec<u64> {
        let mut counts = vec![0u64; 1 << bits];
        for i in 0..entries {
            let bit = i * bits;
            counts[(payload[bit / 8] as usize >> (bit % 8)) & ((1 << bits) - 1)] += 1;
        }
        counts
    }

    #[test]
    fn value_counts_agree_with_entry_by_entry_counts() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let payload: Vec<u8> = (0..1003)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        for bits in [2, 4, 8] {
            for entries in
                [0, 1, 3, 5, 31, 32, 33, 64 * 8 / bits + 1, payload.len() * 8 / bits - 1, payload.len() * 8 / bits]
            {
                assert_eq!(
                    value_counts(&payload, entries, bits),
                    naive_counts(&payload, entries, bits),
                    "{bits} bits, {entries}"
                );
            }
        }
    }

    /// Two-bit entries 0, 1, 2, 0, 1, 2, ...: depths 0..2 mod 3 held 4, 3, 3 times.
    const DEPTHS: &[u64] = &[4, 3, 3];
    const COUNTED: TableFile = TableFile { name: "counted", entries: 10, golden: Golden::Mod3(DEPTHS) };

    fn counted_payload() -> Vec<u8> {
        let mut p = vec![0u8; 8];
        for i in 0..10 {
            p[i / 4] |= ((i % 3) as u8) << (2 * (i % 4));
        }
        p
    }

    #[test]
    fn every_table_has_a_committed_checksum() {
        use crate::tables::pruning::{
            CORNER_PDB_FILE, CORNSLICE_FILE, LARGE_FILE, PHASE1_FILE, PHASE1_MOVES_FILE, PHASE2_FILE,
        };
        for file in [PHASE1_FILE, PHASE2_FILE, CORNSLICE_FILE, CORNER_PDB_FILE, LARGE_FILE, PHASE1_MOVES_FILE] {
            assert!(golden_crc(&file).is_some(), "{} has no entry in GOLDEN_CRC", file.name);
        }
        assert_eq!(GOLDEN_CRC.len(), 6, "an entry names no table");
        assert_eq!(golden_crc(&FILE), None);
    }

    #[test]
    fn an_altered_table_under_a_valid_checksum_is_invalid() {
        let dir = temp_dir("histogram");
        write(&dir, &COUNTED, &counted_payload()).unwrap();
        assert_eq!(state(&dir, &COUNTED), FileState::Valid);
        let mut altered = counted_payload();
        altered[0] ^= 0b0100; // entry 1: distance 1 becomes 0
        write(&dir, &COUNTED, &altered).unwrap(); // a fresh header: the checksum matches
        match state(&dir, &COUNTED) {
            FileState::Invalid(why) => assert!(why.contains("depth histogram"), "{why}"),
            other => panic!("{other:?}"),
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    struct Bytes(Vec<u8>);
    impl Cached for Bytes {
        fn to_bytes(&self) -> Vec<u8> {
            self.0.clone()
        }
        fn from_bytes(bytes: &[u8], _: usize) -> Option<Self> {
            Some(Bytes(bytes.to_vec()))
        }
    }

    fn temporaries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_stopped_build_leaves_nothing_behind() {
        let dir = temp_dir("stopped");
        let stop = |_: &str, _: u64, _: u64| std::ops::ControlFlow::Break(());
        let r = load_or_build::<Bytes>(&dir, &FILE, &stop, |p| {
            p("unit", 0, 5).is_continue().then(|| Bytes(b"hello".to_vec()))
        });
        assert!(matches!(r, Err(CubeError::Interrupted { .. })), "{:?}", r.err());
        assert_eq!(state(&dir, &FILE), FileState::Missing);
        assert!(temporaries(&dir).is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A poller whose interval has passed, as it is 20 ms into a read.
    fn due(progress: Progress) -> Poller {
        let mut poller = Poller::new(progress);
        poller.last -= Poller::EVERY;
        poller
    }

    #[test]
    fn a_read_asks_whether_to_stop_between_pieces() {
        let dir = temp_dir("pieces");
        let payload: Vec<u8> = (0..2 * PIECE + 100).map(|i| (i * 7 % 251) as u8).collect();
        let file = TableFile { name: "pieces", entries: payload.len(), golden: Golden::None };
        write(&dir, &file, &payload).unwrap();
        // Each poll takes the poller's interval, so that every piece's check polls.
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let slow = |name: &str, _: u64, _: u64| {
            assert_eq!(name, super::super::POLL);
            calls.fetch_add(1, Relaxed);
            std::thread::sleep(Poller::EVERY);
            std::ops::ControlFlow::Continue(())
        };
        let read = read_payload(&dir, &file, &mut due(&slow)).ok().expect("a valid file");
        assert_eq!(read.bytes(), &payload[..]);
        assert_eq!(calls.swap(0, Relaxed), 3, "one poll before each of the three pieces");
        let stop_second = |_: &str, _: u64, _: u64| match calls.fetch_add(1, Relaxed) {
            0 => std::ops::ControlFlow::Continue(()),
            _ => std::ops::ControlFlow::Break(()),
        };
        let slow_stop = |n: &str, d: u64, t: u64| {
            std::thread::sleep(Poller::EVERY);
            stop_second(n, d, t)
        };
        assert!(matches!(read_payload(&dir, &file, &mut due(&slow_stop)), Err(Unread::Stopped)));
        assert_eq!(calls.load(Relaxed), 2, "the read went on after it was told to stop");
        // A stopped read leaves the valid file as it was.
        assert_eq!(state(&dir, &file), FileState::Valid);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_packed_table_keeps_the_words_it_was_read_into() {
        use crate::tables::pruning::Mod3Table;
        let dir = temp_dir("words");
        let words: Vec<u64> = (0..1000u64).map(|i| i.wrapping_mul(0x9e37_79b9_7f4a_7c15)).collect();
        let file = TableFile { name: "words", entries: 32 * words.len() - 5, golden: Golden::None };
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        write(&dir, &file, &bytes).unwrap();
        let t = load_or_build::<Mod3Table>(&dir, &file, &super::super::no_progress, |_| None).unwrap();
        assert_eq!(t.words, words);
        assert_eq!(t.entries, file.entries);
        let copied = Mod3Table::from_bytes(&bytes, file.entries).unwrap();
        assert_eq!((copied.words, copied.entries), (words, file.entries));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unwritable_folder_is_reported_before_the_build() {
        let dir = temp_dir("unwritable");
        fs::create_dir_all(&dir).unwrap();
        let blocker = dir.join("file");
        fs::write(&blocker, "not a folder").unwrap();
        let built = std::cell::Cell::new(false);
        let r = load_or_build::<Bytes>(&blocker.join("sub"), &FILE, &super::super::no_progress, |_| {
            built.set(true);
            Some(Bytes(b"hello".to_vec()))
        });
        assert!(matches!(r, Err(CubeError::Cache { .. })));
        assert!(!built.get(), "the table was built before the folder was found unwritable");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_at_a_table_path_is_refused_without_blocking() {
        let dir = temp_dir("fifo");
        fs::create_dir_all(&dir).unwrap();
        let path = std::ffi::CString::new(FILE.path(&dir).to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(path.as_ptr(), 0o600) }, 0);
        match state(&dir, &FILE) {
            FileState::NotAFile(why) => assert!(why.contains("a FIFO, not a regular file"), "{why}"),
            other => panic!("{other:?}"),
        }
        let r = load_or_build::<Bytes>(&dir, &FILE, &super::super::no_progress, |_| Some(Bytes(b"hello".to_vec())));
        match r {
            Err(CubeError::Cache { reason }) => {
                assert!(reason.contains("a FIFO") && reason.contains("remove it"), "{reason}")
            }
            other => panic!("{:?}", other.err()),
        }
        use std::os::unix::fs::FileTypeExt;
        assert!(FILE.path(&dir).symlink_metadata().unwrap().file_type().is_fifo(), "the FIFO was replaced");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn temporaries_of_dead_writers_are_removed_and_live_ones_kept() {
        let dir = temp_dir("stale");
        fs::create_dir_all(&dir).unwrap();
        // A process that has ended (its id is not reused this soon).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        // A live writer in another process (it holds no lock, but it runs).
        let mut sleeper = std::process::Command::new("sleep").arg("30").spawn().unwrap();
        let live = sleeper.id();
        let names = [
            format!(".unit.{dead}-0.tmp"), // this version's name
            format!(".unit.{dead}.tmp"),   // earlier versions' name
            format!(".unit.{live}-0.tmp"),
            format!(".other.{dead}-0.tmp"), // another table's: not this table's business
        ];
        for n in &names {
            fs::write(dir.join(n), "partial").unwrap();
        }
        // A dead writer's file that someone still holds locked (a writer in another pid namespace).
        let locked = dir.join(format!(".unit.{dead}-1.tmp"));
        fs::write(&locked, "partial").unwrap();
        let holder = fs::File::open(&locked).unwrap();
        holder.lock().unwrap();
        // An earlier run's under this process's id (a container's process has the same id each run),
        // and this process's own live one.
        let me = std::process::id();
        fs::write(dir.join(format!(".unit.{me}-0.tmp")), "partial").unwrap();
        let live_here = TempFile::create(&dir, &FILE).unwrap();
        // A day old, under the id of a process that runs now (the id taken since by another process).
        let aged = dir.join(format!(".unit.{live}-1.tmp"));
        let f = fs::File::create(&aged).unwrap();
        f.set_modified(std::time::SystemTime::now() - STALE_AFTER - std::time::Duration::from_secs(60)).unwrap();
        drop(f);

        let removed = remove_stale_temporaries(&dir, &FILE);
        sleeper.kill().unwrap();
        sleeper.wait().unwrap();
        assert_eq!(removed.len(), 4, "{removed:?}");
        let own = live_here.path().file_name().unwrap().to_string_lossy().into_owned();
        let mut kept = vec![names[2].clone(), names[3].clone(), format!(".unit.{dead}-1.tmp"), own];
        kept.sort();
        assert_eq!(temporaries(&dir), kept);
        drop((holder, live_here));
        fs::remove_dir_all(&dir).unwrap();
    }
}
