"""``python -m hydroarm serve [--listen ADDR] [--token-file FILE] ...``: accept masters on a TCP
port and run each one's FMU instance in a host process of its own, as ``orchestrator serve``
does, on a machine that has the package but no ``orchestrator`` executable. A master reaches it
with ``remote={"plant": "HOST:PORT"}`` (or ``orchestrator run --remote plant=HOST:PORT``).
``python -m hydroarm serve --help`` lists the options."""

import sys

from . import _hydroarm

if __name__ == "__main__":
    sys.exit(_hydroarm.host_main(["python -m hydroarm", *sys.argv[1:]]))
