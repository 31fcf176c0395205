"""Planning from many threads on one feature map: every plan succeeds and equals the
plan made alone, under our rules (plans read the map together) and the paper's (plans
take turns, each aiming the landscape at its goal)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import flbbinn
from conftest import ROOT, SCENARIOS


def _queries(m: flbbinn.OccupancyMap, blocked: np.ndarray, n: int, seed: int) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), 2, replace=False)]
        out.append((m.cell_center(int(i0), int(j0)), m.cell_center(int(i1), int(j1))))
    return out


def _plan(fm: flbbinn.FeatureMap, q) -> tuple:
    try:
        p = fm.plan(*q)
    except flbbinn.errors.PlanningError as e:
        return (type(e).__name__,)
    return (p.method, p.path_m.tobytes())


def _in_threads(fm: flbbinn.FeatureMap, queries: list, threads: int, rounds: int) -> list[list[tuple]]:
    """Each thread plans every query `rounds` times; a barrier starts them together."""
    got: list[list[tuple]] = [[] for _ in range(threads)]
    errors: list[BaseException] = []
    go = threading.Barrier(threads)

    def work(k: int) -> None:
        try:
            go.wait()
            for _ in range(rounds):
                got[k].extend(_plan(fm, q) for q in queries)
        except BaseException as e:  # noqa: BLE001 - reported below, with its thread
            errors.append(e)

    ts = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert errors == []
    return got


@pytest.mark.parametrize("fresh", [False, True], ids=["index-built", "index-built-by-the-threads"])
def test_eight_threads_plan_on_one_feature_map_as_one_does(fresh):
    from flbbinn.maps import planning_blocked

    m = flbbinn.load_map(ROOT / "tests" / "data" / "maps" / "ros" / "aws-small-house" / "map.yaml")
    fm = flbbinn.learn(m, robot_radius_m=0.2, missions=2, seed=0)
    queries = _queries(m, planning_blocked(m, 0.2), 25, seed=3)
    alone = [_plan(fm, q) for q in queries]
    assert sum(a[0] in ("flbbinn", "binn") for a in alone) >= 20
    if fresh:
        # a copy has no planning index yet: the threads' first plans build it together
        fm = flbbinn.FeatureMap(fm.core.copy(), fm.map, fm.robot_radius_m, fm.landscape_parameters, fm.neuron_step, fm.whole_map)
    for got in _in_threads(fm, queries, threads=8, rounds=2):
        assert got == alone * 2


def test_paper_rule_plans_take_turns_and_each_climbs_its_own_goal():
    small = flbbinn.load_scenario(SCENARIOS / "paper" / "fig4.yaml").map
    fm = flbbinn.learn(small, robot_radius_m=0.3, missions=1, seed=0, rules="paper")
    from flbbinn.maps import planning_blocked

    queries = _queries(small, planning_blocked(small, 0.3), 6, seed=1)
    alone = [_plan(fm, q) for q in queries]
    assert len({a for a in alone}) > 1
    for got in _in_threads(fm, queries, threads=4, rounds=1):
        assert got == alone


def test_changes_and_plans_on_one_feature_map_take_turns():
    """Changes to the feature map (a repair) and plans on another thread take turns:
    no 'Already borrowed' error, every plan made."""
    sc = flbbinn.load_scenario(SCENARIOS / "paper" / "static.yaml")
    fm = flbbinn.learn(sc.map, robot_radius_m=0.3, missions=1, seed=0)
    pts = fm.neurons_m
    planned: list[tuple] = []

    def plans() -> None:
        for k in range(20):
            planned.append(_plan(fm, (tuple(pts[k % len(pts)]), tuple(pts[-1 - k % len(pts)]))))

    t = threading.Thread(target=plans)
    t.start()
    for _ in range(3):
        fm.core.repair()
    t.join()
    assert len(planned) == 20 and all(p[0] in ("flbbinn", "binn") for p in planned)
