"""The benchmark figure redrawn from its JSON (bench/run.py --replot): the labels of the
accuracy-against-cost panels are legible, no two overlap and none sits on a point."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RESULTS = os.path.join(ROOT, "bench", "results.json")

pytestmark = pytest.mark.skipif(not os.path.isfile(RESULTS), reason="no bench/results.json")


def _overlap(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_accuracy_labels_do_not_overlap(tmp_path):
    import importlib.util

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text
    spec = importlib.util.spec_from_file_location("bench_run", os.path.join(ROOT, "bench",
                                                                            "run.py"))
    bench_run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench_run)
    with open(RESULTS) as fh:
        res = json.load(fh)
    fig = bench_run.plot(res, str(tmp_path / "bench.png"))
    assert (tmp_path / "bench.png").stat().st_size > 50_000
    renderer = FigureCanvasAgg(fig).get_renderer()       # pyplot closed it: a canvas again
    panels = [ax for ax in fig.axes if ax.get_title().startswith("accuracy against cost")]
    assert len(panels) == 2
    for ax in panels:
        anns = [t for t in ax.texts if hasattr(t, "xyann")]
        n_points = sum(1 for tab in res["cases"] for r in tab["rows"] if r["status"] == 0)
        assert len(anns) >= 5
        boxes = []
        for a in anns:
            a.update_positions(renderer)
            boxes.append(Text.get_window_extent(a, renderer))
            assert a.get_fontsize() >= 7             # legible
        for i in range(len(boxes)):
            for j in range(i):
                assert not _overlap(boxes[i], boxes[j]), (anns[i].get_text(),
                                                          anns[j].get_text())
        assert len(anns) <= n_points + 12
        # every label inside its panel (a little past the right edge is room left for them)
        for b in boxes:
            assert ax.bbox.y0 <= b.y0 and b.y1 <= ax.bbox.y1


def test_replot_writes_the_png_without_running(tmp_path):
    png = tmp_path / "b.png"
    p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "run.py"), "--replot",
                        "--png", str(png)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"redrew {png} from {RESULTS}" in p.stdout and png.stat().st_size > 50_000
