//! `swc._swc`: the Python bindings of the swc library (issue 33). Everything here converts
//! between Python and the library's own entry points (`swc::driver`, `swc::emit`,
//! `swc::closed_loop`); nothing of the pipeline is implemented twice.

use numpy::prelude::*;
use numpy::{PyArray1, PyReadonlyArrayDyn};
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use swc::closed_loop::controller::Controller as Ctl;
use swc::closed_loop::query::{self, Query};
use swc::diag::Error;
use swc::driver;

create_exception!(
    _swc,
    SpecError,
    PyValueError,
    "A spec that swc rejects. `str(e)` is the diagnostic `swc` prints; `.message` its first \
     error's headline, `.line` and `.column` (1-based) where it points, `.errors` every error \
     as `swc check --json` lists them (code, message, help, line, column)."
);
create_exception!(
    _swc,
    ControllerError,
    PyValueError,
    "A controller file that swc rejects (damaged, tampered with, or not of this spec); the \
     message is the CLI's."
);

// ---------------------------------------------------------------------------------------------
// Specs: where they come from, and their diagnostics as exceptions.

/// A spec given as a path (str or os.PathLike) or as its text: (name, decoded text).
fn spec_source(obj: &Bound<'_, PyAny>) -> PyResult<driver::Source> {
    let as_path = |p: PathBuf| -> PyResult<driver::Source> {
        let bytes = std::fs::read(&p).map_err(|e| io_error(&p, e))?;
        let name = p.display().to_string();
        driver::decode(&name, &bytes).map_err(|(src, errors)| spec_error(&src, &errors))
    };
    if let Ok(text) = obj.extract::<String>() {
        // A one-line string naming an existing file, or ending in `.sw`, is a path.
        if !text.contains('\n') && (text.ends_with(".sw") || Path::new(&text).is_file()) {
            return as_path(PathBuf::from(text));
        }
        // Decoded as the CLI decodes a file (a byte-order mark dropped, lone CRs read as LF).
        return driver::decode("<string>", text.as_bytes())
            .map_err(|(src, errors)| spec_error(&src, &errors));
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        PyValueError::new_err("a spec is a path (str or os.PathLike) or the spec's text (str)")
    })?;
    as_path(path)
}

fn io_error(path: &Path, e: std::io::Error) -> PyErr {
    if e.kind() == std::io::ErrorKind::NotFound {
        PyFileNotFoundError::new_err((2, "No such file or directory", path.display().to_string()))
    } else {
        pyo3::exceptions::PyOSError::new_err(format!("cannot read `{}`: {e}", path.display()))
    }
}

