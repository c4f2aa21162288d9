#!/usr/bin/env python3
"""OR-Tools on a Baton building scenario: the PDPTW *without transfers*, offline.

Reads a `baton-scenario/1` file on a graph map (a tower from `baton generate building`, the
office scenarios `baton experiment building --scenarios DIR` writes) and solves it with the
OR-Tools routing solver: pickup-and-delivery pairs on one vehicle, time windows, capacities,
and zones as per-vehicle restrictions. Every request is known at time 0 (offline), like
`baton solve`. A robot bound to a zone may only be given items whose pickup and dropoff both
lie in its zone, and drives zone distances (the zone's induced subgraph, lift rides included
when both stops are in it), exactly as Baton measures them. An item no single robot can
carry -- a cross-zone item, which only a hand-over could deliver -- is left out of the model
and counted as undeliverable; every other item sits in a disjunction with a large penalty, so
the solver drops it only when it cannot fit it (hard windows).

Costs are Baton's: distance_cost per metre + k_late per second late (soft windows) +
robot_fixed_cost per robot used (no transfers, so no transfer cost). The solver works in
integer hundredths of a metre and of a second.

Run it (not part of CI):

    python3 -m venv /tmp/ortools-venv && /tmp/ortools-venv/bin/pip install ortools
    baton generate building --floors 4 --robots 12 --items 60 --lift-robots 1 --seed 1 -o t.json
    /tmp/ortools-venv/bin/python bench/ortools_building.py t.json --time-limit 20

Prints one line of JSON: items, cross_zone (items no single robot can carry), delivered,
dropped, cost, distance, lateness, seconds, status. With `--plan FILE` it also writes the
solution as a `baton-plan/1` file (cross-zone and dropped items listed as rejected), so
Baton's independent checker can verify it: `baton check SCENARIO FILE --no-transfers`.
"""

import argparse
import heapq
import json
import math
import sys
import time

from ortools.constraint_solver import pywrapcp, routing_enums_pb2

SCALE = 100  # integer hundredths of a metre / of a second
INF = float("inf")


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def read_graph(doc):
    """Node ids, an index of them, and adjacency lists (lift rides added as Baton adds them)."""
    m = doc.get("map", {})
    if m.get("kind") != "graph":
        fail("only graph maps are supported (a tower or an imported navigation graph)")
    ids = [n["id"] for n in m["nodes"]]
    index = {n: i for i, n in enumerate(ids)}
    adj = [[] for _ in ids]

    def edge(a, b, length, directed):
        adj[a].append((b, length))
        if not directed:
            adj[b].append((a, length))

    for e in m.get("edges", []):
        edge(index[e["from"]], index[e["to"]], float(e["length"]), e.get("directed", False))
    level = {}
    for k, lv in enumerate(m.get("levels", [])):
        for n in lv["nodes"]:
            level[index[n]] = k
    for lift in m.get("lifts", []):
        stops = [index[s] for s in lift["stops"]]
        for i in range(len(stops)):
            for j in range(i + 1, len(stops)):
                a, b = stops[i], stops[j]
                floors = abs(level[a] - level[b]) if a in level and b in level else j - i
                ride = lift["reference_speed"] * (lift["boarding_time"] + floors * lift["floor_time"])
                edge(a, b, ride, False)
    zones = {z["name"]: [index[n] for n in z["nodes"]] for z in m.get("zones", [])}
    return ids, index, adj, zones


def dijkstra(adj, src, allowed):
    d = [INF] * len(adj)
    if not allowed[src]:
        return d
    d[src] = 0.0
    heap = [(0.0, src)]
    while heap:
        du, u = heapq.heappop(heap)
        if du > d[u]:
            continue
        for v, w in adj[u]:
            if allowed[v] and du + w < d[v]:
                d[v] = du + w
                heapq.heappush(heap, (du + w, v))
    return d


class Zone:
    """Distances inside a node set (the whole map when `nodes` is None), rows on demand."""

    def __init__(self, adj, nodes):
        self.adj = adj
        self.allowed = [nodes is None] * len(adj)
        for n in nodes or []:
            self.allowed[n] = True
        self.rows = {}

    def dist(self, a, b):
        if a == b:
            return 0.0
        if a not in self.rows:
            self.rows[a] = dijkstra(self.adj, a, self.allowed)
        return self.rows[a][b]


def robot_zone(r, index, zones):
    z = r.get("zone")
    if z is None:
        return None
    if isinstance(z, str):
        if z not in zones:
            fail(f"robot {r['id']}: unknown zone {z}")
        return zones[z]
    return [index[n] for n in z]


