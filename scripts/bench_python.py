"""Peer benchmark: Python mujoco.Renderer rendering the same MJCF from the same camera.

Usage: python bench_python.py MODEL.xml WIDTH HEIGHT FRAMES
Prints one JSON object: {"fps": ..., "mujoco": version}. Run by `promptnav bench` inside a venv
that has mujoco==3.17.0 (scripts/bench_python.sh makes it).
"""
import json
import sys
import time

import mujoco


def main():
    path, width, height, frames = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    model = mujoco.MjModel.from_xml_path(path)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = [1, 1, 0, 0, 0, 0]  # as promptnav's robot view: hide robot and collision geoms
    with mujoco.Renderer(model, height, width) as r:
        for _ in range(5):
            r.update_scene(data, camera="robot_camera", scene_option=opt)
            r.render()
        t = time.perf_counter()
        for _ in range(frames):
            r.update_scene(data, camera="robot_camera", scene_option=opt)
            r.render()
        dt = time.perf_counter() - t
    print(json.dumps({"fps": frames / dt, "mujoco": mujoco.__version__}))


if __name__ == "__main__":
    main()
