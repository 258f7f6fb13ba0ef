import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

SpecLike = Union[str, os.PathLike[str]]
StateLike = Union[Sequence[float], npt.NDArray[np.float64]]
ModeLike = Union[str, int]

class SpecError(ValueError):
    message: str
    line: int
    column: int
    errors: List[Dict[str, Any]]
    rendered: str

class ControllerError(ValueError): ...

class Report:
    json: Dict[str, Any]
    system: Optional[str]
    theorem: Any
    eta: Optional[float]
    epsilon: Optional[float]
    flow_error: Optional[float]
    e: Optional[float]
    kappa: Optional[float]
    kappa_per_mode: Optional[Dict[str, float]]
    mode_names: List[str]
    lattice_points: Optional[int]
    lattice_shape: Optional[List[int]]
    lattice_spacing: Optional[float]
    symbolic_states: Optional[int]
    memory_estimate_bytes: Optional[int]
    abstraction: Optional[str]
    dwell_steps: Optional[int]
    def __init__(self, data: Dict[str, Any]) -> None: ...

class Controller:
    @property
    def modes(self) -> List[str]: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def system(self) -> str: ...
    @property
    def eta(self) -> float: ...
    @property
    def epsilon(self) -> float: ...
    @property
    def spacing(self) -> float: ...
    @property
    def tau_s(self) -> float: ...
    @property
    def dwell_steps(self) -> Optional[int]: ...
    @property
    def problem(self) -> str: ...
    @property
    def on_cells(self) -> bool: ...
    @property
    def shape(self) -> List[int]: ...
    @property
    def points(self) -> int: ...
    @property
    def winning_states(self) -> int: ...
    def winning(
        self, x: StateLike, mode: Optional[Any] = None, counter: Optional[Any] = None
    ) -> Union[bool, npt.NDArray[np.bool_]]: ...
    def allowed(
        self, x: StateLike, mode: Optional[Any] = None, counter: Optional[Any] = None
    ) -> Union[List[str], npt.NDArray[np.bool_]]: ...
    def choose(
        self, x: StateLike, current_mode: Optional[Any] = None, counter: Optional[Any] = None
    ) -> Union[Optional[str], npt.NDArray[np.int64]]: ...
    def steps(
        self, x: StateLike, mode: Optional[Any] = None, counter: Optional[Any] = None
    ) -> Union[Optional[int], npt.NDArray[np.int64]]: ...
    def lattice(self) -> npt.NDArray[np.float64]: ...
    def winning_points(self) -> npt.NDArray[np.float64]: ...
    def save(self, path: Union[str, os.PathLike[str]], format: Optional[str] = None) -> None: ...
    def to_scots(self, path: Union[str, os.PathLike[str]]) -> List[str]: ...
    def to_dtcontrol(
        self, current_mode: Optional[ModeLike] = None, counter: Optional[int] = None
    ) -> DtControlData: ...
    def plot(
        self,
        ax: Any = None,
        *,
        trajectory: Any = None,
        spec: Optional[SpecLike] = None,
        axes: Optional[Sequence[str]] = None,
        at: Optional[Dict[str, float]] = None,
        panel: Union[int, str, None] = None,
        legend: bool = True,
    ) -> Any: ...

class DtControlData:
    x: npt.NDArray[np.float64]
    y: npt.NDArray[np.int32]
    x_metadata: Dict[str, Any]
    y_metadata: Dict[str, Any]
    index_to_actual: Dict[int, float]
    modes: List[str]
    def as_tuple(
        self,
    ) -> Tuple[
        npt.NDArray[np.float64], Dict[str, Any], npt.NDArray[np.int32], Dict[str, Any], Dict[int, float]
    ]: ...

class Simulation:
    t: npt.NDArray[np.float64]
    x: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    mode: npt.NDArray[np.int64]
    counter: npt.NDArray[np.int64]
    distance: npt.NDArray[np.float64]
    modes: List[str]
    violation: Optional[str]
    reached: Optional[int]
    bound: Optional[int]
    visits: List[int]
    outside_written: int
    epsilon: float
    guarantees: Dict[str, Any]
    csv: str
    report: str
    @property
    def ok(self) -> bool: ...

def check(
    spec: SpecLike, abstraction: str = "auto", max_memory: Union[int, str, None] = None
) -> Report: ...
def synth(
    spec: SpecLike,
    semantics: Optional[str] = None,
    abstraction: str = "auto",
    max_memory: Union[int, str, None] = None,
    progress: Optional[Callable[[str, str, int, int], Any]] = None,
) -> Controller: ...
def load(path: Union[str, os.PathLike[str]]) -> Controller: ...
def simulate(
    spec: SpecLike,
    controller: Controller,
    x0: Sequence[float],
    steps: int,
    plant: Optional[Callable[[npt.NDArray[np.float64], str, float], Sequence[float]]] = None,
    mode: Optional[ModeLike] = None,
    seed: int = 0,
    disturbance: Optional[str] = None,
    noise: Optional[str] = None,
    dense: int = 1,
) -> Simulation: ...