class Model:
    """The scenario as the routing model sees it: node k of the model is a map node with a
    service time, a load change and a window; vehicles have their own distances."""

    def __init__(self, doc):
        ids, index, adj, zones = read_graph(doc)
        self.ids = ids
        p = doc.get("params", {})
        self.p = {
            "windows": p.get("windows", "soft"),
            "k_late": p.get("k_late", 50.0),
            "distance_cost": p.get("distance_cost", 1.0),
            "robot_fixed_cost": p.get("robot_fixed_cost", 0.0),
            "retrieve": p.get("retrieve_duration", 0.0),
            "deliver": p.get("deliver_duration", 0.0),
        }
        self.robots = doc.get("robots", [])
        self.items = doc.get("items", [])
        cache = {}

        def zone_of(r):
            nodes = robot_zone(r, index, zones)
            key = None if nodes is None else tuple(sorted(nodes))
            if key not in cache:
                cache[key] = Zone(adj, nodes)
            return cache[key]

        self.zones = [zone_of(r) for r in self.robots]
        self.index = index
        self.build_nodes()

    def item_window(self, it):
        return it.get("windows", self.p["windows"])

    def build_nodes(self):
        idx = self.index
        # Model nodes: starts, ends, then each servable item's pickup and delivery.
        self.loc, self.service, self.demand = [], [], []
        self.starts, self.ends, self.pairs = [], [], []
        for r in self.robots:
            self.starts.append(self.add(idx[r["start"]], 0.0, 0))
        for r in self.robots:
            end = r.get("end")
            self.ends.append(self.add(idx[end] if end is not None else None, 0.0, 0))
        self.cross_zone = []
        for m, it in enumerate(self.items):
            allowed = self.allowed_vehicles(it)
            if not allowed:
                self.cross_zone.append(it["id"])
                continue
            size = int(it.get("size", 1))
            p = self.add(idx[it["pickup"]], it.get("pickup_duration", self.p["retrieve"]), size)
            d = self.add(idx[it["dropoff"]], it.get("dropoff_duration", self.p["deliver"]), -size)
            self.pairs.append((m, p, d, allowed))

    def add(self, node, service, demand):
        self.loc.append(node)
        self.service.append(service)
        self.demand.append(demand)
        return len(self.loc) - 1

    def allowed_vehicles(self, it):
        p, d = self.index[it["pickup"]], self.index[it["dropoff"]]
        size = int(it.get("size", 1))
        out = []
        for v, r in enumerate(self.robots):
            z = self.zones[v]
            start = self.index[r["start"]]
            if r["capacity"] >= size and z.dist(start, p) < INF and z.dist(p, d) < INF:
                out.append(v)
        return out

    def dist(self, v, i, j):
        """Metres robot v drives from model node i to j (a wildcard end is free to reach)."""
        a, b = self.loc[i], self.loc[j]
        if a is None or b is None:
            return 0.0
        return self.zones[v].dist(a, b)


def solve(doc, time_limit):
    mdl = Model(doc)
    n, nv = len(mdl.loc), len(mdl.robots)
    manager = pywrapcp.RoutingIndexManager(n, nv, mdl.starts, mdl.ends)
    routing = pywrapcp.RoutingModel(manager)
    big = 10**9

    def scaled(x):
        return big if x == INF else int(round(x * SCALE))

    def scaled_up(x):
        # Times round up, so a schedule read back from the cumuls never drives too fast.
        return big if x == INF else int(math.ceil(x * SCALE - 1e-9))

    dist_cb, time_cb = [], []
    for v, r in enumerate(mdl.robots):
        speed = float(r["speed"])
        dmat = [[scaled(mdl.dist(v, i, j)) for j in range(n)] for i in range(n)]
        tmat = [
            [scaled_up(mdl.service[i] + mdl.dist(v, i, j) / speed) for j in range(n)]
            for i in range(n)
        ]
        dist_cb.append(routing.RegisterTransitMatrix(dmat))
        time_cb.append(routing.RegisterTransitMatrix(tmat))
        cost = mdl.p["distance_cost"]
        # Arc cost = distance_cost x metres (integer coefficients: distance_cost is 1 in every
        # generated scenario; other values are rounded to the nearest whole number, at least 1).
        routing.SetArcCostEvaluatorOfVehicle(dist_cb[v], v)
        if cost != 1.0:
            print("note: distance_cost is not 1; arc costs are metres", file=sys.stderr)
        routing.SetFixedCostOfVehicle(int(round(mdl.p["robot_fixed_cost"] * SCALE)), v)
    horizon = big
    routing.AddDimensionWithVehicleTransits(time_cb, horizon, horizon, False, "time")
    tdim = routing.GetDimensionOrDie("time")
    demand_cb = routing.RegisterUnaryTransitCallback(
        lambda i: mdl.demand[manager.IndexToNode(i)]
    )
    caps = [int(r["capacity"]) for r in mdl.robots]
    routing.AddDimensionWithVehicleCapacity(demand_cb, 0, caps, True, "load")
    for v, r in enumerate(mdl.robots):
        start = routing.Start(v)
        t0 = scaled_up(r.get("available_from", 0.0))
        tdim.CumulVar(start).SetRange(t0, t0)
        if r.get("end_latest") is not None:
            tdim.CumulVar(routing.End(v)).SetMax(int(math.floor(r["end_latest"] * SCALE)))
    penalty = 10**8
    k_late = int(round(mdl.p["k_late"]))
    for m, p, d, allowed in mdl.pairs:
        it = mdl.items[m]
        pi, di = manager.NodeToIndex(p), manager.NodeToIndex(d)
        routing.AddPickupAndDelivery(pi, di)
        routing.solver().Add(routing.VehicleVar(pi) == routing.VehicleVar(di))
        routing.solver().Add(tdim.CumulVar(pi) <= tdim.CumulVar(di))
        # The vehicles whose zone holds both ends (-1: the pair is dropped).
        for i in (pi, di):
            routing.VehicleVar(i).SetValues([-1] + allowed)
        routing.AddDisjunction([pi], penalty)
        routing.AddDisjunction([di], penalty)
        # Lower bounds round up and upper bounds down, so the schedule read back keeps them.
        earliest = scaled_up(it["earliest"])
        tdim.CumulVar(pi).SetMin(earliest)
        tdim.CumulVar(di).SetMin(max(earliest, scaled_up(it.get("dropoff_earliest", it["earliest"]))))
        latest = int(math.floor(it["latest"] * SCALE + 1e-9))
        if mdl.item_window(it) == "hard":
            pickup_latest = it.get("pickup_latest")
            if pickup_latest is not None:
                latest_pickup = min(latest, int(math.floor(pickup_latest * SCALE + 1e-9)))
            else:
                latest_pickup = latest
            tdim.CumulVar(pi).SetMax(latest_pickup)
            tdim.CumulVar(di).SetMax(latest)
        else:
            tdim.SetCumulVarSoftUpperBound(di, latest, k_late)
    params = pywrapcp.DefaultRoutingSearchParameters()
    # Insertion by full cost (soft-window penalties included): PARALLEL_CHEAPEST_INSERTION,
    # which prices arcs only, starts soft-window towers ten times later and GLS does not
    # recover in 15 s.
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.LOCAL_CHEAPEST_COST_INSERTION
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromSeconds(int(time_limit))
    started = time.time()
    sol = routing.SolveWithParameters(params)
    seconds = time.time() - started
    return report(doc, mdl, manager, routing, tdim, sol, seconds)


