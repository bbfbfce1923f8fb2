//! Rust errors → Python exceptions, and the guard every computation runs under: the GIL
//! released, an optional thread count, and a caught panic turned into `RuntimeError`.

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use rocktrack_io::IoError;
use rocktrack_pipeline::PipelineError;

pyo3::create_exception!(
    rocktrack,
    ConfigError,
    PyValueError,
    "A pipeline or tracker configuration that does not parse or holds an invalid value \
     (unknown key, wrong type, out of range). The message names the file (or `<python>`), \
     line, column and dotted key where known, as the `rocktrack` CLI prints it."
);

/// Why a call failed, before it becomes a Python exception.
#[derive(Debug)]
pub(crate) enum Failure {
    /// A configuration problem → `rocktrack.ConfigError`.
    Config(String),
    /// A bad argument or input file → `ValueError`.
    Value(String),
    /// A file that does not exist → `FileNotFoundError`.
    NotFound(String),
    /// A caught panic (a bug) → `RuntimeError`.
    Panic(String),
}

impl Failure {
    pub(crate) fn value(message: impl std::fmt::Display) -> Self {
        Failure::Value(message.to_string())
    }

    pub(crate) fn config(message: impl std::fmt::Display) -> Self {
        Failure::Config(message.to_string())
    }
}

/// `true` when `err` or any error in its source chain is an IO "not found".
fn is_not_found(err: &(dyn std::error::Error + 'static)) -> bool {
    let mut here = Some(err);
    while let Some(e) = here {
        if let Some(io) = e.downcast_ref::<std::io::Error>()
            && io.kind() == std::io::ErrorKind::NotFound
        {
            return true;
        }
        here = e.source();
    }
    false
}

impl From<IoError> for Failure {
    fn from(e: IoError) -> Self {
        if is_not_found(&e) {
            Failure::NotFound(e.to_string())
        } else {
            Failure::Value(e.to_string())
        }
    }
}

impl From<PipelineError> for Failure {
    fn from(e: PipelineError) -> Self {
        match e {
            PipelineError::Config { .. } | PipelineError::Invalid { .. } => {
                Failure::Config(e.to_string())
            }
            PipelineError::Io(io) => io.into(),
            other => {
                if is_not_found(&other) {
                    Failure::NotFound(other.to_string())
                } else {
                    Failure::Value(other.to_string())
                }
            }
        }
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::Config(m) => ConfigError::new_err(m),
            Failure::Value(m) => PyValueError::new_err(m),
            Failure::NotFound(m) => PyFileNotFoundError::new_err(m),
            Failure::Panic(m) => PyRuntimeError::new_err(format!(
                "internal error (a bug in rocktrack; please report it): {m}"
            )),
        }
    }
}

/// Runs `f` with the GIL released, on a pool of `threads` worker threads (the global rayon
/// pool when `None`), catching any panic as [`Failure::Panic`]. Results never depend on the
/// thread count (every rocktrack computation is deterministic in it).
pub(crate) fn compute<T, F>(py: Python<'_>, threads: Option<usize>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> Result<T, Failure> + Send,
{
    let pool = match threads {
        Some(n) => Some(pool(n)?),
        None => None,
    };
    let outcome = py.detach(move || {
        catch_unwind(AssertUnwindSafe(move || match pool {
            Some(pool) => pool.install(f),
            None => f(),
        }))
    });
    match outcome {
        Ok(result) => result.map_err(PyErr::from),
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic with a non-string payload".to_string());
            Err(Failure::Panic(message).into())
        }
    }
}

/// The rayon pool of `n` threads, built on first use and kept for the process (building a
/// pool per call would cost more than many detections).
fn pool(n: usize) -> Result<Arc<rayon::ThreadPool>, Failure> {
    static POOLS: OnceLock<Mutex<BTreeMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    if n == 0 {
        return Err(Failure::value("threads must be at least 1"));
    }
    let pools = POOLS.get_or_init(|| Mutex::new(BTreeMap::new()));
    // A poisoned lock only means another thread panicked while inserting; the map is intact.
    let mut pools = pools.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(p) = pools.get(&n) {
        return Ok(p.clone());
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Failure::value(format!("cannot start {n} threads: {e}")))?,
    );
    pools.insert(n, p.clone());
    Ok(p)
}
