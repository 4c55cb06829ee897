"""The README's experiment YAML is the real file, verbatim."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_experiment_yaml_is_the_shipped_file():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Experiments (YAML)"):]
    named = re.search(r"`(experiments/[\w/]+\.yaml)`, verbatim", section)
    assert named, "the section names the file it copies"
    block = re.search(r"```yaml\n(.*?)```\n", section, re.DOTALL)
    assert block and block.start() > named.start()
    assert block.group(1) == (ROOT / named.group(1)).read_text(encoding="utf-8")
