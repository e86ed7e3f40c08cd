"""The notebooks of examples/ run from top to bottom on the real FMUs, fmpy, python-control and Dask
(nbclient, a fresh kernel each), so they never rot; their outputs are not committed."""
import pathlib
import time

import nbformat
import pytest
from nbclient import NotebookClient

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))


def test_there_are_the_six_notebooks_and_none_carries_outputs():
    assert [p.name for p in NOTEBOOKS] == ["01_fmus_with_fmpy.ipynb", "02_linearise_and_margins.ipynb",
                                          "03_adaptive_vs_baseline.ipynb", "04_dask_campaign.ipynb",
                                          "05_grids_and_surveys.ipynb", "06_truth_plant_6dof.ipynb"]
    for p in NOTEBOOKS:
        nb = nbformat.read(p, as_version=4)
        nbformat.validate(nb)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, f"{p.name}: outputs committed"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_top_to_bottom(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    wall = time.perf_counter() - t0
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
    figures = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
               if "image/png" in o.get("data", {})]
    assert figures, f"{path.name}: no figure drawn"
    print(f"{path.name}: executed in {wall:.1f} s")


def test_the_notebook_front_end_is_installed():
    """Issue 29 item 15: the README's 'jupyter lab examples/' and 'jupyter nbconvert' work after make install
    (the [notebooks] extra: jupyterlab, nbconvert): both distributions and their commands beside this Python."""
    import sys
    from importlib.metadata import version
    assert int(version("jupyterlab").split(".")[0]) >= 4 and int(version("nbconvert").split(".")[0]) >= 7
    bin_dir = pathlib.Path(sys.executable).parent
    for tool in ("jupyter", "jupyter-lab", "jupyter-nbconvert"):
        assert (bin_dir / tool).is_file(), tool
    from nbconvert import NotebookExporter      # what 'jupyter nbconvert --to notebook' uses
    assert NotebookExporter().from_notebook_node(nbformat.read(NOTEBOOKS[0], as_version=4))[0].startswith("{")
