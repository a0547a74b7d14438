//! The `adl` Python package: PyO3 bindings over the same functions the `adl` binary calls
//! (`adl-commands`, and the planner's and the model's types). The core crates know nothing of
//! Python; this crate only converts arguments (dicts and numpy arrays in, numpy arrays and
//! plain objects out), calls them, and turns their one-line errors into `adl.AdlError` with the
//! same message.
//!
//! Typed stubs: `adl.pyi` beside `pyproject.toml` (maturin ships it with `py.typed`).

use std::path::PathBuf;

use adl_planner::{CostOverrides, Costs, Order, Plan, Problem};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::create_exception!(
    adl,
    AdlError,
    PyValueError,
    "An error of adl: one line naming the field, row or column, as the command line prints it."
);

/// An `AdlError` with the message of `e` (all causes on one line, as `error: {e:#}` prints).
fn err(e: impl Into<anyhow::Error>) -> PyErr {
    let e: anyhow::Error = e.into();
    AdlError::new_err(format!("{e:#}"))
}

/// `json.dumps(obj)` parsed as a serde_json value (dicts, lists, numbers, strings).
fn to_json(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    let text: String = py
        .import("json")?
        .call_method1("dumps", (obj,))
        .map_err(|e| AdlError::new_err(format!("not JSON-like data: {e}")))?
        .extract()?;
    serde_json::from_str(&text).map_err(err)
}

/// A serde value as a Python object (through `json.loads`).
fn from_json<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(err)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// `obj` as a C-contiguous float64 numpy array: lists, and arrays of booleans, integers or
/// floats in any layout, are converted; anything else (strings, objects, complex numbers) is an
/// error naming `what`.
fn as_f64_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let not_numbers = |e: PyErr| {
        let message = e.to_string().replace(['\n', '\r'], " ");
        AdlError::new_err(format!("{what}: not an array of numbers ({message})"))
    };
    let numpy = py.import("numpy")?;
    let arr = numpy.call_method1("asarray", (obj,)).map_err(not_numbers)?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        return Err(AdlError::new_err(format!(
            "{what}: an array of {}, not of numbers",
            dtype.str()?
        )));
    }
    numpy
        .call_method1("ascontiguousarray", (arr, "float64"))
        .map_err(not_numbers)
}

