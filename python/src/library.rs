//! Libraries of runs (Section 4.4) and estimation (Section 4.5.3) from Python: the plan (screening and header), the
//! library folder (begin, write each run as it comes, finish), one run at one point (what a Dask worker calls), the
//! native multi-threaded build, opening a library, and the estimate from a measured pulse.
//!
//! The folder is `sphygmo_store`'s, the same code the CLI's `library build/merge/show` run (the lock, atomic
//! writes, resume, shards, merge, `library.parquet`), so a library built from Python is read, shown, resumed,
//! merged and estimated from by `sphygmo`, and back. Everything above the Python section is Rust values in and out
//! (JSON text for headers, points and runs); the wrappers at the bottom release the GIL around every run.

use crate::bind::{because, fail, map_err, Fail, Kind};
use crate::PyNetwork;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use serde_json::json;
use sphygmo::analysis::record::{check_pressure_mmhg, coarse_sampling};
use sphygmo::estimate::check::{check_estimate, CheckedEstimate};
use sphygmo::estimate::inversion::{EstimationError, Feature, InversionOptions, Scaling, THESIS_FEATURES};
use sphygmo::estimate::library::{plan, Library, LibraryHeader, LibraryPhysics, LibraryPoint, LibraryRun, Shard};
use sphygmo::estimate::pulse::{estimate_from_pulse, PosteriorRequest, PulseRequest, PulseWarning, WarningSubject};
use sphygmo::estimate::shepard::ShepardOptions;
use sphygmo::estimate::{Axis, ParameterSpace, ScreeningCriteria, SpacePreset};
use sphygmo::network::Network;
use sphygmo::solver::SolverOptions;
use sphygmo_store::{LibraryDir, LockedDir, StoreError, TableStatus};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

// ---------------------------------------------------------------------------------------------------------------
// Plan

/// What `Library.build` asks for (the CLI's `library build` options).
pub struct PlanRequest {
    /// The preset the space and screening start from ([`SpacePreset`]: "physiological" or "thesis").
    pub space: String,
    pub grid: usize,
    /// None: the preset's.
    pub map_range: Option<(f64, f64)>,
    pub co_range: Option<(f64, f64)>,
    /// (axis column name as `sphygmo space --axis` takes it, min, max).
    pub axes: Vec<(String, f64, f64)>,
    pub friction: Option<String>,
    pub wall: Option<String>,
    pub tolerance: f64,
    pub beats: usize,
    pub cfl: f64,
    pub threads: usize,
}

fn pair(what: &str, (a, b): (f64, f64)) -> Result<(f64, f64), Fail> {
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(fail(Kind::Config, format!("{what} ({a}, {b}): needs finite MIN < MAX")));
    }
    Ok((a, b))
}

