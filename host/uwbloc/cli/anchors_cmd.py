"""`uwbloc anchors show|offset|mirror FILE`: the manual path to anchor positions (seed 4.2,
"Load Anchor File", "Customisation") for a file measured by hand or written by `calibrate`."""
from __future__ import annotations

import argparse
import itertools
from typing import Any

import numpy as np

from uwbloc.anchors import AnchorFileError, AnchorSet, check_geometry, load_anchors, save_anchors

from .errors import UserError


def add_parser(sub: Any) -> None:
    p = sub.add_parser("anchors", help="show, offset or mirror an anchors file",
                       description="Anchors files (cfclient's YAML: id -> {x, y, z} in metres): show one with its "
                                   "geometry, move it by per-coordinate offsets, or mirror it through the xy-plane "
                                   "(the z ambiguity of a self-localization, seed 4.2).")
    verbs = p.add_subparsers(dest="verb", metavar="VERB", required=True)
    show = verbs.add_parser("show", help="print the positions, distances and geometry")
    show.add_argument("file", metavar="FILE")
    show.set_defaults(func=run_show)
    off = verbs.add_parser("offset", help="add DX DY DZ to every anchor")
    off.add_argument("file", metavar="FILE")
    for axis in ("DX", "DY", "DZ"):  # three positionals: argparse cannot name a tuple metavar in errors
        off.add_argument(axis.lower(), type=float, metavar=axis, help=f"metres added to every {axis[1]}")
    off.add_argument("--out", metavar="FILE", help="write here instead of changing FILE")
    off.set_defaults(func=run_offset)
    mir = verbs.add_parser("mirror", help="mirror every anchor through the xy-plane (z -> -z)")
    mir.add_argument("file", metavar="FILE")
    mir.add_argument("--out", metavar="FILE", help="write here instead of changing FILE")
    mir.set_defaults(func=run_mirror)


def describe(anchors: AnchorSet) -> str:
    lines = ["anchor        x m        y m        z m"]
    lines += [f"{a:6d} {p[0]:10.3f} {p[1]:10.3f} {p[2]:10.3f}" for a, p in zip(anchors.ids, anchors.positions)]
    lo, hi = anchors.positions.min(axis=0), anchors.positions.max(axis=0)
    lines.append(f"extent: x {lo[0]:.2f} to {hi[0]:.2f}, y {lo[1]:.2f} to {hi[1]:.2f}, z {lo[2]:.2f} to {hi[2]:.2f} m")
    dists = [(float(np.linalg.norm(anchors.position(a) - anchors.position(b))), a, b)
             for a, b in itertools.combinations(anchors.ids, 2)]
    near = min(dists)
    lines.append(f"closest pair: {near[1]}-{near[2]} at {near[0]:.2f} m; farthest: "
                 f"{max(dists)[1]}-{max(dists)[2]} at {max(dists)[0]:.2f} m")
    try:
        check_geometry(anchors, solve_z=True)
        lines.append("geometry: the anchors span 3-D; x, y and z can be solved")
    except AnchorFileError as e:
        lines.append(f"geometry: {str(e).removeprefix('anchors: ')}")
    return "\n".join(lines)


def _write(anchors: AnchorSet, args: argparse.Namespace, what: str) -> int:
    target = args.out or args.file
    save_anchors(target, anchors)  # refuses what reading it back would refuse
    print(f"{args.file}: {what}; written to {target}")
    print(describe(anchors))
    return 0


def run_show(args: argparse.Namespace) -> int:
    anchors = load_anchors(args.file)
    print(f"{args.file}: {len(anchors)} anchors")
    print(describe(anchors))
    return 0


def run_offset(args: argparse.Namespace) -> int:
    from uwbloc.calibrate.frame import shifted

    dx, dy, dz = args.dx, args.dy, args.dz
    if not all(np.isfinite((dx, dy, dz))):
        raise UserError(f"offset: DX DY DZ must be finite numbers, got {dx} {dy} {dz}")
    anchors = shifted(load_anchors(args.file), (dx, dy, dz))
    return _write(anchors, args, f"moved by ({dx:+.3f}, {dy:+.3f}, {dz:+.3f}) m")


def run_mirror(args: argparse.Namespace) -> int:
    from uwbloc.calibrate.frame import mirrored

    return _write(mirrored(load_anchors(args.file)), args, "mirrored through the xy-plane (z -> -z)")
