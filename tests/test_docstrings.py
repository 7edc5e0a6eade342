"""The public functions document their parameters as numpydoc sections, and the gallery draws with granstat.plot."""

import inspect
import pathlib

import pytest

import granstat as gs
import granstat.scene

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples"


def _public_functions():
    for module in (gs.network, gs.plot, gs.plot.style, gs.plot.figures, gs.plot.axes):
        for name in module.__all__:
            value = getattr(module, name)
            if inspect.isfunction(value):
                yield f"{module.__name__}.{name}", value
    for name in ("run", "run_scene", "read_scene", "open_results", "select", "plan"):
        yield f"granstat.scene.{name}", getattr(granstat.scene, name)


@pytest.mark.parametrize("name, func", list(_public_functions()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_parameter_is_in_a_numpydoc_parameters_section(name, func):
    doc = inspect.getdoc(func) or ""
    parameters = [p for p in inspect.signature(func).parameters.values() if p.kind is not p.VAR_KEYWORD]
    if not parameters:
        return
    assert "\nParameters\n----------\n" in doc, f"{name} has no numpydoc Parameters section"
    after = doc.split("\nParameters\n----------\n", 1)[1].splitlines()
    entries = []
    for n, line in enumerate(after):
        if n + 1 < len(after) and after[n + 1].strip() and set(after[n + 1].strip()) == {"-"}:
            break  # the next section's title
        if line and not line.startswith(" "):
            entries.append(line)
    named = {part.strip() for line in entries for part in line.split(" : ")[0].split(",")}
    missing = [p.name for p in parameters if p.name not in named and f"*{p.name}" not in named
               and f"**{p.name}" not in named]
    assert not missing, f"{name}: {missing} not in its Parameters section"


@pytest.mark.parametrize("example", ["plot_chains", "plot_special_functions", "plot_xarray_analysis",
                                     "plot_custom_plugin", "plot_paper_short"])
def test_the_gallery_draws_with_granstat_plot_not_pyplot(example):
    text = (EXAMPLES / f"{example}.py").read_text(encoding="utf-8")
    assert "matplotlib.pyplot" not in text and "plt." not in text
    assert "gs.plot." in text or "report.plot(" in text or "granstat.plot" in text
