"""Bad input raises typed errors with every problem, the same as the command line reports; a
tampered plan is invalid with the broken rule named; nothing aborts the interpreter."""

import json
import re

import pytest

import baton
from conftest import ROOT

BAD = {
    "format": "baton-scenario/1",
    "map": {"kind": "grid", "width": 30, "height": 30},
    "robots": [
        {"id": "r0", "start": "0,0", "capacity": 2, "speed": 1},
        {"id": "r1", "start": "1,1", "capacity": 0, "speed": -1},
        {"id": "r0", "start": "2,2", "capacity": 1, "speed": 1, "carrying": ["nope"]},
    ],
    "items": [
        {"id": "m0", "pickup": "31,0", "dropoff": "3,3", "earliest": 0, "latest": 10},
        {"id": "m1", "pickup": "1,0", "dropoff": "3,3", "earliest": 9, "latest": 2},
        {"id": "m2", "pickup": "1,0", "dropoff": "3,3", "earliest": 0, "latest": 5,
         "windows": "firm"},
    ],
}


def cli_problems(stderr):
    """(code, path) of every problem in the command line's exit-2 message."""
    return [
        (m.group(1), "" if m.group(2) == "(file)" else m.group(2))
        for m in re.finditer(r"^  \[(\w+)\] (\S+):", stderr, re.M)
    ]


@pytest.mark.parametrize(
    "text",
    [json.dumps(BAD), "{ not json", json.dumps({"format": "baton-plan/1"}),
     json.dumps({"format": "baton-scenario/1", "map": {"kind": "grid"}})],
    ids=["many-problems", "not-json", "wrong-format", "broken-map"],
)
def test_scenario_errors_have_the_codes_and_paths_of_the_command_line(cli, tmp_path, text):
    path = tmp_path / "bad.json"
    path.write_text(text)
    proc = cli("solve", path, check=False)
    assert proc.returncode == 2
    expected = cli_problems(proc.stderr)
    assert expected, proc.stderr
    for read in (lambda: baton.Scenario.from_file(path), lambda: baton.Scenario.from_json(text)):
        with pytest.raises(baton.ScenarioError) as e:
            read()
        got = [(p.code, p.path) for p in e.value.problems]
        assert got == expected
        assert all(p.message and p.hint for p in e.value.problems)
        assert isinstance(e.value, baton.FormatError) and isinstance(e.value, ValueError)


def test_a_dict_is_judged_like_the_file():
    with pytest.raises(baton.ScenarioError) as e:
        baton.Scenario.from_json(BAD)
    codes = {p.code for p in e.value.problems}
    assert {"unknown_node", "invalid_value", "duplicate_id", "unknown_item",
            "inverted_window"} <= codes
    # Calls that take a scenario read dicts and text the same way.
    with pytest.raises(baton.ScenarioError):
        baton.solve(BAD)
    with pytest.raises(baton.ScenarioError):
        baton.solve(42)


def tampered(plan_json, change):
    doc = json.loads(plan_json)
    change(doc)
    return doc


def first_deliver(doc):
    for robot in doc["robots"]:
        for i, a in enumerate(robot["actions"]):
            if a["kind"] == "deliver":
                return robot, i, a
    raise AssertionError("no deliver")


def test_a_tampered_plan_is_invalid_with_the_rule_named(cli, tmp_path):
    path = ROOT / "examples" / "tiny-grid.json"
    sc = baton.Scenario.from_file(path)
    plan = baton.solve(sc)

    def early(doc):
        _, _, a = first_deliver(doc)
        a["time"] -= 5

    def costly(doc):
        doc["summary"]["cost"] += 100

    def undelivered(doc):
        robot, i, _ = first_deliver(doc)
        del robot["actions"][i]

    for change, rule in [(early, "travel"), (costly, "cost"), (undelivered, "route")]:
        doc = tampered(plan.to_json(), change)
        report = baton.check(sc, doc)
        assert not report.valid
        assert rule in report.rules(), report.violations
        v = next(v for v in report.violations if v.rule == rule)
        assert v.message
        # The command line finds the same violations.
        f = tmp_path / "tampered.json"
        f.write_text(json.dumps(doc))
        out = cli("check", path, f, check=False).stdout
        assert f"[{rule}]" in out
        assert out.count("\n  [") == len(report.violations)


def test_a_malformed_plan_raises_plan_error():
    with pytest.raises(baton.PlanError) as e:
        baton.Plan.from_json({"format": "baton-plan/1", "robots": "no"})
    assert e.value.problems
    assert isinstance(e.value, baton.FormatError)


def test_bad_arguments_raise_python_errors():
    sc = baton.Scenario.from_file(ROOT / "examples" / "tiny-grid.json")
    with pytest.raises(ValueError):
        baton.solve(sc, improve=-1)
    with pytest.raises(ValueError):
        baton.simulate(sc, report_interval=0)
    with pytest.raises(baton.ScenarioError) as e:
        baton.simulate(sc, faults={"deaths": [{"robot": "nobody", "at": 3}]})
    assert e.value.problems[0].code == "invalid_faults"
    with pytest.raises(ValueError):
        baton.generate_grid(10, robots=0)
    with pytest.raises(OSError):
        baton.Scenario.from_file(ROOT / "no-such-file.json")
