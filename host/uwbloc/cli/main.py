"""uwbloc: ultra-wideband localization for Crazyflie quadcopters.

Every subcommand lives in its own module with `add_parser(subparsers)` and `run(args) -> int`.
Bad input of any kind ends in one line on stderr and exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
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
    "teacher_cmd",
    "student_cmd",
    "classroom_cmd",
    "import_cmd",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, as every other error (argparse prints the usage too)
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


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


class Terminated(KeyboardInterrupt):
    """SIGTERM (a service manager stopping the daemon, `kill`): ends a command as Ctrl-C does,
    through the same clean-up, so recordings and summaries are complete."""


def _on_sigterm(_signum: int, _frame: object) -> None:
    raise Terminated()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # usage errors (exit 2) and --help (exit 0): a code for in-process callers too
        return e.code if isinstance(e.code, int) else 2
    if args.command is None:
        parser.print_help()
        return 2
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a full disk or a closed pipe shows here, not in the interpreter's exit
        return code
    except user_error_types() as e:
        text = str(e) or type(e).__name__
        if isinstance(e, OSError) and e.filename is not None:
            text = f"{e.filename}: {e.strerror}"
        print(f"uwbloc {args.command}: error: {text}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"uwbloc {args.command}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"uwbloc {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`uwbloc ... | head`): stop quietly, as other tools do.
        _silence_stdout()
        return 141
    except OSError as e:  # the disk is full, a device vanished: the environment, not a bug
        if e.filename is None:  # an output without a name: standard output, or a file open for writing
            _silence_stdout_if_broken()
            print(f"uwbloc {args.command}: error: cannot write the output ({e.strerror or e})", file=sys.stderr)
        else:
            print(f"uwbloc {args.command}: error: {e.filename}: {e.strerror or e}", file=sys.stderr)
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _silence_stdout_if_broken() -> None:
    try:
        os.write(sys.stdout.fileno(), b"")  # a full device refuses even an empty write
        sys.stdout.flush()
    except (OSError, ValueError):
        _silence_stdout()


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's last flush has nowhere to fail."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
