"""notebooks/tutorial.ipynb runs top to bottom (nbclient), in under a minute."""

import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "tutorial.ipynb"


def test_the_tutorial_runs_top_to_bottom(tmp_path):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    start = time.perf_counter()
    client = NotebookClient(
        notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    )
    client.execute()
    elapsed = time.perf_counter() - start
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "status ok" in text and "fuzzy" in text  # the runs ran and printed
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # the force and error plots, the comparison
    assert (tmp_path / "tutorial_replay.html").stat().st_size > 100_000  # the replay
    assert elapsed < 60.0, f"the tutorial took {elapsed:.0f} s"