/// Screen the space in the reduced lumped model and make the header ([`plan`], as `sphygmo library build` does
/// before it runs anything), on `threads` threads.
pub fn plan_header(net: &Network, r: &PlanRequest) -> Result<LibraryHeader, Fail> {
    if r.threads == 0 || r.threads > 256 {
        return Err(fail(Kind::Config, format!("threads must lie in 1..=256, got {}", r.threads)));
    }
    if !(r.cfl > 0.0 && r.cfl <= 1.0) {
        return Err(fail(Kind::Config, format!("cfl must lie in (0, 1], got {}", r.cfl)));
    }
    if !(r.tolerance > 0.0 && r.tolerance < 1.0) {
        return Err(fail(Kind::Config, format!("tolerance must lie in (0, 1), got {}", r.tolerance)));
    }
    if r.beats < 2 || r.beats > 10_000 {
        return Err(fail(Kind::Config, format!("beats must lie in 2..=10000, got {}", r.beats)));
    }
    if net.description().heart.is_none() {
        return Err(fail(Kind::Config, "a library needs a network driven by a [heart] (the reduced model)"));
    }
    let preset = SpacePreset::parse(&r.space).map_err(map_err!(Kind::Config, "space"))?;
    let start = preset.space();
    let mut ranges: [(f64, f64); 6] = std::array::from_fn(|k| start.range(Axis::ALL[k]));
    for (name, lo, hi) in &r.axes {
        // The names and units of `sphygmo space --axis` (Axis::parse_user_value): clinical, or the old
        // elv_max_dyn_cm5 in dyn/cm⁵.
        let (lo, hi) = pair(&format!("axes[{name}]"), (*lo, *hi))?;
        let (axis, lo) = Axis::parse_user_value(name, lo).map_err(map_err!(Kind::Config, "axes"))?;
        let (_, hi) = Axis::parse_user_value(name, hi).map_err(map_err!(Kind::Config, "axes"))?;
        ranges[axis.index()] = (lo, hi);
    }
    let space = ParameterSpace::new(ranges).map_err(map_err!(Kind::Config, "axes"))?;
    let grid = space.grid(r.grid).map_err(map_err!(Kind::Config, "grid"))?;
    let given = preset.criteria();
    let map_range = r.map_range.map(|p| pair("map_range", p)).transpose()?.unwrap_or(given.map_mmhg);
    let co_range = r.co_range.map(|p| pair("co_range", p)).transpose()?.unwrap_or(given.co_ml_s);
    let criteria = ScreeningCriteria::new(map_range, co_range).map_err(map_err!(Kind::Config, ""))?;
    let mut options =
        SolverOptions { cfl: r.cfl, steady_tolerance: r.tolerance, max_beats: r.beats, ..Default::default() };
    options.apply_description(net);
    if let Some(f) = crate::bind::friction(r.friction.as_deref())? {
        options.friction = f;
    }
    if let Some(w) = crate::bind::wall(r.wall.as_deref())? {
        options.wall = w;
    }
    let physics = LibraryPhysics::from_options(&options).map_err(map_err!(Kind::Library, ""))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(r.threads)
        .build()
        .map_err(map_err!(Kind::Library, "cannot start the screening's threads"))?;
    pool.install(|| plan(net, physics, &grid, criteria)).map_err(map_err!(Kind::Library, "the screening cannot run"))
}

// ---------------------------------------------------------------------------------------------------------------
// The folder (sphygmo_store)

/// A store error with its causes, as the CLI prints them: "a: b: c".
fn store_fail(e: StoreError) -> Fail {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    fail(Kind::Library, message)
}

pub fn shard(text: Option<&str>) -> Result<Option<Shard>, Fail> {
    text.map(|t| t.parse::<Shard>().map_err(map_err!(Kind::Config, ""))).transpose()
}

/// Run one point of a library (the reduced distributed model), as every build does. `network` must be the
/// header's (by content), the point one of the header's.
pub fn run_one(network: &Network, header: &LibraryHeader, point: LibraryPoint) -> Result<LibraryRun, Fail> {
    header.check_network(network).map_err(map_err!(Kind::Library, ""))?;
    if !header.points.contains(&point) {
        return Err(fail(Kind::Library, format!("grid point {} is not one of the library's points", point.index)));
    }
    Ok(header.run(network, point))
}

