"""Independent check of uavreg's CDR: rosbags' own CDR codec, built from the
.msg definitions (ROS 2 Jazzy's standard ones and msg/msg/*.msg), must read
every payload uavreg wrote to the values it meant, and must itself write the
very same bytes for those values.

usage: cdr_check.py CASES.json MSG_DIR
CASES.json: [{"type": "pkg/msg/Type", "hex": "...", "value": {...}}, ...]
Exit 0 when every case matches; otherwise each mismatch is printed.
"""
import json
import math
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_typestore, get_types_from_msg


def typestore(msg_dir):
    ts = get_typestore(Stores.ROS2_JAZZY)
    add = {}
    for f in sorted(Path(msg_dir).glob("*.msg")):
        add.update(get_types_from_msg(f.read_text(), f"uavreg_msgs/msg/{f.stem}"))
    ts.register(add)
    return ts


def same(a, b):
    """Equal, with JSON's null standing for NaN (JSON has no NaN)."""
    if b is None and isinstance(a, float):
        return math.isnan(a)
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return False
        if math.isnan(a) and math.isnan(b):
            return True
        return float(a) == float(b)
    return a == b


def compare(obj, want, path, errors):
    for key, w in want.items():
        got = getattr(obj, key)
        if isinstance(w, dict):
            compare(got, w, f"{path}.{key}", errors)
        elif isinstance(w, list):
            got = list(got)
            if len(got) != len(w) or not all(same(g, x) for g, x in zip(got, w)):
                errors.append(f"{path}.{key}: {got!r} != {w!r}")
        else:
            if isinstance(got, bool) or isinstance(w, bool):
                ok = bool(got) == bool(w)
            else:
                ok = same(got.item() if hasattr(got, "item") else got, w)
            if not ok:
                errors.append(f"{path}.{key}: {got!r} != {w!r}")


def build(ts, typename, value):
    """A rosbags message object of `typename` holding `value`."""
    import numpy as np

    cls = ts.types[typename]
    fields = ts.fielddefs[typename][1]
    kwargs = {}
    for name, (kind, sub) in fields:
        v = value[name]
        if kind == 2:  # a nested message: sub is its type name
            kwargs[name] = build(ts, sub, v)
        elif kind == 4:  # a sequence: sub = ((kind, (base, bound)), max)
            base = sub[0][1][0]
            if base in ("float32", "float64", "uint8", "int32", "uint32"):
                kwargs[name] = np.array(v, dtype=getattr(np, base))
            else:
                kwargs[name] = list(v)
        else:
            base = sub[0]
            if v is None:
                v = float("nan")
            if base == "float32":
                v = np.float32(v)
            kwargs[name] = v
    return cls(**kwargs)


def main():
    cases = json.loads(Path(sys.argv[1]).read_text())
    ts = typestore(sys.argv[2])
    failures = []
    for i, case in enumerate(cases):
        t = case["type"]
        raw = bytes.fromhex(case["hex"])
        errors = []
        try:
            obj = ts.deserialize_cdr(raw, t)
            compare(obj, case["value"], t, errors)
            again = bytes(ts.serialize_cdr(build(ts, t, case["value"]), t))
            # rosbags pads the body to 4 bytes at the end, as rmw does
            if again.rstrip(b"\0") != raw.rstrip(b"\0") or len(again) < len(raw):
                errors.append(f"{t}: rosbags writes {again.hex()} but uavreg wrote {raw.hex()}")
        except Exception as e:  # a payload rosbags cannot read at all
            errors.append(f"{t}: {type(e).__name__}: {e}")
        if errors:
            failures.append(f"case {i}: " + "; ".join(errors))
    for f in failures:
        print(f)
    print(f"{len(cases) - len(failures)}/{len(cases)} CDR cases match")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
