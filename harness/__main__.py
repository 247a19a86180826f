"""``python -m harness``: the project's command line, found as the console script the installed
project declares (``drillstring``, pyproject.toml ``[project.scripts]``).

The library names no application module: the command line lives in the application layer
and is reached through the installed project's entry point (tests/test_layers.py checks that
nothing in the library imports the application).
"""

import signal
import sys
from importlib.metadata import entry_points

#: The console script of this project.
SCRIPT = "drillstring"


def main() -> int:
    found = [ep for ep in entry_points(group="console_scripts", name=SCRIPT)
             if ep.dist is None or ep.dist.name == "drillstring-friction"]
    if not found:
        print(f"error: the project is not installed (no console script {SCRIPT!r}): run "
              "./build.sh, or pip install -e . in this checkout", file=sys.stderr)
        return 2
    # Ctrl-C before the command line runs: nothing was done. Remembered as well as raised: a
    # library that imports an optional module under a bare ``except:`` swallows the
    # KeyboardInterrupt (a campaign then ran to its end, exit 0, after a Ctrl-C at 1 s)
    interrupted: list[bool] = []

    def on_sigint(signum: int, frame: object) -> None:
        interrupted.append(True)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        console = found[0].load()  # imports the command line (a second or two)
    except KeyboardInterrupt:
        interrupted.append(True)
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted:
        print("error: interrupted", file=sys.stderr)
        return 130
    console()
    return 0


sys.exit(main())
