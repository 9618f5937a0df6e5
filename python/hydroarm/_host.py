"""The host process of a component the package runs outside the interpreter that runs the
system (``isolate=``): ``python -I .../hydroarm/_host.py host --transport shm --link FILE``.

Run as a script, not imported through the package: it loads only the native module, from beside
this file, so a host starts without importing NumPy. The master starts it; it is not meant to be
run by hand (``python -m hydroarm serve`` is the user-facing listener).
"""

import importlib.machinery
import importlib.util
import os
import sys


def _native():
    here = os.path.dirname(os.path.abspath(__file__))
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = os.path.join(here, "_hydroarm" + suffix)
        if os.path.isfile(path):
            spec = importlib.util.spec_from_file_location("_hydroarm", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    sys.stderr.write(f"error: host: no native module _hydroarm beside {here}\n")
    sys.exit(3)


if __name__ == "__main__":
    sys.exit(_native().host_main([sys.argv[0], *sys.argv[1:]]))