/// The native build: `threads` runs at a time, each written as it finishes.
pub fn build_native(network: &Network, dir: &LibraryDir, todo: &[LibraryPoint], threads: usize) -> Result<usize, Fail> {
    if threads == 0 || threads > 256 {
        return Err(fail(Kind::Config, format!("threads must lie in 1..=256, got {threads}")));
    }
    let next = AtomicUsize::new(0);
    let error: Mutex<Option<Fail>> = Mutex::new(None);
    let ran = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                if error.lock().expect("not poisoned").is_some() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&p) = todo.get(i) else { break };
                let written = run_one(network, dir.header(), p).and_then(|run| dir.write_run(&run).map_err(store_fail));
                if let Err(e) = written {
                    *error.lock().expect("not poisoned") = Some(e);
                    break;
                }
                ran.fetch_add(1, Ordering::SeqCst);
            });
        }
    });
    match error.into_inner().expect("not poisoned") {
        Some(e) => {
            Err(Fail { message: format!("the library build stopped (finished runs are kept): {}", e.message), ..e })
        }
        None => Ok(ran.into_inner()),
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Estimation

/// The check as `sphygmo estimate --json` has it.
fn check_json(c: &CheckedEstimate) -> serde_json::Value {
    json!({
        "features": c.features.iter().map(|f| json!({
            "name": f.feature.name(), "measured": f.measured, "resimulated": f.resimulated, "relative": f.relative
        })).collect::<Vec<_>>(),
        "rms": c.rms,
        "surrogate_rms": c.surrogate_rms,
        "converged": c.converged,
    })
}

/// What `sphygmo.estimate` asks for (the CLI's `estimate` options).
pub struct EstimateRequest {
    pub site: String,
    pub fixed: Vec<(String, f64)>,
    pub features: Option<Vec<String>>,
    pub starts: usize,
    pub wave_speed_cm_s: Option<f64>,
    pub height_cm: Option<f64>,
    /// Estimate the heart rate rather than fix it at the measured period's (`--free-hr`).
    pub free_hr: bool,
    /// Re-run the model at the estimate and compare (`sphygmo::estimate::check`; the CLI's default, `--no-check`).
    pub check: bool,
    /// Sample the posterior (90 % intervals, verdicts; the CLI's default, `--no-intervals`), with the library's
    /// calibrated discrepancy ([`sphygmo_store::discrepancy_for`]) given here.
    pub intervals: bool,
    pub discrepancy: Option<Vec<f64>>,
}

/// The features a request names (the thesis's six by default), each known and given once.
fn feature_list(names: &Option<Vec<String>>) -> Result<Vec<Feature>, Fail> {
    let Some(names) = names else {
        return Ok(THESIS_FEATURES.to_vec());
    };
    let mut out = Vec::new();
    for f in names {
        let feature = Feature::parse(f).ok_or_else(|| {
            let known: Vec<&str> = Feature::ALL.iter().map(|f| f.name()).collect();
            fail(Kind::Config, format!("features: unknown feature `{f}`; known: {}", known.join(", ")))
        })?;
        if out.contains(&feature) {
            return Err(fail(Kind::Config, format!("features: `{f}` is given twice")));
        }
        out.push(feature);
    }
    Ok(out)
}

/// As `sphygmo estimate --json` on a pulse given as samples (mmHg every `dt` s): the library's
/// [`estimate_from_pulse`], with the CLI's option checks and JSON.
pub fn estimate(
    library: &Library,
    net: &Network,
    pressure: &[f64],
    dt: f64,
    r: &EstimateRequest,
) -> Result<String, Fail> {
    library.header.check_network(net).map_err(map_err!(Kind::Library, "pass the library's own network"))?;
    let features = feature_list(&r.features)?;
    if r.starts == 0 || r.starts > 100 {
        return Err(fail(Kind::Config, format!("starts must lie in 1..=100, got {}", r.starts)));
    }
    let mut fixed: [Option<f64>; 6] = [None; 6];
    for (name, value) in &r.fixed {
        let (axis, value) = Axis::parse_user_value(name, *value).map_err(map_err!(Kind::Parameter, "fix"))?;
        if fixed[axis.index()].is_some() {
            return Err(fail(Kind::Parameter, format!("fix: `{name}` is fixed twice")));
        }
        fixed[axis.index()] = Some(value);
    }
    let scaling = match (r.wave_speed_cm_s, r.height_cm) {
        (None, None) => None,
        (Some(c), Some(l)) => {
            let rho = net.description().blood.density_g_cm3;
            Some((Scaling::new(c, l, rho).map_err(map_err!(Kind::Config, ""))?, Scaling::model(rho)))
        }
        _ => return Err(fail(Kind::Config, "wave_speed_cm_s and height_cm go together (the scales c0 and L)")),
    };
    if !(dt.is_finite() && dt > 0.0 && dt <= sphygmo::analysis::record::MAX_STEP_S) {
        return Err(fail(Kind::Analysis, format!("estimate: dt = {dt} s must be a sampling interval in (0, 0.05] s")));
    }
    if pressure.len() < 16 {
        return Err(fail(
            Kind::Analysis,
            format!("estimate: the pulse has {} samples, need at least 16", pressure.len()),
        ));
    }
    check_pressure_mmhg("pressure", pressure).map_err(map_err!(Kind::Analysis, "estimate"))?;
    let request = PulseRequest {
        site: r.site.clone(),
        features: features.clone(),
        fixed,
        scaling,
        shepard: ShepardOptions { nq: None, nw: None },
        inversion: InversionOptions { starts: r.starts, ..InversionOptions::default() },
        posterior: r.intervals.then(|| PosteriorRequest { discrepancy: r.discrepancy.clone(), ..Default::default() }),
        hr_from_period: !r.free_hr,
    };
    let result = estimate_from_pulse(library, pressure, dt, &request).map_err(|e| match e {
        EstimationError::Pulse(_) => because(Kind::Analysis, "estimate: cannot read the pulse features")(&e),
        e => because(Kind::Estimation, "")(&e),
    })?;
    // In the CLI's order: the library's warnings, the sampling's, then the pulse's and the fit's.
    let (library_warnings, others): (Vec<&PulseWarning>, Vec<&PulseWarning>) =
        result.warnings.iter().partition(|w| w.subject == WarningSubject::Library);
    let mut warnings: Vec<serde_json::Value> =
        library_warnings.iter().map(|w| json!({"kind": w.kind, "message": w.message})).collect();
    // The estimate's own low_sampling_rate (the upstroke's samples) says more than the record's coarse_sampling.
    let low = result.warnings.iter().any(|w| w.kind == "low_sampling_rate");
    if let Some(note) = coarse_sampling(dt).filter(|_| !low) {
        warnings.push(json!({"kind": "coarse_sampling", "message": note}));
    }
    warnings.extend(others.iter().map(|w| json!({"kind": w.kind, "message": w.message})));
    let check = if r.check {
        let checked = check_estimate(net, library, &request, &result)
            .map_err(|e| because(Kind::Estimation, "estimate: the check (the model re-run at the estimate)")(&e))?;
        if let Some(w) = checked.warning() {
            warnings.push(json!({"kind": w.kind, "message": w.message}));
        }
        Some(checked)
    } else {
        None
    };
    let (estimate, measured) = (&result.estimate, &result.measured);
    let params = result.parameters_json();
    let feats: Vec<serde_json::Value> = features
        .iter()
        .zip(measured)
        .zip(&estimate.predicted)
        .map(|((f, m), p)| json!({"site": r.site, "feature": f.name(), "measured": m, "surrogate": p}))
        .collect();
    Ok(json!({
        "site": r.site,
        "beats": result.pulse.beats.len(),
        "parameters": params,
        "features": feats,
        "misfit": estimate.misfit,
        "evaluations": estimate.evaluations,
        "model_scale": request.scaling.is_some(),
        "library_runs": result.library_runs,
        "hr_from_period": result.hr_from_period,
        "check": check.as_ref().map(check_json),
        "posterior": result.posterior_json(&features.iter().map(|f| format!("{} {f}", r.site)).collect::<Vec<_>>()),
        "warnings": warnings,
    })
    .to_string())
}

// ---------------------------------------------------------------------------------------------------------------
// Python

fn header_from(text: &str) -> Result<LibraryHeader, Fail> {
    let h: LibraryHeader = serde_json::from_str(text).map_err(map_err!(Kind::Library, "not a library header"))?;
    h.check_format().map_err(map_err!(Kind::Library, ""))?;
    Ok(h)
}

fn taken<T>(slot: &Mutex<Option<T>>, what: &str) -> Result<T, Fail> {
    slot.lock()
        .expect("not poisoned")
        .take()
        .ok_or_else(|| fail(Kind::Library, format!("this {what} is finished (or in use): open the folder again")))
}

/// Screen the space and make the header of a library (JSON), without running anything.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (network, *, space=None, grid=4, map_range=None, co_range=None, axes=Vec::new(),
                    friction=None, wall=None, tolerance=0.001, beats=40, cfl=0.9, threads=1))]
