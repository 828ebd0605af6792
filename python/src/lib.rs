//! `heliotwist._native`: the heliotwist library from Python. A thin adapter: every number comes
//! from the same crate the CLI links; reports cross as the CLI's own JSON (parsed by the Python
//! package, so `measure` gives `measure --json`'s keys and values to the last digit) and frames
//! and time series as NumPy arrays that take over the Rust buffers (no copy).
//!
//! Long calls release the GIL. Errors: a scenario key, value or argument the user can fix is a
//! `ValueError` naming it; an array of the wrong kind a `TypeError`; anything else a
//! `RuntimeError`.

use std::path::PathBuf;
use std::sync::OnceLock;

use heliotwist::analysis::loops::{export_continuous, ExportKind};
use heliotwist::experiment::frame::{render_scenario_frame_with, TwistSource};
use heliotwist::experiment::simulate::{simulate, SensorChoice};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::Measurer;
use heliotwist::render::encoding::from_8bit;
use heliotwist::render::filtered::PixelFilter;
use heliotwist::render::Frame;
use heliotwist::scenario::{keys, Scenario};
use heliotwist::sensing::SensorKind;
use heliotwist::sim::Record;
use heliotwist::validate::{ErrorKind, Named};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

/// The module's Rust allocations (python/Cargo.toml says why).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A library error as the Python exception its kind calls for.
fn raise(kind: ErrorKind, message: impl ToString) -> PyErr {
    match kind {
        ErrorKind::UserInput => PyValueError::new_err(message.to_string()),
        ErrorKind::Run => PyRuntimeError::new_err(message.to_string()),
    }
}

fn user(message: impl ToString) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The word of a `Named` choice, or a ValueError naming the argument and the words allowed.
fn word<T: Named>(argument: &str, value: &str) -> PyResult<T> {
    T::from_word(argument, value).map_err(user)
}

/// A scenario: the thesis's by default, or a TOML file's; its values by dotted key.
#[pyclass(name = "Scenario", module = "heliotwist._native", from_py_object)]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
    /// Its measurement pipeline, made at the first `measure` (the camera file read once) and
    /// dropped when a value changes.
    measurer: OnceLock<Measurer>,
}

impl From<Scenario> for PyScenario {
    fn from(inner: Scenario) -> Self {
        Self {
            inner,
            measurer: OnceLock::new(),
        }
    }
}

impl PyScenario {
    fn measurer(&self) -> PyResult<&Measurer> {
        if let Some(m) = self.measurer.get() {
            return Ok(m);
        }
        let m = self.inner.measurer().map_err(|e| raise(e.kind(), e))?;
        Ok(self.measurer.get_or_init(|| m))
    }
}

