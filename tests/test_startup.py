"""What a command imports: scipy only for numeric integration, sympy only with a model."""
from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import contextlib, io, sys
from reports.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    main(sys.argv[1:])
print(" ".join(m for m in ("scipy", "sympy", "z3", "matplotlib") if m in sys.modules))
"""


def imported(*args: str) -> set[str]:
    run = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True,
                         text=True, check=False)
    assert run.returncode in (0, 1), run.stderr
    return set(run.stdout.split())


@pytest.mark.parametrize("args, expected", [
    (["list"], set()),
    (["show", "bouncing_ball"], {"sympy"}),
    (["simulate", "amt_synchronizer"], {"sympy"}),  # closed forms only: no scipy
    (["export", "bouncing_ball", "--format", "json"], {"sympy"}),
    (["check", "bouncing_ball"], {"sympy", "z3"}),
    (["simulate", "bouncing_ball", "--engine", "numeric"], {"sympy", "scipy"}),
])
def test_a_command_imports_only_what_it_uses(args, expected):
    assert imported(*args) == expected