fn library_plan(
    py: Python<'_>,
    network: &PyNetwork,
    space: Option<String>,
    grid: usize,
    map_range: Option<(f64, f64)>,
    co_range: Option<(f64, f64)>,
    axes: Vec<(String, f64, f64)>,
    friction: Option<String>,
    wall: Option<String>,
    tolerance: f64,
    beats: usize,
    cfl: f64,
    threads: usize,
) -> PyResult<String> {
    let space = space.unwrap_or_else(|| SpacePreset::default().name().to_string());
    let r = PlanRequest { space, grid, map_range, co_range, axes, friction, wall, tolerance, beats, cfl, threads };
    let net = network.inner.clone();
    let header = py.detach(move || plan_header(&net, &r))?;
    Ok(serde_json::to_string(&header).expect("a header serializes"))
}

/// A library folder locked for a build, its header not yet written or checked.
#[pyclass(name = "LockedFolder", module = "sphygmo._native", frozen)]
struct PyLocked {
    locked: Mutex<Option<LockedDir>>,
}

#[pymethods]
impl PyLocked {
    /// Write the header (or check it against the folder's: a resume) for shard `K/N` or the whole library:
    /// (the open folder, the points still to run as JSON, warnings).
    #[pyo3(signature = (header_json, shard=None))]
    fn begin(&self, header_json: &str, shard: Option<String>) -> PyResult<(PyFolder, String, Vec<String>)> {
        let header = header_from(header_json)?;
        let shard = crate::library::shard(shard.as_deref())?;
        let locked = taken(&self.locked, "lock")?;
        let (dir, todo, warnings) = locked.begin(&header, shard).map_err(store_fail)?;
        let todo = serde_json::to_string(&todo).expect("points serialize");
        Ok((PyFolder { dir: Mutex::new(Some(dir)) }, todo, warnings))
    }

