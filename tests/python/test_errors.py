"""Bad input raises ValueError / FileNotFoundError with the CLI's one-line message."""
import numpy as np
import pandas as pd
import pytest

import biax
from conftest import cli_error


def test_bad_option_value_has_the_cli_message(tmp_path, source):
    frame = sorted((source / "sample_frames" / "disks").glob("frame_*.jpg"))[0]
    expected = cli_error("detect", frame, "--set", "detect.refine_method=fast", "--out", tmp_path / "f.csv")
    with pytest.raises(ValueError) as e:
        biax.locate(biax.read_image(frame), refine_method="fast")
    assert str(e.value) == expected
    assert "detect.refine_method" in expected


def test_unknown_option_has_the_cli_message(tmp_path, source):
    expected = cli_error("simulate", source / "examples" / "biaxial_quick.toml", "--set", "loading.sigma=3",
                         "--out", tmp_path / "run")
    with pytest.raises(ValueError) as e:
        biax.simulate(source / "examples" / "biaxial_quick.toml", **{"loading.sigma": 3})
    assert str(e.value) == expected


def test_bad_simulate_value_has_the_cli_message(tmp_path, source):
    expected = cli_error("simulate", source / "examples" / "biaxial_quick.toml", "--set", "loading.sigma3=-5",
                         "--out", tmp_path / "run")
    with pytest.raises(ValueError) as e:
        biax.simulate(source / "examples" / "biaxial_quick.toml", loading_sigma3=-5)
    assert str(e.value) == expected


def test_link_bad_search_range_has_the_cli_message(tmp_path):
    df = pd.DataFrame({"frame": [0, 1], "x": [0.0, 1.0], "y": [0.0, 1.0]})
    df.to_csv(tmp_path / "f.csv", index=False)
    expected = cli_error("link", tmp_path / "f.csv", "--search-range", -1, "--out", tmp_path / "t.csv")
    with pytest.raises(ValueError) as e:
        biax.link(df, search_range=-1)
    assert str(e.value) == expected


def test_missing_files():
    with pytest.raises(FileNotFoundError, match="no_such_state.csv"):
        biax.read_state("no_such_state.csv")
    with pytest.raises(FileNotFoundError, match="no_such.toml"):
        biax.simulate("no_such.toml")
    with pytest.raises(FileNotFoundError, match="no_such_folder"):
        biax.track("no_such_folder")


def test_bad_state_file_names_file_and_line(tmp_path):
    (tmp_path / "s.csv").write_text("frame,particle,x,y,angle,corners,inscribed_radius,size\n0,1,0.1,oops,0,0,0.003,0\n")
    with pytest.raises(ValueError, match=r"s\.csv.*2"):
        biax.read_state(tmp_path / "s.csv")


def test_bad_images_and_tables():
    with pytest.raises(ValueError, match="image: expected an 8-bit unsigned"):
        biax.locate(np.zeros((64, 64), dtype=np.float32))
    with pytest.raises(ValueError, match="image: expected a grey"):
        biax.locate(np.zeros((64, 64, 4), dtype=np.uint8))
    with pytest.raises(ValueError, match="column 'y'"):
        biax.link(pd.DataFrame({"frame": [0], "x": [1.0]}), 5)


def test_output_folders_follow_the_cli_rule(tmp_path, source):
    # Another command's folder is refused with the CLI's message (naming force=True, not --force)
    # before anything runs; force=True replaces its contents; the same command continues in it.
    frames = source / "sample_frames" / "disks"
    states = pd.DataFrame({"frame": [0], "particle": [1], "x": [0.01], "y": [0.01], "angle": [0.0],
                           "corners": [0], "inscribed_radius": [0.003], "size": [0]})
    rendered = tmp_path / "rendered"
    biax.render(states, out=rendered, camera_width_px=64, camera_height_px=64)
    assert (rendered / ".biax-output.json").exists()
    with pytest.raises(ValueError) as e:
        biax.track(frames, out=rendered)
    assert "holds the outputs of `biax render`" in str(e.value) and "force=True" in str(e.value)
    assert "--force" not in str(e.value)
    assert not (rendered / "trajectories.csv").exists()
    with pytest.raises(ValueError) as e:
        biax.simulate(source / "examples" / "biaxial_quick.toml", out=rendered, stop_at=0.0)
    assert "holds the outputs of `biax render`" in str(e.value)
    biax.render(states, out=rendered, camera_width_px=64, camera_height_px=64)  # its own folder
    biax.track(frames, out=rendered, force=True)
    assert (rendered / "trajectories.csv").exists() and not (rendered / "groundtruth.csv").exists()


def test_messages_say_what_to_pass_instead():
    """Issue 28: what each of these said before was an OpenCV assertion, an internal temporary
    file, "got dtype <U24" and "key 'sample': unknown"."""
    with pytest.raises(ValueError, match=r"image: expected a non-empty \(H, W\) or \(H, W, 3\) array, got shape \(0, 0\)"):
        biax.locate(np.zeros((0, 0), np.uint8))
    with pytest.raises(ValueError, match=r"frames\[1\]: expected the shape of frames\[0\], \(64, 64, 3\), got \(32, 64, 3\)"):
        biax.track([np.zeros((64, 64, 3), np.uint8), np.zeros((32, 64, 3), np.uint8)])
    with pytest.raises(ValueError, match="a list of file names: pass the folder or a glob"):
        biax.track(["x.jpg"])
    with pytest.raises(ValueError, match=r"sample: expected a dict of sample\.\* keys"):
        biax.simulate({"sample": 5})
