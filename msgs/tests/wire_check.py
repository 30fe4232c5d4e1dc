#!/usr/bin/env python3
"""Check lfd_msgs' Rust CDR encodings against rosbags' ROS 2 Jazzy serializer.

Usage: wire_check.py CASES_JSON MSGS_DIR [OUT_JSON]

CASES_JSON is written by ``tests/wire_format.rs``: a list of
``{"type": "pkg/kind/Name", "value": <the Rust value as JSON>, "cdr": "<hex>"}``.
For every case this script

* builds the typestore ``get_typestore(Stores.ROS2_JAZZY)`` plus the types parsed from
  MSGS_DIR's ``msg/``, ``srv/`` and ``action/`` files (our package) and from
  ``tests/jazzy_defs/`` (standard Jazzy types the store lacks: control_msgs, std_srvs);
* checks that the JSON object's keys are the ROS fields, in ROS order (serde's order is the
  CDR order);
* constructs the value as rosbags dataclasses, serializes it with ``serialize_cdr`` and
  compares the bytes with the Rust bytes;
* checks that every type of our package and of the standard list below has >= 2 cases.

With OUT_JSON it also writes rosbags' little- and big-endian bytes of every case, for the
Rust test to decode (round trip). Exits 0 if everything matched, 1 on a mismatch, 2 if
rosbags is missing or the input is unusable.
"""

from __future__ import annotations

import json
import keyword
import re
import sys
from pathlib import Path

try:
    import numpy as np
    from rosbags.interfaces import Nodetype
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
except ImportError as exc:  # pragma: no cover - environment problem
    print(f'wire_check: cannot import rosbags ({exc}); run `pip install rosbags`', file=sys.stderr)
    sys.exit(2)

# Standard types the Rust crate mirrors and that come from the rosbags Jazzy store.
STORE_TYPES = [
    'builtin_interfaces/msg/Time',
    'builtin_interfaces/msg/Duration',
    'std_msgs/msg/Header',
    'std_msgs/msg/ColorRGBA',
    'std_msgs/msg/Empty',
    'geometry_msgs/msg/Point',
    'geometry_msgs/msg/Point32',
    'geometry_msgs/msg/Vector3',
    'geometry_msgs/msg/Quaternion',
    'geometry_msgs/msg/Pose',
    'geometry_msgs/msg/PoseArray',
    'geometry_msgs/msg/PoseStamped',
    'geometry_msgs/msg/Transform',
    'geometry_msgs/msg/TransformStamped',
    'geometry_msgs/msg/Twist',
    'sensor_msgs/msg/PointField',
    'sensor_msgs/msg/PointCloud2',
    'sensor_msgs/msg/JointState',
    'sensor_msgs/msg/CompressedImage',
    'trajectory_msgs/msg/JointTrajectory',
    'trajectory_msgs/msg/JointTrajectoryPoint',
    'trajectory_msgs/msg/MultiDOFJointTrajectory',
    'trajectory_msgs/msg/MultiDOFJointTrajectoryPoint',
    'tf2_msgs/msg/TFMessage',
    'visualization_msgs/msg/Marker',
    'visualization_msgs/msg/MarkerArray',
    'visualization_msgs/msg/UVCoordinate',
    'visualization_msgs/msg/MeshFile',
    'unique_identifier_msgs/msg/UUID',
]
MIN_CASES_PER_TYPE = 2

SECTIONS = {
    'msg': [''],
    'srv': ['_Request', '_Response'],
    'action': ['_Goal', '_Result', '_Feedback'],
}

DTYPES = {
    'bool': np.bool_,
    'byte': np.uint8,
    'char': np.uint8,
    'int8': np.int8,
    'uint8': np.uint8,
    'int16': np.int16,
    'uint16': np.uint16,
    'int32': np.int32,
    'uint32': np.uint32,
    'int64': np.int64,
    'uint64': np.uint64,
    'float32': np.float32,
    'float64': np.float64,
}
EMPTY_FIELDS = [('structure_needs_at_least_one_member', (Nodetype.BASE, ('uint8', 0)))]


