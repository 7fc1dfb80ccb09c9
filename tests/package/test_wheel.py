"""The `rilievo` wheel as a user has it: installed alone (with NumPy, and pytest to run this) in a
fresh venv, nothing of the build tree on the path.

tests/package/run_wheel_tests.sh WHEEL makes the venv and runs this file in it.
"""
import os
import shutil
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

import rilievo

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))
import elf_deps  # noqa: E402
from shapes import bumps  # noqa: E402

SITE = sysconfig.get_paths()["purelib"]


def test_the_installed_package_is_imported_with_its_api_and_stubs():
    assert os.path.realpath(rilievo.__file__).startswith(os.path.realpath(SITE)), rilievo.__file__
    assert rilievo.__version__ != "unknown"
    for name in ("make_relief", "ReliefSolver", "make_printable", "read_mesh", "write_mesh",
                 "read_height_map", "write_height_map"):
        assert name in rilievo.__all__ and getattr(rilievo, name).__doc__, name
    package = os.path.dirname(rilievo.__file__)
    assert os.path.isfile(os.path.join(package, "py.typed"))
    assert os.path.isfile(os.path.join(package, "_rilievo.pyi"))


def test_a_relief_a_resolve_and_a_printable_solid(tmp_path):
    vertices, faces = bumps(30)
    relief = rilievo.make_relief(vertices, faces, alpha=0.5)
    assert relief["vertices"].shape == vertices.shape and relief["report"]["params"]["alpha"] == 0.5
    solver = rilievo.ReliefSolver(vertices, faces)
    handles = {name: ids.tolist() for name, ids in solver.relief()["handles"].items()}
    handles["attaching"] = handles["attaching"][1:]
    edited = solver.resolve_handles(handles)
    assert edited["handles"]["attaching"].tolist() == handles["attaching"]
    made = rilievo.make_printable(vertices, faces, width_mm=40.0, depth=3.0, base_mm=2.0, margin_mm=2.0, samples=48,
                                  resolution_mm=0.5)
    assert len(made["solid_faces"]) > 0 and made["height_map"].dtype == np.uint16
    assert made["report"]["print"]["undercuts"] == "keep"  # OpenVDB and lib3mf came inside the wheel
    rilievo.write_solid(str(tmp_path / "solid.3mf"), made["solid_vertices"], made["solid_faces"])
    assert (tmp_path / "solid.3mf").read_bytes()[:2] == b"PK"


def test_meshes_and_height_maps_round_trip(tmp_path):
    vertices, faces = bumps(12)
    for suffix in ("obj", "ply", "off", "stl"):
        path = str(tmp_path / f"mesh.{suffix}")
        rilievo.write_mesh(path, vertices, faces)
        read_vertices, read_faces = rilievo.read_mesh(path)
        assert read_faces.dtype == np.int32 and read_vertices.dtype == np.float64
        if suffix != "stl":  # STL keeps no shared vertices
            assert np.array_equal(read_faces, faces) and np.allclose(read_vertices, vertices, atol=1e-6)
        else:
            assert len(read_faces) == len(faces)
    pixels = (np.arange(37 * 23, dtype=np.uint32) * 2851 % 65536).astype(np.uint16).reshape(23, 37)
    rilievo.write_height_map(str(tmp_path / "map.png"), pixels)
    back = rilievo.read_height_map(str(tmp_path / "map.png"))
    assert back.dtype == np.uint16 and np.array_equal(back, pixels)


def test_bad_input_raises_value_error(tmp_path):
    vertices, faces = bumps(8)
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\]"):
        rilievo.make_relief(vertices, faces, alpha=2.0)
    with pytest.raises(ValueError, match="does not exist"):
        rilievo.make_relief(vertices, faces + len(vertices))
    with pytest.raises(ValueError):
        rilievo.read_mesh(str(tmp_path / "missing.obj"))
    (tmp_path / "not.png").write_bytes(b"not a png at all")
    with pytest.raises(ValueError, match="not a PNG"):
        rilievo.read_height_map(str(tmp_path / "not.png"))
    with pytest.raises(ValueError, match="cannot open"):
        rilievo.read_height_map(str(tmp_path / "missing.png"))


def test_the_rilievo_command_runs_on_a_generated_mesh(tmp_path):
    command = shutil.which("rilievo")  # run_wheel_tests.sh puts the venv first on the PATH, as activating it does
    assert command and os.path.dirname(command) == os.path.dirname(sys.executable), command
    assert subprocess.run([command, "--help"], capture_output=True, text=True).returncode == 0
    vertices, faces = bumps(20)
    rilievo.write_mesh(str(tmp_path / "in.obj"), vertices, faces)
    run = subprocess.run([command, str(tmp_path / "in.obj"), str(tmp_path / "out.obj"), "--alpha", "0.5",
                          "--report", str(tmp_path / "report.json"), "--solid", str(tmp_path / "solid.stl"),
                          "--width-mm", "40", "--base-mm", "2", "--margin-mm", "2", "--resolution-mm", "0.5"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out_vertices, out_faces = rilievo.read_mesh(str(tmp_path / "out.obj"))
    assert out_vertices.shape == vertices.shape and np.array_equal(out_faces, faces)
    assert (tmp_path / "solid.stl").stat().st_size > 84 and (tmp_path / "report.json").stat().st_size > 0
    bad = subprocess.run([command, str(tmp_path / "missing.obj"), str(tmp_path / "x.obj")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and bad.stderr
    module = subprocess.run([sys.executable, "-m", "rilievo", "--help"], capture_output=True, text=True)
    assert module.returncode == 0 and "INPUT" in module.stdout + module.stderr


def test_what_the_wheel_installed_loads_nothing_from_outside_it():
    package = os.path.dirname(os.path.realpath(rilievo.__file__))
    folders = [package] + [os.path.join(SITE, name) for name in os.listdir(SITE) if name.startswith("rilievo.libs")]
    files, problems, text = elf_deps.describe(folders)
    print(text)
    assert any(os.path.basename(f).startswith("_rilievo") for f in files)
    assert any(f.endswith(os.path.join("bin", "rilievo")) for f in files)
    assert not problems, text


def test_rilievo_batch_without_its_extra_says_how_to_install_it(tmp_path):
    command = shutil.which("rilievo-batch")
    assert command and os.path.dirname(command) == os.path.dirname(sys.executable), command
    (tmp_path / "in").mkdir()
    rilievo.write_mesh(str(tmp_path / "in" / "m.obj"), *bumps(4))
    run = subprocess.run([command, str(tmp_path / "in"), str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2 and "pip install 'rilievo[batch]'" in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()