/// A TOML value as a Python object.
fn to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value as the TOML value for `key`, whose current value is `like` (an int given for a
/// float key is a float).
fn from_py(key: &str, v: &Bound<'_, PyAny>, like: &toml::Value) -> PyResult<toml::Value> {
    let wrong = |what: &str| {
        user(format!(
            "{key} = {}: {what} (the key holds {})",
            v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string()),
            like.type_str()
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| wrong("an integer too large"))?;
        return Ok(match like {
            toml::Value::Float(_) => toml::Value::Float(i as f64),
            _ => toml::Value::Integer(i),
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(items) = v.cast::<PyList>() {
        let element = match like {
            toml::Value::Array(a) => a.first().cloned(),
            _ => None,
        }
        .unwrap_or(toml::Value::Float(0.0));
        return items
            .iter()
            .map(|x| from_py(key, &x, &element))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // A NumPy scalar or anything else that converts to a float.
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(wrong("not a bool, int, float, str or list"))
}

impl PyScenario {
    fn tree(&self) -> PyResult<toml::Value> {
        toml::Value::try_from(&self.inner).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

/// The value at a dotted key of a TOML tree ([`keys::get`]), or a ValueError naming the key.
fn lookup<'a>(tree: &'a toml::Value, key: &str) -> PyResult<&'a toml::Value> {
    keys::get(tree, key).map_err(|e| user(e.to_string()))
}

#[pymethods]
impl PyScenario {
    /// The thesis's scenario (every key at its default).
    #[staticmethod]
    fn default() -> Self {
        Scenario::default().into()
    }

    /// Read, parse and validate a scenario file (TOML); paths inside it resolve against its folder.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Scenario::load(&path)
            .map(Self::from)
            .map_err(|e| raise(e.kind(), e))
    }

    /// Parse and validate a scenario from TOML text (missing keys keep their defaults).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Scenario::from_toml_str(text)
            .map(Self::from)
            .map_err(|e| raise(e.kind(), e))
    }

    /// The whole scenario as TOML text (every key), which `from_toml` and `--config` read back.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string_pretty(&self.inner).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Every dotted key, in the file's order.
    fn keys(&self) -> PyResult<Vec<String>> {
        fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
            if let toml::Value::Table(t) = v {
                for (k, x) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, x, out);
                }
            } else {
                out.push(prefix.to_string());
            }
        }
        let mut out = Vec::new();
        walk("", &self.tree()?, &mut out);
        Ok(out)
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, lookup(&self.tree()?, key)?)
    }

    /// Set a value by dotted key (`s["camera.roll_deg"] = 0.05`): checked as a scenario file's
    /// value is, with the same message.
    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut tree = self.tree()?;
        let like = lookup(&tree, key).map_or(toml::Value::Float(0.0), Clone::clone);
        let new = from_py(key, value, &like)?;
        keys::set(&mut tree, key, &new).map_err(|e| user(e.to_string()))?;
        let text = toml::to_string(&tree).map_err(|e| user(format!("{key}: {e}")))?;
        let mut parsed = Scenario::from_toml_str(&text).map_err(|e| raise(e.kind(), e))?;
        parsed.base_dir = self.inner.base_dir.clone();
        *self = parsed.into();
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(controller={:?}, station rung {}, {} s)",
            self.inner.controller.kind.word(),
            self.inner.sensing.station_rung,
            self.inner.simulation.duration_s
        )
    }
}

fn scenario_or_default(scenario: Option<&PyScenario>) -> Scenario {
    scenario.map_or_else(Scenario::default, |s| s.inner.clone())
}

/// Render one frame: (frame as a uint16 array, height x width, the truth as JSON text).
#[pyfunction]
#[pyo3(signature = (scenario, twist_deg, profile, seed, noise, rung_angles_rad, pixel_filter, supersample))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scenario: Option<PyScenario>,
    twist_deg: f64,
    profile: &str,
    seed: u64,
    noise: bool,
    rung_angles_rad: Option<Vec<f64>>,
    pixel_filter: Option<&str>,
    supersample: usize,
) -> PyResult<(Bound<'py, PyArray2<u16>>, String)> {
    let s = scenario_or_default(scenario.as_ref());
    let profile: TwistProfile = word("profile", profile)?;
    let filter = pixel_filter
        .map(|f| word::<PixelFilter>("pixel_filter", f).map(|f| (f, supersample)))
        .transpose()?;
    let source = match rung_angles_rad {
        Some(a) => TwistSource::RungAngles(a),
        None => TwistSource::Profile {
            profile,
            amplitude_deg: twist_deg,
        },
    };
    let rendered = py
        .detach(|| render_scenario_frame_with(&s, &source, seed, noise, "python", filter))
        .map_err(user)?;
    let (w, h) = rendered.frame.dimensions();
    let truth = serde_json::to_string(&rendered.truth)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let array = Array2::from_shape_vec((h as usize, w as usize), rendered.frame.into_raw())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((PyArray2::from_owned_array(py, array), truth))
}

