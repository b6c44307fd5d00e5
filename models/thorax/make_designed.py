"""Regenerate ``designed.json`` and ``designed.png``, the mechanism the default design search finds.

Run ``python models/thorax/make_designed.py [DIR]``. It runs ``mjflap design --budget 200`` with
every default (paper air, beta 0, seed 1) into DIR (default ``build/designed``; an existing search
there is resumed, so nothing is flown twice), then writes the search's ``best.params`` to
``designed.json`` and its ``design.png`` to ``designed.png`` beside this script, each through a
temporary name. Never edit those two files by hand.
"""
import json
import os
import sys

from mjflap.output.atomic import write_text
from mjflap.paper.design import DesignConfig, design

HERE = os.path.dirname(os.path.abspath(__file__))


def main(out="build/designed"):
    os.makedirs(out, exist_ok=True)
    result = design(DesignConfig(budget=200), out=out, resume=True)
    result.save(out)
    if result.best is None:
        raise SystemExit("the default search found no verifiable design; designed.json left as it was")
    write_text(os.path.join(HERE, "designed.json"), json.dumps(result.best["params"], indent=2) + "\n")
    with open(os.path.join(out, "design.png"), "rb") as fh:
        write_text(os.path.join(HERE, "designed.png"), fh.read())
    m = result.best["metrics"]
    print(f"designed.json: {result.best['id']}, F_v/D {m['Fv_over_D']:.4f}, F_v {m['Fv']:.4f} N")


if __name__ == "__main__":
    main(*sys.argv[1:2])
