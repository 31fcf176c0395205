"""Checks the commit messages made since the house rule (CONTRIBUTING.md): a subject
of at most 72 characters, a blank line, then a body. Commits up to `BASE` predate the
rule and are left alone. Run from the repository's root (`.ci/run` does):

    python scripts/check_commits.py [--base SHA]

Exit 0 when every new commit follows the rule (or the checkout has no history to
read), 1 naming each commit that does not."""

from __future__ import annotations

import argparse
import subprocess
import sys

#: the last commit before the rule: session 23's landed head
BASE = "dfa7063457c4951ba750b370cd272a415218c9e5"
SUBJECT_MAX = 72


def git(*args: str) -> str:
    return subprocess.run(["git", *args], capture_output=True, text=True, check=True).stdout


def problems(message: str) -> list[str]:
    """What is wrong with one commit message (empty when nothing is)."""
    lines = message.rstrip("\n").split("\n")
    out = []
    subject = lines[0]
    if len(subject) > SUBJECT_MAX:
        out.append(f"subject of {len(subject)} characters (at most {SUBJECT_MAX})")
    if subject.rstrip() != subject or not subject.strip():
        out.append("empty subject or trailing space")
    if len(lines) < 3 or lines[1].strip():
        out.append("no blank line and body after the subject")
    elif not any(line.strip() for line in lines[2:]):
        out.append("an empty body")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default=BASE, help="the last commit not checked (default: the one before the rule)")
    a = ap.parse_args()
    try:
        git("rev-parse", "--verify", "HEAD")
    except (subprocess.CalledProcessError, FileNotFoundError):
        print("check_commits: no git history here; nothing to check")
        return 0
    try:
        base = git("rev-parse", "--verify", f"{a.base}^{{commit}}").strip()
    except subprocess.CalledProcessError:
        # a shallow clone without the base: the newest commit alone
        print(f"check_commits: {a.base[:12]} is not in this history; checking HEAD only")
        base = None
    revs = git("rev-list", "--no-merges", f"{base}..HEAD" if base else "-1", *([] if base else ["HEAD"])).split()
    bad = 0
    for rev in revs:
        msg = git("log", "-1", "--format=%B", rev)
        for p in problems(msg):
            print(f"{rev[:12]} {msg.splitlines()[0][:60]!r}: {p}")
            bad += 1
    print(f"check_commits: {len(revs)} commit(s) since {(base or 'HEAD')[:12]}, {bad} problem(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
