"""The cross-tool suite runs on the pinned tools, and each of them loads its native part. A tool that is
missing, at another version, or cannot load its shared library fails here (never a skip)."""

import importlib.metadata
import pathlib

import pytest

PINS = {line.split("==")[0].lower(): line.split("==")[1].strip()
        for line in (pathlib.Path(__file__).parent / "requirements.txt").read_text().splitlines()
        if "==" in line and not line.startswith("#")}


@pytest.mark.parametrize("package", ["fmpy", "pythonfmu", "libcosimpy", "ecospy"])
def test_pinned_version_installed(package):
    assert importlib.metadata.version(package) == PINS[package]


def test_libcosim_loads():
    from libcosimpy._internal import libcosimc

    assert libcosimc().cosim_execution_create is not None


def test_ecos_loads():
    # ecospy loads libecosc.so (which needs Debian's libtbb12) at import.
    from ecospy import EcosLib

    assert str(EcosLib.version()).startswith("v0.")


def test_fmpy_platform_binaries_load():
    from fmpy import platform
    from fmpy.fmi2 import FMU2Slave  # noqa: F401  (ctypes bindings, loaded by every fmpy test)

    assert platform == "linux64"
