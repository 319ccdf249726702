//! `mjgrasp._native`: the mjgrasp engine for Python. `evaluate` fills the same `RunSpec` the CLI
//! fills and calls the same `batch::evaluate`, into a folder (a temporary one unless `out` is
//! given), and hands back the record lines and the summary exactly as written; `mjgrasp/__init__.py`
//! turns them into arrays and dicts. The GIL is released while simulating; the writing thread
//! checks for Ctrl-C and reports progress about every 100 ms.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use numpy::PyReadonlyArray3;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

// The binary's command line, compiled here too: `mjgrasp` from pip is the same program as the
// binary, and the library stays free of the parser.
#[path = "../../src/cli/mod.rs"]
mod command_line;

use mjgrasp::batch::{RunObserver, evaluate as run};
use mjgrasp::geometry::decomposition::Isolation;
use mjgrasp::geometry::pose::pose_from_matrix;
use mjgrasp::inputs::conventions::GraspFormat;
use mjgrasp::outcome::Outcome;
use mjgrasp::protocol::{PRESETS, Protocol};
use mjgrasp::report::{RESULTS_FILE, SUMMARY_FILE};
use mjgrasp::spec::{ProtocolSource, RunSpec, Setting, SettingNames, SpecError, decomposition_from_json};

fn runtime(e: anyhow::Error) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}"))
}

/// How Python names the settings of a run specification: its keyword arguments.
struct PythonNames;

impl SettingNames for PythonNames {
    fn name(&self, setting: Setting) -> String {
        format!("{}=…", setting.key())
    }
    fn with_value(&self, setting: Setting, value: &str) -> String {
        format!("{}={value}", setting.key())
    }
    fn switched_on(&self, setting: Setting) -> String {
        format!("{}=True", setting.key())
    }
    fn key_with_value(&self, setting: Setting, key: &str, value: &str) -> String {
        format!("{}[{key:?}]={value}", setting.key())
    }
}

/// A bad argument, in Python's words.
fn bad_argument(e: SpecError) -> PyErr {
    PyValueError::new_err(e.message(&PythonNames))
}

/// Progress to a Python callback, Ctrl-C (or an exception in the callback) as a stop.
struct Observer {
    callback: Option<Py<PyAny>>,
    /// The Python exception that stopped the run, raised again once it has stopped.
    raised: Mutex<Option<PyErr>>,
}

impl Observer {
    fn keep(&self, error: PyErr) {
        self.raised.lock().expect("observer lock").get_or_insert(error);
    }
}

impl RunObserver for Observer {
    fn progress(&self, done: usize, total: usize) {
        if let Some(callback) = &self.callback
            && let Err(e) = Python::attach(|py| callback.call1(py, (done, total)).map(drop))
        {
            self.keep(e);
        }
    }

    fn should_stop(&self) -> bool {
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.keep(e);
        }
        self.raised.lock().expect("observer lock").is_some()
    }
}

/// Checks every row of an (N, 4, 4) float64 array as the grasp readers do, naming the row, and
/// writes it unchanged as an .npy that the engine then reads like any grasp file.
fn write_grasp_array(grasps: &PyReadonlyArray3<f64>, path: &Path) -> PyResult<()> {
    let array = grasps.as_array();
    for (i, m) in array.outer_iter().enumerate() {
        let matrix = nalgebra_matrix(&m);
        pose_from_matrix(&matrix).map_err(|e| PyValueError::new_err(format!("grasps[{i}]: {e:#}")))?;
    }
    let values: Vec<f64> = array.iter().copied().collect();
    mjgrasp::inputs::grasp_file::write_npy_values(path, &values, array.shape()[0]).map_err(runtime)
}

fn nalgebra_matrix(m: &numpy::ndarray::ArrayView2<f64>) -> nalgebra::Matrix4<f64> {
    nalgebra::Matrix4::from_fn(|r, c| m[[r, c]])
}

