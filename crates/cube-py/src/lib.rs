//! `manipla._cube`: the Python face of the Rust cube engine.
//!
//! Thin by design: argument conversion, error mapping to the exception
//! classes of `manipla.cube.errors`, and GIL release around long work.

use manipla_cube::cubie::CubieCube;
use manipla_cube::facelet::{Facelets, STANDARD_COLOURS};
use manipla_cube::moves::{Move, MoveSeq};
use manipla_cube::optimal::{self, OptimalOptions, OptimalStatus as CoreOptimalStatus, OptimalTables, Preset};
use manipla_cube::tables::cache::{self, FileState};
use manipla_cube::tables::pruning::{
    CORNER_PDB_FILE, CORNSLICE_FILE, LARGE_FILE, PHASE1_FILE, PHASE1_MOVES_FILE, PHASE2_FILE,
};
use manipla_cube::tables::{Tables, TwoPhasePreset, POLL};
use manipla_cube::twophase::{self, Interrupt, SolveOptions, SolveStatus as CoreSolveStatus};
use manipla_cube::CubeError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Raise the `manipla.cube.errors` class named after the failed check.
fn to_py(err: CubeError) -> PyErr {
    Python::with_gil(|py| {
        let class = py
            .import("manipla.cube.errors")
            .and_then(|m| m.getattr(err.kind()))
            .and_then(|c| c.downcast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(class) => PyErr::from_type(class, err.to_string()),
            Err(_) => PyValueError::new_err(err.to_string()),
        }
    })
}

/// A cube state at the cubie level (immutable).
#[pyclass(frozen, eq, hash, module = "manipla._cube")]
#[derive(Clone, PartialEq, Eq, Hash)]
struct CubeState {
    inner: CubieCube,
}

#[pymethods]
impl CubeState {
    #[new]
    fn solved() -> Self {
        CubeState { inner: CubieCube::SOLVED }
    }

    /// Parse facelets; returns the state and the colour letter of each face (URFDLB).
    #[staticmethod]
    fn from_facelets(text: &str) -> PyResult<(CubeState, String)> {
        let f = Facelets::parse(text).map_err(to_py)?;
        let cube = f.to_cubie().map_err(to_py)?;
        Ok((CubeState { inner: cube }, f.colours.iter().collect()))
    }

    #[staticmethod]
    fn from_cubies(cp: [u8; 8], co: [u8; 8], ep: [u8; 12], eo: [u8; 12]) -> PyResult<CubeState> {
        CubieCube::from_arrays(cp, co, ep, eo).map(|inner| CubeState { inner }).map_err(to_py)
    }

    #[staticmethod]
    fn random(seed: u64) -> CubeState {
        CubeState { inner: manipla_cube::random::random_cube(seed) }
    }

    /// Facelet string, written with the given six colour letters (URFDLB order).
    #[pyo3(signature = (colours = None))]
    fn facelets(&self, colours: Option<&str>) -> PyResult<String> {
        let colours: [char; 6] = match colours {
            None => STANDARD_COLOURS,
            Some(text) => {
                let c: Vec<char> = text.chars().collect();
                c.try_into().map_err(|_| PyValueError::new_err("colours must be six characters"))?
            }
        };
        Ok(Facelets::from_cubie(&self.inner, colours).to_string())
    }

    fn apply_moves(&self, moves: Vec<usize>) -> PyResult<CubeState> {
        let mut c = self.inner;
        for m in moves {
            if m >= 18 {
                return Err(PyValueError::new_err(format!("move index {m} is not in 0..18")));
            }
            c.apply_move(Move::from_index(m));
        }
        Ok(CubeState { inner: c })
    }

    fn multiply(&self, other: &CubeState) -> CubeState {
        CubeState { inner: self.inner.then(&other.inner) }
    }

    fn inverse(&self) -> CubeState {
        CubeState { inner: self.inner.inverse() }
    }

