"""Type hints of the `hydroarm` package (the implementation is hydroarm/__init__.py)."""

import os
from typing import Any, Dict, Iterable, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import dask as dask



PathLike = Union[str, os.PathLike[str]]
Value = Union[float, int, bool, str]

__version__: str

class HydroarmError(Exception):
    """Base of every error of the master; `exit_code` is the CLI's exit status for it. An error
    of `simulate` raised once the run was stepping has the rows completed before it as `result`."""

    exit_code: int
    result: np.ndarray

class BuildError(HydroarmError): ...
class FmuError(HydroarmError): ...
class StepError(HydroarmError): ...

class System:
    name: str
    start_time: Optional[float]
    stop_time: Optional[float]
    step_size: Optional[float]
    algorithm: Optional[str]
    def __init__(
        self,
        name: str = ...,
        *,
        start_time: Optional[float] = ...,
        stop_time: Optional[float] = ...,
        step_size: Optional[float] = ...,
        algorithm: Optional[Literal["jacobi", "gauss-seidel"]] = ...,
    ) -> None: ...
    @classmethod
    def load(cls, path: PathLike) -> System: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def components(self) -> List[str]: ...
    @property
    def sources(self) -> List[str]: ...
    @property
    def connections(self) -> List[Tuple[str, str]]: ...
    @property
    def start_values(self) -> Dict[str, Value]: ...
    def add_component(self, name: str, fmu: PathLike, decimation: int = ...) -> System: ...
    def connect(self, from_: str, to: str) -> System: ...
    def set(self, reference: Union[str, Mapping[str, Value]], value: Optional[Value] = ...) -> System: ...
    def simulate(
        self,
        *,
        stop_time: Optional[float] = ...,
        step_size: Optional[float] = ...,
        algorithm: Optional[Literal["jacobi", "gauss-seidel"]] = ...,
        start_values: Mapping[str, Value] = ...,
        output: Optional[Sequence[str]] = ...,
        start_time: Optional[float] = ...,
        record_every: int = ...,
        tolerance: Optional[float] = ...,
        isolate: Union[None, str, Sequence[str]] = ...,
        remote: Optional[Mapping[str, str]] = ...,
        call_timeout: Optional[float] = ...,
        token: Union[None, str, bytes] = ...,
    ) -> np.ndarray: ...

def simulate(
    system_or_fmu: Union[System, PathLike],
    stop_time: Optional[float] = ...,
    step_size: Optional[float] = ...,
    algorithm: Optional[Literal["jacobi", "gauss-seidel"]] = ...,
    start_values: Mapping[str, Value] = ...,
    output: Optional[Sequence[str]] = ...,
    *,
    start_time: Optional[float] = ...,
    record_every: int = ...,
    tolerance: Optional[float] = ...,
    isolate: Union[None, str, Sequence[str]] = ...,
    remote: Optional[Mapping[str, str]] = ...,
    call_timeout: Optional[float] = ...,
    token: Union[None, str, bytes] = ...,
) -> np.ndarray: ...
def info(path: PathLike) -> str: ...

class ScalarVariable:
    name: str
    valueReference: int
    causality: str
    variability: str
    type: str
    description: Optional[str]
    start: Any
    min: Any
    max: Any
    unit: Optional[str]
    declaredType: Optional[str]

class ModelDescription:
    fmiVersion: str
    modelName: str
    guid: str
    description: Optional[str]
    author: Optional[str]
    version: Optional[str]
    generationTool: Optional[str]
    generationDateAndTime: Optional[str]
    variableNamingConvention: Optional[str]
    coSimulation: Optional[Dict[str, Any]]
    modelExchange: Optional[str]
    defaultExperiment: Optional[Dict[str, Optional[float]]]
    modelVariables: List[ScalarVariable]
    def variable(self, name: str) -> ScalarVariable: ...

def read_model_description(path: PathLike) -> ModelDescription: ...
def grid(axes: Mapping[str, Iterable[Value]]) -> List[Dict[str, Value]]: ...

ParameterSets = Union[Sequence[Mapping[str, Value]], Mapping[str, Sequence[Value]], Any]

def sweep(
    system: Union[System, PathLike],
    parameter_sets: ParameterSets,
    metrics: Sequence[str] = ...,
    jobs: Optional[int] = ...,
    *,
    stop_time: Optional[float] = ...,
    step_size: Optional[float] = ...,
    algorithm: Optional[Literal["jacobi", "gauss-seidel"]] = ...,
    start_time: Optional[float] = ...,
    tolerance: Optional[float] = ...,
    reuse: bool = ...,
    output: Literal["pandas", "arrow", "records"] = ...,
    isolate: Union[None, str, Sequence[str]] = ...,
    remote: Optional[Mapping[str, str]] = ...,
    call_timeout: Optional[float] = ...,
    token: Union[None, str, bytes] = ...,
) -> Any: ...
