//! Houses from Python: generation (the house `promptnav generate --seed S` writes as house
//! `index`), MJCF emission, and one frame rendered from a robot pose (`promptnav render`'s
//! frames, unencoded).

use crate::args;
use crate::errors::{bad, lib_err, to_py};
use numpy::prelude::*;
use numpy::PyArray1;
use promptnav::house::assets::AssetLibrary;
use promptnav::house::generate::generate_numbered;
use promptnav::house::io::{load_spec, parse_spec, to_json, SpecError};
use promptnav::house::HouseConfig;
use promptnav::house::{HouseSpec, LayoutFamily, Split};
use promptnav::mjcf::robot::Robot;
use promptnav::mjcf::{emit as emit_mjcf, EmitOptions, Quality};
use promptnav::render::frames::parse_size;
use promptnav::render::job::{pose_from, Frame, Kind, Scene};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A closed set of names parsed by their serde spelling, or a `ValueError` listing them.
fn named<T: serde::de::DeserializeOwned>(what: &str, value: &str, choices: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(value.to_string()))
        .map_err(|_| bad(format!("{what} '{value}': expected one of {choices}")))
}

/// The house as a Python dict (its JSON spec, as house files hold it).
fn to_dict<'py>(py: Python<'py>, spec: &HouseSpec) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (to_json(spec),))
}

/// A house given as a dict (a spec) or a path to a house file.
pub fn house_arg(py: Python<'_>, house: &Bound<'_, PyAny>) -> PyResult<HouseSpec> {
    if house.is_instance_of::<PyDict>() {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (house,))?
            .extract()?;
        return parse_spec(&text, "house").map_err(py_spec);
    }
    let path: std::path::PathBuf = house
        .extract()
        .map_err(|_| bad("a house is a dict (a house spec) or the path of a house file"))?;
    load_spec(&path).map_err(py_spec)
}

fn py_spec(e: SpecError) -> PyErr {
    let missing =
        matches!(&e, SpecError::Io { error, .. } if error.kind() == std::io::ErrorKind::NotFound);
    to_py(e, missing)
}

/// Generates house `index` of the numbered set with base seed `seed` (what `promptnav
/// generate --seed SEED --rooms A..B --split SPLIT --layout LAYOUT` writes as that house).
/// Returns `(house, mjcf)`: the house spec as a dict and the MJCF text MuJoCo compiles.
#[pyfunction]
#[pyo3(signature = (seed, rooms=(1, 3), split="train", layout="procthor", index=0))]
pub fn generate<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = args::seed)] seed: u64,
    #[pyo3(from_py_with = args::rooms)] rooms: (u32, u32),
    split: &str,
    layout: &str,
    #[pyo3(from_py_with = args::index)] index: u32,
) -> PyResult<(Bound<'py, PyAny>, String)> {
    let config = HouseConfig {
        rooms_min: rooms.0,
        rooms_max: rooms.1,
        split: named::<Split>("split", split, "train, val, test")?,
        layout: named::<LayoutFamily>("layout", layout, "procthor, robothor-like")?,
        ..HouseConfig::default()
    };
    config.validate().map_err(lib_err)?;
    let (spec, xml) = py
        .detach(|| {
            let spec = generate_numbered(index, seed, &config, AssetLibrary::builtin())?;
            let xml = emit_mjcf(&spec, &Robot::builtin(), &EmitOptions::default());
            Ok::<_, promptnav::house::config::HouseError>((spec, xml))
        })
        .map_err(lib_err)?;
    Ok((to_dict(py, &spec)?, xml))
}

/// The MJCF text of `house` (a dict or a house file) with the built-in robot at its start
/// pose, at render quality `quality` (fast, default, pretty).
#[pyfunction]
#[pyo3(signature = (house, quality="fast"))]
pub fn emit(py: Python<'_>, house: &Bound<'_, PyAny>, quality: &str) -> PyResult<String> {
    let spec = house_arg(py, house)?;
    let quality = Quality::parse(quality).ok_or_else(|| {
        bad(format!(
            "quality '{quality}': expected fast, default or pretty"
        ))
    })?;
    let opts = EmitOptions {
        quality,
        ..EmitOptions::default()
    };
    Ok(emit_mjcf(&spec, &Robot::builtin(), &opts))
}

/// Renders one frame of `house` from `pose` (`[x, y, yaw_deg]` or `[x, y, yaw_deg,
/// pitch_deg]`; default the house's start pose) at `size` (`WxH`) as
/// `kind`: `rgb` → uint8 (H, W, 3); `depth` → float32 (H, W), metres; `seg` → `(labels,
/// legend)`, int32 (H, W) indices into `legend` (−1 for nothing), each entry a dict with
/// `id`, `category`, `rgb` (the colour `promptnav render` paints it) and `pixels`.
#[pyfunction]
#[pyo3(signature = (house, pose=None, size="224x224", kind="rgb"))]
pub fn render<'py>(
    py: Python<'py>,
    house: &Bound<'py, PyAny>,
    pose: Option<Vec<f64>>,
    size: &str,
    kind: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = house_arg(py, house)?;
    let (w, h) = parse_size(size).map_err(bad)?;
    let kind = Kind::parse(kind)
        .ok_or_else(|| bad(format!("kind '{kind}': expected rgb, depth or seg")))?;
    let pose = match pose {
        Some(v) => Some(pose_from(&v).map_err(bad)?),
        None => None,
    };
    let frame = py
        .detach(|| {
            // on a thread of its own, as an env's worker renders: the caller's thread keeps no
            // EGL state, which a process forked from it would inherit (docs/python.md#fork)
            std::thread::scope(|s| {
                s.spawn(|| {
                    let mut scene = Scene::from_spec(spec, &Robot::builtin())?;
                    scene.frame(pose, (w, h), kind)
                })
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
        })
        .map_err(lib_err)?;
    let (w, h) = (w as usize, h as usize);
    Ok(match frame {
        Frame::Rgb(px) => PyArray1::from_vec(py, px).reshape([h, w, 3])?.into_any(),
        Frame::Depth(d) => PyArray1::from_vec(py, d).reshape([h, w])?.into_any(),
        Frame::Seg { labels, legend } => {
            let entries = PyList::empty(py);
            for e in legend {
                let d = PyDict::new(py);
                d.set_item("id", e.id)?;
                d.set_item("category", e.category)?;
                d.set_item("rgb", e.rgb.map(u32::from).to_vec())?;
                d.set_item("pixels", e.pixels)?;
                entries.append(d)?;
            }
            let labels = PyArray1::from_vec(py, labels).reshape([h, w])?;
            (labels, entries).into_pyobject(py)?.into_any()
        }
    })
}
