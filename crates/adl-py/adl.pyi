"""Act, Delegate or Learn: plan which tasks a robot acts on, delegates to a human, or learns from a
demonstration, with a learned precondition model filling the planning tables.

Errors raise :class:`AdlError` (a ``ValueError``) with the one-line message the command line
prints after ``error:``.
"""

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

__version__: str

_ArrayLike = npt.ArrayLike
_Path = str | PathLike[str]
_Costs = Mapping[str, float]
# A task list: an array (n, k), a list of {"id", "features", "costs"} dicts or of feature lists,
# or a dict {"tasks": [...], "costs": {...}} (the format of `cargo xtask plan --tasks-file`).
_Tasks = _ArrayLike | Sequence[Mapping[str, Any] | Sequence[float]] | Mapping[str, Any]

class AdlError(ValueError):
    """An error of adl: one line naming the field, row or column."""

class Problem:
    """A planning problem: default costs, tasks (id, rho_pre, cost overrides), transfer table.

    ``Problem(data)`` takes the problem file's format as a dict or JSON text::

        Problem({"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
                 "tasks": [{"id": "t1", "rho_pre": 0.2}, {"id": "t2"}],
                 "transfer": [[0, 0.9], [0, 0]]})

    ``Problem(rho_pre=..., transfer=..., costs=..., ids=..., task_costs=...)`` takes arrays:
    ``rho_pre`` (n,), ``transfer`` (n, n) with ``transfer[j][i]`` the success on task i of the
    skill learned on task j, ``costs`` the default costs (default the paper's 10, 100, 100,
    200), ``ids`` (default t1..tn) and ``task_costs`` a list of per-task overrides.
    """

    def __init__(
        self,
        data: Mapping[str, Any] | str | None = None,
        *,
        rho_pre: _ArrayLike | None = None,
        transfer: _ArrayLike | None = None,
        costs: _Costs | None = None,
        ids: Sequence[str] | None = None,
        task_costs: Sequence[_Costs] | None = None,
    ) -> None: ...
    @staticmethod
    def load(path: _Path) -> Problem:
        """Read a problem file (JSON)."""
    @property
    def n(self) -> int:
        """Number of tasks."""
    @property
    def ids(self) -> list[str]:
        """Task ids, in order."""
    @property
    def rho_pre(self) -> npt.NDArray[np.float64]:
        """rho_pre of each task, shape (n,)."""
    @property
    def transfer(self) -> npt.NDArray[np.float64]:
        """The transfer table, shape (n, n)."""
    @property
    def costs(self) -> dict[str, float]:
        """The default costs."""
    def to_dict(self) -> dict[str, Any]:
        """The problem in the problem file's format."""
    def to_json(self) -> str:
        """The problem file's JSON text (``cargo xtask plan --problem`` reads it)."""
    def __len__(self) -> int: ...

class Decision:
    """One task's decision."""

    @property
    def task(self) -> str: ...
    @property
    def action(self) -> Literal["act", "delegate", "learn"]: ...
    @property
    def skill(self) -> str | None:
        """For an act: "pretrained", "pretrained:<library task>" or the learned task's id."""
    @property
    def success(self) -> float | None:
        """For an act: the skill's success probability."""
    @property
    def expected_cost(self) -> float: ...

class Plan:
    """A plan: one decision per task (in task order), its expected cost and status."""

    @property
    def policy(self) -> str: ...
    @property
    def expected_cost(self) -> float: ...
    @property
    def status(self) -> Literal["optimal", "gap_limit", "time_limit", "stopped", "rule", "heuristic"]: ...
    @property
    def bound(self) -> float | None: ...
    @property
    def gap(self) -> float | None: ...
    @property
    def solve_ms(self) -> float: ...
    @property
    def order(self) -> list[str] | None:
        """Free-order plans: the task ids in the order of execution (learned first)."""
    @property
    def actions(self) -> list[Literal["act", "delegate", "learn"]]: ...
    @property
    def decisions(self) -> list[Decision]: ...
    def to_dict(self) -> dict[str, Any]:
        """The plan as ``cargo xtask plan --json`` prints it."""

@overload
def plan(
    problem: Problem,
    policy: Literal["all"],
    order: Literal["given", "free"] = "given",
    time_limit: float | None = None,
    gap: float = 0.0,
) -> list[Plan]: ...
@overload
def plan(
    problem: Problem,
    policy: str = "adl",
    order: Literal["given", "free"] = "given",
    time_limit: float | None = None,
    gap: float = 0.0,
) -> Plan:
    """Plan with a policy: "adl" (the MIP), "ad", "cba:THETA", "alm", "delegate", "greedy",
    "lagrange" (local search with a certified Lagrangian bound), "exact" (n <= 20) or "all";
    ``order="free"`` lets adl, greedy, lagrange and exact choose the order.
    ``time_limit`` (seconds) and ``gap`` (relative MIP gap) apply to adl."""

