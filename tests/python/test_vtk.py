"""The ParaView snapshots of a run: every .vtp parses as XML with base64 binary arrays whose point
count and values agree with the state file; the .pvd collections list every snapshot by eps_s."""
import base64
import struct
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

import biax

DTYPES = {"Float64": "<f8", "Int64": "<i8", "Int32": "<i4"}


def decode(array):
    """A format="binary" DataArray of a file with header_type UInt64 and the zlib compressor:
    base64(header: blocks, block size, last block size, compressed sizes...) followed by
    base64(the compressed blocks), as VTK's vtkZLibDataCompressor lays it out."""
    assert array.get("format") == "binary"
    text = "".join(array.text.split())
    (blocks,) = struct.unpack("<Q", base64.b64decode(text[:12])[:8])
    header_chars = 4 * ((8 * (3 + blocks) + 2) // 3)
    header = struct.unpack(f"<{3 + blocks}Q", base64.b64decode(text[:header_chars]))
    payload = base64.b64decode(text[header_chars:])
    assert sum(header[3:]) == len(payload)
    data, at = b"", 0
    for size in header[3:]:
        data += zlib.decompress(payload[at:at + size])
        at += size
    assert len(data) == (blocks - 1) * header[1] + header[2] if blocks else len(data) == 0
    values = np.frombuffer(data, dtype=DTYPES[array.get("type")])
    return values.reshape(-1, int(array.get("NumberOfComponents", "1")))


@pytest.fixture(scope="module")
def run(tmp_path_factory, request):
    import os, pathlib
    source = pathlib.Path(os.environ.get("BIAX_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
    out = tmp_path_factory.mktemp("vtk") / "run"
    biax.simulate(source / "examples" / "biaxial_quick.toml", out=out, output_figures=False)
    return out / "snapshots"


def test_every_snapshot_parses_and_matches_its_state(run):
    files = sorted(run.glob("particles_*.vtp"))
    assert [f.name for f in files] == ["particles_eps_s_000.0.vtp", "particles_eps_s_002.5.vtp", "particles_eps_s_005.0.vtp"]
    for f in files:
        root = ET.parse(f).getroot()
        assert root.get("type") == "PolyData" and root.get("header_type") == "UInt64"
        assert root.get("compressor") == "vtkZLibDataCompressor"
        piece = root.find("PolyData/Piece")
        state = biax.read_state(run / f.name.replace("particles_", "state_").replace(".vtp", ".csv"))
        n = len(state)
        assert int(piece.get("NumberOfPolys")) == n
        points = decode(piece.find("Points/DataArray"))
        assert points.shape == (int(piece.get("NumberOfPoints")), 3)
        assert len(points) == 32 * n  # the quick example is all disks, drawn as 32-gons
        offsets = decode(piece.find("Polys/DataArray[@Name='offsets']"))[:, 0]
        assert offsets[-1] == len(points) and np.all(np.diff(offsets) == 32)
        # Each outline's centroid is its particle's position in the state file.
        centres = points[:, :2].reshape(n, 32, 2).mean(axis=1)
        np.testing.assert_allclose(centres[:, 0], state["x"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(centres[:, 1], state["y"], rtol=0, atol=1e-12)
        cells = {a.get("Name"): decode(a) for a in piece.find("CellData")}
        assert cells["corners"][:, 0].tolist() == state["corners"].tolist()
        assert cells["size_class"][:, 0].tolist() == state["size"].tolist()
        assert cells["contact_count"][:, 0].tolist() == state["contacts"].tolist()
        fields = {a.get("Name"): decode(a)[0, 0] for a in root.find("PolyData/FieldData")}
        nominal = float(f.stem.split("_")[-1]) / 100
        assert nominal - 1e-12 <= fields["eps_s"] < nominal + 0.002 and fields["time"] >= 0


def test_contacts_parse(run):
    for f in sorted(run.glob("contacts_*.vtp")):
        piece = ET.parse(f).getroot().find("PolyData/Piece")
        m = int(piece.get("NumberOfLines"))
        assert m > 100
        assert decode(piece.find("Points/DataArray")).shape == (2 * m, 3)
        fn = decode(piece.find("CellData/DataArray[@Name='normal_force']"))[:, 0]
        assert len(fn) == m and np.all(fn >= 0) and fn.max() > 0


def test_pvd_collections(run):
    for kind in ["particles", "contacts"]:
        sets = ET.parse(run / f"{kind}.pvd").getroot().findall("Collection/DataSet")
        assert [float(d.get("timestep")) for d in sets] == [0.0, 0.025, 0.05]
        for d in sets:
            assert (run / d.get("file")).exists()
            assert d.get("file").startswith(kind + "_")