/// The frame a 2-D C-contiguous uint16 or uint8 array holds (uint8 scaled to the sensor's range
/// as the CLI reads an 8-bit file).
fn frame_of(frame: &Bound<'_, PyAny>, max_dn: u16) -> PyResult<Frame> {
    let not_contiguous = || {
        PyTypeError::new_err(
            "frame must be C-contiguous (numpy.ascontiguousarray(frame) makes a copy that is)",
        )
    };
    if let Ok(a) = frame.extract::<PyReadonlyArray2<'_, u16>>() {
        let (h, w) = (a.shape()[0], a.shape()[1]);
        if !a.is_c_contiguous() {
            return Err(not_contiguous());
        }
        let data = a.as_slice().map_err(|_| not_contiguous())?.to_vec();
        return Frame::from_raw(w as u32, h as u32, data)
            .ok_or_else(|| PyTypeError::new_err("frame's buffer does not match its shape"));
    }
    if let Ok(a) = frame.extract::<PyReadonlyArray2<'_, u8>>() {
        let (h, w) = (a.shape()[0], a.shape()[1]);
        if !a.is_c_contiguous() {
            return Err(not_contiguous());
        }
        let data = a.as_slice().map_err(|_| not_contiguous())?.to_vec();
        let grey = image::GrayImage::from_raw(w as u32, h as u32, data)
            .ok_or_else(|| PyTypeError::new_err("frame's buffer does not match its shape"))?;
        return Ok(from_8bit(&grey, max_dn));
    }
    let described = frame
        .getattr("dtype")
        .and_then(|d| Ok((d.str()?.to_string(), frame.getattr("ndim")?.to_string())))
        .map_or_else(
            |_| {
                format!(
                    "a {}",
                    frame
                        .get_type()
                        .name()
                        .map_or("?".into(), |n| n.to_string())
                )
            },
            |(dtype, ndim)| format!("an array of dtype {dtype} with {ndim} dimensions"),
        );
    Err(PyTypeError::new_err(format!(
        "frame must be a 2-D numpy array of dtype uint16 or uint8 (height x width), got {described}"
    )))
}

/// Measure a frame: `measure --json`'s report as JSON text.
#[pyfunction]
#[pyo3(signature = (frame, scenario, all_stations, true_twist_rad))]
fn measure(
    py: Python<'_>,
    frame: &Bound<'_, PyAny>,
    scenario: Option<PyRef<'_, PyScenario>>,
    all_stations: bool,
    true_twist_rad: Option<f64>,
) -> PyResult<String> {
    static DEFAULT: OnceLock<PyScenario> = OnceLock::new();
    let s: &PyScenario = match &scenario {
        Some(s) => s,
        None => DEFAULT.get_or_init(PyScenario::default),
    };
    let measurer = s.measurer()?;
    let frame = frame_of(frame, measurer.max_dn)?;
    let stations = all_stations.then(|| s.inner.rung_stations());
    let report = py.detach(|| {
        measurer
            .report(&frame, true_twist_rad, stations.as_deref())
            .1
    });
    serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A record's time series as NumPy arrays (each Vec handed over, no copy).
fn series<'py>(py: Python<'py>, r: Record) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let columns = [
        ("t_s", r.t_s),
        ("theta_ref_rad", r.theta_ref_rad),
        ("theta_1_rad", r.theta_1_rad),
        ("theta_station_rad", r.theta_station_rad),
        ("theta_tip_rad", r.theta_tip_rad),
        ("differential_twist_true_rad", r.differential_twist_true_rad),
        (
            "differential_twist_measured_rad",
            r.differential_twist_measured_rad,
        ),
        ("current_a", r.current_a),
        ("voltage_v", r.voltage_v),
        ("power_w", r.power_w),
        ("friction_nm", r.friction_nm),
        ("root_torque_nm", r.root_torque_nm),
    ];
    for (name, v) in columns {
        d.set_item(name, PyArray1::from_vec(py, v))?;
    }
    Ok(d)
}

