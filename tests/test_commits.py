"""The commit-message rule of CONTRIBUTING.md, as scripts/check_commits.py reads it."""

from __future__ import annotations

import importlib.util

from conftest import ROOT

spec = importlib.util.spec_from_file_location("check_commits", ROOT / "scripts" / "check_commits.py")
assert spec is not None and spec.loader is not None
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def test_a_subject_a_blank_line_and_a_body_pass():
    assert check.problems("Solve target fields by eq. (7)\n\nWhy, and the numbers measured.\n") == []


def test_a_long_subject_or_no_body_is_named():
    assert any("subject of 73" in p for p in check.problems("x" * 73 + "\n\nbody\n"))
    assert any("blank line" in p for p in check.problems("Fix it\n"))
    assert any("blank line" in p for p in check.problems("Fix it\nno blank line\n"))
    assert any("body" in p for p in check.problems("Fix it\n\n\n"))
    assert any("body" in p for p in check.problems("Fix it\n\n  \n"))
