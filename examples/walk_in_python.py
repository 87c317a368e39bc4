"""Walk from Python: ``naodyn.walk`` runs the walk of ``naodyn walk`` in memory and returns its Result.

    python examples/walk_in_python.py                       # Table 6.1, thesis-legs, the thesis PID, 1 kHz
    python examples/walk_in_python.py --steps 1 --save walk.npz

Prints the number of samples and the duration, the largest joint tracking error (mrad) and the largest |τ| over the
NAO motor limit of any joint; ``--save`` writes the result as ``naodyn walk``'s ``result.npz`` (``naodyn view``,
``naodyn export --result`` and ``naodyn verify`` read it).
"""

from __future__ import annotations

import argparse

import numpy as np

import naodyn


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gait", default="table6.1", help="table6.1, table7.1 or FILE.toml (default table6.1)")
    parser.add_argument("--model", default="thesis-legs", help="thesis-legs, nao-h25-legs or nao-h25")
    parser.add_argument("--steps", type=int, help="number of steps (default: the gait's own)")
    parser.add_argument("--save", help="write the result to this .npz file")
    args = parser.parse_args(argv)
    result = naodyn.walk(gait=args.gait, model=args.model, steps=args.steps)
    limits = {side: naodyn.load(result.model, side).model.upperEffortLimit for side in ("right", "left")}
    limit = np.where((result.support == "right")[:, None], limits["right"], limits["left"])
    print(f"{len(result)} samples, {result.t[-1] - result.t[0]:.3f} s, {result.model}, {result.controller}")
    print(f"max |tracking error| {1e3 * np.abs(result.error).max():.6f} mrad")
    print(f"peak |tau| / limit {(np.abs(result.tau) / limit).max():.6f}")
    if args.save:
        print(f"wrote {result.save(args.save)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