/// A 2-D float array (a 1-D one is one row, an empty one, such as `[]`, no rows) as row
/// vectors, naming `what` on error.
fn rows(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec<f64>>> {
    let arr = as_f64_array(py, obj, what)?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    let size: usize = arr.getattr("size")?.extract()?;
    let arr = match ndim {
        1 if size == 0 => arr.call_method1("reshape", (0, 0))?,
        1 => arr.call_method1("reshape", (1, -1))?,
        2 => arr,
        d => {
            return Err(AdlError::new_err(format!(
                "{what}: a {d}-D array, expected 2-D (one row per task)"
            )));
        }
    };
    let a: PyReadonlyArray2<f64> = arr.extract()?;
    let view = a.as_array();
    Ok(view.rows().into_iter().map(|r| r.to_vec()).collect())
}

/// A planning problem: default costs, the tasks (id, rho_pre, cost overrides) and the transfer
/// table.
///
/// `Problem(data)` takes the problem file's format as a dict (or JSON text);
/// `Problem(rho_pre=..., transfer=..., costs=..., ids=..., task_costs=...)` takes arrays.
#[pyclass(module = "adl", name = "Problem", frozen)]
struct PyProblem {
    /// The problem; made by a predictor, it records each task's best library skill.
    problem: Problem,
    /// The names of the library's skills (problems made by a predictor; empty otherwise).
    library: Vec<String>,
}

#[pymethods]
impl PyProblem {
    #[new]
    #[pyo3(signature = (data=None, *, rho_pre=None, transfer=None, costs=None, ids=None, task_costs=None))]
    fn new(
        py: Python<'_>,
        data: Option<&Bound<'_, PyAny>>,
        rho_pre: Option<&Bound<'_, PyAny>>,
        transfer: Option<&Bound<'_, PyAny>>,
        costs: Option<&Bound<'_, PyAny>>,
        ids: Option<Vec<String>>,
        task_costs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if let Some(data) = data {
            if rho_pre.is_some() || transfer.is_some() || ids.is_some() || task_costs.is_some() {
                return Err(AdlError::new_err(
                    "Problem: give either data (a dict) or the arrays, not both",
                ));
            }
            let text = match data.extract::<String>() {
                Ok(text) => text,
                Err(_) => serde_json::to_string(&to_json(py, data)?).map_err(err)?,
            };
            let problem = Problem::from_json_str(&text).map_err(err)?;
            return Ok(Self {
                problem,
                library: Vec::new(),
            });
        }
        let transfer = match transfer {
            Some(t) => rows(py, t, "transfer")?,
            None => Vec::new(),
        };
        let rho: Vec<f64> = match rho_pre {
            Some(r) => {
                let arr = as_f64_array(py, r, "rho_pre")?;
                arr.call_method0("ravel")?.extract::<Vec<f64>>()?
            }
            None => vec![0.0; transfer.len()],
        };
        let costs: Costs = match costs {
            Some(c) => serde_json::from_value(to_json(py, c)?)
                .map_err(|e| AdlError::new_err(format!("costs: {e}")))?,
            None => Costs::PAPER,
        };
        let overrides: Option<Vec<CostOverrides>> = match task_costs {
            Some(t) => Some(
                serde_json::from_value(to_json(py, t)?)
                    .map_err(|e| AdlError::new_err(format!("task_costs: {e}")))?,
            ),
            None => None,
        };
        let problem = Problem::from_tables(costs, rho, transfer, ids, overrides).map_err(err)?;
        Ok(Self {
            problem,
            library: Vec::new(),
        })
    }

    /// Read a problem file (JSON).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| AdlError::new_err(format!("cannot read {}: {e}", path.display())))?;
        let problem = Problem::from_json_str(&text)
            .map_err(|e| AdlError::new_err(format!("{}: {e}", path.display())))?;
        Ok(Self {
            problem,
            library: Vec::new(),
        })
    }

    /// Number of tasks.
    #[getter]
    fn n(&self) -> usize {
        self.problem.n()
    }

    fn __len__(&self) -> usize {
        self.problem.n()
    }

    /// Task ids, in order.
    #[getter]
    fn ids(&self) -> Vec<String> {
        self.problem.tasks.iter().map(|t| t.id.clone()).collect()
    }

    /// rho_pre of each task, shape (n,).
    #[getter]
    fn rho_pre<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.problem.tasks.iter().map(|t| t.rho_pre).collect();
        PyArray1::from_vec(py, v)
    }

    /// The transfer table T[j][i], shape (n, n).
    #[getter]
    fn transfer<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.problem.n();
        // A problem file may hold the table sparsely (`transfer_sparse`): always n x n here.
        let flat: Vec<f64> = self
            .problem
            .dense_transfer()
            .into_iter()
            .flatten()
            .collect();
        PyArray1::from_vec(py, flat)
            .reshape([n, n])
            .map_err(|e| AdlError::new_err(e.to_string()))
    }

    /// The default costs as a dict.
    #[getter]
    fn costs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.problem.costs)
    }

    /// The problem in the problem file's format, as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.problem)
    }

    /// The problem file's JSON text (`cargo xtask plan --problem` reads it).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.problem).map_err(err)
    }

    fn __repr__(&self) -> String {
        format!("Problem(n={})", self.problem.n())
    }
}

/// One task's decision in a plan.
#[pyclass(module = "adl", name = "Decision", frozen, get_all)]
struct PyDecision {
    /// The task's id.
    task: String,
    /// "act", "delegate" or "learn".
    action: String,
    /// For "act": the skill ("pretrained", "pretrained:<library task>" or a learned task's id).
    skill: Option<String>,
    /// For "act": the skill's success probability.
    success: Option<f64>,
    /// Expected cost of the task.
    expected_cost: f64,
}

#[pymethods]
impl PyDecision {
    fn __repr__(&self) -> String {
        format!(
            "Decision(task={:?}, action={:?}, skill={:?}, expected_cost={})",
            self.task, self.action, self.skill, self.expected_cost
        )
    }
}

/// A plan: one decision per task (in task order), the expected cost and how it was obtained.
#[pyclass(module = "adl", name = "Plan", frozen)]
struct PyPlan {
    plan: Plan,
    /// The names of the library's skills, for the plan's text.
    library: std::sync::Arc<Vec<String>>,
}

