"""What made an output: one record, written into every file a run or a sweep leaves.

:func:`provenance` builds it; ``summary.json``, ``result.npz`` (and a streamed run's
``meta.json``), ``sweep.parquet`` (its schema metadata), the dataset files and the ``.rrd``
recordings all carry the same record under the key ``provenance`` (Parquet: the schema metadata
key ``bearing_cy.provenance``, JSON text).

Fields: ``scenario`` (``Scenario.to_dict()``, SI), ``options`` (the modelling options, also in
the scenario), ``solver``, ``run`` (duration, settle, output rate and every solver option given),
``tolerances`` (``rtol``, ``atol`` or the fixed step ``dt``), ``seed`` (the noise or model seed
where one was used, else None), ``version`` (bearing_cy's), ``git_commit`` and ``git_dirty``
(when the package runs from a git checkout, else None), ``command`` (the command line, shell
quoted), ``python``, ``numpy`` and ``created_utc`` (ISO 8601, seconds, ``Z``).
"""
from __future__ import annotations

import dataclasses
import datetime
import functools
import os
import shlex
import subprocess
import sys
from bearing_cy import __version__

#: schema metadata key of the record in the Parquet files we write
PARQUET_KEY = b"bearing_cy.provenance"

_command = None        # set by the command line (studies.cli.main) to the words it was given


def set_command(words):
    """Record the command line that is running (a list of words); None: ``sys.argv``."""
    global _command
    _command = None if words is None else [str(w) for w in words]


def command_line():
    """The command line that made this output, shell quoted (``sys.argv`` unless the CLI said
    otherwise through :func:`set_command`)."""
    words = _command if _command is not None else list(sys.argv)
    if words and _command is None and words[0]:
        words = [os.path.basename(words[0])] + words[1:]
    return shlex.join(words)


@functools.lru_cache(maxsize=1)
def git_state():
    """(commit, dirty) of the checkout the package runs from, or (None, None) when it is not a
    git checkout of this project (an installed copy: a repository further up, such as a home
    folder kept in git, is not taken for ours)."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if not os.path.exists(os.path.join(here, ".git")):
        return None, None
    try:
        env = {**os.environ, "GIT_OPTIONAL_LOCKS": "0"}
        commit = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=10, env=env, stdin=subprocess.DEVNULL)
        if commit.returncode != 0:
            return None, None
        st = subprocess.run(["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True, timeout=10, env=env,
                            stdin=subprocess.DEVNULL)
        dirty = bool(st.stdout.strip()) if st.returncode == 0 else None
        return commit.stdout.strip() or None, dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


def _plain(v):
    """numpy scalars and arrays as plain Python (JSON)."""
    if hasattr(v, "tolist"):
        return v.tolist()
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def provenance(scenario=None, *, solver=None, run=None, seed=None, **extra) -> dict:
    """The record of what made an output.

    Parameters
    ----------
    scenario : bearing_cy.Scenario, optional
        The scenario (None for a file of many cases, such as a sweep table: its rows hold each
        case's parameters).
    solver : str, optional
        The solver's name.
    run : dict, optional
        The run settings: ``duration``, ``settle`` (s), ``output_rate`` (Hz) and the solver
        options given (``rtol``, ``atol``, ``dt`` ...): ``Result.options``.
    seed : int, optional
        The random seed used for this output (noise added to a record). Without it, the
        scenario's ``options.seed`` where the model has one.
    **extra
        More fields (a sweep's case count, a dataset's windowing), JSON-able.

    Returns
    -------
    dict
        JSON-able: the fields of the module docstring.

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> p = provenance(Scenario(), solver="cvode", run={"rtol": 1e-8, "duration": 1.0})
    >>> p["solver"], p["tolerances"], p["scenario"]["speed"] > 0, p["version"] != ""
    ('cvode', {'rtol': 1e-08}, True, True)
    >>> p["created_utc"].endswith("Z")
    True
    """
    import numpy as np

    run = _plain(dict(run or {}))
    opts = None
    if scenario is not None:
        o = getattr(scenario, "options", None)
        opts = dataclasses.asdict(o) if dataclasses.is_dataclass(o) else None
        if seed is None and opts is not None:
            seed = opts.get("seed")
    commit, dirty = git_state()
    rec = {
        "scenario": _plain(scenario.to_dict()) if scenario is not None else None,
        "options": _plain(opts),
        "solver": solver,
        "run": run,
        "tolerances": {k: run[k] for k in ("rtol", "atol", "dt") if run.get(k) is not None},
        "seed": _plain(seed),
        "version": __version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "command": command_line(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime(
            "%Y-%m-%dT%H:%M:%SZ"),
    }
    rec.update(_plain(extra))
    return rec


def parquet_metadata(record, existing=None):
    """Schema metadata for a pyarrow Table: ``existing`` (a Table's ``schema.metadata``) with
    the record added under :data:`PARQUET_KEY`, as JSON text."""
    import json
    md = dict(existing or {})
    md[PARQUET_KEY] = json.dumps(record, default=float).encode()
    return md

