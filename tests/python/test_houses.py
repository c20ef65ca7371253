"""Houses and frames from Python: generate gives the house the command line writes, its MJCF
loads in the official mujoco bindings, and render gives the command line's frames unencoded."""

import json
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from PIL import Image

import promptnav
from conftest import cli


def test_generate_is_the_cli_house_and_its_mjcf(binary, work):
    out = work / "gen"
    code, _, err = cli(binary, "generate", "--count", "2", "--seed", "42", "--rooms", "2..3",
                       "--split", "val", "--out", out, "--no-maps", "--quiet")
    assert code == 0, err
    for index in (0, 1):
        house, mjcf = promptnav.generate(42, rooms=(2, 3), split="val", index=index)
        hid = f"house-{index:05d}"
        assert house == json.loads((out / f"{hid}.json").read_text())
        assert mjcf == (out / f"{hid}.xml").read_text()
        assert 2 <= len(house["rooms"]) <= 3
    again, mjcf2 = promptnav.generate(42, rooms=(2, 3), split="val")
    assert mjcf2 == promptnav.generate(42, rooms=(2, 3), split="val")[1]
    assert promptnav.generate(43)[1] != mjcf2


def test_the_mjcf_loads_in_the_official_mujoco_bindings():
    house, mjcf = promptnav.generate(7, rooms=(1, 3))
    model = mujoco.MjModel.from_xml_string(mjcf)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert model.ngeom > 20
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)}
    assert any(n and "robot" in n for n in names), names
    assert model.ncam >= 1
    # every object of the house is in the model
    geoms = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
             for g in range(model.ngeom)}
    for obj in house["objects"]:
        assert any(obj["id"] in g for g in geoms), obj["id"]
    pretty = promptnav.emit(house, quality="pretty")
    assert pretty != mjcf and mujoco.MjModel.from_xml_string(pretty).ngeom == model.ngeom


@pytest.mark.parametrize("kind", ["rgb", "depth", "seg"])
def test_render_gives_the_cli_frame(binary, work, kind):
    house, _ = promptnav.generate(5, rooms=(2, 2))
    path = work / f"render-house-{kind}.json"
    path.write_text(json.dumps(house))
    start = house["start_pose"]
    pose = [start["x"], start["y"], start["yaw_deg"] + 60.0, 30.0]
    png = work / f"frame-{kind}.png"
    code, _, err = cli(binary, "render", "--house", path, "--pose", ",".join(map(str, pose)),
                       "--size", "96x64", "--kind", kind, "--out", png)
    assert code == 0, err
    cli_img = np.asarray(Image.open(png))
    got = promptnav.render(house, pose=pose, size=(96, 64), kind=kind)
    if kind == "rgb":
        assert got.shape == (64, 96, 3) and got.dtype == np.uint8
        np.testing.assert_array_equal(got, cli_img)
        assert got.std() > 5  # not a blank frame
    elif kind == "depth":
        assert got.shape == (64, 96) and got.dtype == np.float32
        mm = np.minimum(np.round(np.maximum(got, 0) * 1000), 65535).astype(np.uint16)
        np.testing.assert_array_equal(mm, cli_img)
        assert 0.05 < got.min() < got.max() <= 60.0  # the far plane
    else:
        labels, legend = got
        assert labels.shape == (64, 96) and labels.dtype == np.int32
        colours = np.array([e["rgb"] for e in legend], np.uint8)
        painted = np.where(labels[..., None] >= 0, colours[np.maximum(labels, 0)], 0)
        np.testing.assert_array_equal(painted.astype(np.uint8), cli_img)
        cli_legend = json.loads(png.with_suffix(".json").read_text())
        assert sorted(legend, key=lambda e: e["id"]) == cli_legend
        assert sum(e["pixels"] for e in legend) == int((labels >= 0).sum())


def test_importing_the_package_makes_llvmpipe_rasterise_on_the_rendering_thread_unless_set():
    probe = "import os, promptnav; print(os.environ['LP_NUM_THREADS'])"
    for given, expected in ((None, "0"), ("2", "2")):
        env = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"}
        if given is not None:
            env["LP_NUM_THREADS"] = given
        out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                             text=True, check=True)
        assert out.stdout.strip() == expected, (given, out.stderr)
