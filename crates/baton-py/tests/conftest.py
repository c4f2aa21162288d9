"""Shared fixtures: the repository, its example scenarios, and the `baton` command to compare
with (BATON_CLI, else the release binary in CARGO_TARGET_DIR or target/, built if missing)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def scenario_files():
    """Every `baton-scenario/1` file under examples/ (the directory also has server configs)."""
    out = []
    for path in sorted((ROOT / "examples").rglob("*.json")):
        try:
            doc = json.loads(path.read_text())
        except ValueError:
            continue
        if isinstance(doc, dict) and doc.get("format") == "baton-scenario/1":
            out.append(path)
    return out


def _cli_path():
    if os.environ.get("BATON_CLI"):
        return Path(os.environ["BATON_CLI"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "baton"


@pytest.fixture(scope="session")
def cli():
    """A function running `baton ARGS...` and returning the completed process."""
    path = _cli_path()
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "baton-cli"], cwd=ROOT, check=True
        )
    assert path.exists(), f"no baton binary at {path} (set BATON_CLI)"

    def run(*args, check=True):
        proc = subprocess.run(
            [str(path), *map(str, args)], cwd=ROOT, capture_output=True, text=True
        )
        if check and proc.returncode != 0:
            raise AssertionError(
                f"baton {' '.join(map(str, args))} exited {proc.returncode}:\n{proc.stderr}"
            )
        return proc

    return run


def summary_rows(text):
    """The `  name         value` rows the command line prints, keyed by name with spaces as
    underscores (`late items` -> `late_items`)."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("  ") and len(line) > 15 and not line.startswith("   "):
            rows[line[2:15].strip().replace(" ", "_")] = line[15:].strip()
    return rows
