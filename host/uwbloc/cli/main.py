"""uwbloc: ultra-wideband localization for Crazyflie quadcopters.

Every subcommand lives in its own module with `add_parser(subparsers)` and `run(args) -> int`.
Bad input of any kind ends in one line on stderr and exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from .errors import user_error_types

# One module per command (uwbloc.cli.<name>), in the order `uwbloc --help` lists them.
COMMAND_MODULES = (
    "sim_cmd",
    "replay_cmd",
    "run_cmd",
    "bench_cmd",
    "calibrate_cmd",
    "anchors_cmd",
    "plot_cmd",
    "tune_cmd",
    "import_cmd",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # argparse's own: usage + message; keep it to 2 lines
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="uwbloc", description=__doc__.split("\n\n")[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog="Run `uwbloc COMMAND --help` for each command's options.")
    from uwbloc import __version__
    parser.add_argument("--version", action="version", version=f"uwbloc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}").add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except user_error_types() as e:
        text = str(e) or type(e).__name__
        if isinstance(e, OSError) and e.filename is not None:
            text = f"{e.filename}: {e.strerror}"
        print(f"uwbloc {args.command}: error: {text}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"uwbloc {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`uwbloc ... | head`): stop quietly, as other tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
