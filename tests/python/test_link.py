"""biax.link: trackpy.link's drop-in, equal to `biax link` on the same table."""
import numpy as np
import pandas as pd
import pytest

import biax
from conftest import run_cli


def hand_made():
    """Four particles over five frames, moving right and down at different speeds; particle C is
    missing from frame 2 (memory bridges it) and particle D appears in frame 3. Extra columns
    (mass, label) must be carried through, the row order is shuffled."""
    rows = []
    start = {"A": (10.0, 10.0), "B": (40.0, 12.0), "C": (20.0, 40.0), "D": (60.0, 60.0)}
    speed = {"A": (1.5, 0.5), "B": (-1.0, 1.0), "C": (2.0, -0.5), "D": (0.0, 2.0)}
    for frame in range(5):
        for name, (x0, y0) in start.items():
            if name == "C" and frame == 2:
                continue
            if name == "D" and frame < 3:
                continue
            vx, vy = speed[name]
            rows.append({"frame": frame, "x": x0 + vx * frame, "y": y0 + vy * frame,
                         "mass": 100.0 + frame, "label": name})
    df = pd.DataFrame(rows)
    return df.sample(frac=1.0, random_state=3).reset_index(drop=True)


def test_link_equals_cli(tmp_path):
    df = hand_made()
    df.to_csv(tmp_path / "features.csv", index=False)
    run_cli("link", tmp_path / "features.csv", "--search-range", 5, "--memory", 1, "--out", tmp_path / "tracks.csv")
    cli = pd.read_csv(tmp_path / "tracks.csv")
    linked = biax.link(df, search_range=5, memory=1)
    assert list(linked.columns) == list(df.columns) + ["particle"]
    assert linked["particle"].tolist() == cli["particle"].tolist()
    pd.testing.assert_frame_equal(linked.drop(columns="particle"), df)  # rows and other columns as given
    # Each named particle is one id, four ids in all (C kept its id across its gap).
    assert linked.groupby("label")["particle"].nunique().eq(1).all()
    assert linked["particle"].nunique() == 4
    assert linked.attrs["link_summary"]["memory_links"] == 1


def test_link_without_memory_splits_the_gap(tmp_path):
    df = hand_made()
    df.to_csv(tmp_path / "features.csv", index=False)
    run_cli("link", tmp_path / "features.csv", "--search-range", 5, "--no-predict", "--out", tmp_path / "tracks.csv")
    cli = pd.read_csv(tmp_path / "tracks.csv")
    linked = biax.link(df, 5, predict=False)
    assert linked["particle"].tolist() == cli["particle"].tolist()
    assert linked["particle"].nunique() == 5  # C is two tracks without memory


def test_link_keyword_spellings_agree():
    df = hand_made()
    a = biax.link(df, 5, memory=1, max_exact_subnet_tracks=1)
    b = biax.link(df, 5, memory=1, **{"link.max_exact_subnet_tracks": 1})
    c = biax.link(df, 5, memory=1, link={"max_exact_subnet_tracks": 1})
    assert a["particle"].tolist() == b["particle"].tolist() == c["particle"].tolist()


def test_link_other_column_names():
    df = hand_made().rename(columns={"x": "px", "y": "py", "frame": "t"})
    linked = biax.link(df, 5, memory=1, pos_columns=["px", "py"], t_column="t")
    ref = biax.link(hand_made(), 5, memory=1)
    assert linked["particle"].tolist() == ref["particle"].tolist()