#[pymethods]
impl PyPlan {
    /// The policy's name ("adl", "ad", "cba:0.2", ..., "adl-free-order").
    #[getter]
    fn policy(&self) -> &str {
        &self.plan.policy
    }
    /// Total expected cost, in the problem's cost unit.
    #[getter]
    fn expected_cost(&self) -> f64 {
        self.plan.expected_cost
    }
    /// "optimal", "gap_limit", "time_limit", "stopped", "rule" or "heuristic".
    #[getter]
    fn status(&self) -> &str {
        self.plan.status.as_str()
    }
    /// Lower bound on the optimum (None for rules).
    #[getter]
    fn bound(&self) -> Option<f64> {
        self.plan.bound
    }
    /// Relative gap (None for rules).
    #[getter]
    fn gap(&self) -> Option<f64> {
        self.plan.gap
    }
    /// Planning time in milliseconds.
    #[getter]
    fn solve_ms(&self) -> f64 {
        self.plan.solve_ms
    }
    /// Free-order plans: the task ids in the order of execution.
    #[getter]
    fn order(&self) -> Option<Vec<String>> {
        self.plan.order.as_ref().map(|order| {
            order
                .iter()
                .map(|&i| self.plan.decisions[i].task.clone())
                .collect()
        })
    }
    /// The action of each task, in task order.
    #[getter]
    fn actions(&self) -> Vec<&'static str> {
        self.plan
            .decisions
            .iter()
            .map(|d| d.action.as_str())
            .collect()
    }
    /// One decision per task, in task order.
    #[getter]
    fn decisions(&self) -> Vec<PyDecision> {
        self.plan
            .decisions
            .iter()
            .map(|d| PyDecision {
                task: d.task.clone(),
                action: d.action.as_str().to_string(),
                skill: self.plan.skill_name(d, &self.library),
                success: d.success,
                expected_cost: d.expected_cost,
            })
            .collect()
    }
    /// The plan as `cargo xtask plan --json` prints it, as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.plan.named(&self.library))
    }
    fn __repr__(&self) -> String {
        format!(
            "Plan(policy={:?}, expected_cost={}, status={:?})",
            self.plan.policy,
            self.plan.expected_cost,
            self.plan.status.as_str()
        )
    }
}

/// Plan `problem` with `policy` ("adl", "ad", "cba:THETA", "alm", "delegate", "greedy",
/// "lagrange", "exact", or "all" for the list the command line compares) in `order` ("given"
/// or "free").
#[pyfunction]
#[pyo3(signature = (problem, policy="adl", order="given", time_limit=None, gap=0.0))]
fn plan<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyProblem>,
    policy: &str,
    order: &str,
    time_limit: Option<f64>,
    gap: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let p = problem.get();
    let order: Order = order.parse().map_err(err)?;
    let options =
        adl_commands::plan::solver_options(time_limit, gap, adl_planner::DEFAULT_MAX_ASSIGNMENTS)
            .map_err(err)?;
    let plans = py
        .detach(|| adl_commands::plan::plan_problem(&p.problem, policy, order, &options))
        .map_err(err)?;
    let library = std::sync::Arc::new(p.library.clone());
    let mut plans: Vec<PyPlan> = plans
        .into_iter()
        .map(|plan| PyPlan {
            plan,
            library: library.clone(),
        })
        .collect();
    if policy == "all" {
        Ok(PyList::new(py, plans)?.into_any())
    } else {
        Ok(Bound::new(py, plans.remove(0))?.into_any())
    }
}

/// A trained precondition model: the probability that a skill learned on a task with features
/// `a` succeeds on a task with features `b`.
#[pyclass(module = "adl", name = "Predictor", frozen)]
struct PyPredictor {
    /// Boxed: the model's tensors ask for 64-byte alignment, more than Python's allocator gives
    /// the object that holds it.
    predictor: Box<adl_precond::Predictor>,
    schema: Option<serde_json::Value>,
    /// The prior of a session's update, from the model's `metrics.json`.
    update: adl_eval::beliefs::UpdatePrior,
}