class Mismatch(Exception):
    """A value that does not fit the ROS definition."""


# Field-order differences found while building the current value (reported, then the value is
# still built by field name, so that the byte comparison shows the effect too).
order_problems: list[str] = []


def parse_interfaces(root: Path, package: str) -> dict:
    """Parse the msg/srv/action files of one package under root into a typesdict.

    Every section is parsed under a ``pkg/msg/...`` name so that unqualified field types
    resolve to ``pkg/msg/Type`` as in rosidl, then renamed to rosbags' naming
    (``pkg/srv/Name_Request``, ``pkg/action/Name_Goal``, ...).
    """
    types: dict = {}
    for kind, suffixes in SECTIONS.items():
        for path in sorted((root / kind).glob(f'*.{kind}')):
            text = path.read_text(encoding='utf-8')
            parts = re.split(r'^---[ \t]*$', text, flags=re.MULTILINE)
            if len(parts) != len(suffixes):
                raise SystemExit(f'wire_check: {path}: {len(parts)} sections, expected {len(suffixes)}')
            for part, suffix in zip(parts, suffixes):
                name = f'{path.stem}{suffix}'
                parsed = get_types_from_msg(part, f'{package}/msg/{name}')
                types[f'{package}/{kind}/{name}'] = parsed[f'{package}/msg/{name}']
    return types


def fields_of(store, typename: str) -> list:
    """The (name, desc) fields of a type, with rosidl's placeholder for empty structs."""
    return list(store.fielddefs[typename][1]) or EMPTY_FIELDS


def build(store, typename: str, value):
    """Construct the rosbags dataclass of typename from its JSON value."""
    if not isinstance(value, dict):
        raise Mismatch(f'{typename}: expected a JSON object, got {value!r}')
    fields = fields_of(store, typename)
    names = [name for name, _ in fields]
    if sorted(value) != sorted(names):
        raise Mismatch(f'{typename}: Rust fields {list(value)} != ROS fields {names}')
    if list(value) != names:
        order_problems.append(f'{typename}: Rust field order {list(value)} != ROS order {names}')
    kwargs = {}
    for name, desc in fields:
        pyname = f'{name}_' if keyword.iskeyword(name) else name
        kwargs[pyname] = build_field(store, f'{typename}.{name}', desc, value[name])
    return store.types[typename](**kwargs)


def build_scalar(where: str, base: str, value):
    if base == 'string':
        ok = isinstance(value, str)
    elif base == 'bool':
        ok = isinstance(value, bool)
    elif base.startswith('float'):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    else:
        ok = isinstance(value, int) and not isinstance(value, bool)
    if not ok:
        raise Mismatch(f'{where}: {value!r} is not a {base}')
    return float(value) if base.startswith('float') else value


def build_field(store, where: str, desc, value):
    node, arg = desc
    if node == Nodetype.BASE:
        return build_scalar(where, arg[0], value)
    if node == Nodetype.NAME:
        return build(store, arg, value)
    if node in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        sub, count = arg
        if not isinstance(value, list):
            raise Mismatch(f'{where}: expected a JSON array, got {value!r}')
        if node == Nodetype.ARRAY and len(value) != count:
            raise Mismatch(f'{where}: fixed array of {count}, got {len(value)}')
        if sub[0] == Nodetype.BASE and sub[1][0] != 'string':
            items = [build_scalar(where, sub[1][0], x) for x in value]
            return np.array(items, dtype=DTYPES[sub[1][0]])
        return [build_field(store, f'{where}[{i}]', sub, x) for i, x in enumerate(value)]
    raise Mismatch(f'{where}: unsupported node type {node}')


