"""Every example scenario loads, solves and checks valid; plans and scenarios are written byte
for byte as the command line writes them."""

import json

import pytest

import baton
from conftest import ROOT, scenario_files, summary_rows

EXAMPLES = scenario_files()
IDS = [str(p.relative_to(ROOT)) for p in EXAMPLES]


def test_the_examples_are_found():
    names = {p.name for p in EXAMPLES}
    assert {"tiny-grid.json", "office.json", "euclid-hard.json", "cobot-a.json"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=IDS)
@pytest.mark.parametrize("transfers", [True, False])
def test_every_example_solves_to_a_valid_plan(path, transfers):
    sc = baton.Scenario.from_file(path)
    plan = baton.solve(sc, transfers=transfers)
    report = baton.check(sc, plan)
    assert report.valid, report.violations
    # The checker recomputes the cost from the actions: equal up to rounding.
    assert report.totals == pytest.approx(plan.summary, rel=1e-9)
    assert plan.cost == pytest.approx(plan.summary["cost"])
    if not transfers:
        assert plan.summary["transfers"] == 0
    # A plan read back from its JSON checks the same.
    again = baton.Plan.from_json(plan.to_json())
    assert baton.check(sc, again).valid


@pytest.mark.parametrize("path", EXAMPLES, ids=IDS)
@pytest.mark.parametrize(
    "options, flags",
    [
        ({}, []),
        ({"transfers": False}, ["--no-transfers"]),
        ({"improve_iterations": 30, "seed": 3}, ["--improve-iterations", "30", "--seed", "3"]),
    ],
    ids=["transfers", "no-transfers", "improved"],
)
def test_plan_json_is_byte_identical_to_baton_solve(cli, tmp_path, path, options, flags):
    out = tmp_path / "plan.json"
    cli("solve", path, "--out", out, *flags)
    plan = baton.solve(baton.Scenario.from_file(path), **options)
    expected = out.read_bytes()
    assert (plan.to_json() + "\n").encode() == expected
    mine = tmp_path / "mine.json"
    plan.save(mine)
    assert mine.read_bytes() == expected


def test_the_solve_summary_matches_the_command_line(cli):
    path = ROOT / "examples" / "office.json"
    rows = summary_rows(cli("solve", path, "--out", "/dev/null").stderr)
    sc = baton.Scenario.from_file(path)
    plan = baton.solve(sc)
    for key in ("cost", "distance", "lateness"):
        assert float(rows[key]) == pytest.approx(plan.summary[key], abs=1e-6)
    for key in ("late_items", "transfers", "delivered", "rejected", "robots_used"):
        assert int(rows[key]) == plan.summary[key]
    assert float(rows["lower_bound"].split()[0]) == pytest.approx(baton.lower_bound(sc), abs=1e-6)
    rounds = int(rows["auction"].split()[0])
    assert rounds == plan.auction["rounds"]


@pytest.mark.parametrize("path", EXAMPLES, ids=IDS)
def test_scenarios_round_trip(path):
    sc = baton.Scenario.from_file(path)
    text = sc.to_json()
    assert baton.Scenario.from_json(text).to_json() == text
    assert baton.Scenario.from_json(json.loads(text)).to_json() == text
    assert sc.to_dict() == json.loads(text)


def test_generate_grid_writes_what_baton_generate_writes(cli):
    out = cli("generate", "grid", "--items", "30", "--robots", "12", "--seed", "7").stdout
    sc = baton.generate_grid(30, robots=12, seed=7)
    assert sc.to_json() + "\n" == out
    hard = cli("generate", "grid", "--items", "10", "--robots", "4", "--hard",
               "--chooser", "meeting").stdout
    assert baton.generate_grid(10, robots=4, hard=True, chooser="meeting").to_json() + "\n" == hard


def test_plans_as_rows_and_frames():
    sc = baton.Scenario.from_file(ROOT / "examples" / "office.json")
    plan = baton.solve(sc)
    rows = plan.actions()
    assert rows[0]["kind"] == "start" and rows[0]["index"] == 0
    assert {r["robot"] for r in rows} == set(plan.robot_ids)
    assert sum(r["kind"] == "deliver" for r in rows) == plan.summary["delivered"]
    pd = pytest.importorskip("pandas")
    frame = plan.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(rows[0].keys())
    assert len(frame) == len(rows)


def test_rejected_items_carry_their_reason():
    # One robot, two hard-window items at opposite corners due at the same moment.
    sc = baton.Scenario(map={"kind": "grid", "width": 10, "height": 10},
                        params={"windows": "hard"})
    sc.add_robot("r1", "0,0", 1)
    sc.add_item("near", "1,0", "2,0", 0, 3)
    sc.add_item("far", "10,10", "9,10", 0, 3)
    plan = baton.solve(sc)
    assert [r["item"] for r in plan.rejected] == ["far"]
    assert plan.rejected[0]["reason"]
    assert plan.summary["rejected"] == 1
    assert baton.check(sc, plan).valid