/// Tasks given as an array (n, k) (ids t1..tn) or in the task-list format (a list of dicts or
/// lists, or a dict with "tasks" and "costs"), as the task-list JSON the command line reads.
fn task_list(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<serde_json::Value> {
    let is_array = obj.hasattr("__array__")? && !obj.is_instance_of::<PyList>();
    if is_array {
        serde_json::to_value(rows(py, obj, what)?).map_err(err)
    } else {
        to_json(py, obj)
    }
}

/// Costs given as a dict, if given.
fn costs_arg(py: Python<'_>, costs: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Costs>> {
    costs
        .map(|c| {
            serde_json::from_value(to_json(py, c)?)
                .map_err(|e| AdlError::new_err(format!("costs: {e}")))
        })
        .transpose()
}

impl PyPredictor {
    /// The tables of feature-vector tasks: the command line's one way
    /// ([`adl_eval::features::feature_tables`]).
    fn tables(
        &self,
        py: Python<'_>,
        tasks: &Bound<'_, PyAny>,
        library: Option<&Bound<'_, PyAny>>,
        costs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<adl_eval::tables::Tables> {
        let tasks = task_list(py, tasks, "tasks")?;
        let library = library.map(|l| task_list(py, l, "library")).transpose()?;
        let costs = costs_arg(py, costs)?;
        let predictor = &self.predictor;
        py.detach(|| adl_eval::features::feature_tables(predictor, &tasks, library.as_ref(), costs))
            .map_err(|e| AdlError::new_err(e.message))
    }
}

#[pymethods]
impl PyPredictor {
    /// Load a model directory (`cargo xtask train` or `adl.train` wrote it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let predictor = adl_data::model::load_model_unchecked(&path).map_err(err)?;
        let schema = adl_data::own_data::recorded_schema(&path).map_err(err)?;
        let update = adl_eval::beliefs::UpdatePrior::of_model(
            predictor.info().spread.as_ref(),
            adl_data::model::skill_offset_sd(&path).map_err(err)?,
        );
        Ok(Self {
            predictor: Box::new(predictor),
            schema,
            update,
        })
    }

    /// Feature names, in input order (k).
    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.predictor.info().feature_names.clone()
    }

    /// (min, max) of each feature.
    #[getter]
    fn feature_ranges(&self) -> Vec<(f64, f64)> {
        self.predictor.info().feature_ranges.clone()
    }

    /// Names of the skill features the model takes (empty for a model of the tasks only).
    #[getter]
    fn skill_feature_names(&self) -> Vec<String> {
        self.predictor.info().skill_feature_names.clone()
    }

    /// The domain the model was trained for.
    #[getter]
    fn domain(&self) -> String {
        self.predictor.info().domain.clone()
    }

    /// The schema of the own data the model was trained on (`schema.json`), or None.
    #[getter]
    fn schema<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.schema.as_ref().map(|s| from_json(py, s)).transpose()
    }

    /// Predicted success of the skill learned on each row of `train_features` run on the same
    /// row of `test_features`: arrays (n, k), or one of them (k,) paired with every row of the
    /// other; returns shape (n,). `skill_features`: the skills' descriptions, (n, s) or (s,),
    /// for a model that takes them (`skill_feature_names`); without them the skills are not
    /// known (a skill a demonstration would teach). With `spread=True`, a pair of arrays:
    /// the predictions and each one's spread (the standard deviation of its error, logits).
    #[pyo3(signature = (train_features, test_features, skill_features=None, spread=false))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        train_features: &Bound<'py, PyAny>,
        test_features: &Bound<'py, PyAny>,
        skill_features: Option<&Bound<'py, PyAny>>,
        spread: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        if spread && self.predictor.info().spread.is_none() {
            return Err(AdlError::new_err(
                "spread: the model has no fitted spread (it was trained before spreads were; train it anew)",
            ));
        }
        let k = self.predictor.features();
        let a_arr = as_f64_array(py, train_features, "train_features")?;
        let b_arr = as_f64_array(py, test_features, "test_features")?;
        let shape = |arr: &Bound<'py, PyAny>, what: &str| -> PyResult<(usize, Option<usize>)> {
            let s: Vec<usize> = arr.getattr("shape")?.extract()?;
            match s.as_slice() {
                [w] if *w == k => Ok((1, None)),
                [n, w] if *w == k => Ok((*n, Some(*n))),
                _ => Err(AdlError::new_err(format!(
                    "{what}: shape {s:?}, expected (n, {k}) or ({k},) for the model's {k} features ({})",
                    self.predictor.info().feature_names.join(", ")
                ))),
            }
        };
        let (na, ra) = shape(&a_arr, "train_features")?;
        let (nb, rb) = shape(&b_arr, "test_features")?;
        let n = match (ra, rb) {
            (Some(x), Some(y)) if x != y => {
                return Err(AdlError::new_err(format!(
                    "train_features has {x} rows, test_features {y}"
                )));
            }
            _ => na.max(nb),
        };
        let sk = self.predictor.skill_features();
        let skills: Option<(Vec<f64>, usize)> = match skill_features {
            None => None,
            Some(_) if sk == 0 => {
                return Err(AdlError::new_err(
                    "skill_features: the model takes none (it was trained with --inputs tasks, or on a domain that describes no skill)",
                ));
            }
            Some(d) => {
                let arr = as_f64_array(py, d, "skill_features")?;
                let s: Vec<usize> = arr.getattr("shape")?.extract()?;
                let rows = match s.as_slice() {
                    [w] if *w == sk => 1,
                    [r, w] if *w == sk && (*r == n || n == 1) => *r,
                    _ => {
                        return Err(AdlError::new_err(format!(
                            "skill_features: shape {s:?}, expected ({n}, {sk}) or ({sk},) for the model's {sk} skill features ({})",
                            self.predictor.info().skill_feature_names.join(", ")
                        )));
                    }
                };
                let flat: PyReadonlyArray2<f64> =
                    arr.call_method1("reshape", (-1, sk))?.extract()?;
                Some((flat.as_slice().map_err(err)?.to_vec(), rows))
            }
        };
        let n = skills.as_ref().map_or(n, |(_, rows)| n.max(*rows));
        let a = a_arr.call_method1("reshape", (-1, k))?;
        let b = b_arr.call_method1("reshape", (-1, k))?;
        let a: PyReadonlyArray2<f64> = a.extract()?;
        let b: PyReadonlyArray2<f64> = b.extract()?;
        let (a, b) = (a.as_slice().map_err(err)?, b.as_slice().map_err(err)?);
        let pairs: Vec<adl_precond::Described<'_>> = (0..n)
            .map(|i| {
                let (ia, ib) = (if na == 1 { 0 } else { i }, if nb == 1 { 0 } else { i });
                let skill = skills.as_ref().map(|(d, rows)| {
                    let r = if *rows == 1 { 0 } else { i };
                    &d[r * sk..(r + 1) * sk]
                });
                (&a[ia * k..(ia + 1) * k], &b[ib * k..(ib + 1) * k], skill)
            })
            .collect();
        let predictor = &self.predictor;
        let out = py
            .detach(|| predictor.predict_spread(&pairs))
            .map_err(err)?;
        let p = PyArray1::from_vec(py, out.iter().map(|x| x.p).collect());
        if spread {
            let sd = PyArray1::from_vec(py, out.iter().map(|x| x.sd.unwrap_or(f64::NAN)).collect());
            Ok((p, sd).into_pyobject(py)?.into_any())
        } else {
            Ok(p.into_any())
        }
    }

    /// How sure the model is ({"scale", "floor", "dof", "skills"}: the spread of a prediction
    /// is sqrt((scale m)^2 + floor^2) logits, m the ensemble members' logit standard
    /// deviation; its skill's standardised offset a Student t with dof degrees of freedom, a
    /// normal for None), or None for a model without a fitted spread.
    #[getter]
    fn spread<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.predictor
            .info()
            .spread
            .as_ref()
            .map(|s| from_json(py, s))
            .transpose()
    }

    /// Members of the model's deep ensemble (1: one network).
    #[getter]
    fn ensemble(&self) -> usize {
        self.predictor.info().config.ensemble
    }

    /// The transfer table: entry [i, j] is the predicted success of the skill learned on row i
    /// of `train_features` (m, k) run on row j of `test_features` (n, k); shape (m, n).
    fn transfer_matrix<'py>(
        &self,
        py: Python<'py>,
        train_features: &Bound<'py, PyAny>,
        test_features: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = rows(py, train_features, "train_features")?;
        let b = rows(py, test_features, "test_features")?;
        let predictor = &self.predictor;
        let m = py
            .detach(|| predictor.transfer_matrix(&a, &b))
            .map_err(err)?;
        if m.is_empty() {
            // No training task: shape (0, n), which a list of no rows cannot tell.
            return Ok(PyArray2::zeros(py, [0, b.len()], false));
        }
        PyArray2::from_vec2(py, &m).map_err(|e| AdlError::new_err(e.to_string()))
    }

    /// The planning problem of `tasks` (in order) for a robot whose pretrained skills were
    /// learned on `library`, the model filling rho_pre and T exactly as `cargo xtask plan
    /// --tasks-file F --library L` does. `tasks` and `library`: an array (n, k) or the task-list
    /// format of the command line (a list of {"id", "features", "costs"} dicts or of lists, or
    /// a dict with "tasks" and "costs"). `costs`: the default costs (dict rob, hum, fail, demo)
    /// [default: the task list's "costs", else the paper's 10, 100, 100, 200].
    #[pyo3(signature = (tasks, library=None, costs=None))]
    fn problem(
        &self,
        py: Python<'_>,
        tasks: &Bound<'_, PyAny>,
        library: Option<&Bound<'_, PyAny>>,
        costs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyProblem> {
        let tables = self.tables(py, tasks, library, costs)?;
        let problem = tables.problem_of_all().map_err(err)?;
        Ok(PyProblem {
            problem,
            library: tables.library_names(),
        })
    }

    /// A planning session of `tasks` (in order) for a robot whose pretrained skills were
    /// learned on `library` (both as for `problem`), the model filling every skill's
    /// predictions; `policy` and `update` as for `Session`.
    #[pyo3(signature = (tasks, library=None, costs=None, policy="adl-replan", update=true, time_limit=None, gap=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn session(
        &self,
        py: Python<'_>,
        tasks: &Bound<'_, PyAny>,
        library: Option<&Bound<'_, PyAny>>,
        costs: Option<&Bound<'_, PyAny>>,
        policy: &str,
        update: bool,
        time_limit: Option<f64>,
        gap: f64,
    ) -> PyResult<PySession> {
        let tables = self.tables(py, tasks, library, costs)?;
        PySession::open(
            tables,
            policy,
            update.then_some(self.update),
            time_limit,
            gap,
        )
    }

    fn __repr__(&self) -> String {
        let info = self.predictor.info();
        format!(
            "Predictor(domain={:?}, features={:?})",
            info.domain, info.feature_names
        )
    }
}

