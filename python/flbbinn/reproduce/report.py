"""REPRODUCTION.md from the reproduction document. Every sentence that states a
direction or a reason is built here from the numbers beside it (`sentence`,
`findings`); nothing is fixed text but the definitions."""

from __future__ import annotations

import math
from pathlib import Path

from . import fig4
from .methods import COMPARED, FLBBINN_METHODS, LABELS, METHODS, PAPER_A, PAPER_METHODS, SHORT, direction
from .paper import PAPER, PAPER_SIGMA, PAPER_STATED_WAITS, PAPER_YUAN, SPEED_FROM
from .sigma import TABLE3_METHODS

SCHEMA = "flbbinn/reproduction"
VERSION = 2


def fmt(v: float | int | None, digits: int = 1) -> str:
    """A number for a table ("–" for none)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def ms(s: dict, digits: int = 1) -> str:
    """mean ± std of a stats dict ("–" when it has no values)."""
    return f"{s['mean']:.{digits}f} ± {s['std']:.{digits}f}" if s.get("n") else "–"


def _neurons(r: dict) -> str:
    """Neurons a method's query used, and what they were."""
    if r["feature_neurons"] is None:
        return f"{r['neurons']} (grid)"
    if r["fallback"]:
        return f"{r['neurons']} (grid: fell back; {r['feature_neurons']} F)"
    if r.get("repaired_neurons"):
        return f"{r['neurons']} (grid: repaired, +{r['repaired_neurons']} F; {r['feature_neurons']} F)"
    parts = [f"{r['feature_neurons']} F"]
    if r["corner_neurons"]:
        parts.append(f"{r['corner_neurons']} corners")
    if r["searched_cells"]:
        parts.append(f"{r['searched_cells']} cells")
    return f"{r['neurons']} ({' + '.join(parts)})"


def claims(row: dict, method: str) -> dict:
    """What a sentence about `method` on this row says, recomputed from the numbers:
    whether it used far fewer neurons than BINN, less time, a path no longer; whether
    it fell back to BINN and why."""
    d = direction(row, method)
    r = row[method]
    return d | {"fallback": r["fallback"] is not None, "cause": r["fallback_cause"], "success": r["success"]}


def sentence(name: str, row: dict, method: str) -> str:
    """One FLBBINN method's query on one scenario against BINN, with the reason where
    it goes against the paper."""
    f, b = row[method], row["binn"]
    c = claims(row, method)
    if not (f["success"] and b["success"]):
        who = [LABELS[k] for k, v in (("binn", b), (method, f)) if not v["success"]]
        return f"{' and '.join(who)} did not reach the query target within the time limit."
    out = []
    if c["fallback"] and c["cause"] == "incomplete":
        out.append(
            f"R_rep ended at {f['r_rep']:.3f} < 1, so by the paper's rules the feature matrix was never established and the robot climbed BINN from the start"
        )
    elif c["fallback"]:
        out.append(f"its feature graph had no way (cause {c['cause']}) after {f['replans']} plan(s), and the robot climbed BINN for the rest")
    t_word = "less" if c["lower_time"] else "more" if f["mission_time_s"] > b["mission_time_s"] + 1e-9 else "the same"
    p_word = "shorter" if f["path_length_m"] < b["path_length_m"] - 1e-9 else "longer" if f["path_length_m"] > b["path_length_m"] + 1e-9 else "equal"
    out.append(
        f"its path is {p_word} ({f['path_length_m']:.1f} m against BINN's {b['path_length_m']:.1f} m) and it took {t_word} time "
        f"({f['mission_time_s']:.1f} s against {b['mission_time_s']:.1f} s, {f['mission_time_s'] / b['mission_time_s']:.2f} of BINN's"
        + (f"; the paper's FLBBINN: {PAPER[name]['flbbinn'][2] / PAPER[name]['binn'][2]:.2f})" if method in FLBBINN_METHODS else ")")
    )
    if f["narrow_passes"] or b["narrow_passes"]:
        out.append(
            f"it went through {f['narrow_passes']} gap(s) narrower than two robot diameters (BINN {b['narrow_passes']}), min clearance {fmt(f['min_clearance_m'], 2)} m"
        )
    n_word = "far fewer" if c["fewer_neurons"] else "not far fewer"
    out.append(f"it used {n_word} neurons ({_neurons(f)} against {b['neurons']})")
    if p_word == "longer" and not c["fallback"]:
        ref, plan = row.get("reference_m"), f.get("plan_length_m")
        if ref and plan and plan > 1.05 * ref:
            out.append(
                f"its first plan ({plan:.1f} m) is {plan / ref:.2f} times the exact any-angle path at the same clearance ({ref:.1f} m): the graph holds only where the mission's robots drove"
            )
        elif f["world_events"]:
            out.append(f"the world changed on its way ({f['world_events']} changes) and each method met them at other places and times")
        else:
            out.append("it keeps out of its landscape's negative ring while BINN (equation (2), beta = 0) passes right beside the obstacles")
    return "; ".join(out) + "."


