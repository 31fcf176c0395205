"""The README's reproduction table, generated from the committed reproduction
(docs/reproduction/reproduction.json), never typed in: ``python -m
flbbinn.reproduce.readme --write`` puts it between the README's markers, and a test
checks the README holds what the committed results give.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .paper import PAPER
from .report import fmt

BEGIN = "<!-- reproduction table: generated from docs/reproduction/reproduction.json by `python -m flbbinn.reproduce.readme --write`; do not edit -->"
END = "<!-- end of the reproduction table -->"


def _cell(r: dict) -> str:
    """neurons / path m / time s of one method's query, the neurons named."""
    if r["feature_neurons"] is None:
        n = f"{r['neurons']}"
    elif r["fallback"]:
        # the paper's method's robot climbs its own landscape (7), ours BINN (2)
        climbed = "climbed (7)" if r.get("rules") in ("paper", "printed") else "BINN"
        n = f"{r['neurons']} ({climbed}: {r['fallback_cause']})"
    elif r.get("repaired_neurons"):
        n = f"{r['neurons']} (graph repaired by a grid search)"
    else:
        n = f"{r['neurons']}" + (f" ({r['feature_neurons']} F + {r['searched_cells']} cells)" if r["searched_cells"] else "")
    return f"{n} / {fmt(r['path_length_m'])} / {fmt(r['mission_time_s'])}"


def table(doc: dict) -> str:
    """The table: per scenario, BINN, FLBBINN by the paper's method as printed and with
    the fix its Algorithm 3 needs to run, ours, and the paper's own numbers."""
    rows = dict(doc["table1"]) | {"real-map": doc["table2"]}
    out = [
        BEGIN,
        "| scenario | BINN | FLBBINN, the paper's method as printed | as printed, with the fix its loop needs to run | FLBBINN, ours | the paper: BINN | the paper: FLBBINN |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in rows.items():
        p = PAPER[name]
        out.append(
            f"| {name} | {_cell(r['binn'])} | {_cell(r['printed'])} | {_cell(r['paper'])} | {_cell(r['ours'])} | "
            f"{p['binn'][0]} / {p['binn'][1]} / {p['binn'][2]} | {p['flbbinn'][0]} / {p['flbbinn'][1]} / {p['flbbinn'][2]} |"
        )
    out.append(END)
    return "\n".join(out)


def block_of(readme: str) -> str | None:
    """The README's generated block (markers included), or None."""
    if BEGIN not in readme or END not in readme:
        return None
    a = readme.index(BEGIN)
    return readme[a : readme.index(END, a) + len(END)]


def main() -> None:
    """The command line: ``python -m flbbinn.reproduce.readme [--write]``."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=Path("docs/reproduction/reproduction.json"))
    ap.add_argument("--readme", type=Path, default=Path("README.md"))
    ap.add_argument("--write", action="store_true", help="replace the README's block with the generated table")
    a = ap.parse_args()
    t = table(json.loads(a.results.read_text()))
    if not a.write:
        print(t)
        return
    text = a.readme.read_text()
    old = block_of(text)
    if old is None:
        raise SystemExit(f"{a.readme}: no block between {BEGIN!r} and {END!r}")
    a.readme.write_text(text.replace(old, t))
    print(f"wrote the table into {a.readme}")


if __name__ == "__main__":
    main()
