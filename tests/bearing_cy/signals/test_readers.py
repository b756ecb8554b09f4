"""Round trips of bearing_cy.signals.load_signal through files written by numpy / scipy."""

import doctest

import numpy as np
import pytest
from scipy.io import savemat

import bearing_cy.signals.readers as signals
from bearing_cy.signals.readers import Signal, load_signal


@pytest.fixture
def x():
    return np.random.default_rng(0).normal(size=500)


# ------------------------------------------------------------------ csv


def test_csv_one_column_no_header(tmp_path, x):
    p = tmp_path / "a.csv"
    np.savetxt(p, x)  # %.18e: exact round trip
    s = load_signal(p)
    assert isinstance(s, Signal)
    np.testing.assert_array_equal(s.x, x)
    assert s.x.dtype == np.float64 and s.x.ndim == 1
    assert s.fs is None and s.rpm is None and s.var is None
    assert s.source == str(p)


def test_csv_one_column_with_header_and_fs(tmp_path, x):
    p = tmp_path / "a.csv"
    np.savetxt(p, x, header="accel", comments="")
    s = load_signal(p, fs=12000.0)
    np.testing.assert_array_equal(s.x, x)
    assert s.var == "accel" and s.fs == 12000.0
    assert s.duration == pytest.approx(500 / 12000.0)


def test_csv_columns_by_name_index_and_time_column(tmp_path, x):
    fs = 5000.0
    t = np.arange(x.size) / fs
    p = tmp_path / "b.csv"
    np.savetxt(p, np.c_[t, x, 2 * x], delimiter=",", header="t,accel,tacho", comments="")
    s = load_signal(p, var="accel")
    np.testing.assert_array_equal(s.x, x)
    assert s.var == "accel"
    assert s.fs == pytest.approx(fs, rel=1e-9)  # from the time column
    s2 = load_signal(p, var=2, fs=100.0)  # explicit fs wins
    np.testing.assert_array_equal(s2.x, 2 * x)
    assert s2.var == "tacho" and s2.fs == 100.0
    with pytest.raises(ValueError, match="tacho"):
        load_signal(p)  # two data columns: which one?
    with pytest.raises(ValueError, match="nope"):
        load_signal(p, var="nope")
    with pytest.raises(ValueError, match="out of range"):
        load_signal(p, var=3)


def test_csv_time_and_one_signal_needs_no_var(tmp_path, x):
    p = tmp_path / "c.csv"
    np.savetxt(p, np.c_[np.arange(x.size) / 1000.0, x], delimiter=",", header="time_s,v", comments="")
    s = load_signal(p)
    np.testing.assert_array_equal(s.x, x)
    assert s.var == "v" and s.fs == pytest.approx(1000.0)


def test_csv_two_columns_without_header(tmp_path, x):
    p = tmp_path / "d.csv"
    np.savetxt(p, np.c_[x, -x], delimiter=",")
    with pytest.raises(ValueError, match="var"):
        load_signal(p)
    np.testing.assert_array_equal(load_signal(p, var=1).x, -x)
    np.testing.assert_array_equal(load_signal(p, var="1").x, -x)