/// `errors` as a [`SpecError`]: the CLI's rendering, the first error's headline and position,
/// and every error as `--json` lists them.
fn spec_error(src: &driver::Source, errors: &[Error]) -> PyErr {
    let rendered = swc::diag::render(errors, &src.name, &src.text, false, 100);
    Python::attach(|py| {
        let err = SpecError::new_err(rendered.clone());
        let build = || -> PyResult<()> {
            let v = err.value(py);
            let list = PyList::empty(py);
            for e in errors {
                let d = e.describe();
                let (line, column) = driver::line_col(&src.text, e.span().start);
                let item = PyDict::new(py);
                item.set_item("code", d.code)?;
                item.set_item("message", &d.message)?;
                item.set_item("help", d.help.as_deref())?;
                item.set_item("line", line)?;
                item.set_item("column", column)?;
                list.append(item)?;
            }
            let first = errors.first();
            let (line, column) =
                first.map_or((0, 0), |e| driver::line_col(&src.text, e.span().start));
            v.setattr(
                "message",
                first.map(|e| e.describe().message).unwrap_or_default(),
            )?;
            v.setattr("line", line)?;
            v.setattr("column", column)?;
            v.setattr("errors", list)?;
            v.setattr("rendered", rendered.clone())?;
            Ok(())
        };
        match build() {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn graph_of(abstraction: &str) -> PyResult<driver::Graph> {
    match abstraction {
        "auto" => Ok(driver::Graph::Auto),
        "stored" => Ok(driver::Graph::Stored),
        "implicit" => Ok(driver::Graph::Implicit),
        other => Err(PyValueError::new_err(format!(
            "abstraction must be \"auto\", \"stored\" or \"implicit\", not {other:?}"
        ))),
    }
}

/// A memory budget: bytes (int) or a size as the CLI's `--max-memory` reads it ("800M", "2G").
fn budget_of(max_memory: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u128>> {
    let Some(m) = max_memory else {
        return Ok(None);
    };
    if let Ok(n) = m.extract::<u128>() {
        return Ok(Some(n));
    }
    let s: String = m.extract().map_err(|_| {
        PyValueError::new_err("max_memory is a number of bytes or a size like \"2G\"")
    })?;
    driver::parse_bytes(&s)
        .map(Some)
        .map_err(PyValueError::new_err)
}

/// `swc check --json` of a spec, as a dict (the keys of docs/check-json.md, "ok": true).
#[pyfunction]
#[pyo3(signature = (spec, abstraction = "auto", max_memory = None))]
fn check_json(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    abstraction: &str,
    max_memory: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let src = spec_source(spec)?;
    let graph = graph_of(abstraction)?;
    let asked = budget_of(max_memory)?;
    let budget = asked.unwrap_or_else(driver::default_memory_budget);
    let text = src.text.clone();
    let result = py.detach(move || -> Result<serde_json::Value, Vec<Error>> {
        driver::with_stack(move || {
            if driver::is_uncertified(&text) {
                let c = driver::check_cover(&text)?;
                if asked.is_some() {
                    driver::cover_within_budget(&c, c.memory_estimate, budget)?;
                }
                return Ok(swc::report::cover_json(&c));
            }
            let c = driver::check(&text)?;
            let plan = driver::plan_or_refuse(&c, graph, budget)?;
            if asked.is_some() {
                driver::within_budget(&c, plan.estimate, budget)?;
            }
            Ok(swc::report::json_with(&c, &plan))
        })
    });
    match result {
        Ok(mut v) => {
            v["ok"] = true.into();
            json_to_py(py, &v)
        }
        Err(errors) => Err(spec_error(&src, &errors)),
    }
}

// ---------------------------------------------------------------------------------------------
// Controllers.

/// Where a controller came from: a file, or a synthesis (which can write every artifact).
enum Origin {
    Loaded(Box<Ctl>),
    Synth(Box<driver::Synthesis>),
    Cover(Box<driver::CoverSynthesis>),
}

impl Origin {
    fn ctl(&self) -> &Ctl {
        match self {
            Origin::Loaded(c) => c,
            Origin::Synth(s) => &s.controller,
            Origin::Cover(s) => &s.controller,
        }
    }
}

/// A switching controller: read from ctrl.bin or a tree file (`swc.load`), or synthesized
/// (`swc.synth`). Queries take one state (a sequence of n floats) or many (an (N, n) array) and
/// answer as the closed loop of `swc simulate` does: a state stands for its nearest lattice
/// point (on cells: the cell holding it); with a dwell time N the symbolic state is (point,
/// current mode, counter), the counter saturating at N − 1.
#[pyclass(module = "swc._swc", frozen)]
struct Controller {
    origin: Arc<Origin>,
}

/// States as a C-contiguous float64 array (no copy when `x` already is one), and N for an
/// (N, n) array (`None`: one state).
fn states_of<'py>(
    py: Python<'py>,
    ctl: &Ctl,
    x: &Bound<'py, PyAny>,
) -> PyResult<(PyReadonlyArrayDyn<'py, f64>, Option<usize>)> {
    let np = py.import("numpy")?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    let arr = np.call_method("ascontiguousarray", (x,), Some(&kw))?;
    let arr: PyReadonlyArrayDyn<'py, f64> = arr.extract()?;
    let n = ctl.dimension();
    let shape = arr.shape().to_vec();
    match shape.as_slice() {
        [k] if *k == n => Ok((arr, None)),
        [rows, k] if *k == n => Ok((arr, Some(*rows))),
        _ => Err(PyValueError::new_err(format!(
            "a state has {n} coordinates ({}): give a sequence of {n} floats or an (N, {n}) array, not shape {shape:?}",
            ctl.state_names.join(", ")
        ))),
    }
}

/// One mode (a name or an index), or one per state (a sequence or array of indices or names).
fn modes_of(ctl: &Ctl, mode: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(mode) = mode else {
        return Ok(Vec::new());
    };
    let one = |m: &Bound<'_, PyAny>| -> PyResult<usize> {
        if let Ok(name) = m.extract::<String>() {
            return ctl
                .mode_names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "no mode {name:?}: the modes are {}",
                        ctl.mode_names.join(", ")
                    ))
                });
        }
        let p: i64 = m.extract()?;
        if p < 0 || p as usize >= ctl.modes() {
            return Err(PyValueError::new_err(format!(
                "no mode {p}: the modes are 0..{} ({})",
                ctl.modes(),
                ctl.mode_names.join(", ")
            )));
        }
        Ok(p as usize)
    };
    if mode.extract::<String>().is_ok() || mode.extract::<i64>().is_ok() {
        return Ok(vec![one(mode)?]);
    }
    if let Ok(a) = mode.extract::<numpy::PyReadonlyArray1<'_, i64>>() {
        let v = a.as_array();
        return v
            .iter()
            .map(|&p| {
                if p < 0 || p as usize >= ctl.modes() {
                    Err(PyValueError::new_err(format!("no mode {p}")))
                } else {
                    Ok(p as usize)
                }
            })
            .collect();
    }
    mode.try_iter()?.map(|m| one(&m?)).collect()
}

fn counters_of(counter: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(c) = counter else {
        return Ok(vec![0]);
    };
    if let Ok(i) = c.extract::<usize>() {
        return Ok(vec![i]);
    }
    if let Ok(a) = c.extract::<numpy::PyReadonlyArray1<'_, i64>>() {
        return a
            .as_array()
            .iter()
            .map(|&i| usize::try_from(i).map_err(|_| PyValueError::new_err("a counter is ≥ 0")))
            .collect();
    }
    c.try_iter()?.map(|i| i?.extract::<usize>()).collect()
}

impl Controller {
    fn ctl(&self) -> &Ctl {
        self.origin.ctl()
    }

    /// Runs `query` on `x` with the given modes and counters (lengths checked), without the GIL.
    fn run(
        &self,
        py: Python<'_>,
        query: Query,
        x: &Bound<'_, PyAny>,
        mode: Option<&Bound<'_, PyAny>>,
        counter: Option<&Bound<'_, PyAny>>,
        mode_needed: bool,
    ) -> PyResult<(Vec<i64>, Option<usize>)> {
        let ctl = self.ctl();
        let (arr, rows) = states_of(py, ctl, x)?;
        let modes = modes_of(ctl, mode)?;
        let counters = counters_of(counter)?;
        let n = rows.unwrap_or(1);
        for (what, len) in [("modes", modes.len()), ("counters", counters.len())] {
            if len > 1 && len != n {
                return Err(PyValueError::new_err(format!(
                    "{len} {what} for {n} states: give one, or one per state"
                )));
            }
        }
        if mode_needed && modes.is_empty() && ctl.dwell_steps.is_some() {
            return Err(PyValueError::new_err(
                "this controller has a dwell time: its states are (point, current mode, counter); give the current mode",
            ));
        }
        // Copied while the GIL is held: with it released another Python thread could write
        // into the array while it is read (10⁶ states: 16 MB, about 1 ms).
        let xs = arr
            .as_slice()
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .to_vec();
        drop(arr);
        let out = py.detach(|| query::answer(ctl, query, &xs, &modes, &counters));
        Ok((out, rows))
    }

