"""biax.simulate equals `biax simulate` bit for bit; progress and Ctrl-C."""
import _thread
import json
import threading
import time

import numpy as np
import pandas as pd
import pytest

import biax
from conftest import run_cli


def test_simulate_quick_equals_cli(tmp_path, source):
    toml = source / "examples" / "biaxial_quick.toml"
    run_cli("simulate", toml, "--out", tmp_path / "cli")
    calls = []
    history, summary = biax.simulate(toml, out=tmp_path / "py", progress=lambda *a: calls.append(a))
    cli_bytes = (tmp_path / "cli" / "history.csv").read_bytes()
    assert (tmp_path / "py" / "history.csv").read_bytes() == cli_bytes
    cli = biax.read_history(tmp_path / "cli" / "history.csv")
    pd.testing.assert_frame_equal(history, cli, check_exact=True)
    assert list(history.columns) == cli_bytes.decode().splitlines()[0].split(",")
    assert len(history) > 40 and history["eps_s"].iloc[-1] >= 0.05 - 1e-12
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert summary["particles"] == cli_summary["particles"]
    assert summary["critical_state"] == cli_summary["critical_state"]
    # The progress callback saw every phase begin and end, in order, whatever the machine's
    # speed: the 0.1 s throttle never drops a phase's first report nor its final one (done ==
    # total), so the shear's last call is its end, eps_s = loading.final_shear_strain = 0.05.
    phases = [c[0] for c in calls]
    assert list(dict.fromkeys(phases)) == ["generate", "isotropic", "shear"]
    for phase in ("generate", "isotropic", "shear"):
        last = [c for c in calls if c[0] == phase][-1]
        assert last[1] == last[2], (phase, last)
    for phase in ("generate", "shear"):  # the isotropic fraction follows the unbalanced force
        done = [c[1] for c in calls if c[0] == phase]
        assert done == sorted(done), phase
    assert calls[-1] == ("shear", 0.05, 0.05)


def test_simulate_dict_and_keywords_equal_cli_set(tmp_path, source):
    config = {"sample": {"shape": "disk", "box_width": 0.1, "box_height": 0.1, "seed": 7},
              "loading.final_shear_strain": 0.01, "output": {"snapshot_strains": [], "figures": False, "cs_window_start": 0.005, "cs_window_end": 0.01}}
    run_cli("simulate", "--set", "sample.box_width=0.1", "--set", "sample.box_height=0.1", "--set", "sample.seed=7",
            "--set", "loading.final_shear_strain=0.01", "--set", "output.snapshot_strains=[]",
            "--set", "output.figures=false", "--set", "output.cs_window_start=0.005", "--set", "output.cs_window_end=0.01",
            "--set", "loading.sigma3=19.6e3", "--out", tmp_path / "cli")
    history, summary = biax.simulate(config, loading_sigma3=19.6e3)  # a temporary folder
    cli = biax.read_history(tmp_path / "cli" / "history.csv")
    pd.testing.assert_frame_equal(history, cli, check_exact=True)
    assert summary["particles"] > 100


def test_ctrl_c_stops_a_long_run(tmp_path, source):
    """A SIGINT (as Ctrl-C in a notebook sends) during shear stops the run at the next chunk."""
    toml = source / "examples" / "biaxial_quick.toml"
    sent = []

    def interrupt_once(phase, done, total):
        if phase == "shear" and done > 0.005 and not sent:
            sent.append(time.monotonic())
            _thread.interrupt_main()  # the SIGINT flag; the GIL-holding check sees it next

    with pytest.raises(KeyboardInterrupt):
        # ~10 s to the end on 2 cores; interrupted at eps_s 0.5 %.
        biax.simulate(toml, out=tmp_path / "run", progress=interrupt_once, loading_final_shear_strain=0.5)
    assert sent, "the run never reached shear"
    assert time.monotonic() - sent[0] < 1.0
    assert (tmp_path / "run" / "checkpoint").is_dir()  # written at the start of shear: resumable
    assert not (tmp_path / "run" / "history.csv").exists()


def test_ctrl_c_as_the_run_ends_returns_the_finished_run(tmp_path, source, monkeypatch):
    """Issue 28, item 16: a SIGINT that lands once the run has finished returns the result instead
    of raising KeyboardInterrupt over a complete run (which resume=True then refuses). Python
    raises such a SIGINT at its next check after the call returns: here, as the results are read."""
    toml = source / "examples" / "biaxial_quick.toml"
    read_results = biax._simulate_result
    raised = []

    def interrupted_once(out, stopped):
        if not raised:
            raised.append(True)
            raise KeyboardInterrupt
        return read_results(out, stopped)

    monkeypatch.setattr(biax, "_simulate_result", interrupted_once)
    history, summary = biax.simulate(toml, out=tmp_path / "run")
    assert raised and summary is not None and summary["critical_state"]["q_over_p"] > 0
    assert history["eps_s"].iloc[-1] >= 0.05 - 1e-12
    # An interrupted run that is not complete still raises (it resumes from its checkpoint).
    raised.clear()
    with pytest.raises(KeyboardInterrupt):
        biax.simulate(toml, out=tmp_path / "partial", stop_at=0.01)


@pytest.mark.parametrize("phase", ["generate", "isotropic"])
def test_ctrl_c_stops_the_first_phases_too(tmp_path, source, phase):
    """Issue 28, item 16: generation and isotropic compression check for Ctrl-C as they go, not at
    their end (the full-size example: ~1 s each)."""
    sent = []

    def interrupt_in(p, done, total):
        if p == phase and not sent:
            sent.append(time.monotonic())
            _thread.interrupt_main()

    with pytest.raises(KeyboardInterrupt):
        biax.simulate(source / "examples" / "biaxial_circle.toml", out=tmp_path / "run", progress=interrupt_in,
                      output_frame_interval=0)
    assert sent, "the phase was never reported"
    assert time.monotonic() - sent[0] < 1.0