def test_csv_empty_and_bad(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("accel\n")
    with pytest.raises(ValueError, match="e.csv"):
        load_signal(p)
    q = tmp_path / "f.csv"
    q.write_text("1.0\nnan\n2.0\n")
    with pytest.raises(ValueError, match=r"f\.csv.*NaN"):
        load_signal(q)
    r = tmp_path / "g.csv"
    r.write_text("1,2\n3\n")
    with pytest.raises(ValueError, match="columns"):
        load_signal(r)


# ------------------------------------------------------------------ npy / npz


def test_npy_round_trip(tmp_path, x):
    p = tmp_path / "a.npy"
    np.save(p, x)
    np.testing.assert_array_equal(load_signal(p, fs=1e3).x, x)
    q = tmp_path / "col.npy"
    np.save(q, x[:, None])  # (n, 1) is still a vector
    np.testing.assert_array_equal(load_signal(q).x, x)
    r = tmp_path / "wide.npy"
    np.save(r, np.c_[x, 3 * x, -x])
    np.testing.assert_array_equal(load_signal(r, var=1).x, 3 * x)
    with pytest.raises(ValueError, match="shape"):
        load_signal(r)


def test_npy_non_finite_names_file(tmp_path, x):
    y = x.copy()
    y[7] = np.inf
    p = tmp_path / "bad.npy"
    np.save(p, y)
    with pytest.raises(ValueError, match=r"bad\.npy.*index 7"):
        load_signal(p)


def test_npz_round_trip(tmp_path, x):
    p = tmp_path / "one.npz"
    np.savez(p, accel=x, fs=np.float64(48000.0), rpm=np.float64(1750.0))
    s = load_signal(p)
    np.testing.assert_array_equal(s.x, x)
    assert (s.var, s.fs, s.rpm) == ("accel", 48000.0, 1750.0)
    assert s.fr == pytest.approx(1750.0 / 60.0)
    assert load_signal(p, fs=12000.0).fs == 12000.0
    q = tmp_path / "two.npz"
    np.savez(q, a=x, b=2 * x)
    with pytest.raises(ValueError, match=r"\['a', 'b'\]"):
        load_signal(q)
    np.testing.assert_array_equal(load_signal(q, var="b").x, 2 * x)
    with pytest.raises(ValueError, match="'c'"):
        load_signal(q, var="c")


def test_npz_empty_array_names_variable(tmp_path):
    p = tmp_path / "empty.npz"
    np.savez(p, accel=np.zeros(0), other=np.ones(3))
    with pytest.raises(ValueError, match=r"empty\.npz.*'accel'.*empty"):
        load_signal(p, var="accel")


# ------------------------------------------------------------------ mat


def test_mat_cwru_names(tmp_path, x):
    p = tmp_path / "97.mat"
    savemat(p, {"X097_DE_time": x[:, None], "X097_FE_time": 0.5 * x[:, None], "X097RPM": np.array([[1797]])})
    s = load_signal(p, fs=12000.0)
    np.testing.assert_array_equal(s.x, x)
    assert s.var == "X097_DE_time"
    assert s.rpm == 1797.0 and s.fs == 12000.0
    assert s.fr == pytest.approx(29.95)
    fe = load_signal(p, var="X097_FE_time")
    np.testing.assert_array_equal(fe.x, 0.5 * x)
    assert fe.rpm == 1797.0 and fe.fs is None
    with pytest.raises(ValueError, match=r"X097_BA_time.*X097RPM") as exc:
        load_signal(p, var="X097_BA_time")
    assert "X097_DE_time" in str(exc.value)


def test_mat_two_records_pick_matching_rpm(tmp_path, x):
    # Some CWRU files hold two records; each RPM belongs to its own prefix.
    p = tmp_path / "two.mat"
    savemat(p, {"X098_DE_time": x[:, None], "X099_DE_time": -x[:, None],
                "X098RPM": np.array([[1772.0]]), "X099RPM": np.array([[1750.0]])})
    with pytest.raises(ValueError, match=r"X098_DE_time.*X099_DE_time"):
        load_signal(p)
    s = load_signal(p, var="X099_DE_time")
    np.testing.assert_array_equal(s.x, -x)
    assert s.rpm == 1750.0


def test_mat_without_de_variable(tmp_path, x):
    p = tmp_path / "plain.mat"
    savemat(p, {"acc": x[None, :]})  # row vector
    with pytest.raises(ValueError, match="_DE_time.*acc"):
        load_signal(p)
    s = load_signal(p, var="acc")
    np.testing.assert_array_equal(s.x, x)
    assert s.rpm is None


def test_mat_non_finite_names_variable(tmp_path, x):
    y = x.copy()
    y[3] = np.nan
    p = tmp_path / "nan.mat"
    savemat(p, {"X100_DE_time": y[:, None]})
    with pytest.raises(ValueError, match=r"nan\.mat.*X100_DE_time.*NaN"):
        load_signal(p)


# ------------------------------------------------------------------ general errors


def test_missing_file(tmp_path):
    p = tmp_path / "nowhere.csv"
    with pytest.raises(ValueError, match="nowhere.csv"):
        load_signal(p)
    with pytest.raises(FileNotFoundError):
        load_signal(p)


def test_unknown_extension_and_bad_fs(tmp_path, x):
    p = tmp_path / "a.wav"
    p.write_bytes(b"RIFF")
    with pytest.raises(ValueError, match=".wav"):
        load_signal(p)
    q = tmp_path / "a.npy"
    np.save(q, x)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="fs"):
            load_signal(q, fs=bad)


def test_docstring_examples_run():
    res = doctest.testmod(signals)
    assert res.attempted > 0 and res.failed == 0


def test_cwru_file_with_a_neighbouring_record_picks_its_own(tmp_path):
    # CWRU's 99.mat carries X098_* beside its own X099_* record
    p = tmp_path / "99.mat"
    own = np.sin(np.arange(2000) * 0.01)
    savemat(p, {"X098_DE_time": np.zeros((2000, 1)) + 1.0, "X099_DE_time": own[:, None],
                "X099RPM": np.array([[1750.0]])})
    s = load_signal(str(p), fs=12000.0)
    assert s.var == "X099_DE_time" and s.rpm == 1750.0
    np.testing.assert_allclose(s.x, own)
    with pytest.raises(ValueError, match="several"):
        load_signal(str(tmp_path.joinpath("99.mat").rename(tmp_path / "data.mat")))