    fn coordinates(&self, q: usize, out: &mut Vec<f64>) {
        let ctl = self.ctl();
        let k = ctl.indices(q);
        match &ctl.cells {
            Some(g) => out.extend(k.iter().enumerate().map(|(j, &kj)| g.centre(j, kj))),
            None => out.extend(k.iter().map(|&kj| kj as f64 * ctl.spacing)),
        }
    }

    fn points_array<'py>(
        &self,
        py: Python<'py>,
        keep: impl Fn(usize) -> bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ctl = self.ctl();
        let mut out = Vec::new();
        let mut rows = 0usize;
        for q in 0..ctl.points() {
            if keep(q) {
                self.coordinates(q, &mut out);
                rows += 1;
            }
        }
        let a = PyArray1::from_vec(py, out);
        Ok(a.reshape([rows, ctl.dimension()])?.into_any())
    }
}

/// A colour for Python: a tuple of three ints (a `[u8; 3]` would become `bytes`).
type Rgb = (u8, u8, u8);

fn rgb(c: [u8; 3]) -> Rgb {
    (c[0], c[1], c[2])
}

fn to_bool_array<'py>(py: Python<'py>, v: &[i64]) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.iter().map(|&b| b != 0).collect::<Vec<bool>>()).into_any()
}

#[pymethods]
impl Controller {
    /// The modes' names, in the spec's order (mode indices index this list).
    #[getter]
    fn modes(&self) -> Vec<String> {
        self.ctl().mode_names.clone()
    }

