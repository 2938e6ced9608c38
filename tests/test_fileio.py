"""neurosim.fileio: strict JSON (what metrics.json, basin.json, field.json and a sweep's files are
written with) and atomic writes."""
import errno
import json

import numpy as np
import pytest

from neurosim.fileio import json_text, save_npz, write_text


def test_json_text_writes_what_any_json_reader_takes():
    data = {"e_t": float("nan"), "max": np.float64(np.inf), "low": -np.inf, "n": np.int64(3), "ok": np.bool_(True),
            "laps": [1.5, np.nan, (2, np.float32(0.5))], "arr": np.array([[1.0, np.nan]]), "zero_d": np.array(2.0),
            "name": "a"}
    text = json_text(data)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"e_t": None, "max": None, "low": None, "n": 3, "ok": True,
                                "laps": [1.5, None, [2, 0.5]], "arr": [[1.0, None]], "zero_d": 2.0, "name": "a"}
    # finite values are written as json.dumps writes them: a run's metrics.json is unchanged
    finite = {"e_t": 0.1064, "places": 38, "phases": [{"name": "train", "laps": 3.004}]}
    assert json_text(finite) == json.dumps(finite, indent=2)



def test_a_failed_write_names_the_file_and_leaves_the_old_one(tmp_path, monkeypatch):
    """A full disk raises OSError(ENOSPC) without a file name (numpy's and zipfile's writes): the
    message names the file being written; the old file stays, no temporary file is left."""
    path = write_text(tmp_path / "metrics.json", "old")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(np, "savez", full)
    with pytest.raises(OSError) as e:
        save_npz(tmp_path / "weights.npz", {"w": np.zeros(3)})
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(tmp_path / "weights.npz")
    assert str(e.value) == f"[Errno 28] No space left on device: '{tmp_path / 'weights.npz'}'"
    monkeypatch.setattr("pathlib.Path.write_bytes", full)
    with pytest.raises(OSError) as e:
        write_text(path, "new")
    assert e.value.filename == str(path) and path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_a_directory_where_no_temporary_can_be_made_names_the_file(tmp_path, monkeypatch):
    """A read-only file system fails at the temporary file: the message names the file being written,
    not the temporary's random name."""
    import tempfile

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / ".metrics.json.x1y2.tmp.json"))
    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    with pytest.raises(OSError) as e:
        write_text(tmp_path / "metrics.json", "{}")
    assert str(e.value) == f"[Errno 30] Read-only file system: '{tmp_path / 'metrics.json'}'"
