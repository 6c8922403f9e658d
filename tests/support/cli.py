"""Running the command line as a user does: `python -m engine ARGS` in a subprocess."""
import subprocess
import sys

from conftest import REPO


def detf(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "engine", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600)