/// Evaluates one object; returns (record lines, summary JSON). See `mjgrasp.evaluate`.
#[pyfunction]
#[pyo3(signature = (object, grasps_file, grasps_array, protocol, engine, gripper, format, convention, threads, seed, sample, dataset, density, decomposition, cache, force_gripper, out, worker, progress))]
#[allow(clippy::too_many_arguments)]
fn evaluate(
    py: Python<'_>,
    object: PathBuf,
    grasps_file: Option<PathBuf>,
    grasps_array: Option<PyReadonlyArray3<f64>>,
    protocol: &str,
    engine: &str,
    gripper: Option<String>,
    format: Option<String>,
    convention: Option<String>,
    threads: Option<usize>,
    seed: u64,
    sample: Option<usize>,
    dataset: Option<PathBuf>,
    density: f64,
    decomposition: Option<&str>,
    cache: Option<PathBuf>,
    force_gripper: bool,
    out: Option<PathBuf>,
    worker: Vec<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Vec<String>, String)> {
    // The results of a call without `out`: removed when dropped.
    let temporary = match out {
        None => Some(
            tempfile::Builder::new()
                .prefix("mjgrasp-python-")
                .tempdir()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot create a scratch folder: {e}")))?,
        ),
        Some(_) => None,
    };
    let out_dir = out.unwrap_or_else(|| temporary.as_ref().expect("made").path().join("run"));
    let protocol: serde_json::Value = serde_json::from_str(protocol).map_err(|e| PyValueError::new_err(format!("protocol: not JSON: {e}")))?;
    let format = format
        .map(|name| {
            serde_json::from_value::<GraspFormat>(serde_json::Value::String(name.clone()))
                .map_err(|_| PyValueError::new_err(format!("format={name:?}: unknown grasp format")))
        })
        .transpose()?;
    let decomposition = match decomposition {
        Some(json) => {
            decomposition_from_json(serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("decomposition: {e}")))?).map_err(bad_argument)?
        }
        None => Default::default(),
    };
    let grasps = match (grasps_file, &grasps_array) {
        (Some(file), None) => Some(file),
        (None, Some(array)) => {
            let dir = temporary.as_ref().map_or_else(|| out_dir.clone(), |t| t.path().to_path_buf());
            std::fs::create_dir_all(&dir).map_err(|e| runtime(e.into()))?;
            let path = dir.join("grasps.npy");
            write_grasp_array(array, &path)?;
            Some(path)
        }
        (None, None) => None,
        (Some(_), Some(_)) => return Err(PyValueError::new_err("grasps: give a file or an array, not both")),
    };
    let (program, args) = worker.split_first().map(|(p, a)| (PathBuf::from(p), a.to_vec())).ok_or_else(|| PyValueError::new_err("worker: empty command"))?;
    let observer = Arc::new(Observer { callback: progress, raised: Mutex::new(None) });
    let spec = RunSpec {
        dataset,
        objects: vec![object],
        density,
        grasps,
        format,
        convention,
        gripper,
        force_gripper,
        protocol: ProtocolSource::Value(protocol),
        engine: engine.parse().map_err(|e: anyhow::Error| PyValueError::new_err(format!("engine={engine:?}: {e}")))?,
        decomposition,
        threads,
        seed,
        sample,
        cache,
        isolation: Isolation::ChildProcess { program, args },
        quiet: true,
        observer: Some(observer.clone()),
        ..RunSpec::new(&out_dir)
    };
    let [options] = <[_; 1]>::try_from(spec.runs().map_err(bad_argument)?).map_err(|_| PyRuntimeError::new_err("one object makes one run"))?;
    let result = py.detach(|| run(&options));
    if let Some(raised) = observer.raised.lock().expect("observer lock").take() {
        return Err(raised);
    }
    let summary = result.map_err(runtime)?;
    if summary.outcome() == Outcome::Nothing {
        let why = summary.errors.iter().map(|e| e.error.clone()).collect::<Vec<_>>().join("; ");
        return Err(PyRuntimeError::new_err(format!("nothing was evaluated: {why}")));
    }
    let records = std::fs::read_to_string(out_dir.join(RESULTS_FILE)).map_err(|e| runtime(e.into()))?;
    let lines: Vec<String> = records.lines().map(str::to_string).collect();
    let summary_json = std::fs::read_to_string(out_dir.join(SUMMARY_FILE)).map_err(|e| runtime(e.into()))?;
    Ok((lines, summary_json))
}

/// A preset protocol's every parameter, as JSON.
#[pyfunction]
fn protocol(name: &str) -> PyResult<String> {
    let preset = Protocol::preset(name).ok_or_else(|| PyValueError::new_err(format!("protocol {name:?}: not a preset ({})", PRESETS.join(", "))))?;
    serde_json::to_string(&preset).map_err(|e| runtime(e.into()))
}

/// The preset protocols' names.
#[pyfunction]
fn protocol_names() -> Vec<&'static str> {
    PRESETS.to_vec()
}

/// The command line (`python -m mjgrasp`, the `mjgrasp` console script): `argv` with the
/// program's name first; returns the exit status. `worker` starts decompositions' children.
#[pyfunction]
fn cli(py: Python<'_>, argv: Vec<String>, worker: Vec<String>) -> PyResult<u8> {
    let (program, args) = worker.split_first().map(|(p, a)| (PathBuf::from(p), a.to_vec())).ok_or_else(|| PyValueError::new_err("worker: empty command"))?;
    let worker = Isolation::ChildProcess { program, args };
    Ok(py.detach(|| command_line::main(argv.into_iter().map(Into::into), &worker)))
}

/// The decomposition worker (`python -m mjgrasp._worker decompose-worker --request IN --response OUT`).
#[pyfunction]
fn decompose_worker(request: PathBuf, response: PathBuf) -> PyResult<()> {
    mjgrasp::geometry::decomposition::child::serve(&request, &response).map_err(runtime)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(protocol, m)?)?;
    m.add_function(wrap_pyfunction!(protocol_names, m)?)?;
    m.add_function(wrap_pyfunction!(decompose_worker, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add("__version__", mjgrasp::VERSION)?;
    m.add("MUJOCO_VERSION", mjgrasp::MUJOCO_VERSION)?;
    Ok(())
}
