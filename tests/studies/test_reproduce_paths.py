"""`bearing-cy reproduce`: --report-only finds its stored run wherever it is run, and a default
run writes next to the user, never over the committed docs/reproduction unless asked."""
import json
import os
import shutil

import numpy as np
import pytest

from studies.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMMITTED = os.path.join(ROOT, "docs", "reproduction")


def _n_cases(folder):
    with open(os.path.join(folder, "results.json")) as fh:
        return len(json.load(fh)["cases"])


def _mtimes(folder):
    return {f: os.stat(os.path.join(folder, f)).st_mtime_ns for f in sorted(os.listdir(folder))}


@pytest.fixture
def no_figures(monkeypatch):
    """The path tests check where the report goes, not its figures (test_shah2019 and the first
    test here render those): skipping the 7 figures saves ~25 s a test."""
    import studies.shah2019.report as R
    monkeypatch.setattr(R, "report_figures", lambda *a, **k: [])


needs_committed = pytest.mark.skipif(not os.path.isfile(os.path.join(COMMITTED, "results.json")),
                                     reason="no committed report in this checkout")


@needs_committed
def test_report_only_finds_the_committed_run_from_anywhere(tmp_path, capsys):
    before = _mtimes(COMMITTED)
    assert os.getcwd() == str(tmp_path)                     # not the checkout
    assert main(["reproduce", "shah2019", "--report-only"]) == 0
    out = tmp_path / "out" / "reproduction"
    text = capsys.readouterr().out
    assert f"stored cases of {COMMITTED};" in text and f"to {out}" in text
    assert _n_cases(out) == _n_cases(COMMITTED) > 0
    assert (out / "README.md").read_text().startswith("# Reproduction of Shah & Patel (2019)")
    assert _mtimes(COMMITTED) == before                     # the committed report untouched


@needs_committed
def test_report_only_prefers_the_run_in_out(tmp_path, capsys, no_figures):
    mine = tmp_path / "mine"
    mine.mkdir()
    with open(os.path.join(COMMITTED, "results.json")) as fh:
        doc = json.load(fh)
    (mine / "results.json").write_text(json.dumps(doc))
    shutil.copy(os.path.join(COMMITTED, "spectra.npz"), mine / "spectra.npz")
    assert main(["reproduce", "shah2019", "--report-only", "--out", str(mine)]) == 0
    assert f"stored cases of {mine};" in capsys.readouterr().out
    assert (mine / "README.md").exists()


def test_report_only_without_any_stored_run_is_a_clear_error(tmp_path, capsys, monkeypatch):
    import studies.shah2019 as S
    monkeypatch.setattr(S, "committed_report_dir", lambda: None)
    assert main(["reproduce", "shah2019", "--report-only", "--out", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert "no stored run (results.json and spectra.npz)" in err and "--out DIR" in err


@needs_committed
def test_a_default_run_writes_next_to_the_user_not_over_the_docs(tmp_path, capsys, monkeypatch,
                                                                no_figures):
    import studies.shah2019 as S
    with open(os.path.join(COMMITTED, "results.json")) as fh:
        doc = json.load(fh)
    with np.load(os.path.join(COMMITTED, "spectra.npz")) as z:
        spectra = {k: z[k] for k in z.files}
    calls = []
    monkeypatch.setattr(S, "reproduce", lambda **kw: calls.append(kw) or (doc, spectra))
    before = _mtimes(COMMITTED)
    assert main(["reproduce", "shah2019", "--no-progress"]) == 0
    assert len(calls) == 1
    out = tmp_path / "out" / "reproduction"
    assert f"to {out}" in capsys.readouterr().out
    assert _n_cases(out) == len(doc["cases"]) and (out / "README.md").exists()
    assert _mtimes(COMMITTED) == before