/// Train the precondition model on a lab's own CSV of pairs (as `cargo xtask train --pairs`)
/// and write the model directory `out`; returns the content of its `metrics.json` as a dict.
/// `features` names the features (default columns), or `schema` is a schema file (TOML or
/// JSON); with neither, the schema file beside the CSV is used.
#[pyfunction]
#[pyo3(signature = (pairs, out, *, features=None, schema=None, seed=None, hidden=None, epochs=None, lr=None, progress=false))]
#[allow(clippy::too_many_arguments)]
fn train<'py>(
    py: Python<'py>,
    pairs: PathBuf,
    out: PathBuf,
    features: Option<Vec<String>>,
    schema: Option<PathBuf>,
    seed: Option<u64>,
    hidden: Option<usize>,
    epochs: Option<usize>,
    lr: Option<f64>,
    progress: bool,
) -> PyResult<Bound<'py, PyAny>> {
    use adl_commands::train::{OwnData, TrainRequest};
    let request = TrainRequest {
        out: Some(out),
        overrides: adl_data::model::TrainOverrides {
            seed,
            hidden,
            epochs,
            lr,
            ..Default::default()
        },
        own: Some(OwnData {
            pairs,
            features,
            schema,
        }),
        ..Default::default()
    };
    let report = py
        .detach(|| {
            adl_commands::train::train(&request, &mut |event| {
                if progress && let Some(line) = event.describe() {
                    eprintln!("{line}");
                }
            })
        })
        .map_err(err)?;
    let metrics = report.metrics;
    from_json(py, &metrics)
}

