"""Type stubs of the extension module ``baton._baton`` (re-exported by ``baton``)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

__version__: str

JSON = Union[Dict[str, Any], List[Any], str, int, float, bool, None]
ScenarioLike = Union["Scenario", Dict[str, Any], str]
PlanLike = Union["Plan", Dict[str, Any], str]
StrPath = Union[str, "PathLike[str]"]

class FormatError(ValueError):
    """A file or value that breaks a Baton format; ``problems`` lists every problem found."""

    problems: List[Problem]

class ScenarioError(FormatError):
    """A scenario (file, dict or builder) that breaks ``baton-scenario/1``: the same codes and
    paths as ``baton solve``'s exit-2 message."""

class PlanError(FormatError):
    """A plan or history that is not well-formed ``baton-plan/1``."""

class RequestError(ValueError):
    """A request or call the online planner refused (nothing changed); one ``Problem`` in
    ``problems`` names the field."""

    problems: List[Problem]

class InternalError(RuntimeError):
    """A bug in Baton (a Rust panic), caught before it could abort the interpreter."""

class Problem:
    """One problem of a file or call."""

    code: str
    """Stable code, e.g. ``unknown_node`` (docs/formats.md lists them)."""
    path: str
    """Field path from the top of the file (``items[0].pickup``); empty for the whole file."""
    message: str
    """What is wrong, quoting the offending value."""
    hint: str
    """What to do about it."""

class Scenario:
    """A scenario: map, cost parameters, robots and items (``baton-scenario/1``).

    Read one with ``from_file``/``from_json`` (validated at once), or build one with
    ``Scenario(map=...)``, ``add_robot`` and ``add_item`` (validated by the same reader when
    first used, or by ``validate()``).
    """

    def __init__(
        self,
        map: Dict[str, Any],
        params: Optional[Dict[str, Any]] = None,
        name: Optional[str] = None,
    ) -> None:
        """A new scenario on ``map`` (as a file's ``map``), with optional ``params``."""
    @staticmethod
    def from_json(source: Union[str, Dict[str, Any]]) -> Scenario:
        """Reads JSON text or a dict; raises ``ScenarioError`` with every problem."""
    @staticmethod
    def from_file(path: StrPath) -> Scenario:
        """Reads and validates a ``baton-scenario/1`` file."""
    def to_json(self) -> str:
        """The scenario as ``baton generate`` writes it (every parameter written out)."""
    def to_dict(self) -> Dict[str, Any]:
        """The parsed ``to_json()``."""
    def add_robot(
        self,
        id: str,
        start: str,
        capacity: int,
        speed: float = 1.0,
        *,
        end: Optional[str] = None,
        budget: Optional[float] = None,
        available_from: Optional[float] = None,
        end_latest: Optional[float] = None,
        carrying: Optional[Sequence[str]] = None,
    ) -> None:
        """Adds a robot (fields as in a file's ``robots[]``)."""
    def add_item(
        self,
        id: str,
        pickup: str,
        dropoff: str,
        earliest: float,
        latest: float,
        *,
        release: Optional[float] = None,
        size: Optional[int] = None,
        pickup_latest: Optional[float] = None,
        dropoff_earliest: Optional[float] = None,
        pickup_duration: Optional[float] = None,
        dropoff_duration: Optional[float] = None,
        windows: Optional[Literal["hard", "soft"]] = None,
    ) -> None:
        """Adds an item, a pickup-and-delivery request (fields as in a file's ``items[]``)."""
    def validate(self) -> None:
        """Raises ``ScenarioError`` with every problem when the scenario is not valid."""
    def problems(self) -> List[Problem]:
        """Every problem (empty when valid), without raising."""
    def copy(self) -> Scenario:
        """A copy that can grow on its own."""
    @property
    def robot_ids(self) -> List[str]:
        """Robot ids, in order."""
    @property
    def item_ids(self) -> List[str]:
        """Item ids, in order."""
    @property
    def name(self) -> Optional[str]:
        """The scenario's ``name``, if any."""

