"""Type hints of `hydroarm.dask` (the implementation is hydroarm/dask.py)."""

from typing import Any, Literal, Mapping, Optional, Sequence, Union

from . import ParameterSets, PathLike, System

def sweep(
    client: Any,
    system: Union[System, PathLike],
    parameter_sets: ParameterSets,
    metrics: Sequence[str] = ...,
    *,
    chunk_size: Optional[int] = ...,
    jobs_per_task: int = ...,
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