class Predictor:
    """A trained precondition model: the probability that a skill learned on a task with features
    a succeeds on a task with features b."""

    @staticmethod
    def load(path: _Path) -> Predictor:
        """Load a model directory (written by ``cargo xtask train`` or :func:`train`)."""
    @property
    def feature_names(self) -> list[str]: ...
    @property
    def feature_ranges(self) -> list[tuple[float, float]]: ...
    @property
    def skill_feature_names(self) -> list[str]:
        """The skill features the model takes (empty for a model of the tasks only)."""
    @property
    def domain(self) -> str: ...
    @property
    def schema(self) -> dict[str, Any] | None:
        """The own-data schema the model was trained with (``schema.json``), or None."""
    @overload
    def predict(
        self,
        train_features: _ArrayLike,
        test_features: _ArrayLike,
        skill_features: _ArrayLike | None = None,
        spread: Literal[False] = False,
    ) -> npt.NDArray[np.float64]: ...
    @overload
    def predict(
        self,
        train_features: _ArrayLike,
        test_features: _ArrayLike,
        skill_features: _ArrayLike | None = None,
        *,
        spread: Literal[True],
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def predict(
        self,
        train_features: _ArrayLike,
        test_features: _ArrayLike,
        skill_features: _ArrayLike | None = None,
        spread: bool = False,
    ) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Success of the skill learned on each row of ``train_features`` run on the same row of
        ``test_features``: arrays (n, k), or one of them (k,); returns (n,). ``skill_features``:
        the skills' descriptions, (n, s) or (s,), for a model that takes them
        (``skill_feature_names``); without them the skills are not known yet. With
        ``spread=True``: (predictions, spreads), each spread the standard deviation of that
        prediction's error in logits (an error for a model without a fitted spread)."""
    @property
    def spread(self) -> dict[str, Any] | None:
        """The fitted spread {"scale", "floor", "dof", "skills"}, or None."""
    @property
    def ensemble(self) -> int:
        """Members of the deep ensemble (1: one network)."""
    def transfer_matrix(self, train_features: _ArrayLike, test_features: _ArrayLike) -> npt.NDArray[np.float64]:
        """Entry [i, j]: the skill learned on row i of (m, k) run on row j of (n, k); (m, n)."""
    def problem(self, tasks: _Tasks, library: _Tasks | None = None, costs: _Costs | None = None) -> Problem:
        """The planning problem of ``tasks`` for a robot whose pretrained skills were learned on
        ``library``, as ``cargo xtask plan --tasks-file F --library L`` makes it."""
    def session(
        self,
        tasks: _Tasks,
        library: _Tasks | None = None,
        costs: _Costs | None = None,
        policy: Literal["adl-replan", "adl-replan-free-order", "adl", "adl-free-order"] = "adl-replan",
        update: bool = True,
        time_limit: float | None = None,
        gap: float = 0.0,
    ) -> Session:
        """A planning session of ``tasks`` (as ``cargo xtask session --tasks-file F --library L``),
        the model filling every library skill's predictions."""

def train(
    pairs: _Path,
    out: _Path,
    *,
    features: Sequence[str] | None = None,
    schema: _Path | None = None,
    seed: int | None = None,
    hidden: int | None = None,
    epochs: int | None = None,
    lr: float | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Train on an own-data CSV (as ``cargo xtask train --pairs``), write the model directory
    ``out`` and return its ``metrics.json``."""

def patch(
    base: _Path,
    pairs: _Path,
    out: _Path,
    *,
    features: Sequence[str] | None = None,
    schema: _Path | None = None,
    form: Literal["shift", "affine"] = "shift",
) -> dict[str, Any]:
    """Patch the trained model ``base`` with a CSV of outcomes (as ``cargo xtask train --base
    BASE --pairs PAIRS``: a logit ``shift``, and with ``form="affine"`` a ``slope``, fitted on
    them, applied to every prediction last), write the patched model directory ``out`` (it may be ``base``) and return
    its ``patch.json``: ``form``, ``fitted`` (``shift``, ``slope``, ``outcomes``), ``patch`` (composed with
    the base's own), ``observed_rate``, ``predicted_before``/``_after`` and the log loss of the
    outcomes before and after, in sample and cross-validated by skill. The CSV: columns
    ``train_<f>`` and ``test_<f>`` of the base's features, ``success`` (or ``successes`` and
    ``trials``), ``train_task`` naming the skill, and ``skill_<name>`` where the skill's
    description is known (``adl session --record`` writes it)."""

def domains() -> list[dict[str, Any]]:
    """The domains the commands run (``cargo xtask <command> --domain NAME``), the default
    first, each with its defaults: ``name``, ``title``, ``about``, the directories ``scenes``,
    ``data``, ``model`` and ``figure_out``, Algorithm 1's ``m``, ``n`` (``None``: the whole
    ground set) and ``trials``, the validation ``split`` and the ``figure`` settings."""

class Session:
    """A planning session a robot drives: ``next()`` gives the next decision, ``observe(task,
    success)`` what happened; with a re-planning policy the remaining tasks are planned again
    after every outcome and the success estimates updated (``update``)."""
    def __init__(
        self,
        problem: Problem,
        policy: Literal["adl-replan", "adl-replan-free-order", "adl", "adl-free-order"] = "adl-replan",
        update: bool = True,
        time_limit: float | None = None,
        gap: float = 0.0,
    ) -> None: ...
    def next(self) -> dict[str, Any] | None:
        """The next decision (``task``, ``action``, ``skill``, ``success``, ``expected_cost``,
        ``remaining``), the same until observed; ``None`` when every task is done."""
    def observe(self, task: str, success: bool | None = None) -> float:
        """Record the outcome for ``task`` (``success`` for an act); returns the task's cost."""
    @property
    def total_cost(self) -> float: ...
    @property
    def done(self) -> bool: ...
    def to_json(self) -> str:
        """The session as JSON (the command line's ``--state`` file)."""
    @staticmethod
    def from_json(text: str) -> Session: ...