class Plan:
    """A schedule (``baton-plan/1``): each robot's actions with times, rejected items, totals."""

    @staticmethod
    def from_json(source: Union[str, Dict[str, Any]]) -> Plan:
        """Reads a plan or history (structure only); raises ``PlanError``."""
    @staticmethod
    def from_file(path: StrPath) -> Plan:
        """Reads a ``baton-plan/1`` file."""
    @property
    def cost(self) -> float:
        """Total cost."""
    @property
    def summary(self) -> Dict[str, Union[int, float]]:
        """cost, distance, lateness, late_items, transfers, delivered, rejected, robots_used."""
    @property
    def rejected(self) -> List[Dict[str, Optional[str]]]:
        """Rejected items, each ``{"item": id, "reason": text or None}``."""
    @property
    def robot_ids(self) -> List[str]:
        """Robot ids, in order."""
    @property
    def auction(self) -> Optional[Dict[str, int]]:
        """Auction counters of the run that made the plan (``None`` when read from a file)."""
    def to_json(self) -> str:
        """What ``baton solve --out`` writes, less its final newline."""
    def to_dict(self) -> Dict[str, Any]:
        """The plan as a dict."""
    def save(self, path: StrPath) -> None:
        """Writes the plan exactly as ``baton solve --out`` does."""
    def actions(self) -> List[Dict[str, Any]]:
        """Every action: robot, index, id, kind, item, partner, location, time, duration,
        carried."""
    def to_pandas(self) -> Any:
        """``actions()`` as a pandas DataFrame (needs the ``pandas`` extra)."""

class History(Plan):
    """An executed history from ``simulate``, with latencies and the checker's verdict."""

    @property
    def latencies(self) -> List[float]:
        """Wall-clock seconds per request, in request order."""
    @property
    def latency(self) -> Dict[str, float]:
        """mean_us, p50_us, p99_us, max_us, as ``baton simulate`` prints them."""
    @property
    def end_time(self) -> float:
        """Simulated time at which the run ended."""
    @property
    def timed_out(self) -> bool:
        """The run stopped at the simulator's time limit with work left."""
    @property
    def accepted(self) -> int:
        """Requests accepted."""
    @property
    def wall_seconds(self) -> float:
        """Wall-clock seconds of the whole simulation."""
    @property
    def report(self) -> Report:
        """The checker's verdict on the history."""
    @property
    def valid(self) -> bool:
        """The checker found the history valid."""
    @property
    def lost(self) -> List[str]:
        """Items lost with a dead robot."""
    @property
    def cancelled(self) -> List[str]:
        """Items cancelled by their requester."""

class Violation:
    """One broken rule."""

    rule: str
    """format, framing, carried, route, travel, transfer_match, capacity, window, duration,
    location, accounting or cost."""
    robot: Optional[str]
    item: Optional[str]
    action: Optional[int]
    """Index of the action in the robot's actions, when one action is at fault."""
    message: str

class Report:
    """The checker's verdict."""

    @property
    def valid(self) -> bool:
        """No rule is violated."""
    @property
    def violations(self) -> List[Violation]:
        """Every violation, in the order the rules ran."""
    @property
    def totals(self) -> Dict[str, Union[int, float]]:
        """Totals recomputed from the actions alone."""
    def rules(self) -> List[str]:
        """The rules broken, each once."""
    def __bool__(self) -> bool: ...

class Answer:
    """The online planner's answer to a request."""

    item: str
    accepted: bool
    reason: Optional[str]
    robots: List[str]
    """Robots that will move the item, in custody order."""
    pickup_time: Optional[float]
    delivery_time: Optional[float]
    revised: List[str]
    """Robots whose plans changed."""

