"""Compares two decoded JSON values (or Parquet rows as dicts) with a tolerance on floats.

Used by scripts/run_ab.sh and scripts/screen_ab.sh (`TOL=x`): two floats are the same when
they differ by at most x·max(1, |old|) (both NaN count as the same); everything else
(strings, integers, booleans, keys, lengths) must be equal.
"""
import math


def compare(a, b, tol, path="", out=None):
    """Returns (the largest float difference within `tol`, the paths that differ beyond it)."""
    out = [] if out is None else out
    num = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool)
    if num(a) and num(b) and (isinstance(a, float) or isinstance(b, float)):
        if math.isnan(a) and math.isnan(b):
            return 0.0, out
        d = abs(a - b)
        if math.isnan(d) or d > tol * max(1.0, abs(b)):
            out.append(f"{path}: {a} vs {b}")
            return 0.0, out
        return d, out
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{path}: keys {sorted(a.keys() ^ b.keys())}")
            return 0.0, out
        return max([compare(a[k], b[k], tol, f"{path}.{k}", out)[0] for k in a] + [0.0]), out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} vs {len(b)} items")
            return 0.0, out
        pairs = enumerate(zip(a, b))
        return max([compare(x, y, tol, f"{path}[{i}]", out)[0] for i, (x, y) in pairs] + [0.0]), out
    if a != b:
        out.append(f"{path}: {a!r} vs {b!r}")
    return 0.0, out
