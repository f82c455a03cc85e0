"""Anchors file (cfclient's format): round trip and one clear message per bad input."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uwbloc.anchors import AnchorFileError, AnchorSet, check_geometry, load_anchors, parse_anchors, save_anchors

GOOD = """\
1: {x: 0.0, y: 0.0, z: 0.2}
2: {x: 6.0, y: 0.0, z: 2.8}
3: {x: 6.0, y: 6.0, z: 0.2}
4:
  x: 0
  y: 6
  z: 2.8
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "anchors.yaml"
    p.write_text(text)
    return p


def test_load_good_file(tmp_path: Path) -> None:
    a = load_anchors(write(tmp_path, GOOD))
    assert a.ids == (1, 2, 3, 4)
    np.testing.assert_allclose(a.position(4), [0.0, 6.0, 2.8])
    assert a.index(3) == 2
    assert 5 not in a and 2 in a


def test_anchors_are_numbered_as_the_crazyflie_does(tmp_path: Path) -> None:
    """Id 0 is an ordinary anchor (the Crazyflie numbers them from 0), and so is 255."""
    text = "".join(f"{i}: {{x: {float(i)}, y: {float(i % 2)}, z: {0.3 + 2.4 * (i // 3)}}}\n" for i in range(6))
    a = load_anchors(write(tmp_path, text))
    assert a.ids == (0, 1, 2, 3, 4, 5) and a.index(0) == 0
    check_geometry(a, solve_z=True)
    b = parse_anchors({0: {"x": 0, "y": 0, "z": 0}, 255: {"x": 4, "y": 0, "z": 0}, 7: {"x": 0, "y": 4, "z": 0},
                       128: {"x": 0, "y": 0, "z": 3}})
    assert b.ids == (0, 7, 128, 255)
    p = tmp_path / "b.yaml"
    save_anchors(p, b)
    assert load_anchors(p) == b


def test_save_load_round_trip(tmp_path: Path) -> None:
    a = AnchorSet.from_mapping({7: (0.1, 0.2, 0.3), 2: (1e-3, -4.5, 2.0), 16: (6.0, 6.0, 2.9),
                                1: (1.0 / 3.0, 2.0, 0.0)})
    p = tmp_path / "out.yaml"
    save_anchors(p, a)
    b = load_anchors(p)
    assert b == a  # exact: floats are written with repr


def test_positions_are_read_only() -> None:
    a = AnchorSet.from_mapping({1: (0, 0, 0), 2: (1, 0, 0), 3: (0, 1, 0), 4: (0, 0, 1)})
    with pytest.raises(ValueError):
        a.positions[0, 0] = 5.0
    with pytest.raises(KeyError, match="anchor 9 is not in the anchor set"):
        a.index(9)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: {x: 0, y: 0, z: 0}\n2: {x: 1, y: 0, z: 0}\n", r"anchor id 'a' is not an integer"),
        ("1.5: {x: 0, y: 0, z: 0}\n", r"anchor id 1.5 is not an integer"),
        ("true: {x: 0, y: 0, z: 0}\n", r"anchor id True is not an integer"),
        ("-1: {x: 0, y: 0, z: 0}\n", r"anchor id -1 is outside 0-255"),
        ("256: {x: 0, y: 0, z: 0}\n", r"anchor id 256 is outside 0-255"),
        ("".join(f"{i}: {{x: {i}, y: 0, z: 0}}\n" for i in range(17)), r"17 anchors, a tag ranges at most 16"),
        ("1: {x: 0, y: 0}\n", r"anchor 1: missing coordinate z"),
        ("1: {x: 0, y: 0, z: 0, w: 1}\n", r"anchor 1: unexpected key w \(only x, y, z and range_bias\)"),
        ("1: {x: 0, y: north, z: 0}\n", r"anchor 1\.y: 'north' is not a number"),
        ("1: {x: 0, y: .nan, z: 0}\n", r"anchor 1\.y: nan is not finite"),
        ("1: {x: .inf, y: 0, z: 0}\n", r"anchor 1\.x: inf is not finite"),
        ("1: {x: 0, y: 0, z: 0}\n1: {x: 1, y: 0, z: 0}\n", r"line 2: duplicate key 1 \(first at line 1\)"),
        ("1: [0, 0, 0]\n", r"anchor 1: expected \{x, y, z\}, got list"),
        ("- 1\n- 2\n", r"expected a mapping of anchor id to \{x, y, z\}, got list"),
        ("", r"expected a mapping of anchor id to \{x, y, z\}, got empty"),
        ("1: {x: 0, y: 0, z: 0}\n2: {x: 1, y: 0, z: 0}\n3: {x: 0, y: 1, z: 0}\n", r"3 anchors, at least 4 are needed"),
        ("1: {x: 0, y: 0, z: 0\n2: {x: 1}\n", r"line \d+: YAML syntax error"),
        ("anchors:\n  1: {x: 0, y: 0, z: 0}\n", r"anchor id 'anchors' is not an integer"),
    ],
)
def test_bad_file_messages(tmp_path: Path, text: str, message: str) -> None:
    p = write(tmp_path, text)
    with pytest.raises(AnchorFileError, match=message) as info:
        load_anchors(p)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(p))


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(AnchorFileError, match=r"cannot read anchors file"):
        load_anchors(tmp_path / "missing.yaml")
    d = tmp_path / "dir.yaml"
    d.mkdir()
    with pytest.raises(AnchorFileError, match=r"cannot read anchors file"):
        load_anchors(d)


def test_parse_mapping_source_prefix() -> None:
    with pytest.raises(AnchorFileError, match=r"^scenario\.anchors: anchor id 300 is outside 0-255$"):
        parse_anchors({300: {"x": 0, "y": 0, "z": 0}}, "scenario.anchors")
    with pytest.raises(AnchorFileError, match=r"^m: anchor 3\.z: '1' is not a number$"):
        parse_anchors({3: {"x": 0, "y": 0, "z": "1"}}, "m")


def test_geometry_checks() -> None:
    flat = AnchorSet.from_mapping({1: (0, 0, 2), 2: (6, 0, 2), 3: (6, 6, 2), 4: (0, 6, 2)})
    with pytest.raises(AnchorFileError, match=r"all anchors \(1, 2, 3, 4\) are coplanar .* z cannot be solved"):
        check_geometry(flat, solve_z=True)
    check_geometry(flat, solve_z=False)  # fine for x, y
    line = AnchorSet.from_mapping({1: (0, 0, 0), 2: (1, 1, 1), 3: (2, 2, 2.0), 4: (3, 3, 3)})
    with pytest.raises(AnchorFileError, match="collinear"):
        check_geometry(line, solve_z=True)
    with pytest.raises(AnchorFileError, match="collinear in plan view"):
        check_geometry(line, solve_z=False)
    # a tilted plane is still a plane
    tilted = AnchorSet.from_mapping({1: (0, 0, 0), 2: (6, 0, 3), 3: (6, 6, 3), 4: (0, 6, 0), 5: (3, 3, 1.5)})
    with pytest.raises(AnchorFileError, match="coplanar"):
        check_geometry(tilted, solve_z=True)
    good = AnchorSet.from_mapping({1: (0, 0, 0.2), 2: (6, 0, 2.8), 3: (6, 6, 0.2), 4: (0, 6, 2.8)})
    check_geometry(good, solve_z=True)
