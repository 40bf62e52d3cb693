"""biax.locate on a sample frame equals `biax detect`'s rows; read_state reads a state file."""
import numpy as np
import pandas as pd

import biax
from conftest import run_cli


def sample_frame(source):
    return sorted((source / "sample_frames" / "disks").glob("frame_*.jpg"))[3]


def test_locate_equals_detect(tmp_path, source):
    path = sample_frame(source)
    run_cli("detect", path, "--out", tmp_path / "features.csv")
    cli = pd.read_csv(tmp_path / "features.csv")
    found = biax.locate(biax.read_image(path), frame=3)
    assert list(found.columns) == list(cli.columns)
    assert len(found) == len(cli) > 100
    assert found["frame"].eq(3).all() and cli["frame"].eq(3).all()
    assert found["size"].tolist() == cli["size"].tolist()
    # The CSV holds 10 significant digits.
    for c in ["x", "y", "r", "edge_residual", "angle", "dot_confidence"]:
        np.testing.assert_allclose(found[c], cli[c], rtol=1e-9, atol=1e-9, equal_nan=True, err_msg=c)


def test_locate_channel_orders_and_grey(source):
    rgb = biax.read_image(sample_frame(source))
    bgr = biax.read_image(sample_frame(source), channels="bgr")
    assert np.array_equal(rgb[..., ::-1], bgr)
    a = biax.locate(rgb)
    b = biax.locate(bgr, channels="bgr")
    pd.testing.assert_frame_equal(a, b)
    assert a["angle"].notna().mean() > 0.9
    # A grey image: the same stickers (min over channels is what detection sees), no dots.
    grey = bgr.min(axis=2)
    g = biax.locate(grey)
    np.testing.assert_allclose(g["x"], a["x"])
    assert g["angle"].isna().all()


def test_locate_options_are_the_detect_keys(source):
    img = biax.read_image(sample_frame(source))
    moments = biax.locate(img, refine_method="moments")
    rays = biax.locate(img)
    assert abs(len(moments) - len(rays)) <= 5
    assert moments["r"].mean() != rays["r"].mean()  # the option reached the refinement


def test_read_state(tmp_path):
    (tmp_path / "s.csv").write_text("frame,particle,x,y,angle,corners,inscribed_radius,size\n"
                                    "0,1,0.1,0.2,0.5,6,0.003,0\n0,2,0.3,0.4,-1,0,0.005,1\n")
    s = biax.read_state(tmp_path / "s.csv")
    assert list(s.columns) == ["frame", "particle", "x", "y", "angle", "corners", "inscribed_radius", "size", "contacts"]
    assert s["corners"].tolist() == [6, 0]
    assert s["x"].tolist() == [0.1, 0.3]
    assert s["contacts"].tolist() == [-1, -1]