/// Patch the trained model in `base` with a CSV of outcomes (as `cargo xtask train --base BASE
/// --pairs PAIRS`: a logit shift, and with `form="affine"` a slope, fitted on them) and write
/// the patched model directory `out` (it may be `base`); returns its `patch.json` (what the fit
/// found, the log loss before and after) as a dict. `features` or `schema` say how to read the
/// CSV (default: the base's feature names with the default columns, as `session --record`
/// writes them).
#[pyfunction]
#[pyo3(signature = (base, pairs, out, *, features=None, schema=None, form="shift"))]
fn patch<'py>(
    py: Python<'py>,
    base: PathBuf,
    pairs: PathBuf,
    out: PathBuf,
    features: Option<Vec<String>>,
    schema: Option<PathBuf>,
    form: &str,
) -> PyResult<Bound<'py, PyAny>> {
    use adl_commands::train::{OwnData, PatchRequest};
    let request = PatchRequest {
        base,
        own: OwnData {
            pairs,
            features,
            schema,
        },
        out: Some(out),
        form: adl_commands::train::PatchForm::parse(form).ok_or_else(|| {
            AdlError::new_err(format!("form {form:?}: expected \"shift\" or \"affine\""))
        })?,
    };
    let (_, report) = py
        .detach(|| adl_commands::train::patch(&request))
        .map_err(err)?;
    from_json(py, &report)
}

