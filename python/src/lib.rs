//! `sphygmo._native`: the Python binding of the `sphygmo` crate (PyO3 + numpy), built by maturin.
//!
//! A thin edge, as in polars and pydantic-core: the crate stays pure Rust; this module converts types (numpy arrays
//! in and out, JSON text for structured results, which `sphygmo/*.py` turns into dicts), raises the exceptions of
//! `sphygmo.errors` from the crate's typed errors (each with the error's own message), checks what would make the
//! crate panic before calling it, and releases the GIL around every simulation and library run. Units are those of
//! the crate's edges: clinical (mmHg, ml, ml/s, L/min, bpm, PRU), time in s, lengths in cm.
//!
//! Every call into the `sphygmo` and `sphygmo-store` crates goes through the plain-Rust functions of [`bind`]
//! (networks, runs, analysis) and [`library`] (plan, folder, runs, estimate), so that a change of the crates' API is
//! a small edit there.

mod bind;
mod library;

use bind::Fail;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// A validated arterial network with its derived quantities (immutable).
#[pyclass(name = "Network", module = "sphygmo._native", frozen)]
struct PyNetwork {
    inner: Arc<sphygmo::network::Network>,
}

#[pymethods]
impl PyNetwork {
    /// The embedded 28-segment standard case of the thesis.
    #[staticmethod]
    fn standard() -> PyNetwork {
        PyNetwork { inner: Arc::new(bind::standard()) }
    }

    /// A network from a description in TOML (the format of `sphygmo network export`).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<PyNetwork> {
        Ok(PyNetwork { inner: Arc::new(bind::from_toml(text)?) })
    }

    /// A network from a description in TOML given as bytes (a file's contents; invalid UTF-8 is named by line).
    #[staticmethod]
    fn from_toml_bytes(bytes: &[u8]) -> PyResult<PyNetwork> {
        Ok(PyNetwork { inner: Arc::new(bind::from_toml_bytes(bytes)?) })
    }

    /// A network from its description as JSON (what `to_json` writes; used to ship a network to Dask workers).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyNetwork> {
        Ok(PyNetwork { inner: Arc::new(bind::from_json(text)?) })
    }

    /// A network converted from an openBF configuration (YAML, SI units) and its inlet file.
    #[staticmethod]
    #[pyo3(signature = (path, inlet=None))]
    fn from_openbf(path: PathBuf, inlet: Option<PathBuf>) -> PyResult<PyNetwork> {
        Ok(PyNetwork { inner: Arc::new(bind::from_openbf(&path, inlet.as_deref())?) })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.description().name.clone()
    }

    #[getter]
    fn sites(&self) -> Vec<String> {
        self.inner.description().sites.iter().map(|s| s.name.clone()).collect()
    }

    /// The content hash the library header records (`fnv1a64:…`).
    #[getter]
    fn content_hash(&self) -> String {
        sphygmo::estimate::library::network_hash(&self.inner)
    }

    /// The network's total peripheral resistance (PRU).
    #[getter]
    fn peripheral_resistance_pru(&self) -> f64 {
        sphygmo::units::cgs_to_pru(self.inner.peripheral_resistance_cgs())
    }

    #[getter]
    fn nodes(&self) -> usize {
        self.inner.node_count()
    }

    fn to_toml(&self) -> PyResult<String> {
        Ok(bind::to_toml(&self.inner)?)
    }

    fn to_json(&self) -> String {
        bind::to_json(&self.inner)
    }

    /// The settable parameters: (name, unit, nominal value for this network, min, max, meaning).
    fn parameter_table(&self) -> Vec<(String, String, f64, f64, f64, String)> {
        bind::parameter_table(&self.inner)
    }

    /// Run to the periodic steady state; returns (summary JSON, waveforms dict of numpy arrays).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (parameters, *, friction=None, wall=None, beats=40, tolerance=0.005, cfl=0.9, reduced=false,
                        probes=Vec::new(), allow_unconverged=false))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        parameters: Vec<(String, f64)>,
        friction: Option<String>,
        wall: Option<String>,
        beats: usize,
        tolerance: f64,
        cfl: f64,
        reduced: bool,
        probes: Vec<(u32, f64)>,
        allow_unconverged: bool,
    ) -> PyResult<(String, Bound<'py, PyDict>)> {
        let request = bind::SimulationRequest {
            parameters,
            friction,
            wall,
            beats,
            tolerance,
            cfl,
            reduced,
            probes,
            allow_unconverged,
        };
        let net = self.inner.clone();
        let prepared = bind::prepare_simulation(&net, &request)?;
        let run = py.detach(move || bind::run_simulation(prepared))?;
        let waves = PyDict::new(py);
        let rec = run.recording;
        waves.set_item("period_s", rec.period_s)?;
        waves.set_item("time_s", rec.time_s.into_pyarray(py))?;
        let traces: Vec<Trace<'py>> = rec
            .traces
            .into_iter()
            .map(|t| {
                (
                    t.name,
                    t.pressure_mmhg.into_pyarray(py),
                    t.velocity_cm_s.into_pyarray(py),
                    t.flow_ml_s.into_pyarray(py),
                )
            })
            .collect();
        waves.set_item("traces", traces)?;
        waves.set_item("lv_pressure_mmhg", rec.lv_pressure_mmhg.into_pyarray(py))?;
        waves.set_item("lv_volume_ml", rec.lv_volume_ml.into_pyarray(py))?;
        waves.set_item("aortic_valve_flow_ml_s", rec.aortic_valve_flow_ml_s.into_pyarray(py))?;
        waves.set_item("venous_pressure_mmhg", rec.venous_pressure_mmhg.into_pyarray(py))?;
        Ok((run.summary_json, waves))
    }

    fn __repr__(&self) -> String {
        format!(
            "Network({:?}: {} segments, {} nodes, sites {:?})",
            self.inner.description().name,
            self.inner.segments().len(),
            self.inner.node_count(),
            self.sites()
        )
    }
}

