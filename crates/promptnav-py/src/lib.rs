//! `promptnav._native`: the Python extension module under the `promptnav` package
//! (`python/promptnav`). A thin layer over the Rust library, so every rule (episodes, rewards,
//! metrics, rendering, policies) has one implementation:
//!
//! - [`env::VecEnv`]: N navigation envs on the library's threaded vector env, stepped with the
//!   GIL released, returning batched numpy arrays (the single env is the same class with N = 1);
//! - [`house`]: house generation, MJCF emission and one-frame rendering;
//! - [`policy::Policy`]: a shipped checkpoint stepped from Python.
//!
//! Errors become Python exceptions carrying the message the command line prints after
//! `promptnav: error: `: `FileNotFoundError` for a missing file the caller named, `ValueError`
//! for other bad input, `RuntimeError` for a failure while working ([`errors`]). Integer and
//! weight arguments are checked by [`args`] (a `TypeError` or `ValueError` naming them).

mod args;
mod env;
mod errors;
mod house;
mod policy;

use pyo3::prelude::*;

/// The module `promptnav._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::VecEnv>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(house::generate, m)?)?;
    m.add_function(wrap_pyfunction!(house::render, m)?)?;
    m.add_function(wrap_pyfunction!(house::emit, m)?)?;
    m.add_function(wrap_pyfunction!(env::task_info, m)?)?;
    m.add_function(wrap_pyfunction!(env::scalarize, m)?)?;
    m.add_function(wrap_pyfunction!(env::episode_seed, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
