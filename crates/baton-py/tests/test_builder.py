"""The builder: a scenario made piece by piece is the same as the file, and is judged by the
file's rules."""

import json

import pytest

import baton
from conftest import ROOT


def test_the_builder_makes_the_same_scenario_as_the_file():
    doc = json.loads((ROOT / "examples" / "tiny-grid.json").read_text())
    sc = baton.Scenario(map=doc["map"], params=doc.get("params"), name=doc.get("name"))
    for it in doc["items"]:
        fields = {k: v for k, v in it.items() if k not in ("id", "pickup", "dropoff",
                                                          "earliest", "latest")}
        sc.add_item(it["id"], it["pickup"], it["dropoff"], it["earliest"], it["latest"],
                    **fields)
    for r in doc["robots"]:
        fields = {k: v for k, v in r.items() if k not in ("id", "start", "capacity", "speed")}
        sc.add_robot(r["id"], r["start"], r["capacity"], r["speed"], **fields)
    assert sc.to_json() == baton.Scenario.from_json(doc).to_json()
    assert sc.robot_ids == [r["id"] for r in doc["robots"]]
    assert sc.item_ids == [it["id"] for it in doc["items"]]
    assert baton.solve(sc).to_json() == baton.solve(baton.Scenario.from_json(doc)).to_json()


def test_a_builder_is_validated_when_used():
    sc = baton.Scenario(map={"kind": "grid", "width": 4, "height": 4})
    sc.add_robot("r1", "9,9", 0)
    assert [(p.code, p.path) for p in sc.problems()] == [
        ("unknown_node", "robots[0].start"),
        ("invalid_value", "robots[0].capacity"),
    ]
    with pytest.raises(baton.ScenarioError) as e:
        sc.validate()
    assert len(e.value.problems) == 2
    with pytest.raises(baton.ScenarioError):
        baton.solve(sc)


def test_a_valid_builder_has_no_problems():
    sc = baton.Scenario(map={"kind": "grid", "width": 4, "height": 4})
    sc.add_robot("r1", "0,0", 2, end="4,4", budget=1.5)
    sc.add_item("m1", "1,1", "3,3", 0, 30, size=2)
    assert sc.problems() == []
    plan = baton.solve(sc)
    assert plan.summary["delivered"] == 1


def test_copies_grow_apart():
    a = baton.Scenario(map={"kind": "grid", "width": 4, "height": 4})
    a.add_robot("r1", "0,0", 1)
    b = a.copy()
    b.add_robot("r2", "1,0", 1)
    assert a.robot_ids == ["r1"] and b.robot_ids == ["r1", "r2"]


def test_values_that_are_not_json_are_refused_without_a_crash():
    sc = baton.Scenario(map={"kind": "grid", "width": 4, "height": 4})
    with pytest.raises(ValueError):
        sc.add_item("m1", "0,0", "1,1", 0, float("nan"))
    with pytest.raises(TypeError):
        sc.add_item("m1", "0,0", "1,1", 0, object())
    with pytest.raises(TypeError):
        baton.Scenario(map={1: "grid"})