    #[getter]
    fn is_solved(&self) -> bool {
        self.inner.is_solved()
    }
    #[getter]
    fn cp(&self) -> Vec<u32> {
        self.inner.cp.iter().map(|&x| x as u32).collect()
    }
    #[getter]
    fn co(&self) -> Vec<u32> {
        self.inner.co.iter().map(|&x| x as u32).collect()
    }
    #[getter]
    fn ep(&self) -> Vec<u32> {
        self.inner.ep.iter().map(|&x| x as u32).collect()
    }
    #[getter]
    fn eo(&self) -> Vec<u32> {
        self.inner.eo.iter().map(|&x| x as u32).collect()
    }
}

/// Move indices (3 * face + power - 1, faces URFDLB) of a Singmaster string.
#[pyfunction]
fn parse_moves(text: &str) -> PyResult<Vec<usize>> {
    MoveSeq::parse(text).map(|s| s.0.iter().map(|m| m.index()).collect()).map_err(to_py)
}

/// Singmaster text of move indices.
#[pyfunction]
fn format_moves(moves: Vec<usize>) -> PyResult<String> {
    if let Some(m) = moves.iter().find(|&&m| m >= 18) {
        return Err(PyValueError::new_err(format!("move index {m} is not in 0..18")));
    }
    Ok(MoveSeq(moves.into_iter().map(Move::from_index).collect()).to_string())
}

/// How a two-phase search ended: the core's `twophase::SolveStatus`, as a
/// Python enum (`manipla.cube.SolveStatus` maps each member to its own).
#[pyclass(frozen, eq, eq_int, hash, module = "manipla._cube")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum SolveStatus {
    TargetMet,
    Timeout,
    Exhausted,
    Cancelled,
}

impl From<CoreSolveStatus> for SolveStatus {
    fn from(status: CoreSolveStatus) -> Self {
        match status {
            CoreSolveStatus::TargetMet => SolveStatus::TargetMet,
            CoreSolveStatus::Timeout => SolveStatus::Timeout,
            CoreSolveStatus::Exhausted => SolveStatus::Exhausted,
            CoreSolveStatus::Cancelled => SolveStatus::Cancelled,
        }
    }
}

#[pymethods]
impl SolveStatus {
    /// Every member, in declaration order.
    #[staticmethod]
    fn members() -> Vec<SolveStatus> {
        vec![SolveStatus::TargetMet, SolveStatus::Timeout, SolveStatus::Exhausted, SolveStatus::Cancelled]
    }
}

/// How an optimal search ended: the core's `optimal::OptimalStatus`, as a
/// Python enum (`manipla.cube.SolveStatus` maps each member to its own).
#[pyclass(frozen, eq, eq_int, hash, module = "manipla._cube")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum OptimalStatus {
    Optimal,
    Timeout,
    Cancelled,
}

impl From<CoreOptimalStatus> for OptimalStatus {
    fn from(status: CoreOptimalStatus) -> Self {
        match status {
            CoreOptimalStatus::Optimal => OptimalStatus::Optimal,
            CoreOptimalStatus::Timeout => OptimalStatus::Timeout,
            CoreOptimalStatus::Cancelled => OptimalStatus::Cancelled,
        }
    }
}

#[pymethods]
impl OptimalStatus {
    /// Every member, in declaration order.
    #[staticmethod]
    fn members() -> Vec<OptimalStatus> {
        vec![OptimalStatus::Optimal, OptimalStatus::Timeout, OptimalStatus::Cancelled]
    }
}

/// A flag another thread can set to stop a running search.
#[pyclass(frozen, module = "manipla._cube")]
struct CancelToken {
    flag: Arc<AtomicBool>,
}

#[pymethods]
impl CancelToken {
    #[new]
    fn new() -> Self {
        CancelToken { flag: Arc::new(AtomicBool::new(false)) }
    }
    fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }
    #[getter]
    fn cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }
}

static TABLES: Mutex<Option<Arc<Tables>>> = Mutex::new(None);

