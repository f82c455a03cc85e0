"""`uwbloc import usd LOG --out DIR`: a Crazyflie's uSD-card event log as uwbloc's files
(docs/usd-import.md). The report goes to stderr: what the log holds, where decoding stopped and
whether the CRC matched, and which files were written or skipped."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from uwbloc.fileio import make_folder
from uwbloc.importers.usd_files import Table, check_targets, t_ms, tables, write_table
from uwbloc.importers.usdlog import UsdLog, UsdLogError, decode
from uwbloc.inputs import MAX_USD_LOG_BYTES, read_bytes

from .errors import UserError


def add_parser(sub: Any) -> None:
    p = sub.add_parser("import", help="read a log from another system into recording files",
                       description="Convert a log recorded elsewhere into uwbloc's recording files "
                                   "(docs/recording.md), ready for `uwbloc replay`.")
    kinds = p.add_subparsers(dest="kind", metavar="KIND", required=True)
    usd = kinds.add_parser("usd", help="the Crazyflie's uSD-card event log (Micro SD card deck)",
                           description="Decode a Crazyflie uSD-card event log (the Micro SD card deck's event "
                                       "logging) and write ranges.csv (estDistance), tdoa.csv (estTDOA), truth.csv "
                                       "(estPose: the motion-capture pose) and imu.csv (estAcceleration, "
                                       "estGyroscope) from the events present. Times are the Crazyflie's clock "
                                       "in ms; anchor ids as the log numbers them. A log cut short or damaged "
                                       "keeps every event read before the damage.")
    usd.add_argument("log", metavar="LOG", help="the binary log file from the SD card (e.g. log00)")
    usd.add_argument("--out", required=True, metavar="DIR", help="folder for the CSV files (created if missing)")
    usd.set_defaults(func=run_usd)


def run_usd(args: argparse.Namespace) -> int:
    source, out_dir = Path(args.log), Path(args.out)
    data = read_bytes(source, "a uSD-card log", MAX_USD_LOG_BYTES)
    try:
        log = decode(data)
    except UsdLogError as e:
        raise UserError(f"{source}: {e}") from None
    if not log.events_read:
        raise UserError(f"{source}: no event could be read ({'; '.join(decoding_state(log))})")
    outputs = tables(log)
    written = [t for t in outputs if t.skipped is None]
    check_targets(out_dir, [t.name for t in written], source)
    make_folder(out_dir, "--out")
    for table in written:
        write_table(table, out_dir)
    print(report(source, log, outputs, out_dir), file=sys.stderr)
    return 0


def decoding_state(log: UsdLog) -> tuple[str, str]:
    """Where event decoding ended, and what the CRC says."""
    crc = "CRC-32 matches" if log.crc_ok else "CRC-32 does not match (the file was cut short or is damaged)"
    if log.stop_reason is None:
        return f"{log.events_read} events, decoded up to the CRC at byte {log.stopped_at}", crc
    return f"stopped at byte {log.stopped_at} of {log.size} after {log.events_read} events: {log.stop_reason}", crc


def report(source: Path, log: UsdLog, outputs: list[Table], out_dir: Path) -> str:
    lines = [f"uwbloc import usd: {source}: format version {log.version}, {log.size} bytes, "
             f"{len(log.types)} event types", *(f"  {part}" for part in decoding_state(log))]
    if log.damaged_timestamps:
        lines.append(f"  {log.damaged_timestamps} events dropped: their timestamps break the time order "
                     "by more than 1 s (damaged)")
    used = {name for t in outputs if t.skipped is None for name in t.sources}
    width = max(len(s.kind.name) for s in log.series.values())
    lines.append(f"  {'event type':<{width}}     id   events  variables")
    for s in log.series.values():
        note = "" if s.kind.name in used or not len(s) else "  (not imported)"
        if s.kind.problem:
            note = f"  ({s.kind.problem})"
        lines.append(f"  {s.kind.name:<{width}} {s.kind.type_id:6d} {len(s):8d}  "
                     f"{', '.join(s.kind.variables) or '-'}{note}")
    t0 = min(min(s.t_us) for s in log.series.values() if len(s))
    t1 = max(max(s.t_us) for s in log.series.values() if len(s))
    lines.append(f"  time span {t_ms(t0)} - {t_ms(t1)} ms on the Crazyflie's clock "
                 f"({(t1 - t0) / 1e6:.3f} s)")
    for t in outputs:
        if t.skipped is not None:
            stale = f" (the older {t.name} there is left as it was)" if (out_dir / t.name).exists() else ""
            lines.append(f"  skipped {t.name}: {t.skipped}{stale}")
            continue
        dropped = "".join(f"; {n} left out: {why}" for why, n in t.dropped.items())
        lines.append(f"  wrote {out_dir / t.name}: {len(t.rows)} rows from {', '.join(t.sources)}{dropped}")
    return "\n".join(lines)
