"""The ``vision-avoid`` command line: one subcommand per module, loaded lazily.

Each command module exposes ``add_arguments(parser)`` and ``run(args) -> int``. Bad input (unknown
agent, suite or flag, unreadable file, invalid config) and failures outside the code (disk full, an
output that is not a regular file, a run folder in use, a worker process killed twice) end with a
one-line message on stderr and exit code 2, never a traceback. Ctrl-C ends a command with exit code
130, SIGTERM the same way with 143 (both cleanly: partial results kept for ``--resume``).

Bad input is an exception of the project's own types (:data:`baselines.errors.BAD_INPUT`); anything
else is a bug and shows its traceback, under a line saying so.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import importlib.metadata
import os
import signal
import sys
import threading

from ..errors import BAD_INPUT, Terminated
from ..extras import rl_extra_hint
from ..harness.backends import WorkerError

#: The distribution's name on PyPI (``pip install vision-avoid-env``).
DISTRIBUTION = "vision-avoid-env"

#: Subcommand -> (module, one-line help).
COMMANDS = {
    "reproduce": (
        "baselines.commands.reproduce",
        "run the paper's Sec. IV scenario and draw Fig. 3",
    ),
    "evaluate": (
        "baselines.commands.evaluate",
        "evaluate one agent on one suite, write the results",
    ),
    "compare": ("baselines.commands.compare", "compare agents on suites: tables, summary, plots"),
    "train": (
        "baselines.commands.train",
        "train a learned baseline (SB3: ppo, sac, td3, recurrent-ppo)",
    ),
    "sweep": (
        "baselines.commands.sweep",
        "train one algorithm over several seeds, evaluate the runs, aggregate over seeds",
    ),
    "estimators": (
        "baselines.commands.estimators",
        "fast estimator versus EKF shoot-out, with plots",
    ),
    "bench": ("baselines.commands.bench", "speed benchmark: env, vector env, agent, PPO, memory"),
    "configs": (
        "baselines.commands.configs",
        "list the shipped configs, print their installed paths",
    ),
}


#: Printed above the traceback of an exception that is not bad input.
BUG_NOTICE = "a bug in vision-avoid, not in your input; please report it with this traceback:"


#: What ends a command with one line and exit code 2: bad input (:data:`baselines.errors.BAD_INPUT`,
#: :class:`baselines.harness.io.OutputError` included) and worker processes that died twice.
ONE_LINE_ERRORS = (*BAD_INPUT, WorkerError)
#: ``OSError`` numbers that say the machine, not the code, failed a write (e.g. stdout to /dev/full).
WRITE_FAILURES = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EPIPE, errno.EIO, errno.EROFS)
#: The longest error message printed (a huge value in a config is cut in the middle).
MESSAGE_LIMIT = 400


def one_line(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` as one line (line breaks shown as ``\\n``) of at most about ``limit`` characters."""
    text = str(text).replace("\r", "\\r").replace("\n", "\\n")
    if len(text) > limit:
        cut = len(text) - limit
        text = f"{text[: limit // 2]}[... {cut} characters ...]{text[-limit // 2 :]}"
    return text


def _terminate(signum, frame):
    raise Terminated


def _silence_stdout() -> None:
    """Point stdout at /dev/null after a failed write, so the exit does not fail on it again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def run_reporting_errors(prog: str, call) -> int:
    """``call()``'s exit code; bad input and dead workers (:data:`ONE_LINE_ERRORS`) and failed writes
    (:data:`WRITE_FAILURES`, stdout included) end with one line ``prog: error: ...`` on stderr and 2,
    Ctrl-C with 130, SIGTERM with 143, a missing module of the ``rl`` extra with the line that
    installs it. The scripts in ``scripts/`` run through it too.

    Any other exception is a bug: the line :data:`BUG_NOTICE`, then its traceback (re-raised)."""
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main else None
    try:
        code = int(call() or 0)
        sys.stdout.flush()  # stdout to a full disk fails here, not silently at exit
        return code
    except ONE_LINE_ERRORS as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        hint = rl_extra_hint(exc)
        if hint is None:
            print(f"{prog}: {BUG_NOTICE}", file=sys.stderr)
            raise
        print(f"{prog}: error: {one_line(hint)}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.errno not in WRITE_FAILURES:
            print(f"{prog}: {BUG_NOTICE}", file=sys.stderr)
            raise
        _silence_stdout()
        where = f" '{exc.filename}'" if exc.filename else ""
        print(f"{prog}: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"{prog}: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception:
        print(f"{prog}: {BUG_NOTICE}", file=sys.stderr)
        raise
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)


def package_version() -> str:
    """The installed distribution's version (``importlib.metadata``), or a note that the sources
    run without being installed."""
    try:
        return importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return "(not installed: running from the sources)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vision-avoid",
        description="Vision-only obstacle avoidance benchmark (vision_avoid_env).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    module = importlib.import_module(COMMANDS[args.command][0])
    return run_reporting_errors(f"vision-avoid {args.command}", lambda: module.run(args))


if __name__ == "__main__":
    sys.exit(main())
