"""The README quotes runs only through tables generated from the committed results."""

from __future__ import annotations

import json
import re

from conftest import ROOT
from flbbinn.reproduce import readme


def test_the_readme_table_is_the_one_the_committed_reproduction_gives():
    doc = json.loads((ROOT / "docs" / "reproduction" / "reproduction.json").read_text())
    text = (ROOT / "README.md").read_text()
    block = readme.block_of(text)
    assert block is not None, "the README has lost its generated block"
    assert block == readme.table(doc), "README.md's table differs from docs/reproduction: run python -m flbbinn.reproduce.readme --write"
    # the table says which columns are the paper's method, as printed and with the fix
    assert "the paper's method as printed" in block and "as printed, with the fix its loop needs to run" in block


def test_every_picture_the_readme_shows_exists():
    text = (ROOT / "README.md").read_text()
    for path in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (ROOT / path).is_file(), path


def test_the_readmes_python_type_checks_strictly(tmp_path):
    """README's Python, as a user's script would use the API, passes `mypy --strict`."""
    import subprocess
    import sys

    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no Python"
    script = tmp_path / "readme_example.py"
    script.write_text("\n\n".join(blocks))
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--follow-imports=silent", str(script)], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 0, r.stdout + r.stderr
