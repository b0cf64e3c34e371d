"""The README stays true: its example runs and prints what it says; CI runs its command."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _block(language: str) -> str:
    match = re.search(rf"```{language}\n(.*?)```", README, re.S)
    assert match, f"README.md has no {language} block"
    return match.group(1)


def test_the_readme_example_prints_what_the_readme_shows(tmp_path):
    script = tmp_path / "example.py"
    script.write_text(_block("python"), encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONIOENCODING="utf-8")
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                            cwd=tmp_path, env=env, timeout=300, encoding="utf-8")
    assert result.returncode == 0, result.stderr
    assert result.stdout == _block("text")


def test_the_readme_example_is_about_fifteen_lines():
    lines = [line for line in _block("python").splitlines() if line.strip()]
    assert len(lines) <= 16


def test_ci_runs_the_readme_test_command():
    setup = README.split("## Set up", 1)[1].split("```\n", 2)[1]
    test_command = setup.strip().split(" && ")[-1]
    assert test_command == "v/bin/python -m pytest"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert re.search(rf"^\s*{re.escape(test_command)}\s*(\|\||$)", ci, re.M), \
        "the CI script must run the README's test command"


def test_the_readme_and_the_help_say_that_a_py_model_runs_as_code():
    """A user learns before loading a .py model that it is run (hardening issue, item 21)."""
    assert "A `.py` model is Python code\nand runs when it is loaded" in README
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="200")
    for command in ("show", "simulate", "check", "report"):
        text = subprocess.run([sys.executable, "-m", "reports.cli", command, "--help"],
                              capture_output=True, text=True, env=env, timeout=120).stdout
        assert "a .py file is run as Python code, so name only files you trust" in \
            " ".join(text.split()), command
