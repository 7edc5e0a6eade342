"""docs/sources.md cannot rot: each of its Python blocks (a file source, a simulator, one that resumes) runs."""

import pathlib
import re

import pytest

PAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "sources.md"
BLOCKS = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)


def test_the_page_has_the_three_examples():
    assert len(BLOCKS) == 3
    assert "ForceSource" in BLOCKS[0] and "requires_path = False" in BLOCKS[1] and "SteppedSource" in BLOCKS[2]
    assert all("check_source(" in block for block in BLOCKS)


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=["file-source", "simulator", "resumes"])
def test_each_example_runs_and_passes_check_source(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[index], f"{PAGE}:block{index + 1}", "exec"), {"__name__": f"sources_md_{index}"})