def first_difference(a: bytes, b: bytes) -> int:
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return i
    return min(len(a), len(b))


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    cases_path, msgs_dir = Path(argv[1]), Path(argv[2])
    out_path = Path(argv[3]) if len(argv) == 4 else None

    store = get_typestore(Stores.ROS2_JAZZY)
    package_xml = (msgs_dir / 'package.xml').read_text(encoding='utf-8')
    match = re.search(r'<name>\s*([a-z0-9_]+)\s*</name>', package_xml)
    if not match:
        print(f'wire_check: no <name> in {msgs_dir / "package.xml"}', file=sys.stderr)
        return 2
    package = match.group(1)
    ours = parse_interfaces(msgs_dir, package)

    vendored: dict = {}
    defs_root = msgs_dir / 'tests' / 'jazzy_defs'
    for pkg_dir in sorted(p for p in defs_root.iterdir() if p.is_dir()):
        for name, typedef in parse_interfaces(pkg_dir, pkg_dir.name).items():
            if name in store.fielddefs:
                print(f'wire_check: note: the Jazzy store has {name}; using its definition')
            else:
                vendored[name] = typedef
    store.register({**ours, **vendored})

    required = sorted(ours) + sorted(vendored) + STORE_TYPES
    missing_defs = [t for t in required if t not in store.fielddefs]
    if missing_defs:
        print(f'wire_check: types not in the store: {missing_defs}', file=sys.stderr)
        return 2

    cases = json.loads(cases_path.read_text(encoding='utf-8'))
    failures = 0
    counts: dict[str, int] = {}
    out = []
    for index, case in enumerate(cases):
        typename = case['type']
        counts[typename] = counts.get(typename, 0) + 1
        ours_bytes = bytes.fromhex(case['cdr'])
        order_problems.clear()
        try:
            if typename not in store.fielddefs:
                raise Mismatch(f'{typename}: unknown type')
            obj = build(store, typename, case['value'])
            le = bytes(store.serialize_cdr(obj, typename))
            be = bytes(store.serialize_cdr(obj, typename, little_endian=False))
        except Mismatch as exc:
            failures += 1
            print(f'MISMATCH case {index} ({typename}): {exc}')
            continue
        except Exception as exc:  # noqa: BLE001 - report and go on
            failures += 1
            print(f'ERROR case {index} ({typename}): rosbags could not serialize: {exc!r}')
            continue
        if order_problems:
            failures += 1
            for problem in dict.fromkeys(order_problems):
                print(f'MISMATCH case {index} ({typename}): {problem}')
        if le != ours_bytes:
            failures += 1
            offset = first_difference(le, ours_bytes)
            print(f'MISMATCH case {index} ({typename}): bytes differ at offset {offset} '
                  f'(rosbags {len(le)} bytes, Rust {len(ours_bytes)} bytes)')
            lo = max(0, offset - 8)
            print(f'  at {lo}..:  rosbags {le[lo:offset + 16].hex(" ")}')
            print(f'  at {lo}..:  rust    {ours_bytes[lo:offset + 16].hex(" ")}')
            print(f'  rosbags: {le.hex()}')
            print(f'  rust:    {ours_bytes.hex()}')
            continue
        if order_problems:
            continue
        out.append({'index': index, 'le': le.hex(), 'be': be.hex()})

    uncovered = [t for t in required if counts.get(t, 0) < MIN_CASES_PER_TYPE]
    for typename in uncovered:
        failures += 1
        print(f'MISSING: {typename} has {counts.get(typename, 0)} cases, '
              f'need >= {MIN_CASES_PER_TYPE}')

    if out_path is not None:
        out_path.write_text(json.dumps(out), encoding='utf-8')

    if failures:
        print(f'wire_check: FAILED: {failures} problem(s) in {len(cases)} values '
              f'of {len(counts)} types')
        return 1
    print(f'wire_check: {len(cases)} values of {len(counts)} types match rosbags '
          f'{Stores.ROS2_JAZZY.name} byte for byte ({len(ours)} lfd_msgs types, '
          f'{len(vendored)} vendored Jazzy types, {len(STORE_TYPES)} store types)')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
