"""neurosim.fileio's strict JSON: what metrics.json, basin.json, field.json and a sweep's files are written with."""
import json

import numpy as np

from neurosim.fileio import json_text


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

