"""Renders each model's scene (models/*/scene.xml) offscreen to docs/assets/models/NAME.png (`make pictures`).

Each scene is loaded the way mjflap flies it (the rigs add the wing's membrane from the planform table at
load time, so the file alone would show a bare frame) and drawn in a pose partway through a stroke, with
the wing rotated, from the scene's own default camera. Needs an OpenGL context without a display:
`MUJOCO_GL=egl` (the Makefile sets it; `osmesa` also works where EGL is absent).

    python scripts/render_models.py [OUT_DIR]
"""
from __future__ import annotations

import math
import os
import sys

import mujoco
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WIDTH, HEIGHT = 640, 480


def _flapper() -> mujoco.MjModel:
    from mjflap.geometry.wing import DEFAULT_PLANFORM, load_planform
    from mjflap.lab.rig import FlapperRig
    return FlapperRig(0.0, planform=load_planform(DEFAULT_PLANFORM)).model


def _thorax() -> mujoco.MjModel:
    from mjflap.thorax.params import ThoraxParams
    from mjflap.thorax.rig import ThoraxRig
    return ThoraxRig(ThoraxParams()).model


# (model builder, joint angles in deg, camera azimuth, elevation, distance in m, look-at point in m)
SCENES = {
    "flapper": (_flapper, {"flap": -30.0, "rotation": 20.0}, 160.0, -30.0, 0.7, (0.05, 0.1, 0.55)),
    "thorax": (_thorax, {"flap": -30.0, "rotation": 20.0}, 160.0, -30.0, 0.5, (0.04, 0.07, 0.28)),
}


def render(name: str, out_dir: str) -> str:
    build, pose, azimuth, elevation, distance, lookat = SCENES[name]
    model = build()
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    for joint, deg in pose.items():
        data.qpos[model.joint(joint).qposadr[0]] = math.radians(deg)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    camera.azimuth, camera.elevation, camera.distance = azimuth, elevation, distance
    camera.lookat[:] = lookat
    with mujoco.Renderer(model, HEIGHT, WIDTH) as renderer:
        renderer.update_scene(data, camera)
        pixels = renderer.render()
    path = os.path.join(out_dir, f"{name}.png")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.imsave(path, np.ascontiguousarray(pixels))
    return path


def main(argv: list[str]) -> int:
    out_dir = argv[1] if len(argv) > 1 else os.path.join(ROOT, "docs", "assets", "models")
    os.makedirs(out_dir, exist_ok=True)
    for name in SCENES:
        path = render(name, out_dir)
        print(f"{path}: {os.path.getsize(path) / 1024:.0f} KB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