/// Run the scenario's maneuver and free decay: (`simulate --json`'s report as JSON text, the
/// maneuver's time series, the free decay's). `progress`, when given, is called with the
/// maneuver's fraction done (0 to 1) about every 1 %.
#[pyfunction]
#[pyo3(signature = (scenario, sensor, seed, drop_frames, duration_s, progress))]
fn simulate_run<'py>(
    py: Python<'py>,
    scenario: Option<PyScenario>,
    sensor: &str,
    seed: u64,
    drop_frames: f64,
    duration_s: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let mut s = scenario_or_default(scenario.as_ref());
    if let Some(d) = duration_s {
        s.simulation.duration_s = d;
        s.validate().map_err(|e| raise(e.kind(), e))?;
    }
    let kind: SensorKind = word("sensor", sensor)?;
    let choice = SensorChoice::new(kind, seed, drop_frames)
        .map_err(|e| user(e.to_string().replace("drop_probability", "drop_frames")))?;
    let run = py.detach(|| {
        let mut last = -1.0;
        let mut report = |f: f64| {
            if let Some(cb) = &progress {
                if f - last >= 0.01 || f >= 1.0 {
                    last = f;
                    Python::attach(|py| {
                        // A failing callback is the caller's: report it and go on.
                        if let Err(e) = cb.call1(py, (f,)) {
                            e.print(py);
                        }
                    });
                }
            }
        };
        simulate(&s, choice, None, &mut report)
    });
    let run = run.map_err(|e| raise(e.kind(), e))?;
    let report =
        serde_json::to_string(&run.report).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let records = run.records;
    Ok((
        report,
        series(py, records.maneuver)?,
        series(py, records.free_decay)?,
    ))
}

/// The state-space matrices (A, B, C, D) of `loop` ("plant", "inner", "outer") and the names of
/// the states, inputs and outputs.
#[pyfunction]
#[pyo3(signature = (scenario, loop_kind))]
#[allow(clippy::type_complexity)]
fn export_state_space_of<'py>(
    py: Python<'py>,
    scenario: Option<PyScenario>,
    loop_kind: &str,
) -> PyResult<(
    Vec<Bound<'py, PyArray2<f64>>>,
    (Vec<String>, Vec<String>, Vec<String>),
)> {
    let s = scenario_or_default(scenario.as_ref());
    let kind: ExportKind = word("loop", loop_kind)?;
    let e = export_continuous(&s.closed_loop(), kind).map_err(user)?;
    let matrix = |m: &Vec<Vec<f64>>| {
        let (r, c) = (m.len(), m.first().map_or(0, Vec::len));
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        Array2::from_shape_vec((r, c), flat)
            .map(|a| PyArray2::from_owned_array(py, a))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    };
    Ok((
        vec![matrix(&e.a)?, matrix(&e.b)?, matrix(&e.c)?, matrix(&e.d)?],
        (e.states, e.inputs, e.outputs),
    ))
}

/// The closed loop's eigenvalues as the project computes them (the ideal continuous loop; a
/// frame law's sampled loop as equivalent continuous eigenvalues): (real parts, imaginary parts).
#[pyfunction]
fn closed_loop_eigenvalues(scenario: Option<PyScenario>) -> (Vec<f64>, Vec<f64>) {
    let s = scenario_or_default(scenario.as_ref());
    let e = s.closed_loop().closed_loop_eigenvalues();
    (
        e.iter().map(|z| z.re).collect(),
        e.iter().map(|z| z.im).collect(),
    )
}

/// The words each choice takes: {"profile": [...], "sensor": [...], "pixel_filter": [...], "loop": [...]}.
#[pyfunction]
fn choices(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    fn words<T: Named>() -> Vec<&'static str> {
        T::NAMES.iter().map(|(w, _)| *w).collect()
    }
    let d = PyDict::new(py);
    d.set_item("profile", words::<TwistProfile>())?;
    d.set_item("sensor", words::<SensorKind>())?;
    d.set_item("pixel_filter", words::<PixelFilter>())?;
    d.set_item("loop", words::<ExportKind>())?;
    Ok(d)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(measure, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_run, m)?)?;
    m.add_function(wrap_pyfunction!(export_state_space_of, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop_eigenvalues, m)?)?;
    m.add_function(wrap_pyfunction!(choices, m)?)?;
    Ok(())
}
