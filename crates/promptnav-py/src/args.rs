//! Integer arguments, checked: a Python int or anything with `__index__` (a numpy integer, a
//! 0-d integer array) in the range of the Rust type. A bool, a float (NaN included) or an array
//! is a `TypeError`, a value out of range a `ValueError`, each naming the argument, so nothing
//! is truncated (no 2.7 → 2) and no `OverflowError` of the binding layer reaches the caller.
//! Weights ([`weights`]) are one flat sequence of numbers, never a flattened nested one. The
//! extractors below are for `#[pyo3(from_py_with = ...)]`, one per argument name.

use crate::errors::bad;
use pyo3::exceptions::{PyOverflowError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

/// An integer type an argument converts to, with its range.
pub trait Whole: TryFrom<i128> {
    /// The smallest value.
    const LO: i128;
    /// The largest value.
    const HI: i128;
}

macro_rules! whole_types {
    ($($t:ty),*) => {$(
        impl Whole for $t {
            const LO: i128 = <$t>::MIN as i128;
            const HI: i128 = <$t>::MAX as i128;
        }
    )*};
}
whole_types!(u32, u64, usize, i64);

/// Argument `name` as an integer of type `T`: a Python int or anything with `__index__` (a
/// numpy integer, a 0-d integer array); see the module doc.
pub fn whole<T: Whole>(value: &Bound<'_, PyAny>, name: &str) -> PyResult<T> {
    let not_int = || {
        let kind = value
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        PyTypeError::new_err(format!("{name} must be an integer, not {kind}"))
    };
    if value.is_instance_of::<PyBool>() {
        return Err(not_int());
    }
    let range = || {
        bad(format!(
            "{name} {value} is out of range: expected an integer from {} to {}",
            T::LO,
            T::HI
        ))
    };
    match value.extract::<i128>() {
        Ok(v) => T::try_from(v).map_err(|_| range()),
        Err(e) if e.is_instance_of::<PyOverflowError>(value.py()) => Err(range()),
        Err(_) => Err(not_int()),
    }
}

/// Extractors for `#[pyo3(from_py_with = ...)]`: argument `name` as a `T` ([`whole`]).
macro_rules! extractors {
    ($($f:ident: $t:ty = $name:literal),* $(,)?) => {$(
        #[doc = concat!("Argument `", $name, "` ([`whole`]).")]
        pub fn $f(value: &Bound<'_, PyAny>) -> PyResult<$t> {
            whole(value, $name)
        }
    )*};
}
extractors!(
    seed: u64 = "seed",
    run_seed: u64 = "run_seed",
    index: u32 = "index",
    num_envs: usize = "num_envs",
    action: i64 = "action",
);

/// An optional argument: `None`, or what `extract` makes of the value.
fn or_none<T>(
    value: &Bound<'_, PyAny>,
    extract: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<Option<T>> {
    if value.is_none() {
        Ok(None)
    } else {
        extract(value).map(Some)
    }
}

/// Argument `seed`, or `None`.
pub fn seed_or_none(value: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    or_none(value, seed)
}

/// Argument `goal` (a category index, which the caller checks), or `None`.
pub fn goal_or_none(value: &Bound<'_, PyAny>) -> PyResult<Option<i64>> {
    or_none(value, |v| whole(v, "goal"))
}

/// Argument `weights`: a flat sequence of numbers (a list, a tuple, a 1-D array). A nested one
/// (a 2-D array, a list of lists) is a `ValueError` naming it, never flattened.
pub fn weights(value: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let not_numbers = || PyTypeError::new_err("weights must be a sequence of numbers");
    if value.is_instance_of::<PyString>() {
        return Err(not_numbers());
    }
    value
        .try_iter()
        .map_err(|_| not_numbers())?
        .map(|w| {
            let w = w?;
            if w.hasattr("__len__")? {
                return Err(bad(
                    "weights must be one-dimensional: one number per objective",
                ));
            }
            w.extract::<f64>().map_err(|_| not_numbers())
        })
        .collect()
}

/// Argument `weights`, or `None`.
pub fn weights_or_none(value: &Bound<'_, PyAny>) -> PyResult<Option<Vec<f64>>> {
    or_none(value, weights)
}

/// Argument `rooms`: a pair `(min, max)` of room counts.
pub fn rooms(value: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let pair: Vec<Bound<'_, PyAny>> = value
        .extract()
        .ok()
        .filter(|p: &Vec<_>| p.len() == 2)
        .ok_or_else(|| PyTypeError::new_err("rooms must be a pair (min, max) of room counts"))?;
    Ok((whole(&pair[0], "rooms")?, whole(&pair[1], "rooms")?))
}
