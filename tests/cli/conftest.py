import json
import os
import subprocess
import sys

import pytest

from marionette.cli import main


class Result:
    def __init__(self, code, out, err):
        self.code, self.out, self.err = code, out, err

    def json(self):
        return json.loads(self.out)


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: cli("rig", "show", "--json") -> Result(code, stdout, stderr)."""
    def run(*args):
        code = main([str(a) for a in args])
        cap = capsys.readouterr()
        return Result(code, cap.out, cap.err)
    return run


@pytest.fixture
def cli_process():
    """Run the real `marionette` entry point in a subprocess (exit codes and tracebacks as a user sees them)."""
    def run(*args, timeout=60, **kw):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        p = subprocess.run([sys.executable, "-m", "marionette", *map(str, args)], capture_output=True, text=True,
                           timeout=timeout, env=env, **kw)
        return Result(p.returncode, p.stdout, p.stderr)
    return run