/// One site's waveforms for Python: (name, pressure mmHg, velocity cm/s, flow ml/s).
type Trace<'py> = (String, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn slice(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().to_vec()
}

/// Checked sampling of a time column (s): returns (dt, t0).
#[pyfunction]
fn sampling(time_s: PyReadonlyArray1<'_, f64>) -> PyResult<(f64, f64)> {
    Ok(bind::sampling(&slice(&time_s))?)
}

/// Pulse features (Figure 4.1) of every beat and their mean, as JSON.
#[pyfunction]
#[pyo3(signature = (pressure, dt, check_mmhg=true))]
fn features(pressure: PyReadonlyArray1<'_, f64>, dt: f64, check_mmhg: bool) -> PyResult<String> {
    Ok(bind::features(&slice(&pressure), dt, check_mmhg)?)
}

/// Input impedance per harmonic over the record's whole beats, as JSON.
#[pyfunction]
#[pyo3(signature = (pressure, flow, dt, harmonics=15))]
fn impedance(
    pressure: PyReadonlyArray1<'_, f64>,
    flow: PyReadonlyArray1<'_, f64>,
    dt: f64,
    harmonics: usize,
) -> PyResult<String> {
    Ok(bind::impedance(&slice(&pressure), &slice(&flow), dt, harmonics)?)
}

/// Forward and backward waves (Li): (JSON of Z0 and the reflection, P+, P-, Q+, Q-).
#[pyfunction]
#[pyo3(signature = (pressure, flow, dt, z0=None, upstroke_fraction=0.5))]
#[allow(clippy::type_complexity)]
fn separate<'py>(
    py: Python<'py>,
    pressure: PyReadonlyArray1<'_, f64>,
    flow: PyReadonlyArray1<'_, f64>,
    dt: f64,
    z0: Option<f64>,
    upstroke_fraction: f64,
) -> PyResult<(
    String,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let (json, s) = bind::separate(&slice(&pressure), &slice(&flow), dt, z0, upstroke_fraction)?;
    Ok((
        json,
        s.p_forward.into_pyarray(py),
        s.p_backward.into_pyarray(py),
        s.q_forward.into_pyarray(py),
        s.q_backward.into_pyarray(py),
    ))
}

/// Foot-to-foot pulse wave velocity, as JSON.
#[pyfunction]
fn pwv(
    proximal: PyReadonlyArray1<'_, f64>,
    distal: PyReadonlyArray1<'_, f64>,
    dt: f64,
    distance_cm: f64,
) -> PyResult<String> {
    Ok(bind::pwv(&slice(&proximal), &slice(&distal), dt, distance_cm)?)
}

/// The settable parameters, the 27 of Table 4.1: (number, name, unit, min, max, meaning).
#[pyfunction]
fn parameter_limits() -> Vec<(u8, String, String, f64, f64, String)> {
    sphygmo::solver::PARAMETERS
        .iter()
        .map(|p| (p.number, p.name.to_string(), p.unit.to_string(), p.min, p.max, p.meaning.to_string()))
        .collect()
}

/// A site or probe name as the prefix of its waveform columns (as in `waveforms.csv`).
#[pyfunction]
fn column_prefix(name: &str) -> String {
    sphygmo::network::column_prefix(name)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyNetwork>()?;
    m.add_function(wrap_pyfunction!(sampling, m)?)?;
    m.add_function(wrap_pyfunction!(features, m)?)?;
    m.add_function(wrap_pyfunction!(impedance, m)?)?;
    m.add_function(wrap_pyfunction!(separate, m)?)?;
    m.add_function(wrap_pyfunction!(pwv, m)?)?;
    m.add_function(wrap_pyfunction!(parameter_limits, m)?)?;
    m.add_function(wrap_pyfunction!(column_prefix, m)?)?;
    library::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DYN_CM2_PER_MMHG", sphygmo::units::DYN_CM2_PER_MMHG)?;
    Ok(())
}

impl From<Fail> for PyErr {
    /// The exception class of `sphygmo.errors` named by the failure's kind, carrying the crate's message.
    fn from(f: Fail) -> PyErr {
        Python::attach(|py| {
            let class = py.import("sphygmo.errors").and_then(|m| m.getattr(f.kind.class_name()));
            match class.and_then(|c| c.call1((f.message.clone(),))) {
                Ok(instance) => PyErr::from_value(instance),
                Err(e) => e,
            }
        })
    }
}
