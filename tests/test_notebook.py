"""examples/quickstart.ipynb: committed without outputs, and every cell runs (nbclient, the
`notebook` extra, which the test extra includes). Its answers are checked, not just its run:
the quarter car's bounce frequency against the closed form, and the study's five cases."""
import json
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


def test_the_notebook_is_committed_without_outputs():
    cells = json.loads(NOTEBOOK.read_text())["cells"]
    code = [c for c in cells if c["cell_type"] == "code"]
    assert code and all(c["outputs"] == [] and c["execution_count"] is None for c in code)


def test_the_quickstart_notebook_runs_and_its_answers_are_right():
    nbformat = pytest.importorskip("nbformat", reason="pip install 'ridsim_sym[notebook]'")
    nbclient = pytest.importorskip("nbclient", reason="pip install 'ridsim_sym[notebook]'")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(notebook, timeout=900, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    text = "\n".join(output.get("text", "") for cell in notebook.cells
                     if cell.cell_type == "code" for output in cell.outputs)
    ours = float(text.split("natural frequencies (Hz): [")[1].split()[0])
    closed_form = float(text.split("closed form: ")[1].split()[0])
    assert ours == pytest.approx(closed_form, rel=0.02)          # the bounce mode
    assert "5 cases done, 0 failed" in text
