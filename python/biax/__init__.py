"""biax from Python: the tracker, the linker, the DEM biaxial test and the synthetic camera.

Each function is a thin layer over biax's C++ libraries (the module biax._core): numpy arrays in,
pandas DataFrames out. Options are keyword arguments named like the TOML keys of the matching
`biax` command (`biax track --print-config`, `biax simulate --print-config`), written in any of
three ways::

    biax.locate(image, **{"detect.refine_method": "moments"})   # the dotted key itself
    biax.locate(image, detect_refine_method="moments")          # dots as underscores
    biax.locate(image, detect={"refine_method": "moments"})     # one dict per section
    biax.locate(image, refine_method="moments")                 # the last part, when unique

A bad option or bad input raises ValueError (FileNotFoundError for a missing path) with the same
one-line message as the command line. Long calls release the GIL; biax.simulate stops at the next
chunk of steps on Ctrl-C (KeyboardInterrupt).
"""
import json
import math
import os
import tempfile

import numpy as np
import pandas as pd

from . import _core

__version__ = _core.__version__

__all__ = ["locate", "link", "track", "simulate", "read_state", "read_image", "render", "__version__"]

# The OpenCV I/O plugin (TIFF, BMP, video) installed beside the package, if the caller has not
# chosen one (the library also finds the one of the build tree it was built in).
_plugin = os.path.join(os.path.dirname(__file__), "libbiax_opencv_io.so")
if os.path.exists(_plugin):
    os.environ.setdefault("BIAX_OPENCV_IO_PLUGIN", _plugin)


def _toml(value):
    """A Python value as TOML text for a "key=value" override."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise ValueError(f"option value {value!r}: expected a number, bool, string or list")


def _overrides(options, keys):
    """Keyword arguments -> ["key=value", ...] for the schema whose keys are `keys`.

    A name that matches no key is passed on as it is, so the library reports it as unknown with
    the CLI's message."""
    keys = list(keys)
    by_underscore = {k.replace(".", "_"): k for k in keys}
    by_leaf = {}
    for k in keys:
        by_leaf.setdefault(k.rsplit(".", 1)[-1], []).append(k)
    sections = {k.rsplit(".", 1)[0] for k in keys if "." in k}
    out = []

    def add(name, value):
        if isinstance(value, dict) and (name in sections or any(k.startswith(name + ".") for k in keys)):
            for sub, v in value.items():
                add(f"{name}.{sub}", v)
            return
        if name in sections and not isinstance(value, dict):
            raise ValueError(f"{name}: expected a dict of {name}.* keys (e.g. {{'{name}': "
                             f"{{...}}}} or '{name}.<key>'=...), got {value!r}")
        if name in keys:
            key = name
        elif name in by_underscore:
            key = by_underscore[name]
        elif len(by_leaf.get(name, [])) == 1:
            key = by_leaf[name][0]
        else:
            key = name
        out.append(f"{key}={_toml(value)}")

    for name, value in options.items():
        add(name, value)
    return out


def _frame(columns, index=None):
    return pd.DataFrame(columns, index=index, copy=False)


def read_image(path, channels="rgb"):
    """Decodes an image file as biax does (8 bit; channels "rgb", as matplotlib and imageio give
    them, or "bgr", as OpenCV does). Truncated PNG/JPEG/BMP files are refused."""
    return _core.read_image(os.fspath(path), _rgb(channels))


def _rgb(channels):
    if channels not in ("rgb", "bgr"):
        raise ValueError(f"channels: expected 'rgb' or 'bgr', got {channels!r}")
    return channels == "rgb"


def locate(image, frame=0, channels="rgb", **options):
    """Every sticker of one image: a DataFrame with the columns of features.csv (frame, x, y, r
    [px, origin at the centre of the top-left pixel, y down], size, edge_residual, angle [deg,
    red -> green, CCW in the image], dot_confidence).

    image: uint8 array (H, W) grey or (H, W, 3) colour, `channels` "rgb" (default) or "bgr". A
    grey image has no dots: angle is NaN. Options: the detect.* and dots.* keys of `biax detect`;
    without detect.small_radius_px the sticker radii are estimated from this image."""
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.shape[0] == 0 or image.shape[1] == 0:
        raise ValueError(f"image: expected a non-empty (H, W) or (H, W, 3) array, got shape {image.shape}")
    cols = _core.locate(image, int(frame), _overrides(options, _core.detect_keys()), _rgb(channels))
    return _frame(cols)


