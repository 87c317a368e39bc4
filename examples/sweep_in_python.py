"""Sweep from Python: ``naodyn.sweep`` runs the walks of a sweep spec in this process and returns their rows.

    python examples/sweep_in_python.py                  # K_p x 0.5, 1, 2 on Table 6.1's walk, 1 step
    python examples/sweep_in_python.py --spec SPEC.toml

The spec is a dict here (the tables of a SPEC.toml; ``--spec`` reads a file instead); each row is a dict of the
columns ``naodyn sweep`` writes to ``sweep.csv``. Prints one line per walk: the varied values and the metrics.
"""

from __future__ import annotations

import argparse

import naodyn

#: The spec of the example: the thesis PID's K_p scaled by 0.5, 1 and 2 on the first step of Table 6.1's walk.
SPEC = {
    "walk": {"gait": "table6.1", "model": "thesis-legs", "controller": "pid", "steps": 1},
    "samples": {"method": "grid"},
    "vary": {"gains.kp": [0.5, 1.0, 2.0]},
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", help="a SPEC.toml (default: the spec above)")
    args = parser.parse_args(argv)
    rows = naodyn.sweep(SPEC if args.spec is None else args.spec)
    for row in rows:
        print(", ".join(f"{key} = {value!r}" for key, value in row.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
