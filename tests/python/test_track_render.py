"""biax.track equals `biax track`; arrays track as their files do; render -> locate round trip."""
import numpy as np
import pandas as pd
import pytest

import biax
from conftest import run_cli


def test_track_folder_equals_cli(tmp_path, source):
    frames = source / "sample_frames" / "disks"
    run_cli("track", frames, "--loads", frames / "loads.csv", "--out", tmp_path / "cli")
    trajectories, rotation = biax.track(frames, loads=str(frames / "loads.csv"))
    cli_t = pd.read_csv(tmp_path / "cli" / "trajectories.csv")
    cli_r = pd.read_csv(tmp_path / "cli" / "rotation.csv")
    assert list(trajectories.columns) == list(cli_t.columns)
    assert list(rotation.columns) == list(cli_r.columns)
    assert len(trajectories) == len(cli_t) > 20000
    for c in ["frame", "particle", "size"]:
        assert trajectories[c].tolist() == cli_t[c].tolist(), c
    for c in ["x", "y", "r", "angle", "theta"]:
        # trajectories.csv has 6 decimals
        np.testing.assert_allclose(trajectories[c], cli_t[c], rtol=0, atol=5.1e-7, equal_nan=True, err_msg=c)
    for c in cli_r.columns:
        np.testing.assert_allclose(rotation[c], cli_r[c], rtol=1e-8, atol=1e-12, equal_nan=True, err_msg=c)
    assert rotation["eps_s"].iloc[-1] > 0 and rotation["r_m"].iloc[-1] > 0
    assert trajectories.attrs["summary"]["frames"] == len(rotation)


def test_track_arrays_equal_their_files(source):
    files = sorted((source / "sample_frames" / "disks").glob("frame_*.jpg"))[:3]
    images = [biax.read_image(f) for f in files]
    calls = []
    from_arrays, rot_a = biax.track(images, progress=lambda *a: calls.append(a))
    from_files, rot_f = biax.track(str(source / "sample_frames" / "disks" / "frame_0000[0-2].jpg"))
    pd.testing.assert_frame_equal(from_arrays, from_files)
    pd.testing.assert_frame_equal(rot_a, rot_f)
    assert from_arrays["frame"].unique().tolist() == [0, 1, 2]


def test_render_then_locate(tmp_path):
    # Three disks and a hexagon in a 60 mm field, seen by a 512 px camera.
    states = pd.DataFrame({"frame": [0, 0, 0, 0], "particle": [1, 2, 3, 4],
                           "x": [0.015, 0.045, 0.015, 0.045], "y": [0.015, 0.015, 0.045, 0.045],
                           "angle": [0.0, 0.5, 1.0, 1.5], "corners": [0, 0, 0, 6],
                           "inscribed_radius": [0.005, 0.003, 0.005, 0.005], "size": [1, 0, 1, 1]})
    frames, truth = biax.render(states, camera_width_px=512, camera_height_px=512, noise_sigma=0)
    assert len(frames) == 1 and frames[0].shape == (512, 512, 3) and frames[0].dtype == np.uint8
    assert len(truth) == 4 and truth.attrs["camera"]["width_px"] == 512
    found = biax.locate(frames[0]).sort_values("x", kind="stable")
    assert len(found) == 4
    t = truth.sort_values("x", kind="stable")
    # Pair by nearest truth position.
    for _, f in found.iterrows():
        d = np.hypot(truth["x"] - f["x"], truth["y"] - f["y"])
        assert d.min() < 0.2
    with pytest.raises(ValueError, match="camera.width_px"):
        biax.render(states, camera_width_px=2)
