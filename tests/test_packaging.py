"""The install: pandas, pyarrow and tqdm in the base dependencies (sweep and to_pandas need
them), requires-python as tomllib needs (3.11), and scripts/install.sh checking and installing
every declared dependency (so that running it twice stays a no-op)."""
import importlib.util
import os
import re
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# distribution name -> the module install.sh's check imports
MODULE_OF = {"scikit-sundae": "sksundae", "rerun-sdk": "rerun", "cython": "Cython",
             "scikit-learn": "sklearn"}


def _name(req):
    return re.match(r"[A-Za-z0-9_.-]+", req).group(0).lower()


def _project():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        return tomllib.load(fh)["project"]


def test_base_dependencies_and_python():
    proj = _project()
    base = {_name(r) for r in proj["dependencies"]}
    assert {"numpy", "scipy", "matplotlib", "pandas", "pyarrow", "tqdm"} <= base
    assert proj["requires-python"] == ">=3.11"
    assert importlib.util.find_spec("tomllib") is not None      # what 3.11 brings
    extras = proj["optional-dependencies"]
    assert {_name(r) for r in extras["xarray"]} == {"xarray"}
    assert "pyarrow" not in {_name(r) for r in extras["sweep"]}   # base now, not an extra


def test_install_script_checks_and_installs_every_dependency():
    with open(os.path.join(ROOT, "scripts", "install.sh")) as fh:
        sh = fh.read()
    checked = set(re.findall(r'"([A-Za-z_]+)"', sh[sh.index("mods = ["):sh.index("missing =")]))
    pip = sh[sh.index("pip install -q"):sh.index("fi", sh.index("pip install -q"))]
    installed = {_name(r) for r in re.findall(r'"([^"$]+)"', pip)}
    proj = _project()
    wanted = {_name(r) for r in proj["dependencies"] + proj["optional-dependencies"]["test"]}
    assert wanted <= installed, wanted - installed
    for dist in wanted:
        assert MODULE_OF.get(dist, dist) in checked, dist
    # safe to run twice: pip only when a module is missing
    assert 'if [ "$need" = "1" ]; then' in sh
