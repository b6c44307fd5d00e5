"""Regenerate ``designed.json`` and ``designed.png``, the mechanism the default design search finds.

Run ``python models/thorax/make_designed.py [DIR]``. It runs ``mjflap design --budget 200`` with
every default (paper air, beta 0, seed 1) into DIR (default ``build/designed``; an existing search
there is resumed, so nothing is flown twice), then writes the search's ``best.params`` to
``designed.json`` and its ``design.png`` to ``designed.png`` beside this script, each through a
temporary name. Never edit those two files by hand.
"""
import json
import os
import shutil
import sys
import tempfile

from mjflap.paper.design import design

HERE = os.path.dirname(os.path.abspath(__file__))


def _replace(path, write):
    fd, tmp = tempfile.mkstemp(dir=HERE, prefix=".tmp-")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def main(out="build/designed"):
    os.makedirs(out, exist_ok=True)
    result = design(budget=200, directory=out, resume=True)
    result.save(out)
    if result.best is None:
        raise SystemExit("the default search found no verifiable design; designed.json left as it was")

    def params(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(result.best["params"], fh, indent=2)
            fh.write("\n")
    _replace(os.path.join(HERE, "designed.json"), params)
    _replace(os.path.join(HERE, "designed.png"), lambda tmp: shutil.copyfile(os.path.join(out, "design.png"), tmp))
    m = result.best["metrics"]
    print(f"designed.json: {result.best['id']}, F_v/D {m['Fv_over_D']:.4f}, F_v {m['Fv']:.4f} N")


if __name__ == "__main__":
    main(*sys.argv[1:2])
