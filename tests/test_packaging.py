"""The install: pandas, pyarrow and tqdm in the base dependencies (sweep and to_pandas need
them), requires-python as tomllib needs (3.11), a lock file pinning every declared dependency
exactly, and scripts/install.sh installing it into the project's own .venv (never the system's
interpreter; pip skipped while the lock is unchanged)."""
import importlib.util
import os
import re
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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


def _lock():
    """requirements/lock.txt as {name: version}, and every requirement line that is not a pin."""
    pins, loose = {}, []
    with open(os.path.join(ROOT, "requirements", "lock.txt")) as fh:
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if not line or line.startswith("-"):
                continue
            m = re.fullmatch(r"([A-Za-z0-9_.-]+)==([0-9][A-Za-z0-9_.+!-]*)(\s*;.*)?", line)
            if m:
                pins[m.group(1).lower().replace("_", "-")] = m.group(2)
            else:
                loose.append(line)
    return pins, loose


def test_lock_pins_every_declared_dependency_exactly():
    pins, loose = _lock()
    assert not loose, loose                                    # exact versions only
    proj = _project()
    wanted = {_name(r).replace("_", "-") for r in proj["dependencies"]}
    for extra in proj["optional-dependencies"].values():
        wanted |= {_name(r).replace("_", "-") for r in extra}
    # and the build tools of the in-place build, the notebook runner and the rig's classifier
    wanted |= {"setuptools", "wheel", "cython", "nbclient", "nbformat", "ipykernel",
               "scikit-learn"}
    assert wanted <= set(pins), sorted(wanted - set(pins))
    # every pin satisfies pyproject's own bounds (a lock that contradicts them would be stale)
    from packaging.requirements import Requirement
    for r in proj["dependencies"] + [x for e in proj["optional-dependencies"].values() for x in e]:
        req = Requirement(r)
        v = pins[req.name.lower().replace("_", "-")]
        assert req.specifier.contains(v, prereleases=True), (r, v)
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        build = tomllib.load(fh)["build-system"]["requires"]
    for r in build:
        req = Requirement(r)
        assert req.specifier.contains(pins[req.name.lower()], prereleases=True), (r, pins)


def test_install_script_uses_a_project_venv_and_the_lock():
    with open(os.path.join(ROOT, "scripts", "install.sh")) as fh:
        sh = fh.read()
    code = "\n".join(l for l in sh.splitlines() if not l.lstrip().startswith("#"))
    assert '-m venv "$VENV"' in code and 'VENV="$HERE/.venv"' in code
    # every pip call goes through the environment's interpreter, never the system's
    pips = re.findall(r"^\s*(\S+)\s+(?:-m pip|install)\b", code, flags=re.M)
    assert pips and all(p in ('"$VPY"', "pipq") for p in pips), pips
    assert '"$VPY" -m pip "$@"' in code
    assert "-r \"$LOCK\"" in code and "LOCK=requirements/lock.txt" in code
    # safe and quick to run twice: pip only when the lock's hash differs from the installed one
    assert 'if [ "$want" != "$have" ]; then' in code
    with open(os.path.join(ROOT, ".gitignore")) as fh:
        # ".venv" (not ".venv/"): a .venv that is a symlink to a shared environment is ignored too
        assert ".venv" in fh.read().split()
    for script in ("test.sh", "main.sh"):
        with open(os.path.join(ROOT, "scripts", script)) as fh:
            assert "exec .venv/bin/python -m " in fh.read(), script