    /// Release the lock without building.
    fn release(&self) {
        self.locked.lock().expect("not poisoned").take();
    }
}

/// A library folder open for a build (holding its lock until `finish`).
#[pyclass(name = "LibraryFolder", module = "sphygmo._native", frozen)]
struct PyFolder {
    dir: Mutex<Option<LibraryDir>>,
}

#[pymethods]
impl PyFolder {
    /// The folder's header (JSON, with its shard if any): what workers run points of.
    fn header_json(&self) -> PyResult<String> {
        let guard = self.dir.lock().expect("not poisoned");
        let dir = guard.as_ref().ok_or_else(|| fail(Kind::Library, "this build is finished"))?;
        Ok(serde_json::to_string(dir.header()).expect("a header serializes"))
    }

    /// Write one run (JSON, as `library_run_point` returns it) into the folder.
    fn write_run(&self, run_json: &str) -> PyResult<()> {
        let run: LibraryRun = serde_json::from_str(run_json).map_err(map_err!(Kind::Library, "not a library run"))?;
        let guard = self.dir.lock().expect("not poisoned");
        let dir = guard.as_ref().ok_or_else(|| fail(Kind::Library, "this build is finished"))?;
        Ok(dir.write_run(&run).map_err(store_fail)?)
    }

    /// Run `points` (JSON list) here, `threads` at a time, writing each as it finishes; returns how many ran.
    fn build_native(&self, py: Python<'_>, network: &PyNetwork, points_json: &str, threads: usize) -> PyResult<usize> {
        let todo: Vec<LibraryPoint> =
            serde_json::from_str(points_json).map_err(map_err!(Kind::Library, "not a list of library points"))?;
        let net = network.inner.clone();
        let dir = taken(&self.dir, "build")?;
        let (dir, ran) = py.detach(move || {
            let ran = build_native(&net, &dir, &todo, threads);
            (dir, ran)
        });
        *self.dir.lock().expect("not poisoned") = Some(dir);
        Ok(ran?)
    }

    /// Release the lock without finishing (a build that stopped: its finished runs are kept).
    fn abandon(&self) {
        self.dir.lock().expect("not poisoned").take();
    }

    /// Read the folder back, write `library.parquet`, release the lock.
    fn finish(&self, py: Python<'_>) -> PyResult<()> {
        let dir = taken(&self.dir, "build")?;
        py.detach(move || dir.finish().map(|_| ()).map_err(store_fail))?;
        Ok(())
    }
}

/// Lock a library folder for a build (created if missing): (the lock, warnings).
#[pyfunction]
fn library_lock(dir: PathBuf) -> PyResult<(PyLocked, Vec<String>)> {
    let (locked, warnings) = LibraryDir::lock(&dir).map_err(store_fail)?;
    Ok((PyLocked { locked: Mutex::new(Some(locked)) }, warnings))
}

