"""`baton.simulate` is `baton simulate`: the same history, byte for byte, and the same totals."""

import json

import pytest

import baton
from conftest import ROOT, scenario_files, summary_rows

FAULTS = {"delay": {"probability": 0.3, "min": 1, "max": 4},
          "deaths": [{"robot": "r1", "at": 12}]}


@pytest.mark.parametrize(
    "path, options, flags",
    [
        (ROOT / "examples" / "office.json", {}, []),
        (ROOT / "examples" / "tiny-grid.json", {"transfers": False}, ["--no-transfers"]),
        (ROOT / "examples" / "tiny-grid.json", {"faults": FAULTS, "seed": 5},
         ["--faults", json.dumps(FAULTS), "--seed", "5"]),
    ],
    ids=["office", "tiny-no-transfers", "tiny-faults"],
)
def test_the_history_is_the_one_baton_simulate_writes(cli, tmp_path, path, options, flags):
    out = tmp_path / "h.json"
    text = cli("simulate", path, "--out", out, *flags).stdout
    history = baton.simulate(baton.Scenario.from_file(path), **options)
    assert (history.to_json() + "\n").encode() == out.read_bytes()
    rows = summary_rows(text)
    s = history.summary
    assert float(rows["cost"]) == pytest.approx(s["cost"], abs=1e-6)
    assert int(rows["delivered"]) == s["delivered"]
    assert int(rows["transfers"]) == s["transfers"]
    assert int(rows["lost"]) == len(history.lost)
    assert float(rows["ended_at"]) == pytest.approx(history.end_time, abs=1e-6)
    assert "history valid" in text and history.valid
    assert len(history.latencies) == history.accepted + len(history.rejected)
    assert set(history.latency) == {"mean_us", "p50_us", "p99_us", "max_us"}


def test_histories_check_as_histories():
    sc = baton.Scenario.from_file(ROOT / "examples" / "tiny-grid.json")
    history = baton.simulate(sc, faults=FAULTS, seed=2)
    assert baton.check(sc, history, history=True).valid
    assert history.report.totals == baton.check(sc, history, history=True).totals
    assert isinstance(history, baton.Plan)


@pytest.mark.parametrize("path", scenario_files(), ids=lambda p: p.name)
def test_every_example_simulates_to_a_valid_history(path):
    sc = baton.Scenario.from_file(path)
    with_t = baton.simulate(sc)
    without = baton.simulate(sc, transfers=False)
    assert with_t.valid and without.valid
    assert not with_t.timed_out
    assert without.summary["transfers"] == 0
