"""biax from Python: the tracker, the linker, the DEM biaxial test and the synthetic camera.

Each function is a thin layer over biax's C++ libraries (the module biax._core): numpy arrays in,
pandas DataFrames out. Options are keyword arguments named like the TOML keys of the matching
`biax` command (`biax track --print-config`, `biax simulate --print-config`; every key is in the
documentation's configuration reference), written in any of four ways::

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

__all__ = ["locate", "link", "track", "simulate", "read_state", "read_history", "read_image", "render", "__version__"]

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
    """Decode an image file as biax does.

    PNG and JPEG through libjpeg-turbo and libpng, other formats (TIFF, BMP) through OpenCV's
    codecs in biax's plugin. Truncated or damaged PNG, JPEG and BMP files are refused.

    Parameters
    ----------
    path : str or os.PathLike
        The image file.
    channels : {"rgb", "bgr"}
        The order of the colour channels: "rgb" as matplotlib and imageio give them, "bgr" as
        OpenCV does.

    Returns
    -------
    numpy.ndarray
        uint8, (H, W) for a grey image, (H, W, 3) for a colour one.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        The file is not an image biax can decode, with the CLI's one-line message.

    Examples
    --------
    >>> import biax
    >>> img = biax.read_image("sample_frames/disks/frame_00000.jpg")
    >>> img.shape, img.dtype
    ((2048, 2048, 3), dtype('uint8'))
    """
    return _core.read_image(os.fspath(path), _rgb(channels))


def _rgb(channels):
    if channels not in ("rgb", "bgr"):
        raise ValueError(f"channels: expected 'rgb' or 'bgr', got {channels!r}")
    return channels == "rgb"


def locate(image, frame=0, channels="rgb", **options):
    """Find every sticker of one image, with its dots' orientation.

    The stages of `biax detect` on one frame: Hough detection of the stickers, sub-pixel
    refinement of centre and radius, small/big classification, and the red and green dots.

    Parameters
    ----------
    image : numpy.ndarray
        uint8, (H, W) grey or (H, W, 3) colour. A grey image has no dots: its angles are NaN.
    frame : int
        The frame number written in the `frame` column.
    channels : {"rgb", "bgr"}
        The order of a colour image's channels.
    **options
        The ``detect.*`` and ``dots.*`` keys of `biax detect` (e.g. ``refine_method="moments"``,
        ``detect_small_radius_px=11``). Without detect.small_radius_px the sticker radii are
        estimated from this image.

    Returns
    -------
    pandas.DataFrame
        A row per sticker, with the columns of features.csv: frame, x, y, r [px, origin at the
        centre of the top-left pixel, y down], size ("small" or "big"), edge_residual [px],
        angle [deg, red to green, counter-clockwise in the image], dot_confidence.

    Raises
    ------
    ValueError
        A bad image or option, with the CLI's one-line message.

    See Also
    --------
    track : the whole sequence, linked, with rotations.

    Examples
    --------
    >>> import biax
    >>> features = biax.locate(biax.read_image("sample_frames/disks/frame_00000.jpg"))
    >>> list(features.columns)
    ['frame', 'x', 'y', 'r', 'size', 'edge_residual', 'angle', 'dot_confidence']
    >>> len(features) > 2000
    True
    """
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.shape[0] == 0 or image.shape[1] == 0:
        raise ValueError(f"image: expected a non-empty (H, W) or (H, W, 3) array, got shape {image.shape}")
    cols = _core.locate(image, int(frame), _overrides(options, _core.detect_keys()), _rgb(channels))
    return _frame(cols)


def link(f, search_range, memory=0, pos_columns=None, t_column="frame", **options):
    """Link a feature table into trajectories (Crocker–Grier): trackpy.link's drop-in.

    Parameters
    ----------
    f : pandas.DataFrame
        The features: a frame column and two position columns; other columns are carried
        through.
    search_range : float
        The largest displacement between two frames [px].
    memory : int
        How many frames a feature may be missing and keep its identity.
    pos_columns : list of str, optional
        The two position columns (default ``["x", "y"]``).
    t_column : str
        The frame column.
    **options
        The ``link.*`` keys of `biax track`: predict, bootstrap, neighbour_radius_px,
        max_exact_subnet_tracks, max_mean_candidates.

    Returns
    -------
    pandas.DataFrame
        A copy of `f` (rows and index as given) with a `particle` column, ids 0, 1, 2, ... in
        order of first appearance; ``.attrs["link_summary"]`` holds the linker's counts.

    Raises
    ------
    ValueError
        A missing column, non-integer frames, or a search range far above the spacing of the
        points (refused before any work, with the frame and the estimate named).

    Examples
    --------
    >>> import pandas as pd
    >>> import biax
    >>> f = pd.DataFrame({"frame": [0, 0, 1, 1], "x": [10.0, 50.0, 11.0, 51.0], "y": [10.0, 10.0, 10.5, 9.5]})
    >>> biax.link(f, search_range=5).particle.tolist()
    [0, 1, 0, 1]
    """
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
    """Read a particle state file (``biax simulate``'s frames/states.csv and snapshots).

    Parameters
    ----------
    path : str or os.PathLike
        The state file (common/particle_state.h).

    Returns
    -------
    pandas.DataFrame
        A row per particle and frame: frame, particle, x, y [m, y up], angle [rad], corners,
        inscribed_radius [m], size, contacts (-1 when the file has none).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        The file is not a state file, with the line and column named.

    Examples
    --------
    >>> import tempfile, os
    >>> import biax
    >>> run = os.path.join(tempfile.mkdtemp(), "quick")
    >>> _ = biax.simulate("examples/biaxial_quick.toml", out=run)
    >>> states = biax.read_state(os.path.join(run, "frames", "states.csv"))
    >>> list(states.columns)
    ['frame', 'particle', 'x', 'y', 'angle', 'corners', 'inscribed_radius', 'size', 'contacts']
    """
    return _frame(_core.read_state(os.fspath(path)))


def read_history(path):
    """Read a run's history.csv (``biax simulate``), every value as written.

    Parameters
    ----------
    path : str or os.PathLike
        The history file.

    Returns
    -------
    pandas.DataFrame
        A row every output.history_interval of ε_s: step, time, eps_1, eps_3, eps_v, eps_s,
        sigma_1, sigma_3, p, q, q_over_p, void_ratio, r_m, z_m, rotation_ratio, inertial_number,
        ... (SI; r_m in degrees).

    Raises
    ------
    FileNotFoundError
        The file does not exist.

    Examples
    --------
    >>> import tempfile, os
    >>> import biax
    >>> run = os.path.join(tempfile.mkdtemp(), "quick")
    >>> history, _ = biax.simulate("examples/biaxial_quick.toml", out=run)
    >>> biax.read_history(os.path.join(run, "history.csv")).equals(history)
    True
    """
    return _frame(_core.read_history(os.fspath(path)))


def _is_path(x):
    return isinstance(x, (str, os.PathLike))


def track(frames, out=None, channels="rgb", frame_numbers=None, progress=None, force=False, **options):
    """Track a photo sequence: trajectories and rotations, as ``biax track`` does.

    Detection, dots, Crocker–Grier linking and cumulative rotations over the whole sequence.

    Parameters
    ----------
    frames : str, os.PathLike or sequence of numpy.ndarray
        A folder of images, a glob (``"run/*.jpg"``), a video file, or a sequence of uint8 arrays
        (grey or colour), handed to the tracker as lossless PNG files in a temporary folder.
    out : str or os.PathLike, optional
        A folder to write the command's outputs into as well (overlays, summary.json, ...); as
        with ``biax track --out``, another command's folder is refused unless `force`.
    channels : {"rgb", "bgr"}
        The order of the channels of colour arrays.
    frame_numbers : sequence of int, optional
        The frame numbers of arrays (default 0, 1, ...).
    progress : callable, optional
        ``progress(phase, done, total)``, called at most every 0.1 s.
    force : bool
        Replace the contents of an `out` folder that holds another command's outputs (only
        biax's files are removed; see "Output folders" in the guide).
    **options
        Every key of ``biax track --print-config`` (``detect.*``, ``dots.*``, ``link.*``,
        ``geometry.*``, ``roi.*``, ``output.*``, ``input.*``), e.g. ``link_memory=3``,
        ``loads="run/loads.csv"``, ``**{"geometry.px_per_mm": 5.85}``.

    Returns
    -------
    trajectories : pandas.DataFrame
        The columns of trajectories.csv (frame, particle, x, y, r [px], size, angle, theta
        [deg, cumulative, counter-clockwise in the image], edge_residual, dot_confidence), rows by
        frame then particle; ``.attrs["features"]`` holds the feature table and
        ``.attrs["summary"]`` summary.json. With a camera file (``camera=...``) the box-frame
        ``x_mm, y_mm`` are in `out`'s trajectories.csv only, not in this table.
    rotation : pandas.DataFrame
        The columns of rotation.csv: per frame r_m, r_m_small, r_m_big [deg], rotation_ratio,
        and the load log's strains and stresses when input.loads is given.

    Raises
    ------
    ValueError
        Bad frames or options, or a sequence with no sticker, with the CLI's one-line message.

    Examples
    --------
    >>> import biax
    >>> traj, rotation = biax.track("sample_frames/disks", loads="sample_frames/disks/loads.csv")
    >>> traj.frame.nunique(), traj.particle.nunique() > 2000
    (10, True)
    >>> bool(rotation.r_m.iloc[-1] > 0)
    True
    """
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
    """Run the biaxial test on the DEM, as ``biax simulate`` does.

    Sample generation by radius expansion, isotropic compression to σ3, then shear at constant
    σ3 to loading.final_shear_strain. The run writes exactly the command's files (history.csv is
    byte-identical). Ctrl-C stops it at the next chunk of steps with KeyboardInterrupt; `out`
    keeps its last checkpoint, and ``resume=True`` continues.

    Parameters
    ----------
    config : str, os.PathLike or dict, optional
        A TOML file, a dict of keys (``{"loading": {"sigma3": 19.6e3}}`` or
        ``{"loading.sigma3": 19.6e3}``), or None for the defaults.
    out : str or os.PathLike, optional
        The run folder, with every output of the command (history.csv, summary.json,
        snapshots/, frames/, figures/, checkpoint/); None: a temporary folder, removed
        afterwards. Another command's folder is refused unless `force`.
    resume : bool
        Continue the interrupted run in `out`.
    stop_at : float, optional
        Stop with a checkpoint at this ε_s (the history so far is returned, the summary is None).
    progress : callable, optional
        ``progress(phase, done, total)`` with phase "generate", "isotropic" (done 0..1) or
        "shear" (done = ε_s), called at most every 0.1 s.
    force : bool
        Replace the contents of an `out` folder that holds another command's outputs.
    **overrides
        Keys of ``biax simulate --print-config`` over `config`: ``loading_sigma3=19.6e3``,
        ``**{"sample.seed": 3}``, ``output={"vtk": False}``.

    Returns
    -------
    history : pandas.DataFrame
        history.csv: a row every output.history_interval of ε_s (strains, stresses, p, q, q/p, e,
        r_m, Z^m, rotation ratio, I, wall forces, ...).
    summary : dict or None
        summary.json (configuration and seed, the critical-state window and means, r_m at 7.5,
        15, 20, 22.5 and 30 %, steps, run time, ...); None when stopped by `stop_at`.

    Raises
    ------
    ValueError
        A bad configuration (the key and what it expects named), or a run that cannot go on
        (isotropic compression not converged, an unstable overlap).
    KeyboardInterrupt
        Ctrl-C, at the next chunk of steps.

    Examples
    --------
    >>> import biax
    >>> history, summary = biax.simulate("examples/biaxial_quick.toml", loading_sigma3=19.6e3)
    >>> round(float(history.eps_s.iloc[-1]), 3)
    0.05
    >>> 0 < summary["critical_state"]["q_over_p"] < 2
    True
    """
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
    """Render particle states into camera frames with their exact truth (the synthetic camera).

    As ``biax render --states`` does: silver rod faces, a dark sticker with a red and a green
    dot, lighting, noise, blur, optionally JPEG, through a camera model with a lens.

    Parameters
    ----------
    states : pandas.DataFrame
        Particle states as `read_state` gives them (frame, particle, x, y, angle, corners,
        inscribed_radius, size), one frame or several.
    out : str or os.PathLike, optional
        A folder to keep the frame files in (None: a temporary one); another command's folder is
        refused unless `force`.
    channels : {"rgb", "bgr"}
        The order of the returned images' channels.
    force : bool
        Replace the contents of an `out` folder that holds another command's outputs.
    **camera
        The seed, ``camera.*`` and ``render.*`` keys of ``biax render --print-config``
        (``camera_width_px=1024``, ``fov_width_mm=120``, ``render={"noise_sigma": 0}``, ...).

    Returns
    -------
    frames : list of numpy.ndarray
        uint8 images, one per frame of `states`.
    truth : pandas.DataFrame
        groundtruth.csv: the columns of trajectories.csv, border_px, x_mm, y_mm;
        ``.attrs["camera"]`` holds the camera model.

    Raises
    ------
    ValueError
        Missing columns or a bad option, with the CLI's one-line message.

    Examples
    --------
    >>> import tempfile, os
    >>> import biax
    >>> run = os.path.join(tempfile.mkdtemp(), "quick")
    >>> _ = biax.simulate("examples/biaxial_quick.toml", out=run)
    >>> states = biax.read_state(os.path.join(run, "frames", "states.csv"))
    >>> frames, truth = biax.render(states[states.frame == 0], camera_width_px=512, camera_height_px=512)
    >>> len(frames), frames[0].shape
    (1, (512, 512, 3))
    """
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