/// Run one point of a library: (network JSON, header JSON, point JSON) → run JSON. What a Dask worker calls.
#[pyfunction]
fn library_run_point(py: Python<'_>, network_json: &str, header_json: &str, point_json: &str) -> PyResult<String> {
    let net = crate::bind::from_json(network_json)?;
    let header = header_from(header_json)?;
    let point: LibraryPoint =
        serde_json::from_str(point_json).map_err(map_err!(Kind::Library, "not a library point"))?;
    let run = py.detach(move || run_one(&net, &header, point))?;
    Ok(serde_json::to_string(&run).expect("a run serializes"))
}

/// Read a library folder: (header JSON, runs JSON, completeness JSON, warnings).
#[pyfunction]
fn library_open(dir: PathBuf) -> PyResult<(String, String, String, Vec<String>)> {
    let (library, warnings) = sphygmo_store::open(&dir).map_err(store_fail)?;
    Ok((
        serde_json::to_string(&library.header).expect("a header serializes"),
        serde_json::to_string(&library.runs).expect("runs serialize"),
        serde_json::to_string(&library.completeness()).expect("serializes"),
        warnings,
    ))
}

/// Merge library folders (shards) into a new whole library at `out`: warnings.
#[pyfunction]
fn library_merge(py: Python<'_>, out: PathBuf, shards: Vec<PathBuf>) -> PyResult<Vec<String>> {
    let warnings = py.detach(move || sphygmo_store::merge_with_warnings(&out, &shards).map_err(store_fail))?.1;
    Ok(warnings)
}

/// Whether `library.parquet` is current: "absent", "current", "stale" or "unreadable: why".
#[pyfunction]
fn library_table_status(dir: PathBuf) -> PyResult<String> {
    Ok(match sphygmo_store::table_status(&dir).map_err(store_fail)? {
        TableStatus::Absent => "absent".into(),
        TableStatus::Current => "current".into(),
        TableStatus::Stale => "stale".into(),
        TableStatus::Unreadable(why) => format!("unreadable: {why}"),
        other => format!("{other:?}"),
    })
}

/// Estimate the six parameters of a pulse from a library folder (JSON as `sphygmo estimate --json`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (dir, network, pressure, dt, *, site="radial".to_string(), fixed=Vec::new(), features=None,
                    starts=6, wave_speed_cm_s=None, height_cm=None, free_hr=false, check=true, intervals=true))]
fn estimate_from(
    py: Python<'_>,
    dir: PathBuf,
    network: &PyNetwork,
    pressure: PyReadonlyArray1<'_, f64>,
    dt: f64,
    site: String,
    fixed: Vec<(String, f64)>,
    features: Option<Vec<String>>,
    starts: usize,
    wave_speed_cm_s: Option<f64>,
    height_cm: Option<f64>,
    free_hr: bool,
    check: bool,
    intervals: bool,
) -> PyResult<String> {
    let p = pressure.as_array().to_vec();
    if let Some((i, v)) = p.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(fail(Kind::Analysis, format!("estimate: pressure sample {i} is not a finite number ({v})")).into());
    }
    let mut r = EstimateRequest {
        site,
        fixed,
        features,
        starts,
        wave_speed_cm_s,
        height_cm,
        free_hr,
        check,
        intervals,
        discrepancy: None,
    };
    let net = network.inner.clone();
    let out = py.detach(move || {
        let (library, _) = sphygmo_store::open(&dir).map_err(store_fail)?;
        if r.intervals {
            let features = feature_list(&r.features)?;
            let (sigma, _) =
                sphygmo_store::discrepancy_for(&dir, &library, &[(&r.site, &features)]).map_err(store_fail)?;
            r.discrepancy = sigma;
        }
        estimate(&library, &net, &p, dt, &r)
    })?;
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLocked>()?;
    m.add_class::<PyFolder>()?;
    m.add_function(wrap_pyfunction!(library_plan, m)?)?;
    m.add_function(wrap_pyfunction!(library_lock, m)?)?;
    m.add_function(wrap_pyfunction!(library_run_point, m)?)?;
    m.add_function(wrap_pyfunction!(library_open, m)?)?;
    m.add_function(wrap_pyfunction!(library_merge, m)?)?;
    m.add_function(wrap_pyfunction!(library_table_status, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_from, m)?)?;
    Ok(())
}
