"""The README's Python example runs as written (in a temporary folder)."""
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_readme_python_api_example_runs():
    with open(os.path.join(ROOT, "README.md")) as fh:
        text = fh.read()
    block = re.search(r"## Python API.*?```python\n(.*?)```", text, re.S).group(1)
    assert "2 * math.pi" not in block and "Scenario.from_units(" in block
    ns = {}
    exec(compile(block, "README.md", "exec"), ns)
    r, df, ev = ns["r"], ns["df"], ns["ev"]
    assert r.success and len(df) == len(r.t) and df.attrs["units"]["v_h"] == "m/s"
    assert len(ev) == len(r.events) and ev["settling"].any() and not ev["settling"].all()
    assert os.path.exists("case.npz")              # written in the test's own folder