def link(f, search_range, memory=0, pos_columns=None, t_column="frame", **options):
    """trackpy.link's drop-in: a copy of the feature table `f` with a `particle` column (ids 0, 1,
    2, ... in order of first appearance), rows and index as given.

    search_range [px], memory [frames] as in trackpy; other options are the link.* keys of
    `biax track` (predict, bootstrap, neighbour_radius_px, max_exact_subnet_tracks,
    max_mean_candidates)."""
    pos_columns = list(pos_columns) if pos_columns is not None else ["x", "y"]
    if len(pos_columns) != 2:
        raise ValueError(f"pos_columns: expected two columns (x, y), got {pos_columns}")
    for c in [t_column] + pos_columns:
        if c not in f.columns:
            raise ValueError(f"features: column '{c}': expected a column {t_column}, "
                             f"{pos_columns[0]}, {pos_columns[1]} (found {', '.join(map(str, f.columns))})")
    frames = f[t_column].to_numpy()
    if frames.dtype.kind == "f" and not np.all(np.isfinite(frames) & (frames == np.round(frames))):
        raise ValueError(f"features: column '{t_column}': expected integer frame numbers")
    particle, summary = _core.link(frames.astype(np.int64, copy=False),
                                   f[pos_columns[0]].to_numpy(dtype=np.float64),
                                   f[pos_columns[1]].to_numpy(dtype=np.float64),
                                   float(search_range), int(memory), _overrides(options, _core.link_keys()))
    out = f.copy()
    out["particle"] = particle
    out.attrs["link_summary"] = summary
    return out


def read_state(path):
    """A particle state file (common/particle_state.h: frame, particle, x, y [m, y up], angle
    [rad], corners, inscribed_radius [m], size, contacts (-1 when the file has none))."""
    return _frame(_core.read_state(os.fspath(path)))


def read_history(path):
    """A run's history.csv (biax simulate) as a DataFrame, every value as written."""
    return _frame(_core.read_history(os.fspath(path)))


def _is_path(x):
    return isinstance(x, (str, os.PathLike))


def track(frames, out=None, channels="rgb", frame_numbers=None, progress=None, force=False, **options):
    """Tracks a photo sequence: (trajectories, rotation) DataFrames with the columns of
    trajectories.csv and rotation.csv (plus `track.features`, `track.summary` as attributes of
    the trajectories: .attrs["features"], .attrs["summary"]).

    frames: a folder of images, a glob ("run/*.jpg"), a video file, or a sequence of uint8 arrays
    (grey or colour, `channels` "rgb" or "bgr"; numbered 0, 1, ... or by `frame_numbers`; they
    are handed to the tracker as lossless PNG files in a temporary folder).
    out: a folder to write the CLI's outputs into as well (overlays, summary.json, ...); as with
    `biax track --out`, another command's folder is refused unless force=True (which replaces
    its contents; see the README's "Output folders").
    progress: callable(phase, done, total), called at most every 0.1 s.
    Options: every key of `biax track --print-config` (detect.*, dots.*, link.*, geometry.*,
    output.*, input.*), e.g. link_memory=3, **{"geometry.px_per_mm": 5.85}."""
    overrides = _overrides(options, _core.track_keys())
    out = "" if out is None else os.fspath(out)
    if _is_path(frames):
        return _track_result(*_core.track(os.fspath(frames), overrides, out, progress, bool(force)))
    frames = list(frames)
    if frames and all(_is_path(f) for f in frames):
        raise ValueError("frames: a list of file names: pass the folder or a glob instead "
                         "(e.g. track('run') or track('run/*.jpg')), or the images as arrays")
    images = [np.asarray(f) for f in frames]
    if not images:
        raise ValueError("frames: expected at least one image, got an empty sequence")
    for k, image in enumerate(images):
        if image.shape != images[0].shape:
            raise ValueError(f"frames[{k}]: expected the shape of frames[0], {images[0].shape}, got {image.shape}")
    numbers = list(range(len(images))) if frame_numbers is None else [int(n) for n in frame_numbers]
    rgb = _rgb(channels)
    with tempfile.TemporaryDirectory(prefix="biax_frames_") as tmp:
        _core.write_frames(images, numbers, tmp, rgb)
        return _track_result(*_core.track(tmp, overrides, out, progress, bool(force)))


def _track_result(features, trajectories, rotation, summary):
    # Rows by frame, then particle, as trajectories.csv has them.
    t = _frame(trajectories).sort_values(["frame", "particle"], kind="stable", ignore_index=True)
    t.attrs["features"] = _frame(features)
    t.attrs["summary"] = json.loads(summary)
    return t, _frame(rotation)