/// A time budget in seconds; infinity (or a budget past any clock) is none.
fn budget(timeout: Option<f64>) -> PyResult<Option<Duration>> {
    match timeout {
        None => Ok(None),
        Some(t) if t.is_nan() || t < 0.0 => {
            Err(PyValueError::new_err(format!("timeout must be a non-negative number of seconds, got {t}")))
        }
        Some(t) => Ok(Duration::try_from_secs_f64(t).ok()),
    }
}

/// The first error of a table build's progress reports, kept for the caller.
type Failed = Arc<Mutex<Option<PyErr>>>;

/// Reports table-build progress to a Python callback (taking the GIL for
/// each report) and looks for Ctrl-C. The first error, the callback's own
/// or the KeyboardInterrupt of a signal, stops the build and is kept. A
/// load's polls (named `POLL`) only look for Ctrl-C: they report nothing,
/// so no bar shows for a table that is read, not built.
fn reporter(progress: Option<PyObject>) -> (impl Fn(&str, u64, u64) -> ControlFlow<()> + Sync, Failed) {
    let failed: Failed = Arc::new(Mutex::new(None));
    let keep = failed.clone();
    let report = move |name: &str, done: u64, total: u64| {
        Python::with_gil(|py| {
            let result = match &progress {
                Some(cb) if name != POLL => cb.call1(py, (name, done, total)).map(|_| ()),
                _ => Ok(()),
            };
            match result.and_then(|()| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    keep.lock().expect("progress error slot").get_or_insert(e);
                    ControlFlow::Break(())
                }
            }
        })
    };
    (report, failed)
}

/// A failed load as a Python error: the progress report's own error when it
/// stopped the build.
fn load_error(err: CubeError, failed: &Failed) -> PyErr {
    match failed.lock().expect("progress error slot").take() {
        Some(e) => e,
        None => to_py(err),
    }
}

/// The tables for `dir`, loaded once per process (built and cached if needed).
/// A `small` request is served by `fast` tables already loaded (they give
/// the same solutions). The loader lock is only ever taken with the GIL
/// released, so a second Python thread waiting for it cannot block the
/// first one's progress reports.
fn tables(py: Python<'_>, dir: PathBuf, preset: TwoPhasePreset, progress: Option<PyObject>) -> PyResult<Arc<Tables>> {
    let (report, failed) = reporter(progress);
    py.allow_threads(|| {
        let mut slot = TABLES.lock().map_err(|_| PyValueError::new_err("table loader poisoned"))?;
        let enough = |t: &&Arc<Tables>| t.dir == dir && (preset == TwoPhasePreset::Small || t.phase1_moves.is_some());
        if let Some(t) = slot.as_ref().filter(enough) {
            return Ok(t.clone());
        }
        let loaded = Arc::new(Tables::load_or_build(&dir, preset, &report).map_err(|e| load_error(e, &failed))?);
        *slot = Some(loaded.clone());
        Ok(loaded)
    })
}

fn parse_twophase_preset(name: &str) -> PyResult<TwoPhasePreset> {
    match name {
        "small" | "large" => Ok(TwoPhasePreset::Small),
        "fast" => Ok(TwoPhasePreset::Fast),
        other => Err(bad_preset(other)),
    }
}

/// Load (or build and cache) the two-phase tables of `preset` in `dir`
/// (`large` is an optimal-solver preset; its two-phase tables are `small`'s).
#[pyfunction]
#[pyo3(signature = (dir, progress = None, preset = "small"))]
fn load_tables(py: Python<'_>, dir: PathBuf, progress: Option<PyObject>, preset: &str) -> PyResult<()> {
    tables(py, dir, parse_twophase_preset(preset)?, progress).map(|_| ())
}

