"""Figures and tables in Jupyter with no magic (issue 28): a notebook executed with nbclient shows
granstat's figures as images and its summaries as HTML tables, with pyplot's inline backend off."""

import os

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

CELLS = [
    "import granstat as gs\n"
    "pack = gs.data.lammps_pack()\n"
    "ds = gs.load(pack / 'contacts.granular.dump.gz', preset='lammps-granular', atoms=pack / 'atoms.granular.dump.gz')",
    "report = gs.fit(ds, models='q,exponential', snapshot=0)\nfig = report.plot()\nfig",
    "ds.granstat",
    "gs.network.summary(ds).granstat",
    "report",
    "gs.plot.plot_chains(ds)",
]


def test_a_notebook_shows_figures_and_tables_without_magic(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")  # no inline backend: only granstat's own repr can show a figure
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code) for code in CELLS])
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [[o for o in cell.outputs if o.output_type == "execute_result"] for cell in notebook.cells]
    assert not any(o.output_type == "error" for cell in notebook.cells for o in cell.outputs)
    figure = outputs[1][0].data
    assert figure["image/png"]  # the fit figure, base64 PNG
    assert "Figure size" in figure["text/plain"] and "<img" in figure["text/html"]
    assert "<table" in outputs[2][0].data["text/html"] and "per_snapshot" not in outputs[2][0].data["text/html"]
    summary = outputs[3][0].data["text/html"]
    assert "granstat network summary" in summary and "contact_count" in summary
    assert "<table" in outputs[4][0].data["text/html"]  # the fit report
    assert outputs[5][0].data["image/png"]  # a network figure
    assert not os.listdir(tmp_path)  # nothing written where the notebook runs