/// A planning session a robot drives: `next()` gives the next decision, `observe(task,
/// success)` what happened; with a re-planning policy the remaining tasks are planned again
/// after every outcome, the success estimates updated (`update`).
#[pyclass(module = "adl", name = "Session")]
struct PySession {
    session: adl_eval::session::Session,
}

impl PySession {
    fn open(
        tables: adl_eval::tables::Tables,
        policy: &str,
        update: Option<adl_eval::beliefs::UpdatePrior>,
        time_limit: Option<f64>,
        gap: f64,
    ) -> PyResult<PySession> {
        let options = adl_commands::plan::solver_options(time_limit, gap, 0).map_err(err)?;
        let session =
            adl_eval::session::Session::new(tables, policy, update, options).map_err(err)?;
        Ok(PySession { session })
    }
}

#[pymethods]
impl PySession {
    /// A session of `problem` (an `adl.Problem`; its library is one skill, `pretrained`), with
    /// `policy` "adl-replan" (default), "adl-replan-free-order", "adl" or "adl-free-order";
    /// `update=False` keeps the model's predictions.
    #[new]
    #[pyo3(signature = (problem, policy="adl-replan", update=true, time_limit=None, gap=0.0))]
    fn new(
        problem: &Bound<'_, PyProblem>,
        policy: &str,
        update: bool,
        time_limit: Option<f64>,
        gap: f64,
    ) -> PyResult<Self> {
        let tables = adl_eval::tables::Tables::from_problem(&problem.get().problem);
        PySession::open(
            tables,
            policy,
            update.then_some(adl_eval::beliefs::UpdatePrior::DEFAULT),
            time_limit,
            gap,
        )
    }

    /// The next decision as a dict (`task`, `action`, `skill`, `success`, `expected_cost`,
    /// `remaining`), the same until its outcome is observed; `None` when every task is done.
    fn next<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let session = &mut self.session;
        let next = py.detach(|| session.next()).map_err(err)?;
        next.map(|d| {
            from_json(
                py,
                &serde_json::json!({
                    "task": d.task,
                    "action": d.action.as_str(),
                    "skill": d.skill.map(|s| self.session.tables.skill_name(s)),
                    "success": d.success,
                    "expected_cost": d.expected_cost,
                    "remaining": self.session.remaining().len(),
                }),
            )
        })
        .transpose()
    }

    /// Record the outcome of the decision for `task`: `success` for an act; nothing for a
    /// learn (the demonstration was given) or a delegate. Returns the task's cost.
    #[pyo3(signature = (task, success=None))]
    fn observe(&mut self, task: &str, success: Option<bool>) -> PyResult<f64> {
        Ok(self.session.observe(task, success).map_err(err)?.cost)
    }

    /// What the tasks done so far cost.
    #[getter]
    fn total_cost(&self) -> f64 {
        self.session.total_cost()
    }

    /// Whether every task is done.
    #[getter]
    fn done(&self) -> bool {
        self.session.is_done()
    }

    /// The session as JSON (the command line's `--state` file).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.session).map_err(err)
    }

    /// A session saved by `to_json` (or the command line's `--state`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let session = serde_json::from_str(text)
            .map_err(|e| AdlError::new_err(format!("not a session state: {e}")))?;
        Ok(PySession { session })
    }
}

/// The domains the commands run (`cargo xtask ... --domain NAME`), each with its defaults, as
/// dicts, the default first.
#[pyfunction]
fn domains<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    from_json(py, &adl_commands::domains::all())
}

/// The `adl` module.
#[pymodule]
fn adl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("AdlError", m.py().get_type::<AdlError>())?;
    m.add_class::<PyProblem>()?;
    m.add_class::<PyPlan>()?;
    m.add_class::<PyDecision>()?;
    m.add_class::<PyPredictor>()?;
    m.add_class::<PySession>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(patch, m)?)?;
    m.add_function(wrap_pyfunction!(domains, m)?)?;
    Ok(())
}