/// (name, path, size in bytes or None, state) of every table file in `dir`.
#[pyfunction]
fn table_files(dir: PathBuf) -> Vec<(String, String, Option<u64>, String)> {
    [PHASE1_FILE, PHASE2_FILE, CORNSLICE_FILE, PHASE1_MOVES_FILE, CORNER_PDB_FILE, LARGE_FILE]
        .iter()
        .map(|f| {
            let path = f.path(&dir);
            let size = std::fs::metadata(&path).ok().map(|m| m.len());
            let state = match cache::state(&dir, f) {
                FileState::Valid => "valid".to_string(),
                FileState::Missing => "missing".to_string(),
                FileState::Invalid(why) | FileState::NotAFile(why) => format!("invalid: {why}"),
            };
            (f.name.to_string(), path.display().to_string(), size, state)
        })
        .collect()
}

#[pyfunction]
fn default_cache_dir() -> String {
    manipla_cube::tables::default_cache_dir().display().to_string()
}

/// A hook that looks for Ctrl-C (and other signals) and keeps the error.
fn ctrl_c_hook() -> (Interrupt, Arc<Mutex<Option<PyErr>>>) {
    let interrupted: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let seen = interrupted.clone();
    let hook = move || match Python::with_gil(|py| py.check_signals()) {
        Ok(()) => false,
        Err(e) => {
            *seen.lock().expect("signal slot") = Some(e);
            true
        }
    };
    (Arc::new(hook), interrupted)
}

/// Loaded optimal tables, one per preset (small, large).
static OPTIMAL_TABLES: Mutex<[Option<Arc<OptimalTables>>; 2]> = Mutex::new([None, None]);

/// The optimal solver's tables of a preset (`fast` is a two-phase preset;
/// its optimal tables are `small`'s).
fn parse_preset(name: &str) -> PyResult<Preset> {
    match name {
        "small" | "fast" => Ok(Preset::Small),
        "large" => Ok(Preset::Large),
        other => Err(bad_preset(other)),
    }
}

fn bad_preset(name: &str) -> PyErr {
    let shown: String = name.chars().take(20).collect();
    PyValueError::new_err(format!("preset must be 'small', 'fast' or 'large', not {shown:?}"))
}

fn optimal_tables(
    py: Python<'_>,
    dir: PathBuf,
    preset: &str,
    progress: Option<PyObject>,
) -> PyResult<Arc<OptimalTables>> {
    let preset = parse_preset(preset)?;
    let base = tables(py, dir.clone(), TwoPhasePreset::Small, progress.as_ref().map(|p| p.clone_ref(py)))?;
    let (report, failed) = reporter(progress);
    py.allow_threads(|| {
        let mut slots = OPTIMAL_TABLES.lock().map_err(|_| PyValueError::new_err("table loader poisoned"))?;
        let slot = &mut slots[preset as usize];
        if let Some(t) = slot.as_ref().filter(|t| Arc::ptr_eq(&t.base, &base)) {
            return Ok(t.clone());
        }
        let loaded =
            Arc::new(OptimalTables::load_or_build(base, &dir, preset, &report).map_err(|e| load_error(e, &failed))?);
        *slot = Some(loaded.clone());
        Ok(loaded)
    })
}

/// Load (or build and cache) the optimal solver's tables of a preset in `dir`.
#[pyfunction]
#[pyo3(signature = (dir, preset = "small", progress = None))]
fn load_optimal_tables(py: Python<'_>, dir: PathBuf, preset: &str, progress: Option<PyObject>) -> PyResult<()> {
    optimal_tables(py, dir, preset, progress).map(|_| ())
}

/// The heuristic's proven lower bound for a state.
#[pyfunction]
#[pyo3(signature = (state, dir, preset = "small"))]
fn optimal_lower_bound(py: Python<'_>, state: &CubeState, dir: PathBuf, preset: &str) -> PyResult<usize> {
    let t = optimal_tables(py, dir, preset, None)?;
    Ok(optimal::lower_bound(&t, &state.inner))
}

/// What `solve_optimal` returns to Python: (status, solutions as move-index
/// lists, lower bound, enumeration complete, nodes, seconds).
type OptimalReply = (OptimalStatus, Vec<Vec<usize>>, usize, bool, u64, f64);

