"""The docs' gallery and claim table from a quick replay (`make figures`).

Runs `mjflap replay --quick` into build/figures-replay (or reads the finished replay folder given as the
first argument), then stores in docs/assets/replay/ its summary.json (the docs build renders the claim
table from it) and each figure, scaled to at most 900 pixels wide so that each stays well under 200 KB.

    python scripts/replay_figures.py [FINISHED_REPLAY_DIR]
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEST = os.path.join(ROOT, "docs", "assets", "replay")
WIDTH = 900


def main(argv: list[str]) -> int:
    if len(argv) > 1:
        src = argv[1]
    else:
        src = os.path.join(ROOT, "build", "figures-replay")
        shutil.rmtree(src, ignore_errors=True)
        subprocess.run([sys.executable, "-m", "mjflap", "replay", "--quick", "--out", src], check=True)
    os.makedirs(DEST, exist_ok=True)
    shutil.copyfile(os.path.join(src, "summary.json"), os.path.join(DEST, "summary.json"))
    for name in sorted(os.listdir(src)):
        if not name.endswith(".png"):
            continue
        img = Image.open(os.path.join(src, name)).convert("RGB")
        if img.width > WIDTH:
            img = img.resize((WIDTH, round(img.height * WIDTH / img.width)), Image.LANCZOS)
        path = os.path.join(DEST, name)
        img.quantize(colors=128).save(path, optimize=True)
        print(f"{path}: {os.path.getsize(path) / 1024:.0f} KB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
