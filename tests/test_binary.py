"""The shared library inside each FMU: exactly the 34 FMI 2.0 CS symbols, and only libc-family dependencies."""

import subprocess
import zipfile

EXPECTED = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
LIBC_FAMILY = ("linux-vdso", "libc.so", "libm.so", "libgcc_s.so", "libpthread.so", "libdl.so", "ld-linux", "librt.so")


def _extract_binary(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        assert all("\\" not in n for n in names)
        sos = [n for n in names if n.startswith("binaries/linux64/") and n.endswith(".so")]
        assert len(sos) == 1, names
        z.extract(sos[0], tmp_path)
        for info in z.infolist():
            assert info.compress_type in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
    return tmp_path / sos[0]


def test_exactly_the_34_fmi2_symbols(any_fmu, tmp_path):
    so = _extract_binary(any_fmu, tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], check=True, capture_output=True, text=True).stdout
    text_symbols = {line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["T"]}
    assert text_symbols == EXPECTED, f"extra: {text_symbols - EXPECTED}, missing: {EXPECTED - text_symbols}"
    assert len(EXPECTED) == 34


def test_only_libc_family_dependencies(any_fmu, tmp_path):
    so = _extract_binary(any_fmu, tmp_path)
    out = subprocess.run(["ldd", str(so)], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        lib = line.strip().split()[0].rsplit("/", 1)[-1]
        assert lib.startswith(LIBC_FAMILY), f"unexpected dependency {lib}"
