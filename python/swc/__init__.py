"""swc from Python: check specs, synthesize, load, query and simulate switching controllers.

The package calls the swc library (the Rust crate in this repository) through its extension
module ``swc._swc``; every answer is the library's own, as the ``swc`` command gives it.

    import swc
    ctl = swc.synth("specs/boost.sw")              # or swc.load("boost.bin")
    ctl.choose([1.55, 5.75], current_mode="1")     # the refined controller's decision
    ctl.winning(states)                            # an (N, 2) array: vectorised in Rust

See docs/python.md for the whole API and a worked example.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _plot, _swc
from ._swc import Controller, ControllerError, SpecError, load, synth

__all__ = [
    "check",
    "synth",
    "load",
    "simulate",
    "Controller",
    "Report",
    "Simulation",
    "DtControlData",
    "SpecError",
    "ControllerError",
]

__version__ = _swc.__version__

SpecLike = Union[str, "os.PathLike[str]"]


class Report:
    """What ``swc check --json`` reports on a spec, as attributes and as the dict ``.json``.

    Attributes (``None`` where the spec's kind has no such fact, e.g. on cells): ``system``,
    ``theorem``, ``eta``, ``epsilon``, ``flow_error`` (e), ``kappa`` (the κ used),
    ``kappa_per_mode`` (dict mode name → κ_p), ``lattice_points``, ``lattice_shape``,
    ``lattice_spacing``, ``symbolic_states``, ``memory_estimate_bytes``, ``abstraction``,
    ``dwell_steps``, ``mode_names``. ``.json`` holds every key (docs/check-json.md).
    """

    def __init__(self, data: Dict[str, Any]):
        self.json: Dict[str, Any] = data
        g = data.get
        self.system: Optional[str] = g("system")
        self.theorem: Any = g("theorem")
        self.eta: Optional[float] = g("eta")
        self.epsilon: Optional[float] = g("epsilon")
        self.flow_error: Optional[float] = g("flow_error")
        self.e: Optional[float] = self.flow_error
        self.kappa: Optional[float] = g("kappa")
        self.mode_names: List[str] = list(g("mode_names") or [])
        per_mode = g("kappa_per_mode")
        self.kappa_per_mode: Optional[Dict[str, float]] = (
            dict(zip(self.mode_names, per_mode)) if per_mode is not None else None
        )
        self.lattice_points: Optional[int] = g("lattice_points")
        self.lattice_shape: Optional[List[int]] = g("lattice_shape")
        self.lattice_spacing: Optional[float] = g("lattice_spacing")
        self.symbolic_states: Optional[int] = g("symbolic_states")
        self.memory_estimate_bytes: Optional[int] = g("memory_estimate_bytes")
        self.abstraction: Optional[str] = g("abstraction")
        self.dwell_steps: Optional[int] = g("dwell_steps")

    def __repr__(self) -> str:
        return (
            f"<swc.Report {self.system}: η = {self.eta}, ε = {self.epsilon}, "
            f"{self.lattice_points} lattice points, {self.symbolic_states} symbolic states, "
            f"~{self.memory_estimate_bytes} bytes>"
        )


def check(spec: SpecLike, abstraction: str = "auto", max_memory: Union[int, str, None] = None) -> Report:
    """Checks a spec as ``swc check`` does and returns its :class:`Report`.

    ``spec`` is a path (str ending in ``.sw``, an existing file, or os.PathLike) or the spec's
    text. ``abstraction`` ("auto", "stored", "implicit") and ``max_memory`` (bytes, or a size
    like "2G") are the CLI's ``--abstraction`` and ``--max-memory``. A rejected spec raises
    :class:`SpecError` with the CLI's diagnostic (``.message``, ``.line``, ``.column``).
    """
    return Report(_swc.check_json(spec, abstraction, max_memory))


@dataclass
class Simulation:
    """A closed-loop run (``swc.simulate``): one row per sampling instant.

    ``t`` (K,), ``x`` (K, n) the plant's states, ``q`` (K, n) the symbolic states' lattice
    points, ``mode`` (K,) the mode applied from each instant (an index into ``modes``),
    ``counter`` (K,) the periods since the last switch, ``distance`` (K,) ‖x − q‖;
    ``violation`` the first broken guarantee (None: every check held) and ``ok``;
    ``reached`` / ``bound`` the period the target was reached and the promised bound;
    ``visits`` the samples at the goal; ``outside_written`` how many samples were outside the
    boxes as written (a warning under ``guarantee lattice``);
    ``guarantees`` what the spec guarantees (the ``guaranteed`` and
    ``guaranteed_between_samples`` objects of ``swc check --json``); ``csv`` the run as
    ``swc simulate -o traj.csv`` writes it; ``report`` what ``swc simulate`` prints for the
    run, line for line (a broken guarantee, which the CLI writes to stderr, is its last line).
    """

    t: np.ndarray
    x: np.ndarray
    q: np.ndarray
    mode: np.ndarray
    counter: np.ndarray
    distance: np.ndarray
    modes: List[str]
    violation: Optional[str]
    reached: Optional[int]
    bound: Optional[int]
    visits: List[int]
    outside_written: int
    epsilon: float
    guarantees: Dict[str, Any] = field(repr=False)
    csv: str = field(repr=False)
    report: str = field(repr=False)

    @property
    def ok(self) -> bool:
        """Whether every guarantee held at every instant of the run."""
        return self.violation is None


def simulate(
    spec: SpecLike,
    controller: Controller,
    x0: Sequence[float],
    steps: int,
    plant: Optional[Callable[[np.ndarray, str, float], Sequence[float]]] = None,
    mode: Union[str, int, None] = None,
    seed: int = 0,
    disturbance: Optional[str] = None,
    noise: Optional[str] = None,
    dense: int = 1,
) -> Simulation:
    """Runs the closed loop of ``swc simulate spec ctrl --from x0 --steps steps``.

    The controller must be the spec's (checked as the CLI checks it). Without ``plant`` the
    plant is the spec's own (the exact affine flow, or the reference integrator for nonlinear
    modes). ``disturbance`` and ``noise`` are the CLI's ``--disturbance random|worst|zero``
    and ``--noise random|zero``, ``seed`` its ``--seed`` and ``dense`` its ``--dense`` (points
    per period checked between the samples); ``None`` is the CLI's default: random where the
    spec has a ``disturbance`` box (a ``measurement error``), else zero. With ``plant``,
    ``plant(x, mode, dt)`` is the state after ``dt`` = τs in mode ``mode`` (its name) from
    ``x`` (a float64 array): the loop is closed around your model (its disturbance is yours:
    ``disturbance`` and ``noise`` must then be None or "zero"), and every guarantee is still
    checked at every instant. ``mode`` is the current mode at the start. A start outside the
    winning set raises ValueError with the CLI's message. The result's ``report`` is what the
    CLI prints.
    """
    d = _swc.simulate_raw(
        spec, controller, [float(v) for v in x0], int(steps), plant, mode, int(seed),
        disturbance, noise, int(dense),
    )
    return Simulation(modes=controller.modes, **d)


@dataclass
class DtControlData:
    """A controller as dtControl's SCOTS loader (``ScotsDatasetLoader``) builds its dataset
    from the controller's SCOTS file (``to_scots``): one row per winning state.

    ``x`` (W, n) float64, the states' coordinates (lattice points k·h, or cells' centres; dtControl
    computes them as float32 from the file); ``y`` (W, m) int32, the allowed modes' labels,
    label p + 1 for mode p (the SCOTS input value p + 1), padded with −1; ``x_metadata``
    (``variables``, ``categorical``, ``state_mapping`` — the states' SCOTS indices, i.e. lattice
    point indices —, ``min_outer`` / ``max_outer`` the grid's first and last point,
    ``min_inner`` / ``max_inner`` the winning states' bounds, ``step_size``); ``y_metadata``
    (``variables``, ``min``, ``max``, ``step_size``, ``num_rows``, ``num_flattened``);
    ``index_to_actual`` label → input value. ``modes`` names the modes (mode p: label p + 1).
    ``as_tuple()`` is the loader's return value, ``(x, x_metadata, y, y_metadata,
    index_to_actual)``, so that a dtControl dataset can be filled without a file::

        from dtcontrol.dataset.single_output_dataset import SingleOutputDataset
        ds = SingleOutputDataset("boost.scs")   # the name dtControl reports; nothing is read
        ds.x, ds.x_metadata, ds.y, ds.y_metadata, ds.index_to_actual = ctl.to_dtcontrol().as_tuple()
    """

    x: np.ndarray
    y: np.ndarray
    x_metadata: Dict[str, Any]
    y_metadata: Dict[str, Any]
    index_to_actual: Dict[int, float]
    modes: List[str]

    def as_tuple(self):
        """``(x, x_metadata, y, y_metadata, index_to_actual)``, as dtControl's loaders return."""
        return (self.x, self.x_metadata, self.y, self.y_metadata, self.index_to_actual)