/// Optimal IDA* search. Returns (OptimalStatus, solutions as move-index lists,
/// lower bound, enumeration complete, nodes, seconds).
#[pyfunction]
#[pyo3(signature = (state, dir, preset = "small", timeout = None, threads = 1, cancel = None, enumerate = false, within = 0, max_solutions = 0, progress = None))]
// Each argument is one of the Python function's keyword arguments.
#[allow(clippy::too_many_arguments)]
fn solve_optimal(
    py: Python<'_>,
    state: &CubeState,
    dir: PathBuf,
    preset: &str,
    timeout: Option<f64>,
    threads: usize,
    cancel: Option<&CancelToken>,
    enumerate: bool,
    within: usize,
    max_solutions: usize,
    progress: Option<PyObject>,
) -> PyResult<OptimalReply> {
    let t = optimal_tables(py, dir, preset, progress)?;
    let (interrupt, interrupted) = ctrl_c_hook();
    let options = OptimalOptions {
        timeout: budget(timeout)?,
        threads: threads.max(1),
        cancel: cancel.map(|c| c.flag.clone()),
        enumerate,
        within,
        max_solutions,
        interrupt: Some(interrupt),
    };
    let cube = state.inner;
    let r = py.allow_threads(|| optimal::solve_optimal(&t, &cube, &options));
    if let Some(e) = interrupted.lock().expect("signal slot").take() {
        return Err(e);
    }
    let solutions = r.solutions.iter().map(|s| s.0.iter().map(|m| m.index()).collect()).collect();
    Ok((r.status.into(), solutions, r.lower_bound, r.enumeration_complete, r.nodes, r.elapsed.as_secs_f64()))
}

/// Two-phase search. Returns (SolveStatus, move indices or None, nodes, seconds).
/// The GIL is released; Ctrl-C (or a CancelToken) stops the search. The
/// calling thread searches too and looks for Ctrl-C every 20 ms.
#[pyfunction]
#[pyo3(signature = (state, dir, max_length = None, timeout = None, threads = 1, cancel = None, progress = None, preset = "small"))]
// Each argument is one of the Python function's keyword arguments.
#[allow(clippy::too_many_arguments)]
fn solve(
    py: Python<'_>,
    state: &CubeState,
    dir: PathBuf,
    max_length: Option<usize>,
    timeout: Option<f64>,
    threads: usize,
    cancel: Option<&CancelToken>,
    progress: Option<PyObject>,
    preset: &str,
) -> PyResult<(SolveStatus, Option<Vec<usize>>, u64, f64)> {
    let t = tables(py, dir, parse_twophase_preset(preset)?, progress)?;
    let (interrupt, interrupted) = ctrl_c_hook();
    let options = SolveOptions {
        max_length,
        timeout: budget(timeout)?,
        threads: threads.max(1),
        cancel: cancel.map(|c| c.flag.clone()),
        interrupt: Some(interrupt),
    };
    let cube = state.inner;
    let result = py.allow_threads(|| twophase::solve(&t, &cube, &options));
    if let Some(e) = interrupted.lock().expect("signal slot").take() {
        return Err(e);
    }
    let moves = result.moves.map(|m| m.0.iter().map(|x| x.index()).collect());
    Ok((result.status.into(), moves, result.nodes, result.elapsed.as_secs_f64()))
}

#[pymodule]
fn _cube(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<CubeState>()?;
    m.add_class::<CancelToken>()?;
    m.add_class::<SolveStatus>()?;
    m.add_class::<OptimalStatus>()?;
    m.add_function(wrap_pyfunction!(parse_moves, m)?)?;
    m.add_function(wrap_pyfunction!(format_moves, m)?)?;
    m.add_function(wrap_pyfunction!(load_tables, m)?)?;
    m.add_function(wrap_pyfunction!(table_files, m)?)?;
    m.add_function(wrap_pyfunction!(default_cache_dir, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(load_optimal_tables, m)?)?;
    m.add_function(wrap_pyfunction!(optimal_lower_bound, m)?)?;
    m.add_function(wrap_pyfunction!(solve_optimal, m)?)?;
    Ok(())
}