def report(doc, mdl, manager, routing, tdim, sol, seconds):
    out = {
        "scenario": doc.get("name", ""),
        "items": len(mdl.items),
        "cross_zone": len(mdl.cross_zone),
        "seconds": round(seconds, 2),
    }
    if sol is None:
        out.update(status="no solution", delivered=0)
        return out, None
    distance = lateness = 0.0
    delivered = late_items = used = 0
    late_of = {d: mdl.items[m] for m, _, d, _ in mdl.pairs}
    item_of = {p: mdl.items[m] for m, p, _, _ in mdl.pairs}
    plan_robots, served = [], set()
    for v, r in enumerate(mdl.robots):
        i = routing.Start(v)
        moved = False
        acts = [action("start", None, r["start"], r.get("available_from", 0.0), 0.0)]
        while not routing.IsEnd(i):
            j = sol.Value(routing.NextVar(i))
            a, b = manager.IndexToNode(i), manager.IndexToNode(j)
            distance += mdl.dist(v, a, b)
            t = sol.Min(tdim.CumulVar(j)) / SCALE
            if b in item_of:
                it = item_of[b]
                acts.append(action("retrieve", it["id"], it["pickup"], t, mdl.service[b]))
            if b in late_of:
                it = late_of[b]
                delivered += 1
                moved = True
                served.add(it["id"])
                late = max(0.0, t - it["latest"])
                lateness += late
                late_items += late > 1e-9 * max(1.0, abs(it["latest"]))
                acts.append(action("deliver", it["id"], it["dropoff"], t, mdl.service[b]))
            i = j
        acts.append(action("end", None, r.get("end"), sol.Min(tdim.CumulVar(i)) / SCALE, 0.0))
        plan_robots.append({"id": r["id"], "actions": acts})
        used += moved
    p = mdl.p
    cost = p["distance_cost"] * distance + p["k_late"] * lateness + p["robot_fixed_cost"] * used
    out.update(
        status="ok",
        delivered=delivered,
        dropped=len(mdl.pairs) - delivered,
        cost=round(cost, 3),
        distance=round(distance, 3),
        lateness=round(lateness, 3),
    )
    rejected = [it["id"] for it in mdl.items if it["id"] not in served]
    plan = {
        "format": "baton-plan/1",
        "robots": plan_robots,
        "rejected": rejected,
        "summary": {
            "cost": cost, "distance": distance, "lateness": lateness,
            "late_items": late_items, "transfers": 0, "delivered": delivered,
            "rejected": len(rejected), "robots_used": used,
        },
    }
    return out, plan


def action(kind, item, location, t, duration):
    return {"kind": kind, "item": item, "partner": None, "location": location,
            "time": t, "duration": duration}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="a baton-scenario/1 file on a graph map")
    ap.add_argument("--time-limit", type=float, default=20.0, help="solver seconds (default 20)")
    ap.add_argument("--plan", help="also write the solution as a baton-plan/1 file, for "
                    "`baton check SCENARIO PLAN --no-transfers`")
    a = ap.parse_args()
    try:
        with open(a.scenario) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read {a.scenario}: {e}")
    out, plan = solve(doc, a.time_limit)
    if a.plan and plan is not None:
        with open(a.plan, "w") as f:
            json.dump(plan, f)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