def simulate(config=None, out=None, resume=False, stop_at=None, progress=None, force=False, **overrides):
    """Runs the biaxial test on the DEM as `biax simulate` does: (history DataFrame, summary dict).

    config: a TOML file (path), a dict of keys ({"loading": {"sigma3": 19.6e3}} or
    {"loading.sigma3": 19.6e3}), or None for the defaults; keyword arguments override it
    (loading_sigma3=19.6e3, **{"sample.seed": 3}). out: the run folder, with every output of
    the CLI (history.csv, summary.json, snapshots/, frames/, figures/, checkpoint/); None: a
    temporary folder, removed afterwards. Another command's folder is refused unless
    force=True, as with `biax simulate --out`. resume: continue the interrupted run in `out`.
    stop_at: stop with a checkpoint at this eps_s (the history so far is returned, summary None).
    progress: callable(phase, done, total) with phase "generate", "isotropic" (done 0..1) or
    "shear" (done = eps_s), called at most every 0.1 s. Ctrl-C stops the run at the next chunk
    of steps with KeyboardInterrupt; `out` keeps its last checkpoint (resume=True continues)."""
    keys = _core.simulate_keys()
    config_path = ""
    settings = []
    if isinstance(config, dict):
        settings = _overrides(config, keys)
    elif config is not None:
        config_path = os.fspath(config)
    settings += _overrides(overrides, keys)
    if out is None:
        if resume:
            raise ValueError("simulate: resume: expected out=DIR, the folder of the run to continue")
        with tempfile.TemporaryDirectory(prefix="biax_run_") as tmp:
            return _simulate(config_path, settings, tmp, False, stop_at, progress, False)
    return _simulate(config_path, settings, os.fspath(out), resume, stop_at, progress, force)


def _simulate(config_path, settings, out, resume, stop_at, progress, force):
    try:
        stopped, _ = _core.simulate(config_path, settings, out, bool(resume),
                                    -1.0 if stop_at is None else float(stop_at), progress, bool(force))
        return _simulate_result(out, stopped)
    except KeyboardInterrupt:
        # A Ctrl-C that lands as the run ends (Python sees it once the call returns) must not
        # throw a finished run away: resume=True would then refuse it as complete.
        if stop_at is None and _run_complete(out):
            return _simulate_result(out, False)
        raise


def _run_complete(out):
    try:
        with open(os.path.join(out, "checkpoint", "protocol.json"), encoding="utf-8") as f:
            done = json.load(f).get("phase") == "done"
        return done and os.path.exists(os.path.join(out, "summary.json"))
    except (OSError, ValueError):
        return False


def _simulate_result(out, stopped):
    history_path = os.path.join(out, "history.csv")
    if stopped:
        return (read_history(history_path) if os.path.exists(history_path) else None), None
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    return read_history(history_path), summary


def render(states, out=None, channels="rgb", force=False, **camera):
    """The synthetic camera on particle states (a DataFrame like read_state's): (frames, truth),
    frames a list of uint8 images (`channels` "rgb" or "bgr"), truth the ground-truth DataFrame
    (groundtruth.csv: the columns of trajectories.csv, border_px, x_mm, y_mm), as
    `biax render --states` makes them. truth.attrs["camera"] holds the camera model.

    Options: seed, camera.* and render.* keys (camera_width_px=1024, fov_width_mm=120,
    render={"noise_sigma": 0}, ...). out: a folder to keep the frame files in (None: temporary);
    another command's folder is refused unless force=True, as with `biax render --out`."""
    need = ["frame", "particle", "x", "y", "angle", "corners", "inscribed_radius", "size"]
    missing = [c for c in need if c not in states.columns]
    if missing:
        raise ValueError(f"states: expected columns {', '.join(need)} (missing {', '.join(missing)})")
    overrides = _overrides(camera, _core.render_keys())
    rgb = _rgb(channels)

    def run(folder):
        cam = _core.render(*(states[c].to_numpy() for c in need), overrides, folder, bool(force))
        files = sorted(p for p in os.listdir(folder) if p.startswith("frame_"))
        frames = [_core.read_image(os.path.join(folder, p), rgb) for p in files]
        truth = pd.read_csv(os.path.join(folder, "groundtruth.csv"), float_precision="round_trip")
        truth.attrs["camera"] = cam
        return frames, truth

    if out is not None:
        return run(os.fspath(out))
    with tempfile.TemporaryDirectory(prefix="biax_render_") as tmp:
        return run(tmp)