class OnlinePlanner:
    """The library's online planner, one call for one call."""

    def __init__(
        self,
        scenario: ScenarioLike,
        transfers: bool = True,
        *,
        now: float = 0.0,
        plan_items: bool = True,
        delay_threshold: float = 5.0,
        dead_timeout: float = 10.0,
        transfer_scope: Literal["all", "touched"] = "all",
        parallel: bool = True,
        max_waiting_per_robot: Optional[int] = None,
    ) -> None:
        """A planner at time ``now``; ``plan_items=False`` knows only the items aboard robots
        at the start (as ``baton simulate`` starts). ``max_waiting_per_robot``: the admission
        limit (a request is rejected at once while this many accepted requests per working
        robot wait for pickup; ``None``: no limit)."""
    def request(self, item: Dict[str, Any]) -> Answer:
        """A new request (a dict as in ``items[]``)."""
    def advance(self, now: float, reports: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
        """Robots report ``{"robot", "at", "ready_at", "done"}``; returns the events."""
    def cancel(self, item: str) -> List[str]:
        """The requester cancelled ``item``; returns the robots whose plans changed."""
    def robot_delayed(self, robot: str) -> List[str]:
        """The robot fell behind; its unheld items are re-auctioned."""
    def robot_dead(self, robot: str) -> List[Dict[str, Any]]:
        """The robot is dead; returns the events (lost items, re-plans)."""
    def map_changed(self, closed: List[Tuple[str, str]]) -> List[str]:
        """Every edge closed now, as node pairs of the original map (``[]`` reopens all)."""
    def add_robot(self, robot: Dict[str, Any]) -> str:
        """A robot joins (a dict as in ``robots[]``, carrying nothing); returns its id."""
    def improve(self, iterations: int, seed: int = 1) -> List[str]:
        """Ruin-and-recreate iterations on the current schedule."""
    def schedule(self) -> Plan:
        """The current schedule."""
    def item_state(self, item: str) -> Dict[str, Any]:
        """``{"state": ..., "robot"/"time"/"reason": ...}``."""
    def is_alive(self, robot: str) -> bool: ...
    def plan_of(self, robot: str) -> List[Dict[str, Any]]:
        """The robot's plan: id, kind, item, partner, location, time, duration, carried, link."""
    def path(self, a: str, b: str) -> List[str]:
        """Shortest path on the current map (empty when unreachable)."""
    def travel_time(self, robot: str, a: str, b: str) -> float:
        """How long the robot takes from ``a`` to ``b``."""
    @property
    def now(self) -> float: ...
    @property
    def robot_ids(self) -> List[str]: ...
    @property
    def item_ids(self) -> List[str]: ...
    @property
    def closed_edges(self) -> List[Tuple[str, str]]: ...

def solve(
    scenario: ScenarioLike,
    transfers: bool = True,
    improve: Optional[float] = None,
    seed: int = 1,
    *,
    improve_iterations: Optional[int] = None,
    parallel: bool = True,
) -> Plan:
    """Plans every item offline with the auction, as ``baton solve``; ``improve`` seconds (or
    ``improve_iterations``) of the schedule improver follow when given. Releases the GIL;
    Ctrl-C interrupts it."""

def check(scenario: ScenarioLike, plan: PlanLike, history: bool = False) -> Report:
    """The independent checker, as ``baton check [--history]``."""

def simulate(
    scenario: ScenarioLike,
    transfers: bool = True,
    faults: Optional[Union[Dict[str, Any], str]] = None,
    seed: int = 0,
    *,
    report_interval: float = 1.0,
    delay_threshold: float = 5.0,
    dead_timeout: float = 10.0,
    improve_per_minute: float = 0.0,
    transfer_scope: Literal["all", "touched"] = "all",
) -> History:
    """Runs the scenario online in simulated time, as ``baton simulate``."""

def generate_grid(
    items: int,
    robots: int = 80,
    seed: int = 1,
    hard: bool = False,
    chooser: Literal["paper", "meeting"] = "paper",
) -> Scenario:
    """The paper's grid scenario, as ``baton generate grid``."""

def lower_bound(scenario: ScenarioLike) -> float:
    """A cost no schedule can beat (the bound ``baton solve`` prints)."""

def summarize(scenario: ScenarioLike, plan: PlanLike) -> Plan:
    """``plan`` with its summary recomputed from its entries."""

def fig6_columns() -> List[str]:
    """The columns of ``results.csv``."""

def fig6_runs(
    trials: int = 50, items: Optional[List[int]] = None, robots: int = 80, seed: int = 1
) -> List[Dict[str, Any]]:
    """The runs of ``baton experiment fig6``: ``{items, trial, seed, transfers}``."""

def fig6_run(
    items: int,
    trial: int,
    seed: int,
    transfers: bool,
    robots: int = 80,
    *,
    improve_per_minute: float = 0.0,
    parallel: bool = False,
) -> Dict[str, Any]:
    """One run of Fig. 6: its ``results.csv`` row."""
