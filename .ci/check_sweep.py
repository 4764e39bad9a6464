"""Reads a sweep's table with independent readers (pyarrow for Parquet, the csv module for CSV)
and checks it: usage `check_sweep.py <out dir> <points>`.

- results.parquet and results.csv hold the same rows and columns;
- every point appears, in order, with no error or panic row;
- the column types are the documented ones (docs/sweeps.md);
- every simulated grasp held, was measured stable, and its measured smallest eigenvalue of K̃
  is within 1% of the full model's;
- summary.md and the SVG figures exist.
"""
import csv
import math
import pathlib
import sys

import pyarrow.parquet as pq
import pyarrow as pa

out, points = pathlib.Path(sys.argv[1]), int(sys.argv[2])
table = pq.read_table(out / "results.parquet")
rows = table.to_pylist()
with open(out / "results.csv", newline="") as f:
    csv_rows = list(csv.DictReader(f))

names = table.schema.names
assert names[:2] == ["point", "seed"], names
assert names[-2:] == ["steps", "wall_s"], names
assert table.schema.field("point").type == pa.uint64()
assert table.schema.field("status").type == pa.string()
for col in ("lambda_min_measured", "lambda_min_model", "servo_spectral_radius", "wall_s"):
    assert table.schema.field(col).type == pa.float64(), col
for col in ("force_closure", "held", "measured_stable", "predicted_stable"):
    assert table.schema.field(col).type == pa.bool_(), col
assert list(csv_rows[0].keys()) == names, (list(csv_rows[0].keys()), names)
assert len(rows) == len(csv_rows) == points, (len(rows), len(csv_rows), points)
assert [r["point"] for r in rows] == list(range(points)), [r["point"] for r in rows]


def same(a, b):
    """A Parquet value and its CSV text."""
    if a is None:
        return b == ""
    if isinstance(a, bool):
        return b == ("true" if a else "false")
    if isinstance(a, float):
        return math.isclose(a, float(b), rel_tol=1e-12, abs_tol=0.0)
    return str(a) == b


for r, c in zip(rows, csv_rows):
    for k in names:
        assert same(r[k], c[k]), (r["point"], k, r[k], c[k])
    assert r["status"] in ("pass", "fail"), (r["point"], r["status"], r["reason"])
    assert r["held"] is True and r["measured_stable"] is True, r
    err = abs(r["lambda_min_measured"] - r["lambda_min_model"]) / r["lambda_min_model"]
    assert err < 0.01, (r["point"], err)
summary = (out / "summary.md").read_text()
assert f"{points} rows" in summary, summary[:200]
for fig in ("outcome_0.svg", "outcome_1.svg", "predicted_vs_measured.svg", "confusion.svg", "map.svg"):
    text = (out / "figures" / fig).read_text()
    assert text.startswith("<svg") and text.rstrip().endswith("</svg>"), fig
print(f"sweep table {out}: {points} points, {len(names)} columns, Parquet and CSV agree")
