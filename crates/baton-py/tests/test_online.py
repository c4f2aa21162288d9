"""`baton.OnlinePlanner` is the library's online planner: driven step by step from Python (see
drive.py) it reproduces `baton simulate`'s history; each call does what the library's does."""

import pytest

import baton
from conftest import ROOT
from drive import Drive


@pytest.mark.parametrize("transfers, flags", [(True, []), (False, ["--no-transfers"])],
                         ids=["transfers", "no-transfers"])
def test_python_drive_reproduces_baton_simulate(cli, tmp_path, transfers, flags):
    sc = baton.generate_grid(24, robots=8, seed=11)
    path = tmp_path / "s.json"
    path.write_text(sc.to_json() + "\n")
    out = tmp_path / "h.json"
    cli("simulate", path, "--out", out, *flags)
    drive = Drive(baton.Scenario.from_file(path), transfers=transfers)
    history = drive.run()
    assert (history.to_json() + "\n").encode() == out.read_bytes()
    assert baton.check(sc, history, history=True).valid
    assert len(drive.answers) == 24
    if transfers:
        assert history.summary["transfers"] > 0


def test_python_drive_reproduces_the_office_run(cli, tmp_path):
    path = ROOT / "examples" / "office.json"
    out = tmp_path / "h.json"
    cli("simulate", path, "--out", out)
    history = Drive(baton.Scenario.from_file(path)).run()
    assert (history.to_json() + "\n").encode() == out.read_bytes()


def office():
    return baton.Scenario.from_file(ROOT / "examples" / "office.json")


def test_requests_are_answered_with_robots_and_times():
    sc = baton.generate_grid(6, robots=4, seed=2)
    planner = baton.OnlinePlanner(sc, plan_items=False)
    assert planner.item_ids == []
    for item in sc.to_dict()["items"]:
        ans = planner.request(item)
        assert ans.accepted and ans.robots and ans.item == item["id"]
        assert ans.pickup_time <= ans.delivery_time
    plan = planner.schedule()
    assert plan.summary["delivered"] == 6
    assert planner.item_state("m0")["state"] == "planned"


def test_an_admission_limit_rejects_at_once_while_the_backlog_is_full():
    sc = baton.generate_grid(6, robots=2, seed=2)
    items = sc.to_dict()["items"]
    planner = baton.OnlinePlanner(sc, plan_items=False, max_waiting_per_robot=1)
    answers = [planner.request(item) for item in items[:3]]
    assert [a.accepted for a in answers] == [True, True, False]
    assert "saturated" in answers[2].reason and not answers[2].revised
    assert planner.item_state(items[2]["id"])["state"] == "rejected"
    unlimited = baton.OnlinePlanner(sc, plan_items=False)
    assert all(unlimited.request(item).accepted for item in items[:3])
    with pytest.raises(ValueError):
        baton.OnlinePlanner(sc, plan_items=False, max_waiting_per_robot=0)


def test_bad_requests_raise_and_change_nothing():
    planner = baton.OnlinePlanner(office(), plan_items=False, now=100.0)
    before = planner.schedule().to_json()
    with pytest.raises(baton.ScenarioError) as e:
        planner.request({"id": "x", "pickup": "nowhere", "dropoff": "lab", "earliest": 0,
                         "latest": 500})
    assert [(p.code, p.path) for p in e.value.problems] == [("unknown_node", "item.pickup")]
    with pytest.raises(baton.RequestError) as e:
        planner.request({"id": "x", "pickup": "mailroom", "dropoff": "mailroom",
                         "earliest": 0, "latest": 10, "windows": "hard"})
    assert e.value.problems[0].path
    assert planner.schedule().to_json() == before
    with pytest.raises(KeyError):
        planner.cancel("no-such-item")


def test_the_planner_absorbs_what_the_world_does():
    sc = office()
    planner = baton.OnlinePlanner(sc)  # the scenario's items planned at once
    ids = sc.item_ids
    assert all(planner.item_state(m)["state"] == "planned" for m in ids)
    revised = planner.cancel(ids[0])
    assert planner.item_state(ids[0])["state"] == "cancelled"
    assert isinstance(revised, list)
    robot = planner.robot_ids[0]
    events = planner.robot_dead(robot)
    assert {"event": "dead", "robot": robot} in events
    assert not planner.is_alive(robot)
    new = planner.add_robot({"id": "spare", "start": "mailroom", "capacity": 2, "speed": 1})
    assert new == "spare" and planner.robot_ids[-1] == "spare"
    planner.robot_delayed(planner.robot_ids[1])
    # Every item not cancelled is still planned on the robots left alive.
    plan = planner.schedule()
    assert plan.summary["delivered"] + len(plan.rejected) == len(ids) - 1
    with pytest.raises(baton.RequestError):
        planner.add_robot({"id": "spare", "start": "mailroom", "capacity": 1, "speed": 1})


def test_reports_move_the_plan_forward():
    sc = baton.generate_grid(4, robots=2, seed=5)
    planner = baton.OnlinePlanner(sc)
    robot = planner.robot_ids[0]
    plan = planner.plan_of(robot)
    assert plan[0]["kind"] == "start"
    events = planner.advance(0.5, [{"robot": robot, "at": plan[0]["location"],
                                    "ready_at": 0.5, "done": []}])
    assert isinstance(events, list)
    assert planner.now == 0.5


def test_closing_an_edge_retimes_the_plans():
    sc = baton.Scenario(map={"kind": "grid", "width": 4, "height": 0})
    sc.add_robot("r1", "0,0", 1)
    sc.add_item("m1", "1,0", "4,0", 0, 100)
    planner = baton.OnlinePlanner(sc)
    assert planner.travel_time("r1", "0,0", "4,0") == 4
    planner.map_changed([("2,0", "3,0")])
    assert planner.closed_edges == [("2,0", "3,0")]
    assert planner.path("0,0", "4,0") == []
    planner.map_changed([])
    assert planner.path("0,0", "4,0") == ["0,0", "1,0", "2,0", "3,0", "4,0"]