def _to_dtcontrol(
    self: Controller, current_mode: Union[str, int, None] = None, counter: Optional[int] = None
) -> DtControlData:
    """The dataset dtControl builds from this controller's SCOTS file (a :class:`DtControlData`).

    dtControl reads SCOTS files (``to_scots``; bench/dtcontrol.md runs it on them); this is
    the same data in memory, for dtControl's Python API or any other learner, without a file
    round trip. With a dwell time SCOTS holds one file per (current mode, counter), and so
    does this: give ``current_mode`` and ``counter`` (0 … N − 1).
    """
    d = self._dtcontrol(current_mode, None if counter is None else int(counter))
    return DtControlData(modes=self.modes, **d)


def _controller_plot(
    self: Controller,
    ax: Any = None,
    *,
    trajectory: Any = None,
    spec: Optional[SpecLike] = None,
    axes: Optional[Sequence[str]] = None,
    at: Optional[Dict[str, float]] = None,
    panel: Union[int, str, None] = None,
    legend: bool = True,
) -> Any:
    """Draws the controller map of ``swc plot`` with matplotlib and returns the Axes.

    The same picture: the lattice cells coloured by the modes allowed there (two modes: the
    paper's greys; more: a colour per set), with a dwell time one panel per current mode and
    the lazy controller's; the goal (0 steps) outlined, dashed; the spec's boxes (safe
    outlined, avoid hatched, the target) — a synthesized controller's own spec, or ``spec``
    (which must be the controller's, as ``swc plot --spec``); ``trajectory`` (a
    :class:`Simulation`, or a pair ``(x, mode)``) drawn on it in the colour of each period's
    mode. ``axes`` (two state names) and ``at`` ({name: value}) pick the slice of a larger
    controller (``--axes``, ``--at``). ``ax``: draw into it (one panel: choose it with
    ``panel``, an index or caption, or give one Axes per panel); else a new figure. Returns
    the Axes, or a list of them for several panels. Needs matplotlib (ImportError if it is
    not installed).
    """
    return _plot.plot(self, ax, trajectory=trajectory, spec=spec, axes=axes, at=at, panel=panel,
                      legend=legend)


Controller.plot = _controller_plot
Controller.to_dtcontrol = _to_dtcontrol