    /// The state variables' names.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.ctl().state_names.clone()
    }

    /// The system's name.
    #[getter]
    fn system(&self) -> String {
        self.ctl().system.clone()
    }

    /// η, the lattice's precision (0 on cells).
    #[getter]
    fn eta(&self) -> f64 {
        self.ctl().eta
    }

    /// ε, the precision of the bisimulation (0 on cells).
    #[getter]
    fn epsilon(&self) -> f64 {
        self.ctl().epsilon
    }

    /// The lattice spacing h = 2η/√n: point k has coordinates k·h (0 on cells).
    #[getter]
    fn spacing(&self) -> f64 {
        self.ctl().spacing
    }

    /// The sampling period τs.
    #[getter]
    fn tau_s(&self) -> f64 {
        self.ctl().tau_s
    }

    /// N, the dwell time in periods, or None.
    #[getter]
    fn dwell_steps(&self) -> Option<u32> {
        self.ctl().dwell_steps
    }

    /// The objective: "safety", "reach-avoid", "reach-and-stay" or "recurrence".
    #[getter]
    fn problem(&self) -> String {
        use swc::closed_loop::controller::Problem;
        match self.ctl().problem {
            Problem::Safety => "safety",
            Problem::ReachAvoid => "reach-avoid",
            Problem::ReachStay => "reach-and-stay",
            Problem::Recurrence => "recurrence",
        }
        .into()
    }

    /// Whether the controller is on cells (a spec without a certificate).
    #[getter]
    fn on_cells(&self) -> bool {
        self.ctl().cells.is_some()
    }

    /// Lattice points (or cells) per axis.
    #[getter]
    fn shape(&self) -> Vec<u64> {
        self.ctl().shape.clone()
    }

    /// The number of lattice points (or cells).
    #[getter]
    fn points(&self) -> usize {
        self.ctl().points()
    }

    /// The number of winning symbolic states (states (point, mode, counter) with a dwell time).
    #[getter]
    fn winning_states(&self) -> usize {
        self.ctl().winning_states()
    }

    /// Whether x is winning: without `mode`, whether its point is a winning start (with a
    /// dwell time: in some mode, counter 0 — the starts `swc simulate` accepts); with `mode`
    /// (and `counter`), whether that symbolic state wins. One state → bool; an (N, n) array →
    /// a bool array of N.
    #[pyo3(signature = (x, mode = None, counter = None))]
    fn winning<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
        counter: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (v, rows) = self.run(py, Query::Winning, x, mode, counter, false)?;
        Ok(match rows {
            None => pyo3::types::PyBool::new(py, v[0] != 0)
                .to_owned()
                .into_any(),
            Some(_) => to_bool_array(py, &v),
        })
    }

    /// The modes allowed at x (with a dwell time: at the state (x's point, mode, counter), so
    /// `mode` is needed). One state → a list of mode names (empty: not winning); an (N, n)
    /// array → an (N, m) bool array, column p for mode p.
    #[pyo3(signature = (x, mode = None, counter = None))]
    fn allowed<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
        counter: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (v, rows) = self.run(py, Query::Allowed, x, mode, counter, true)?;
        let m = self.ctl().modes();
        Ok(match rows {
            None => {
                let names: Vec<String> = (0..m)
                    .filter(|&p| v[0] >> p & 1 == 1)
                    .map(|p| self.ctl().mode_names[p].clone())
                    .collect();
                PyList::new(py, names)?.into_any()
            }
            Some(n) => {
                let flat: Vec<bool> = v
                    .iter()
                    .flat_map(|&mask| (0..m).map(move |p| mask >> p & 1 == 1))
                    .collect();
                PyArray1::from_vec(py, flat).reshape([n, m])?.into_any()
            }
        })
    }

    /// The refined controller's decision at x, as `swc simulate` (policy lazy) takes it: the
    /// current mode if it is allowed at the state (x's point, current mode, counter), else the
    /// allowed mode of smallest index. With a dwell time N the counter is the periods spent in
    /// the current mode (saturating at N − 1); a switch is allowed only at N − 1. Without a
    /// current mode (no dwell time only): the first allowed mode. One state → a mode name, or
    /// None where x is not winning; an (N, n) array → an int64 array of mode indices (−1: not
    /// winning); `current_mode` and `counter` may then be arrays of one per state.
    #[pyo3(signature = (x, current_mode = None, counter = None))]
    fn choose<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        current_mode: Option<&Bound<'py, PyAny>>,
        counter: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (v, rows) = self.run(py, Query::Choose, x, current_mode, counter, true)?;
        Ok(match rows {
            None if v[0] < 0 => py.None().into_bound(py),
            None => self.ctl().mode_names[v[0] as usize]
                .clone()
                .into_pyobject(py)?
                .into_any(),
            Some(_) => PyArray1::from_vec(py, v).into_any(),
        })
    }

    /// The steps to the goal (the target) of x's state, for controllers with a target: one
    /// state → an int, or None where it cannot reach the goal; an (N, n) array → an int64
    /// array (−1: cannot). A safety controller has no steps (ValueError).
    #[pyo3(signature = (x, mode = None, counter = None))]
    fn steps<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
        counter: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if self.ctl().steps.is_none() {
            return Err(PyValueError::new_err(
                "a safety controller has no steps to a goal (only controllers with `reach`, `stay` or `recur` do)",
            ));
        }
        let (v, rows) = self.run(py, Query::Steps, x, mode, counter, true)?;
        Ok(match rows {
            None if v[0] < 0 => py.None().into_bound(py),
            None => v[0].into_pyobject(py)?.into_any(),
            Some(_) => PyArray1::from_vec(py, v).into_any(),
        })
    }

    /// The coordinates of every lattice point (on cells: every cell's centre), an (P, n)
    /// float64 array, the first axis varying fastest (the order of the flat point index).
    fn lattice<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.points_array(py, |_| true)
    }

    /// The coordinates of the winning starts (`winning(x)` true), an (W, n) float64 array.
    fn winning_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let ctl = self.ctl();
        self.points_array(py, |q| query::winning_start(ctl, q))
    }

    /// Writes the controller to `path`, its format told by the extension as `swc synth -o`
    /// does (or by `format`: bin, json, csv, c, scots, dot, tree.json, tree.dot, tree.c, png,
    /// svg). A controller from `swc.synth` writes every format the CLI writes; one read with
    /// `swc.load` writes ctrl.bin, CSV and SCOTS (the others need the spec: synthesize it
    /// again).
    #[pyo3(signature = (path, format = None))]
    fn save(&self, py: Python<'_>, path: PathBuf, format: Option<String>) -> PyResult<()> {
        use swc::emit::Format;
        let f = Format::of(&path, format.as_deref()).map_err(PyValueError::new_err)?;
        if matches!(f, Format::C | Format::TreeC) {
            swc::emit::outputs::c_include_ok(&path).map_err(PyValueError::new_err)?;
        }
        let origin = self.origin.clone();
        let outputs = vec![(path.clone(), f)];
        let leaves = swc::closed_loop::tree::Leaves::One;
        let r = py.detach(move || -> Result<(), String> {
            match &*origin {
                Origin::Synth(s) => {
                    if f == Format::Dot {
                        swc::emit::dot::fits(&s.certified, &path)?;
                    }
                    swc::emit::all_or_none(|| swc::emit::write_artifacts(s, &outputs, leaves))
                        .map(|_| ())
                }
                Origin::Cover(s) => {
                    if let Some(why) = swc::emit::cells_format(f) {
                        return Err(why);
                    }
                    swc::emit::all_or_none(|| {
                        swc::emit::write_cover_artifacts(
                            &s.controller,
                            &s.covered.system,
                            &outputs,
                            leaves,
                        )
                    })
                    .map(|_| ())
                }
                Origin::Loaded(ctl) => {
                    let err = |e: std::io::Error| format!("cannot write `{}`: {e}", path.display());
                    match f {
                        Format::Bin => swc::emit::bin::write(ctl, &path).map_err(err),
                        Format::Scots => swc::emit::scots::write_files(ctl, &path).map(|_| ()),
                        Format::Csv => swc::emit::write_atomic_with(&path, &mut |w| {
                            swc::emit::table::write_csv(ctl, w)
                        })
                        .map_err(err),
                        _ => Err(format!(
                            "a controller read from a file is saved as ctrl.bin, CSV or SCOTS here; for `{}` synthesize it with swc.synth (or `swc synth -o`)",
                            path.display()
                        )),
                    }
                }
            }
        });
        r.map_err(PyValueError::new_err)
    }

    /// Writes the controller as SCOTS v0.2 `StaticController` files, the files `swc synth -o
    /// ctrl.scs` writes (docs/formats.md): `path` itself; with a dwell time one file per
    /// (current mode, counter), `ctrl_mode<name>_i<i>.scs`. Works on a loaded controller too
    /// (the format holds the controller only). Returns the paths written.
    fn to_scots(&self, py: Python<'_>, path: PathBuf) -> PyResult<Vec<String>> {
        let origin = self.origin.clone();
        let written = py
            .detach(move || swc::emit::scots::write_files(origin.ctl(), &path))
            .map_err(PyValueError::new_err)?;
        Ok(written.iter().map(|p| p.display().to_string()).collect())
    }

    /// What dtControl's SCOTS loader builds from this controller's SCOTS file (one plane: with a
    /// dwell time, the current mode and counter of file `_mode<name>_i<i>`): a dict of
    /// `x`, `x_metadata`, `y`, `y_metadata`, `index_to_actual` (see `swc.Controller.to_dtcontrol`).
    #[pyo3(signature = (current_mode = None, counter = None))]
    fn _dtcontrol<'py>(
        &self,
        py: Python<'py>,
        current_mode: Option<&Bound<'py, PyAny>>,
        counter: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ctl = self.ctl();
        let modes = modes_of(ctl, current_mode)?;
        if modes.len() > 1 {
            return Err(PyValueError::new_err("give one current mode"));
        }
        let (p, i) = match (ctl.dwell_steps, modes.first(), counter) {
            (None, None, None) => (0, 0),
            (None, ..) => {
                return Err(PyValueError::new_err(
                    "this controller has no dwell time: its SCOTS file has no current mode or counter (give neither)",
                ));
            }
            (Some(n), Some(&p), Some(i)) if (i as u64) < n as u64 => (p, i),
            (Some(n), Some(_), Some(i)) => {
                return Err(PyValueError::new_err(format!(
                    "counter {i} is not below the dwell time N = {n} (a SCOTS file per counter 0..{})",
                    n - 1
                )));
            }
            (Some(n), ..) => {
                return Err(PyValueError::new_err(format!(
                    "this controller has a dwell time (N = {n}): SCOTS and dtControl see one file per (current mode, counter); give current_mode (one of {}) and counter (0..{})",
                    ctl.mode_names.join(", "),
                    n - 1
                )));
            }
        };
        if let Some(g) = &ctl.cells {
            swc::emit::scots::on_scots_grid(g, &ctl.state_names).map_err(PyValueError::new_err)?;
        }
        let m = ctl.modes();
        let n = ctl.dimension();
        let mut xs = Vec::new();
        let mut ys: Vec<i32> = Vec::new();
        let mut mapping = Vec::new();
        let mut present = vec![false; m];
        for q in 0..ctl.points() {
            let s = ctl.state_index(q, p, i);
            if !ctl.is_winning(s) {
                continue;
            }
            mapping.push(q);
            self.coordinates(q, &mut xs);
            let row = ys.len();
            for a in (0..m).filter(|&a| ctl.is_allowed(s, a)) {
                ys.push(a as i32 + 1);
                present[a] = true;
            }
            ys.resize(row + m, -1);
        }
        let rows = mapping.len();
        // The SCOTS grids (emit::scots): the state grid, inputs 1..m (input value p + 1 for
        // mode p).
        let (eta, lower, upper) = swc::emit::scots::state_grid(ctl);
        let column = |j: usize, f: fn(f64, f64) -> f64, start: f64| {
            (0..rows).map(|r| xs[r * n + j]).fold(start, f)
        };
        let x_meta = PyDict::new(py);
        x_meta.set_item("variables", ctl.state_names.clone())?;
        x_meta.set_item("categorical", PyList::empty(py))?;
        x_meta.set_item("state_mapping", mapping)?;
        x_meta.set_item("min_outer", lower)?;
        x_meta.set_item("max_outer", upper)?;
        if rows > 0 {
            x_meta.set_item(
                "min_inner",
                (0..n)
                    .map(|j| column(j, f64::min, f64::INFINITY))
                    .collect::<Vec<_>>(),
            )?;
            x_meta.set_item(
                "max_inner",
                (0..n)
                    .map(|j| column(j, f64::max, f64::NEG_INFINITY))
                    .collect::<Vec<_>>(),
            )?;
        }
        x_meta.set_item("step_size", eta)?;
        let values: Vec<f64> = (0..m)
            .filter(|&a| present[a])
            .map(|a| a as f64 + 1.0)
            .collect();
        let index_to_actual = PyDict::new(py);
        for &v in &values {
            index_to_actual.set_item(v as i64, v)?;
        }
        let y_meta = PyDict::new(py);
        y_meta.set_item("variables", vec!["u_0"])?;
        y_meta.set_item("min", values.first().map(|&v| vec![v]))?;
        y_meta.set_item("max", values.last().map(|&v| vec![v]))?;
        y_meta.set_item("step_size", vec![1.0])?;
        y_meta.set_item("num_rows", rows)?;
        y_meta.set_item("num_flattened", rows * m)?;
        let d = PyDict::new(py);
        d.set_item("x", PyArray1::from_vec(py, xs).reshape([rows, n])?)?;
        d.set_item("y", PyArray1::from_vec(py, ys).reshape([rows, m])?)?;
        d.set_item("x_metadata", x_meta)?;
        d.set_item("y_metadata", y_meta)?;
        d.set_item("index_to_actual", index_to_actual)?;
        Ok(d)
    }

    /// What `swc plot` draws, for `swc.Controller.plot`: the panels (caption, classes, the
    /// class of every point as a (ny, nx) uint16 array), the axes' ranges and titles, the
    /// goal, the spec's boxes and the colours, of the controller or its slice on `axes` at
    /// `at` (as `swc plot --axes a,b --at name=v`), with the boxes of `spec` (a synthesized
    /// controller's own spec by default; a loaded one's must match by hash, as `--spec`).
    #[pyo3(signature = (spec = None, axes = None, at = None))]
    fn _map<'py>(
        &self,
        py: Python<'py>,
        spec: Option<&Bound<'py, PyAny>>,
        axes: Option<Vec<String>>,
        at: Option<std::collections::HashMap<String, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ctl = self.ctl();
        let index = |name: &str| -> PyResult<usize> {
            ctl.state_names
                .iter()
                .position(|x| x == name)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "no state variable {name:?}; the controller's are {}",
                        ctl.state_names.join(", ")
                    ))
                })
        };
        let pair = match axes.as_deref() {
            None => (0, 1),
            Some([a, b]) => (index(a)?, index(b)?),
            Some(_) => {
                return Err(PyValueError::new_err(format!(
                    "axes are two state variables, e.g. axes=({})",
                    ctl.state_names
                        .iter()
                        .map(|s| format!("{s:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        };
        let mut cut = vec![None; ctl.dimension()];
        for (name, v) in at.into_iter().flatten() {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "at[{name:?}] = {v} is not a finite number"
                )));
            }
            cut[index(&name)?] = Some(v);
        }
        let system: Option<swc::model::System> = match spec {
            Some(spec) => {
                let src = spec_source(spec)?;
                if swc::closed_loop::controller::spec_hash(&src.text) != ctl.spec_hash {
                    return Err(ControllerError::new_err(format!(
                        "the controller was synthesized from another spec than `{}`; run `swc synth` again",
                        src.name
                    )));
                }
                let text = src.text.clone();
                let checked = py.detach(move || {
                    driver::with_stack(move || {
                        if driver::is_uncertified(&text) {
                            driver::check_cover(&text).map(|c| c.system)
                        } else {
                            driver::check(&text).map(|c| c.system)
                        }
                    })
                });
                Some(checked.map_err(|errors| spec_error(&src, &errors))?)
            }
            None => match &*self.origin {
                Origin::Synth(s) => Some(s.certified.system.clone()),
                Origin::Cover(s) => Some(s.covered.system.clone()),
                Origin::Loaded(_) => None,
            },
        };
        use swc::emit::plot;
        let (map, overlay) =
            plot::view(ctl, system.as_ref(), pair, &cut).map_err(PyValueError::new_err)?;
        let content = plot::content(&map, &overlay).map_err(PyValueError::new_err)?;
        let (nx, ny) = (map.shape[0] as usize, map.shape[1] as usize);
        let panels = PyList::empty(py);
        for p in content.panels {
            let item = PyDict::new(py);
            item.set_item("caption", p.caption)?;
            let classes: Vec<(String, Rgb)> =
                p.classes.into_iter().map(|(l, c)| (l, rgb(c))).collect();
            item.set_item("classes", classes)?;
            item.set_item("cells", PyArray1::from_vec(py, p.cells).reshape([ny, nx])?)?;
            panels.append(item)?;
        }
        let d = PyDict::new(py);
        d.set_item("title", content.title)?;
        d.set_item("panels", panels)?;
        d.set_item("x_range", content.ranges[0])?;
        d.set_item("y_range", content.ranges[1])?;
        d.set_item("axes", pair)?;
        d.set_item(
            "axis_titles",
            overlay
                .axis_titles
                .clone()
                .unwrap_or_else(|| [map.state_names[0].clone(), map.state_names[1].clone()]),
        )?;
        match content.goal {
            Some((g, label)) => {
                d.set_item(
                    "goal",
                    (PyArray1::from_vec(py, g).reshape([ny, nx])?, label),
                )?;
            }
            None => d.set_item("goal", py.None())?,
        }
        d.set_item("goal_rgb", rgb(content.goal_rgb))?;
        let boxes = PyList::empty(py);
        for (kind, lo, hi) in &overlay.boxes {
            let name = match kind {
                plot::BoxKind::Safe => "safe",
                plot::BoxKind::Avoid => "avoid",
                plot::BoxKind::Target => "target",
            };
            boxes.append((name, kind.legend(map.problem), rgb(kind.rgb()), *lo, *hi))?;
        }
        d.set_item("boxes", boxes)?;
        d.set_item(
            "mode_rgb",
            (0..ctl.modes())
                .map(|p| rgb(plot::mode_rgb(p)))
                .collect::<Vec<_>>(),
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let c = self.ctl();
        format!(
            "<swc.Controller {}: {} ({}), {} points, {} winning states, modes [{}]{}>",
            c.system,
            self.problem(),
            if c.cells.is_some() {
                "on cells".to_string()
            } else {
                format!("η = {}", c.eta)
            },
            c.points(),
            c.winning_states(),
            c.mode_names.join(", "),
            c.dwell_steps
                .map_or(String::new(), |n| format!(", dwell N = {n}"))
        )
    }
}

/// Reads a controller file: ctrl.bin, or a tree file (ctrl.tree.json), told apart by its
/// first bytes as `swc info` does. A missing file raises FileNotFoundError; a damaged or
/// tampered one ControllerError with the CLI's message.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<Controller> {
    if let Err(e) = std::fs::metadata(&path) {
        return Err(io_error(&path, e));
    }
    let p = path.clone();
    let r = py.detach(move || -> Result<Ctl, String> {
        // As `swc info` reads it: the same reader (both kinds of file) and the same words.
        swc::emit::read_controller(&p).map(|l| l.controller)
    });
    match r {
        Ok(ctl) => Ok(Controller {
            origin: Arc::new(Origin::Loaded(Box::new(ctl))),
        }),
        Err(e) => Err(ControllerError::new_err(e)),
    }
}

// ---------------------------------------------------------------------------------------------
// Synthesis.

enum Synthesized {
    Lattice(Box<driver::Synthesis>),
    Cover(Box<driver::CoverSynthesis>),
}

/// Synthesizes the controller of a spec (a path or its text), as `swc synth` does. The GIL
/// is released while it works. `semantics` overrides the spec's ("adversarial" or
/// "choice"; None: the spec's, as the CLI). `progress(stage, phase, done, total)` is called
/// about ten times a second with the current stage and the long stages' counts (total 0:
/// unknown). Ctrl-C raises KeyboardInterrupt at once; the library has no cancel hook, so the
/// abandoned work finishes on its own thread in the background.
#[pyfunction]
#[pyo3(signature = (spec, semantics = None, abstraction = "auto", max_memory = None, progress = None))]
fn synth(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    semantics: Option<&str>,
    abstraction: &str,
    max_memory: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Controller> {
    use swc::syntax::ast::Semantics;
    let src = spec_source(spec)?;
    let graph = graph_of(abstraction)?;
    let semantics = match semantics {
        None => None,
        Some("adversarial") => Some(Semantics::Adversarial),
        Some("choice") => Some(Semantics::Choice),
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "semantics must be \"adversarial\" or \"choice\", not {other:?}"
            )));
        }
    };
    let budget = budget_of(max_memory)?.unwrap_or_else(driver::default_memory_budget);
    let cells = driver::is_uncertified(&src.text);
    if cells && semantics == Some(Semantics::Choice) {
        return Err(PyValueError::new_err(
            "`--semantics choice` is not sound on the abstraction on cells (a spec without a certificate): the abstraction over-approximates, so the controller must win against every successor",
        ));
    }
    let meter = Arc::new(swc::progress::Meter::default());
    let stage: Arc<Mutex<&'static str>> = Arc::new(Mutex::new(""));
    let (tx, rx) = std::sync::mpsc::channel();
    // (`detach` needs a Sync closure environment.)
    let rx = Mutex::new(rx);
    let (m2, s2, text) = (meter.clone(), stage.clone(), src.text.clone());
    std::thread::Builder::new()
        .name("swc-synth".into())
        .stack_size(256 << 20)
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut on_stage = |s: &'static str| {
                    if let Ok(mut g) = s2.lock() {
                        *g = s;
                    }
                };
                if cells {
                    driver::synthesize_cover(&text, budget, 0, &mut on_stage, &m2)
                        .map(|s| Synthesized::Cover(Box::new(s)))
                } else {
                    driver::synthesize_with(
                        &text,
                        semantics,
                        budget,
                        graph,
                        &|_| 0,
                        &mut on_stage,
                        &m2,
                        None,
                    )
                    .map(|s| Synthesized::Lattice(Box::new(s)))
                }
            }));
            let _ = tx.send(r);
        })
        .map_err(|e| PyValueError::new_err(format!("cannot start the synthesis thread: {e}")))?;
    let mut last = None;
    let result = loop {
        let got = py.detach(|| match rx.lock() {
            Ok(rx) => rx.recv_timeout(std::time::Duration::from_millis(100)),
            Err(_) => Err(std::sync::mpsc::RecvTimeoutError::Disconnected),
        });
        match got {
            Ok(r) => break r,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyValueError::new_err(
                    "the synthesis thread ended without a result (a bug in swc: please report it)",
                ));
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        // Ctrl-C (KeyboardInterrupt) returns at once; nothing was written, and the worker's
        // result is dropped when it ends.
        py.check_signals()?;
        if let Some(cb) = &progress {
            let s = stage.lock().map(|g| *g).unwrap_or("");
            let (phase, done, total) = meter.read();
            let now = (s, phase, done, total);
            if last != Some(now) {
                cb.call1(py, now)?;
                last = Some(now);
            }
        }
    };
    match result {
        Ok(Ok(Synthesized::Lattice(s))) => Ok(Controller {
            origin: Arc::new(Origin::Synth(s)),
        }),
        Ok(Ok(Synthesized::Cover(s))) => Ok(Controller {
            origin: Arc::new(Origin::Cover(s)),
        }),
        Ok(Err(errors)) => Err(spec_error(&src, &errors)),
        Err(_) => Err(PyValueError::new_err(
            "the synthesis panicked (a bug in swc)",
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// The closed loop.

/// The closed loop of `swc simulate`; returns a dict (see `swc.simulate`).
#[pyfunction]
#[pyo3(signature = (spec, controller, x0, steps, plant = None, mode = None, seed = 0, disturbance = None, noise = None, dense = 1))]
#[allow(clippy::too_many_arguments)]
fn simulate_raw(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    controller: &Controller,
    x0: Vec<f64>,
    steps: usize,
    plant: Option<Py<PyAny>>,
    mode: Option<&Bound<'_, PyAny>>,
    seed: u64,
    disturbance: Option<&str>,
    noise: Option<&str>,
    dense: usize,
) -> PyResult<Py<PyAny>> {
    use swc::closed_loop::simulate::{self as sim, Disturbance, Perturbation, StartError};
    // `swc simulate --disturbance random|worst|zero --noise random|zero`.
    let disturbance = match disturbance {
        None => None,
        Some("random") => Some(Disturbance::Random),
        Some("worst") => Some(Disturbance::Worst),
        Some("zero") => Some(Disturbance::Zero),
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "disturbance must be \"random\", \"worst\", \"zero\" or None (the CLI's default: random where the spec has a disturbance), not {other:?}"
            )));
        }
    };
    let noise = match noise {
        None => None,
        Some("random") => Some(true),
        Some("zero") => Some(false),
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "noise must be \"random\", \"zero\" or None (the CLI's default: random where the spec has a measurement error), not {other:?}"
            )));
        }
    };
    if plant.is_some()
        && (matches!(disturbance, Some(Disturbance::Random | Disturbance::Worst))
            || noise == Some(true))
    {
        return Err(PyValueError::new_err(
            "disturbance= and noise= perturb the spec's own plant; with plant= your model is the plant (add its disturbance there): give disturbance=None or \"zero\" and noise=None or \"zero\"",
        ));
    }
    if dense == 0 {
        return Err(PyValueError::new_err(
            "dense is the points per period (1: the sampling instants only), at least 1",
        ));
    }
    if plant.is_some() && dense > 1 {
        return Err(PyValueError::new_err(
            "dense > 1 checks the spec's own plant between samples; with plant= only the sampling instants are checked (dense=1)",
        ));
    }
    let src = spec_source(spec)?;
    let text = src.text.clone();
    let c = py
        .detach(move || driver::with_stack(move || driver::check(&text)))
        .map_err(|errors| spec_error(&src, &errors))?;
    let ctl = controller.ctl();
    if ctl.cells.is_some() {
        return Err(PyValueError::new_err(
            "swc.simulate runs controllers on the lattice; for one on cells use `swc simulate`",
        ));
    }
    if let Some(why) = swc::closed_loop::verify::header_mismatch(&c, ctl) {
        return Err(ControllerError::new_err(format!(
            "the controller is not this spec's controller: {why}; run `swc synth` again"
        )));
    }
    let hash = swc::closed_loop::controller::spec_hash(&src.text);
    if ctl.spec_hash != hash {
        return Err(ControllerError::new_err(format!(
            "the controller was synthesized from another spec (hash {:016x}, `{}` has {hash:016x}); run `swc synth` again",
            ctl.spec_hash, src.name
        )));
    }
    let mode0 = modes_of(ctl, mode)?.first().copied();
    let start_error = |e: StartError| -> PyErr {
        let why = match e {
            StartError::Dimension { expected, found } => {
                format!("the spec has {expected} state variables, x0 gives {found}")
            }
            StartError::OutsideDomain => {
                "its nearest lattice point is outside the controller's domain".into()
            }
            StartError::NotWinning => match mode0 {
                Some(p) => format!(
                    "it is not in the controller's winning set in mode {}",
                    ctl.mode_names[p]
                ),
                None => "it is not in the controller's winning set in any mode".into(),
            },
            StartError::NoSuchMode(p) => format!("no mode {p}"),
        };
        let hint = match e {
            StartError::NotWinning | StartError::OutsideDomain => {
                match sim::nearest_winning_start(ctl, &x0, mode0) {
                    Some((x, p)) => format!(
                        "; the nearest winning start is {x:?} in mode {}",
                        ctl.mode_names[p]
                    ),
                    None => "; no state of this controller is winning".into(),
                }
            }
            _ => String::new(),
        };
        PyValueError::new_err(format!("cannot start from {x0:?}: {why}{hint}"))
    };
    let has_disturbance = c.system.modes.iter().any(|m| m.disturbance.is_some());
    // As the CLI: random where the spec has a disturbance (a measurement error), else zero.
    let perturbation = Perturbation {
        disturbance: match disturbance {
            Some(d) => d,
            None if has_disturbance && plant.is_none() => Disturbance::Random,
            None => Disturbance::Zero,
        },
        noise: noise.unwrap_or(c.system.measurement.is_some()) && plant.is_none(),
        seed,
    };
    let own_plant = plant.is_some();
    let trajectory = match plant {
        None => {
            let (c2, origin, x) = (&c, controller.origin.clone(), x0.clone());
            py.detach(move || {
                sim::simulate_perturbed(
                    c2,
                    origin.ctl(),
                    &x,
                    mode0,
                    steps,
                    sim::Policy::Lazy,
                    dense,
                    perturbation,
                )
            })
        }
        Some(f) => {
            // The user's plant, called with the GIL held: (x, mode name, τs) → x'.
            let failed: std::cell::RefCell<Option<PyErr>> = std::cell::RefCell::new(None);
            let n = ctl.dimension();
            let call = |p: usize, x: &[f64]| -> Vec<f64> {
                if failed.borrow().is_some() {
                    return vec![f64::NAN; n];
                }
                let r = (|| -> PyResult<Vec<f64>> {
                    let xa = PyArray1::from_slice(py, x);
                    let y = f.call1(py, (xa, ctl.mode_names[p].clone(), c.tau_s))?;
                    let y: Vec<f64> = py
                        .import("numpy")?
                        .call_method1("asarray", (y, "float64"))?
                        .call_method0("tolist")?
                        .extract()?;
                    if y.len() != n {
                        return Err(PyValueError::new_err(format!(
                            "the plant returned {} coordinates, the state has {n}",
                            y.len()
                        )));
                    }
                    Ok(y)
                })();
                match r {
                    Ok(y) => y,
                    Err(e) => {
                        *failed.borrow_mut() = Some(e);
                        vec![f64::NAN; n]
                    }
                }
            };
            let t = sim::simulate_plant(&c, ctl, &x0, mode0, steps, sim::Policy::Lazy, &call);
            if let Some(e) = failed.into_inner() {
                return Err(e);
            }
            t
        }
    }
    .map_err(start_error)?;
    let d = PyDict::new(py);
    let k = t_len(&trajectory);
    let n = ctl.dimension();
    let flat = |f: &dyn Fn(&sim::Sample) -> &[f64]| -> Vec<f64> {
        trajectory
            .samples
            .iter()
            .flat_map(|s| f(s).to_vec())
            .collect()
    };
    let times: Vec<f64> = trajectory
        .samples
        .iter()
        .map(|s| s.k as f64 * ctl.tau_s)
        .collect();
    d.set_item("t", PyArray1::from_vec(py, times))?;
    d.set_item(
        "x",
        PyArray1::from_vec(py, flat(&|s| &s.x)).reshape([k, n])?,
    )?;
    d.set_item(
        "q",
        PyArray1::from_vec(py, flat(&|s| &s.q)).reshape([k, n])?,
    )?;
    d.set_item(
        "mode",
        PyArray1::from_vec(
            py,
            trajectory
                .samples
                .iter()
                .map(|s| s.mode as i64)
                .collect::<Vec<_>>(),
        ),
    )?;
    d.set_item(
        "counter",
        PyArray1::from_vec(
            py,
            trajectory
                .samples
                .iter()
                .map(|s| s.counter as i64)
                .collect::<Vec<_>>(),
        ),
    )?;
    d.set_item(
        "distance",
        PyArray1::from_vec(
            py,
            trajectory
                .samples
                .iter()
                .map(|s| s.distance)
                .collect::<Vec<_>>(),
        ),
    )?;
    d.set_item(
        "violation",
        trajectory.violation.as_ref().map(|v| v.to_string()),
    )?;
    d.set_item("reached", trajectory.reached)?;
    d.set_item("bound", trajectory.bound)?;
    d.set_item("visits", trajectory.visits.clone())?;
    d.set_item("outside_written", trajectory.outside_written)?;
    let g = swc::closed_loop::guarantee::guarantees(&c);
    let gj = serde_json::json!({
        "at_instants": g.json_at_instants(),
        "between": g.json_between(),
    });
    d.set_item("guarantees", json_to_py(py, &gj)?)?;
    d.set_item("epsilon", c.epsilon)?;
    d.set_item(
        "csv",
        sim::csv(&trajectory, &ctl.state_names, &ctl.mode_names, ctl.tau_s),
    )?;
    let run = swc::report::SimulationRun {
        x0: &x0,
        steps,
        mode0,
        perturbation,
        has_disturbance,
        own_plant,
        dense,
    };
    let mut report = swc::report::simulation_text(&c, ctl, &trajectory, &run);
    if let Some(v) = &trajectory.violation {
        // The CLI's stderr line, without its `error: `.
        report.push_str(&format!("a guarantee was broken: {v}\n"));
    }
    d.set_item("report", report)?;
    Ok(d.into_any().unbind())
}

fn t_len(t: &swc::closed_loop::simulate::Trajectory) -> usize {
    t.samples.len()
}

/// The swc library, from Python: check, synthesize, load, query and simulate switching
/// controllers (see the `swc` package).
#[pymodule]
fn _swc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SpecError", py.get_type::<SpecError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(check_json, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_raw, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
