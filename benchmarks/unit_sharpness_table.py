"""Writes the table of the unit spiral pair's peak curvature rate that flypath ships.

    python benchmarks/unit_sharpness_table.py

``flypath.geometry.corners`` reads ``F(gamma)``, the largest ``|dkappa/ds|`` of the unit spiral
pair of a ``gamma`` corner, from ``src/flypath/data/unit_sharpness.npy`` (corners up to 3 rad)
instead of measuring it for every new corner angle (~0.2 ms an angle: a city route's first query
has thousands). This measures the table again (~2.5 s) and writes it; tests/property/
test_sharpness_props.py checks rows of the shipped one against a new measurement.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from flypath.geometry.corners import TABLE_FILE, TABLE_STEP, TABLE_TOP, unit_sharpness_table


def main() -> None:
    out = Path(__file__).resolve().parents[1] / "src" / "flypath" / "data" / TABLE_FILE
    t = time.perf_counter()
    table = unit_sharpness_table()
    np.save(out, table)
    print(f"{out}: {table.shape[0]} rows, 0 to {TABLE_TOP} rad every {TABLE_STEP:.3g} rad, "
          f"measured in {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
