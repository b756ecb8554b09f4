"""Issue 24, deliverable 2: a signal file is refused by the size it declares (npy and npz member
headers, MATLAB variable headers, CSV rows counted by streaming), before any array is read;
``allow_large`` reads it anyway. The files here are small on disk and large in what they
declare, as the trial's were (a 2.3 MB .npz of 3e8 samples)."""
import io
import zipfile

import numpy as np
import pytest

import bearing_cy.plumbing.limits as limits
from bearing_cy.plumbing.limits import TooLargeError
from bearing_cy.signals.readers import declared_size, load_signal


def _npy_header(shape, dtype="<f8"):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False,
                                               "shape": shape})
    return buf.getvalue()


def test_an_npz_member_declaring_3e8_samples_is_refused_from_its_header(tmp_path):
    p = tmp_path / "b.npz"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("x.npy", _npy_header((300_000_000,)) + b"\0" * 64)   # header, no data
        zf.writestr("fs.npy", _npy_header(()) + np.float64(12000).tobytes())
    assert p.stat().st_size < 4096
    d = declared_size(p)
    assert d.samples == 300_000_000 and d.bytes >= 8 * 300_000_000
    with pytest.raises(TooLargeError, match="3e\\+08 samples, from its .npz member headers"):
        load_signal(p)


def test_a_sparse_npy_counts_every_axis(tmp_path):
    p = tmp_path / "s.npy"
    with open(p, "wb") as fh:
        fh.write(_npy_header((1, 400_000_000)))
        fh.truncate(fh.tell() + 8 * 400_000_000)     # sparse: no blocks on disk
    assert declared_size(p).samples == 400_000_000
    with pytest.raises(TooLargeError, match="4e\\+08 samples"):
        load_signal(p, fs=12000.0)


def test_a_compressed_mat_is_refused_from_its_variable_headers(tmp_path, monkeypatch):
    from scipy.io import savemat
    p = tmp_path / "m.mat"
    savemat(p, {"X001_DE_time": np.zeros((200_000, 1)), "X001RPM": [[1797.0]]},
            do_compression=True)
    assert p.stat().st_size < 10_000                  # 1.6 MB of data in a few kB
    d = declared_size(p)
    assert d.samples == 200_000
    monkeypatch.setitem(limits.LIMITS, "memory", 96 * 100_000)
    with pytest.raises(TooLargeError, match="mat variable headers"):
        load_signal(p, fs=12000.0)
    assert load_signal(p, fs=12000.0, allow_large=True).x.size == 200_000


def test_csv_rows_are_counted_not_estimated_from_long_first_lines(tmp_path, monkeypatch):
    p = tmp_path / "long_then_short.csv"
    long = "1." + "0" * 3000 + "1\n"
    with open(p, "w") as fh:
        fh.write(long * 30)
        fh.write("0\n" * 150_000)
    from bearing_cy.signals._csv import estimated_rows, sniff_csv
    assert estimated_rows(p, sniff_csv(p)) < 1000        # what the old estimate saw
    assert declared_size(p).samples == 150_030
    monkeypatch.setitem(limits.LIMITS, "memory", 96 * 100_000)
    with pytest.raises(TooLargeError, match="samples, from its counted rows"):
        load_signal(p, fs=12000.0)
    assert load_signal(p, fs=12000.0, allow_large=True).x.size == 150_030


def test_the_npz_reader_loads_only_the_signal_and_the_scalars(tmp_path, monkeypatch):
    p = tmp_path / "two.npz"
    np.savez(p, x=np.arange(1000.0), fs=12000.0, rpm=1797.0)
    s = load_signal(p)
    assert s.fs == 12000.0 and s.rpm == 1797.0 and s.x.size == 1000


@pytest.mark.parametrize("data, what", [
    (np.array(["2020-01-01", "2020-01-02"] * 50, dtype="datetime64[D]"), "dates"),
    (np.ones(100, dtype=bool), "booleans"),
    (np.array(["a", "b"] * 50), "text"),
])
def test_non_numeric_dtypes_are_not_read_as_signals(tmp_path, data, what):
    p = tmp_path / "d.npy"
    np.save(p, data)
    with pytest.raises(ValueError, match=what):
        load_signal(p, fs=12000.0)


def test_a_loader_error_names_the_file(tmp_path):
    p = tmp_path / "junk.npy"
    p.write_bytes(b"\x93NUMPY garbage that is not a header")
    with pytest.raises(ValueError) as e:
        load_signal(p, fs=12000.0)
    assert "junk.npy" in str(e.value)
    q = tmp_path / "junk.npz"
    q.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ValueError) as e:
        load_signal(q)
    assert "junk.npz" in str(e.value)
