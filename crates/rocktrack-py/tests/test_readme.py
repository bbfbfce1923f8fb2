"""The README's Python examples run as written (in a scratch directory): the root README's
"Using rocktrack from Python" section and every example of this crate's README."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def python_blocks(path, section=None):
    text = path.read_text()
    if section is not None:
        text = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.mark.parametrize(
    "readme, section",
    [("README.md", "Using rocktrack from Python"), ("crates/rocktrack-py/README.md", None)],
)
def test_readme_examples_run(readme, section, tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    blocks = python_blocks(ROOT / readme, section)
    assert blocks, f"{readme} has no python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, readme, "exec"), {"__name__": "__readme__"})
