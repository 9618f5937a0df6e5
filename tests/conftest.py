"""Shared fixtures for the cross-tool tests.

The FMUs under test are the ones `cargo xtask fmu` writes to target/fmu/; `cargo xtask test`
builds them before it runs pytest. A missing FMU is a failure, never a skip.
"""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"
PLANT = FMU_DIR / "HydraulicRobot.fmu"
CONTROLLER = FMU_DIR / "AdaptiveController.fmu"
ORCHESTRATOR = ROOT / "target" / "release" / "orchestrator"


def _existing(path: pathlib.Path) -> pathlib.Path:
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run `cargo xtask fmu` (or `cargo xtask test`) first")
    return path


@pytest.fixture(scope="session")
def plant_fmu() -> pathlib.Path:
    return _existing(PLANT)


@pytest.fixture(scope="session")
def controller_fmu() -> pathlib.Path:
    return _existing(CONTROLLER)


@pytest.fixture(scope="session", params=["plant", "controller"])
def any_fmu(request) -> pathlib.Path:
    return _existing(PLANT if request.param == "plant" else CONTROLLER)
