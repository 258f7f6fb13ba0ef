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

from . import _swc
from ._swc import Controller, ControllerError, SpecError, load, synth

__all__ = [
    "check",
    "synth",
    "load",
    "simulate",
    "Controller",
    "Report",
    "Simulation",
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
    ``swc simulate -o traj.csv`` writes it.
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
) -> Simulation:
    """Runs the closed loop of ``swc simulate spec ctrl --from x0 --steps steps``.

    The controller must be the spec's (checked as the CLI checks it). Without ``plant`` the
    plant is the spec's own (the exact affine flow, or the reference integrator for nonlinear
    modes; disturbances and measurement noise as the CLI's defaults, from ``seed``). With
    ``plant``, ``plant(x, mode, dt)`` is the state after ``dt`` = τs in mode ``mode`` (its
    name) from ``x`` (a float64 array): the loop is closed around your model, and every
    guarantee is still checked at every instant. ``mode`` is the current mode at the start.
    A start outside the winning set raises ValueError with the CLI's message.
    """
    d = _swc.simulate_raw(spec, controller, [float(v) for v in x0], int(steps), plant, mode, seed)
    return Simulation(modes=controller.modes, **d)
