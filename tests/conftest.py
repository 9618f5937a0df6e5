"""Shared fixtures for the cross-tool tests.

The FMUs under test are the ones `cargo xtask fmu` writes to target/fmu/ (with the paper system as
target/fmu/paper.ssp); the orchestrator is target/release/orchestrator; the foreign pythonfmu FMUs are built
from tests/foreign/*.py into tests/build/. `cargo xtask test` builds all of them before it runs pytest.
A missing artifact or tool is a failure, never a skip.

Every cross-tool comparison records the deviation it measured through the `report` fixture; the session
prints them as one table at the end (pytest's terminal summary, so it is in the CI log without `-s`).
"""

import pathlib
import re
import shutil
import subprocess
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"
PLANT = FMU_DIR / "HydraulicRobot.fmu"
CONTROLLER = FMU_DIR / "AdaptiveController.fmu"
PAPER_SSP = FMU_DIR / "paper.ssp"
ORCHESTRATOR = ROOT / "target" / "release" / "orchestrator"
FOREIGN_BUILD = ROOT / "tests" / "build"
FOREIGN = ("SignalSource", "Gain", "Integrator")
# The orchestrator's misbehaving test FMU: the C source, and the Rust fixture that holds its
# modelDescription.xml (read from there, so that both suites test the same FMU).
MISBEHAVE_C = ROOT / "orchestrator" / "tests" / "c_fmu" / "misbehave.c"
MISBEHAVE_RS = ROOT / "orchestrator" / "tests" / "misbehaving" / "mod.rs"
# Its `action` parameter (see misbehave.c): what it does at its `act_at`-th step.
HANG, ABORT = 3, 7

_DEVIATIONS = []  # (tool, check, measured, bound)


def _existing(path: pathlib.Path, how="run `cargo xtask fmu` (or `cargo xtask test`) first") -> pathlib.Path:
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: {how}")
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


@pytest.fixture(scope="session", params=["plant", "controller", "plant-fmi3", "controller-fmi3"])
def any_archive(request) -> pathlib.Path:
    """Each of our archives: FMI 2.0 (target/fmu/) and FMI 3.0 (target/fmu/fmi3/)."""
    fmu = PLANT if request.param.startswith("plant") else CONTROLLER
    return _existing(FMU_DIR / "fmi3" / fmu.name if request.param.endswith("fmi3") else fmu)


@pytest.fixture(scope="session")
def paper_ssp() -> pathlib.Path:
    return _existing(PAPER_SSP)


@pytest.fixture(scope="session")
def orchestrator() -> pathlib.Path:
    return _existing(ORCHESTRATOR, "run `cargo build --release -p orchestrator` (or `cargo xtask test`) first")


@pytest.fixture(scope="session")
def foreign() -> dict:
    """{model name: .fmu} of the pythonfmu FMUs built from tests/foreign/."""
    how = "the test command builds it with pythonfmu from tests/foreign/ (`cargo xtask test`)"
    return {name: _existing(FOREIGN_BUILD / f"{name}.fmu", how) for name in FOREIGN}


@pytest.fixture(scope="session")
def victim_fmu(tmp_path_factory) -> pathlib.Path:
    """victim.fmu: the misbehaving FMU (one component `victim`, 0..1 s in steps of 1 ms), which at
    its `act_at`-th step does what `action` says (HANG, ABORT, ...), compiled here with cc."""
    if shutil.which("cc") is None:
        raise FileNotFoundError("the C compiler `cc` is not on PATH: it builds the misbehaving test FMU")
    found = re.search(r'const MODEL_DESCRIPTION: &str = r#"(.*?)"#;', MISBEHAVE_RS.read_text(), re.S)
    if found is None:
        raise ValueError(f"{MISBEHAVE_RS}: no MODEL_DESCRIPTION constant to take the FMU's modelDescription.xml from")
    directory = tmp_path_factory.mktemp("victim")
    library = directory / "misbehave.so"
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(library), str(MISBEHAVE_C)], check=True)
    fmu = directory / "victim.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", found.group(1))
        z.write(library, "binaries/linux64/misbehave.so")
    return fmu


@pytest.fixture
def report():
    """report(tool, what, measured, bound): records one measured deviation for the summary table."""

    def record(tool, what, measured, bound):
        _DEVIATIONS.append((tool, what, measured, bound))

    return record


def pytest_terminal_summary(terminalreporter):
    if not _DEVIATIONS:
        return
    write = terminalreporter.write_line
    terminalreporter.section("cross-tool agreement with our orchestrator (deviation relative to each variable's peak)")
    worst = {}
    for tool, _, measured, _ in _DEVIATIONS:
        worst[tool] = max(worst.get(tool, 0.0), measured)
    for tool, measured in worst.items():
        checks = sum(1 for t, *_ in _DEVIATIONS if t == tool)
        write(f"AGREEMENT {tool:<9} max deviation {measured:.3e} over {checks} checks")
    write("")
    write(f"{'tool':<9} {'check':<52} {'deviation':>10} {'bound':>8}")
    for tool, what, measured, bound in _DEVIATIONS:
        write(f"{tool:<9} {what:<52} {measured:>10.3e} {bound:>8.0e}")