def findings(doc: dict) -> list[str]:
    """Where each FLBBINN method, with the paper's rules first, does not reproduce the
    paper's claims (far fewer neurons, less time, a path no longer than BINN's on
    every scenario; lower mean time over random positions), with the numbers."""
    out = []
    rows = dict(doc["table1"]) | {"real-map": doc["table2"]}
    for method in FLBBINN_METHODS:
        failed = [n for n, r in rows.items() if not r[method]["success"]]
        if failed:
            out.append(
                f"{LABELS[method]}, the worked example: did not reach the query target in {len(failed)} of {len(rows)} scenarios: "
                + ", ".join(f"{n} ({_failure(rows[n][method])})" for n in failed)
                + "."
            )
        for claim, words in (("fewer_neurons", "far fewer neurons"), ("lower_time", "less time"), ("shorter_path", "a path no longer")):
            bad = [n for n, r in rows.items() if not direction(r, method)[claim] and r[method]["success"]]
            if bad:
                detail = ", ".join(
                    f"{n} ({rows[n][method]['neurons']} against {rows[n]['binn']['neurons']} neurons)"
                    if claim == "fewer_neurons"
                    else f"{n} ({fmt(rows[n][method]['mission_time_s'])} against {fmt(rows[n]['binn']['mission_time_s'])} s)"
                    if claim == "lower_time"
                    else f"{n} ({fmt(rows[n][method]['path_length_m'])} against {fmt(rows[n]['binn']['path_length_m'])} m)"
                    for n in bad
                )
                out.append(f"{LABELS[method]}, the worked example: not {words} than BINN in {len(bad)} of {len(rows)} scenarios: {detail}.")
        slow = []
        for n, t in doc["table1_random"].items():
            if method not in t["summary"]:
                continue
            fm, bm = t["summary"][method]["mission_time_s"], t["summary"]["binn"]["mission_time_s"]
            if not (fm.get("n") and bm.get("n") and fm["mean"] < bm["mean"]):
                slow.append(f"{n} ({ms(fm)} against {ms(bm)} s)")
        if slow:
            out.append(
                f"{LABELS[method]}, random positions: mean time not lower than BINN's in {len(slow)} of {len(doc['table1_random'])} scenarios: {', '.join(slow)}."
            )
    for n, t in doc["table1_random"].items():
        for r in t["rows"]:
            for k in ("printed", "paper"):
                if r[k]["fallback"] is None and r[k]["success"] and r["binn"]["success"]:
                    out.append(
                        f"{LABELS[k]}, {n} seed {r['seed']}: R_rep reached 1, so its matrix was established and planned over: "
                        f"{fmt(r[k]['path_length_m'])} m / {fmt(r[k]['mission_time_s'])} s against BINN's {fmt(r['binn']['path_length_m'])} m / "
                        f"{fmt(r['binn']['mission_time_s'])} s."
                    )
                elif r[k]["fallback_cause"] == "does_not_terminate":
                    out.append(
                        f"{LABELS[k]}, {n} seed {r['seed']}: R_rep reached 1 and Algorithm 3's loop as printed did not terminate; the robot climbed (7)."
                    )
    a5 = [(n, r["missions"]["paper_a5"]) for n, r in rows.items() if r["missions"]["paper_a5"]["rescued"] < r["missions"]["paper_a5"]["targets"]]
    if a5:
        out.append(
            f"{LABELS['paper_a5']}: its learning missions left targets unrescued in {len(a5)} of {len(rows)} scenarios ("
            + ", ".join(f"{n} {m['rescued']}/{m['targets']} with {m['stalls']} stalls" for n, m in a5)
            + f"): the plateau of A = {PAPER_A:g} has true local maxima."
        )
    gate = [(n, r["r_rep_sensed"]["paper"]) for n, r in rows.items() if r["r_rep_sensed"]["paper"] is not None and r["r_rep_sensed"]["paper"] < 1.0]
    if gate:
        out.append(
            f"With the cells its robots sensed as R_rep's denominator the paper's gate still stays shut in {len(gate)} of {len(rows)} scenarios "
            f"(R_rep {', '.join(f'{n} {v:.3f}' for n, v in gate)})."
        )
    if "table3" in doc:
        t3 = doc["table3"]
        for k, _, _ in TABLE3_METHODS:
            tr = table3_trend(t3, k)
            # the direction against the paper's, whichever way it goes
            same = tr["travel_rises"] and all(v == t3["reps"] for v in tr["success"])
            way = "the paper's direction" if same else "not the paper's direction"
            out.append(
                f"{LABELS[k]}, Table III ({way}): travel {'rises' if tr['travel_rises'] else 'does not rise'} with σ "
                f"({', '.join(fmt(v) for v in tr['travel_m'])} m against the paper's {', '.join(f'{v[0]:g}' for v in PAPER_SIGMA.values())} m), "
                f"successes {', '.join(str(v) + '/' + str(t3['reps']) for v in tr['success'])} against the paper's 20/20."
            )
    if doc.get("fig4"):
        for name, _ in fig4.METHODS:
            hits = {s: r["collisions"] for s, r in doc["fig4"][name].items() if r["collisions"]}
            if hits:
                out.append(
                    f"{LABELS[name]}, Fig. 4: collisions with the obstacles at σ = "
                    + ", ".join(f"{s} ({n})" for s, n in hits.items())
                    + ": with no ring a segment between two free cells passes a block's corner closer than the robot's radius (the paper: at σ = -1.5 'the robot might have collisions with obstacles')."
                )
            o = fig4.ordered_like_the_paper(doc["fig4"][name])
            if not (o["length"] and o["clearance"]):
                runs = doc["fig4"][name]
                out.append(
                    f"{LABELS[name]}, Fig. 4: length {'rises' if o['length'] else 'does not rise'} and clearance {'rises' if o['clearance'] else 'does not rise'} "
                    f"with σ ({', '.join(fmt(r['path_length_m']) + ' m' for r in runs.values())} at σ = {', '.join(runs)}); the paper's rise."
                )
    incomplete = [n for n, r in rows.items() if r["paper"]["fallback_cause"] == "incomplete"]
    if incomplete:
        reps = ", ".join(f"{n} {rows[n]['learned']['paper']['r_rep']:.3f}" for n in incomplete)
        out.append(
            f"By the paper's rules the matrix is established only at R_rep = 1, which the learning never reached in {len(incomplete)} of {len(rows)} scenarios (R_rep {reps}): "
            "R_rep counts every cell with non-negative activity, also the rooms and corners no robot saw."
        )
    return out


def markdown(doc: dict) -> str:
    """REPRODUCTION.md from the reproduction document."""
    L: list[str] = []
    a = L.append
    tm = doc["time_model"]
    a("# Reproduction of Li & Yang, IEEE TIE 2024, by flbbinn")
    a("")
    a(
        f"flbbinn {doc['flbbinn_version']}, {'quick' if doc['quick'] else 'full'} run ({len(doc['seeds'])} random seeds a scenario), "
        f"{doc['wall_time_s']:.0f} s on this machine. Every number below is in `reproduction.json` (schema `{SCHEMA}` v{VERSION}); "
        "each scenario's results.json (ours and the paper's rules) is in `runs/` beside this file (the copy in the repository, docs/reproduction, leaves them out)."
    )
    a("")
    a("## The methods")
    a("")
    a("Every table shows these side by side (docs/design.md lists each addition of ours with its switch):")
    a("")
    a("- **BINN**: traditional BINN, equation (2) (beta = 0), climbs the query target's field; its robot waits until activity reaches it.")
    a(
        "- **FLBBINN, the paper's method as printed** (`features.rules: printed`): its robots climb equation (7) with beta = "
        f'{doc.get("paper_beta", 1.0):g} (the paper: "a positive constant"; docs/design.md says how it was chosen); Algorithm 2\'s channels '
        "and connection checks read that same landscape, with the targets still waiting as its inputs (a query's goal afterwards); Algorithm 3's "
        "loop runs as printed, each end joined to its corresponding feature neuron, no shortcut and no string pulling; every addition of ours "
        "off. As printed the loop starts at f_target, whose cost is infinite, so it never improves a neighbour and ends only where both ends "
        "share their feature neuron (`LoopDoesNotTerminateError`). The paper establishes the matrix at R_rep = 1; until then its robots climb "
        "(7), and so does this column."
    )
    a(
        "- **FLBBINN, as printed with the fix its Algorithm 3 needs to run** (`features.rules: paper`): the same, with the loop read as the "
        "Dijkstra it describes (cost zero at f_target, where it starts; f_curr the open neuron of least cost)."
    )
    a(
        "- **FLBBINN, as printed with the fix, planned below R_rep = 1**: the same learned neurons with one rule of ours (`plan_incomplete`): what "
        "Algorithm 3 does with the paper's Algorithm 2 once it may run."
    )
    a(f"- **FLBBINN, as printed with the fix, at the paper's A = {PAPER_A:g}** (our scenarios use A = 10): its own mission and query.")
    a(
        "- **FLBBINN, ours** (`features.rules: flbbinn`, the default): plain BINN fields (2); the checks read the safety landscape, (7) with "
        "the obstacles as its only inputs, whose ring closes no passage the robot fits through; chains, repair, local joins, planning below "
        "R_rep = 1, string pulling."
    )
    a("")
    a(
        "*Neurons* counts, for every method alike, what its query used: the feature neurons (F), the corners and the grid cells a local "
        "join searched (each also in its own column); a query that climbed BINN, from the start or after a fallback, used every grid cell."
    )
    a("")
    a("## The time model, calibrated once")
    a("")
    sp = tm["implied_speeds"]
    a(
        f"Robots drive at {tm['speed_mps']:g} m/s: FLBBINN plans at once, so the paper's FLBBINN time is its path over the speed, and its "
        f"rows give {', '.join(f'{k} {sp[k]:.3f}' for k in SPEED_FROM)} m/s (house-closed {sp['house-closed']:.3f}, the real map "
        f"{sp['real-map']:.3f}: the mean of the first four). BINN's fields share one compute budget of {tm['budget']:g} neuron updates per "
        "second over all their neurons (`time.neuron_updates_per_s`), found once on the static query so that BINN waits there as long as "
        f"the paper's static row implies ({tm['waits']['static']['paper_s']:.2f} s = 52.6 s - 60.4 m / {tm['speed_mps']:g} m/s), and held "
        "for every scenario (`python -m flbbinn.reproduce.calibrate`)."
    )
    a("")
    a("| scenario | BINN neurons | BINN wait here s | the paper's implied wait s | the paper's stated wait s |")
    a("| --- | --- | --- | --- | --- |")
    for n, w in tm["waits"].items():
        stated = PAPER_STATED_WAITS.get(n)
        a(f"| {n} | {w['neurons']} | {fmt(w['ours_s'])} | {w['paper_s']:.1f} | {fmt(stated)} |")
    a("")
    a(
        "The paper's text states two waits of its own: "
        + "; ".join(f"{n} {v:g} s (its rows imply {tm['waits'][n]['paper_s']:.1f} s)" for n, v in PAPER_STATED_WAITS.items())
        + ". Stated and implied disagree by several times on the house, so the calibration uses the static row alone."
    )
    a("")
    a("## Table I: the worked example (each scenario's fixed query)")
    a("")
    a("| scenario | method | neurons used | path m | time s | BINN wait s | min clearance m | narrow gaps | fallback | paper neurons / path m / time s |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, row in doc["table1"].items():
        for k in METHODS:
            r = row[k]
            p = PAPER[name]["binn" if k == "binn" else "flbbinn"]
            paper = f"{p[0]} / {p[1]} / {p[2]}" if k in ("binn", "printed", "paper") else ""
            a(
                f"| {name} | {SHORT[k]} | {_neurons(r)} | {fmt(r['path_length_m'])} | {fmt(r['mission_time_s'])} | "
                f"{fmt(r['wait_s']) if k == 'binn' else ''} | {fmt(r['min_clearance_m'], 2)} | {r['narrow_passes']} | {r['fallback_cause'] or ''} | {paper} |"
            )
    a("")
    a(
        "The paper's numbers come from its own layouts (the figures are missing; each scenario file describes ours), so lengths differ; "
        "the comparison is about direction. Learned: "
        + "; ".join(
            f"{n} {r['learned']['paper']['feature_neurons']} neurons in {r['learned']['paper']['components']} part(s) by the paper's rules, "
            f"{r['learned']['ours']['feature_neurons']} in {r['learned']['ours']['components']} by ours"
            for n, r in doc["table1"].items()
        )
        + "."
    )
    a("")
    a(
        f"The paper's A = {PAPER_A:g} against our A = 10, the paper's method's learning missions (targets rescued of all, stalls): "
        + "; ".join(
            f"{n} A = {PAPER_A:g}: {r['missions']['paper_a5']['rescued']}/{r['missions']['paper_a5']['targets']}, {r['missions']['paper_a5']['stalls']} stalls; "
            f"A = 10: {r['missions']['paper']['rescued']}/{r['missions']['paper']['targets']}, {r['missions']['paper']['stalls']} stalls"
            for n, r in (dict(doc["table1"]) | {"real-map": doc["table2"]}).items()
        )
        + f". At A = {PAPER_A:g} the lateral gain 6.83 mu B exceeds A: free space settles on a plateau with true local maxima (docs/design.md)."
    )
    a("")
    a(
        "R_rep's denominator (the paper's gate is R_rep = 1): every cell with non-negative activity, the paper's reading, against the cells its "
        "mission's robots sensed (in sight of a cell they passed), for the paper's method and ours: "
        + "; ".join(
            f"{n} {r['learned']['paper']['r_rep']:.3f} against {fmt(r['r_rep_sensed']['paper'], 3)} (ours {r['learned']['ours']['r_rep']:.3f} against "
            f"{fmt(r['r_rep_sensed']['ours'], 3)})"
            for n, r in (dict(doc["table1"]) | {"real-map": doc["table2"]}).items()
        )
        + "."
    )
    a("")
    a("### What each method did, scenario by scenario")
    a("")
    for name, per in doc["sentences"].items():
        for k in COMPARED:
            a(f"- **{name}**, {LABELS[k]}: {per[k]}")
    a("")
    a(f"## Table I by the paper's protocol: random positions ({len(doc['seeds'])} seeds a scenario, mean ± std over the runs that succeeded)")
    a("")
    a(
        "Robots, targets and the query's ends at random free cells; on the maps of convex blocks every block that does not touch the "
        "map's edge moved by up to two cells; the house keeps its walls."
    )
    a("")
    a("| scenario | method | success | neurons used | path m | time s | time / BINN's | faster than BINN | narrow gaps | fallbacks | collisions |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, t in doc["table1_random"].items():
        n = len(t["seeds"])
        s = t["summary"]
        for k in (m for m in METHODS if m in s):
            v = s[k]
            ratio = ms(v["time_ratio"], 2) if k != "binn" else ""
            faster = f"{v['lower_time']}/{n}" if k != "binn" else ""
            a(
                f"| {name} | {SHORT[k]} | {v['success']}/{n} | {ms(v['neurons'], 0)} | {ms(v['path_length_m'])} | {ms(v['mission_time_s'])} | "
                f"{ratio} | {faster} | {v['narrow_passes']} | {v['fallbacks']} | {v['collisions']} |"
            )
    a("")
    a("![each FLBBINN method over BINN per query, random variants](figures/random-ratios.png)")
    a("")
    r = doc["table2"]
    real = PAPER["real-map"]
    a("## Table II: the real map")
    a("")
    a(
        "The Willow Garage office map (0.1 m cells) cropped to 324 x 103 cells (33,372 neurons, the paper's count), three robots, six targets, then a query across the map."
    )
    a("")
    a("| method | neurons used | path m | time s | fallback | paper neurons / path m / time s |")
    a("| --- | --- | --- | --- | --- | --- |")
    for k in METHODS:
        x = r[k]
        pp = real["binn" if k == "binn" else "flbbinn"]
        a(
            f"| {LABELS[k]} | {_neurons(x)} | {fmt(x['path_length_m'])} | {fmt(x['mission_time_s'])} | {x['fallback_cause'] or ''} | {pp[0]} / {pp[1]} / {pp[2]} |"
        )
    a("")
    _table3(doc, a)
    _chi(doc, a)
    a("## Figures")
    a("")
    a("### The parameter figure")
    a("")
    a("![activity landscapes for (A, mu)](figures/parameters.png)")
    a("")
    info = doc["parameters"]
    lo = {k: v["log10_min"] for k, v in info.items()}
    steep = min(lo, key=lo.get)  # type: ignore[arg-type]
    flat = max(lo, key=lo.get)  # type: ignore[arg-type]
    a(
        f"The steepest landscape is {steep} (log10 ζ down to {lo[steep]:.1f}), the flattest {flat} (down to {lo[flat]:.1f}): larger A makes "
        "activity fall faster with distance from a target, larger mu spreads it further."
    )
    a("")
    fig4_section(doc, a)
    for name, files in doc["figures"].items():
        if isinstance(files, list):
            a(f"### {name}")
            a("")
            a(" ".join(f"![{name} {Path(f).stem.removeprefix(name + '-')}]({f})" for f in files))
            a("")
    a("## Where the paper's claims are not reproduced")
    a("")
    found = doc["findings"]
    if not found:
        a("Nowhere: every FLBBINN method plans with far fewer neurons, less time and a path no longer than BINN's in every scenario.")
    for f in found:
        a(f"- {f}")
    a("")
    a("## Direction checks (the worked example)")
    a("")
    a("| scenario | method | far fewer neurons (≥ 10x) | less time | path no longer | lower mean time (random) |")
    a("| --- | --- | --- | --- | --- | --- |")
    yes = lambda v: "yes" if v else ("no" if v is not None else "–")  # noqa: E731
    for name, per in doc["checks"].items():
        for k, c in per.items():
            a(
                f"| {name} | {SHORT[k]} | {yes(c['fewer_neurons'])} | {yes(c['lower_time'])} | {yes(c['shorter_path'])} | {yes(c.get('lower_mean_time_random'))} |"
            )
    a("")
    return "\n".join(L)


def _table3(doc: dict, a) -> None:
    t3 = doc["table3"]
    a(
        f"## Table III: sigma on the real map, with moving people and sudden obstacles ({t3['reps']} runs of one route each, "
        f"{t3['route_length_m']:.1f} m at its shortest)"
    )
    a("")
    a(
        f"Each run has its own {t3['people']} people (discs of radius 0.3 m walking 4 m across the route at 0.4-1.0 m/s) and "
        f"{t3['boxes']} boxes (0.6 m) appearing on it in the first 25 s, the same for every sigma and method (seeded); success is the target "
        "reached with no collision. Min clearance is the least, over the runs, of the simulator's distance from the robot's 0.3 m "
        "footprint to an obstacle cell."
    )
    a("")
    a("| sigma | method | learned neurons (parts) | success | travel m | min clearance m | mean min clearance m | collisions | fallbacks | paper m (success) |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for s, e in t3["sigma"].items():
        for k, rules, _ in TABLE3_METHODS:
            v = e[k]
            learned = e["learned"][rules]
            paper = f"{PAPER_SIGMA[float(s)][0]} ({PAPER_SIGMA[float(s)][1]}/20)" if k == "printed" else ""
            a(
                f"| {s} | {SHORT[k]} | {learned['feature_neurons']} ({learned['components']}) | {v['success']}/{t3['reps']} | {ms(v['path_length_m'])} | "
                f"{fmt(v['min_clearance_m'], 3)} | {fmt(v['mean_min_clearance_m'], 3)} | {v['collisions']} | {v['fallbacks']} | {paper} |"
            )
    y = t3["yuan"]
    if "skipped" in y:
        a(f"| – | Yuan et al. | not run: {y['skipped']} | | | | | | | {PAPER_YUAN[0]} ({PAPER_YUAN[1]}/20) |")
    else:
        a(
            f"| – | Yuan et al. (frozen) | {y['model']['features']} (GMM of {y['model']['components']}) | {y['success']}/{t3['reps']} | {ms(y['path_length_m'])} | "
            f"{fmt(y['min_clearance_m'], 3)} | {fmt(y['mean_min_clearance_m'], 3)} | {y['collisions']} | – | {PAPER_YUAN[0]} ({PAPER_YUAN[1]}/20) |"
        )
    a("")
    for line in doc["table3_notes"]:
        a(f"- {line}")
    a("")


def _chi(doc: dict, a) -> None:
    g = doc["gap"]
    c, f = g["chi"], g["flbbinn"]
    a("## Chi et al.'s matrix against FLBBINN's (the paper's eq. (18) discussion, Fig. 6)")
    a("")
    a(
        "Chi et al. join two feature neurons wherever the straight segment between them is clear of the obstacles grown by the robot's "
        "radius; FLBBINN also keeps the segment out of the safety ring. Over the paper's rules' neurons in every scenario of Table I "
        "(the `Chi et al.` rows above) and on a hand-made room whose wall has a 0.8 m gap for a 0.6 m robot:"
    )
    a("")
    a("| method | edges | path m | min clearance m | narrow gaps | collisions |")
    a("| --- | --- | --- | --- | --- | --- |")
    for name, v in (("Chi et al.", c), ("FLBBINN", f)):
        a(f"| {name} | {len(v['edges'])} | {v['path_length_m']:.2f} | {v['min_clearance_m']:.2f} | {v['narrow_passes']} | {v['collisions']} |")
    a("")
    joined = [e for e in c["edges"] if e not in f["edges"]]
    a(
        f"Chi et al. join {', '.join(f'N{x + 1}-N{y + 1}' for x, y in joined) or 'no pair'} that FLBBINN refuses; their robot's way is "
        f"{'shorter' if c['path_length_m'] < f['path_length_m'] else 'not shorter'} ({c['path_length_m']:.2f} against {f['path_length_m']:.2f} m) "
        f"with {'less' if c['min_clearance_m'] < f['min_clearance_m'] else 'no less'} clearance ({c['min_clearance_m']:.2f} against {f['min_clearance_m']:.2f} m)."
    )
    a("")
    a(f"![Fig. 6]({doc['figures']['gap']})")
    a("")
    rows = dict(doc["table1"]) | {"real-map": doc["table2"]}
    narrow = {k: sum(r[k]["narrow_passes"] for r in rows.values()) for k in ("chi", "paper_early", "ours")}
    clear = {
        k: min((r[k]["min_clearance_m"] for r in rows.values() if r[k]["min_clearance_m"] is not None), default=None) for k in ("chi", "paper_early", "ours")
    }
    a(
        f"Over the six worked examples, narrow gaps passed: Chi et al. {narrow['chi']}, FLBBINN with the paper's rules below R_rep = 1 "
        f"{narrow['paper_early']}, ours {narrow['ours']}; the least clearance: {fmt(clear['chi'], 3)}, {fmt(clear['paper_early'], 3)} and "
        f"{fmt(clear['ours'], 3)} m."
    )
    a("")


def table3_notes(t3: dict) -> list[str]:
    """Sentences on Table III computed from it: the parts of the learned graphs, the
    fallbacks, and whether clearance rises with sigma."""
    out = []
    sig = list(t3["sigma"])
    reps = t3["reps"]
    y = t3.get("yuan", {})
    if "runs" in y:
        out.append(
            f"Yuan et al.'s frozen model ({y['model']['features']} features from a mixture of {y['model']['components']} components fitted to "
            f"{y['model']['poses']} tour poses, {y['model']['tour_edges']} tour transitions): {y['success']}/{reps} successes; "
            f"{y['no_plan']} runs found no way over its features, {y['collisions']} ended in a collision (it follows its plan as made, "
            "with no clearance and no update when the world changes)."
        )
    parts = ", ".join(
        f"σ = {s}: {e['learned']['paper']['components']} by the paper's rules, {e['learned']['flbbinn_before_repair']['components']} by ours before the repair, "
        f"{e['learned']['flbbinn']['components']} after"
        for s, e in t3["sigma"].items()
    )
    out.append(f"Parts of the learned feature graph: {parts}.")
    for k, _, _ in TABLE3_METHODS:
        fb = {s: t3["sigma"][s][k]["fallbacks"] for s in sig}
        climbs = "(7), whose ring follows σ" if k in PAPER_METHODS else "BINN (2), which keeps no ring, so its clearance does not follow σ"
        if any(fb.values()):
            out.append(f"{LABELS[k]} fell back in {', '.join(f'{v}/{reps} runs at σ = {s}' for s, v in fb.items())}; a fallback climbs {climbs}.")
        failed = {s: reps - t3["sigma"][s][k]["success"] for s in sig}
        if any(failed.values()):
            why = "; ".join(f"σ = {s}: {_why(t3['sigma'][s][k])}" for s, v in failed.items() if v)
            out.append(f"{LABELS[k]} did not reach the target cleanly in {', '.join(f'{v}/{reps} at σ = {s}' for s, v in failed.items() if v)} ({why}).")
        clear = [t3["sigma"][s][k]["mean_min_clearance_m"] for s in sig]
        if all(c is not None for c in clear):
            rises = all(b >= a_ - 1e-9 for a_, b in zip(clear, clear[1:])) and clear[-1] > clear[0] + 1e-3
            out.append(
                f"{LABELS[k]}: the mean min clearance {'rises' if rises else 'does not rise'} with σ ({', '.join(f'{c:.3f}' for c in clear)} m at σ = {', '.join(sig)})."
            )
        trend = table3_trend(t3, k)
        out.append(
            f"{LABELS[k]}: travel {'rises' if trend['travel_rises'] else 'does not rise'} with σ "
            f"({', '.join(fmt(v) for v in trend['travel_m'])} m; the paper {', '.join(f'{PAPER_SIGMA[float(x)][0]:g}' for x in sig)} m, rising), "
            f"successes {', '.join(f'{v}/{reps}' for v in trend['success'])} (the paper 20/20 each)."
        )
    return out


def _why(e: dict) -> str:
    """Why a method's runs at one sigma failed: fallback causes, collisions, not reached."""
    causes: dict[str, int] = {}
    for r in e["runs"]:
        if r["success"]:
            continue
        c = "collision" if r["collisions"] else (r["fallback_cause"] or "no way") if r["reached"] else f"not reached ({r['fallback_cause'] or 'no fallback'})"
        causes[c] = causes.get(c, 0) + 1
    return ", ".join(f"{n} {c}" for c, n in causes.items())


def table3_trend(t3: dict, method: str) -> dict:
    """Table III for one method in the paper's terms: mean travel at each sigma (None
    where no run succeeded), whether it rises with sigma as the paper's does, and the
    successes."""
    sig = list(t3["sigma"])
    travel = [t3["sigma"][s][method]["path_length_m"].get("mean") for s in sig]
    ok = [v for v in travel if v is not None]
    rises = len(ok) == len(travel) and all(b >= a - 1e-9 for a, b in zip(travel, travel[1:])) and travel[-1] > travel[0] + 1e-6  # type: ignore[operator]
    return {"travel_m": travel, "travel_rises": rises, "success": [t3["sigma"][s][method]["success"] for s in sig]}


def fig4_section(doc: dict, a) -> None:
    """Fig. 4 and the beta sweep: each run's length and clearances."""
    f = doc.get("fig4")
    if not f:
        return
    a("### Fig. 4: one rescue at three σ")
    a("")
    a(f"![one rescue at three sigma]({doc['figures']['sigma']})")
    a("")
    a(
        f"`{f['scenario']}`: one robot, one target across four blocks; each method learns from the mission at each σ, then one robot from "
        f"rest drives the same way. Clearance: from the robot's footprint to the nearest obstacle cell, the minimum and the mean over the "
        f"points within {f['near_m']:g} m of one."
    )
    a("")
    a("| method | σ | beta | path m | min clearance m | mean clearance m | collisions | how |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, _ in fig4.METHODS:
        for s, r in f[name].items():
            how = f"climbed (7): {r['fallback_cause']}" if r["fallback_cause"] else "planned over the feature matrix"
            a(
                f"| {SHORT[name]} | {s} | {r['beta']:g} | {fmt(r['path_length_m'])} | {fmt(r['min_clearance_m'], 2)} | "
                f"{fmt(r['mean_clearance_near_m'], 2)} | {r['collisions']} | {how} |"
            )
    a("")
    for name, _ in fig4.METHODS:
        o = fig4.ordered_like_the_paper(f[name])
        a(
            f"- {LABELS[name]}: {fig4.distinct_paths(f[name])} different paths at the three σ; length {'rises' if o['length'] else 'does not rise'} "
            f"and clearance {'rises' if o['clearance'] else 'does not rise'} with σ (the paper's Fig. 4: both rise)."
        )
    a("")
    a('The beta sweep (the paper\'s method on the same map; the paper leaves beta open, "a positive constant, beta in [0, 1]"):')
    a("")
    a("| beta | " + " | ".join(f"σ = {s}: path m / mean clearance m" for s in next(iter(f["beta_sweep"].values()))) + " | different paths |")
    a("| --- | " + " | ".join("---" for _ in next(iter(f["beta_sweep"].values()))) + " | --- |")
    for b, per in f["beta_sweep"].items():
        a(
            f"| {b} | "
            + " | ".join(f"{fmt(r['path_length_m'])} / {fmt(r['mean_clearance_near_m'], 2)}" for r in per.values())
            + f" | {fig4.distinct_paths(per)} |"
        )
    a("")


def _failure(r: dict) -> str:
    """Why a method's query did not reach its target, as far as the row tells."""
    how = f"fell back ({r['fallback_cause']}) and " if r["fallback"] else ""
    return f"{how}stopped after {fmt(r['path_length_m'])} m"
