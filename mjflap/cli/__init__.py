"""The ``mjflap`` command line: it parses, calls the library and prints (mjflap/cli/commands.py).

Bad input prints one line on stderr naming the value and its allowed range, and exits with
code 2; a diverging simulation or a failed write prints one line and exits with code 1; Ctrl-C
exits 130 and SIGTERM 143. ``mjflap --help`` builds no command's arguments, so it answers before
any of the science loads; a command's arguments are built when it is asked for.
"""
from __future__ import annotations

import argparse
import sys

from mjflap.errors import InputError, SimulationError, UnavailableError, one_line


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every cleanup (worker pools, clusters) runs."""


def _on_sigterm(signum, frame):
    raise _Terminated()


def _check_environment() -> None:
    """InputError for settings of the environment that would stop a library mid-import with a
    traceback (numba's thread count)."""
    import os
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and int(threads) >= 1):
        raise InputError(f"NUMBA_NUM_THREADS = {one_line(threads, 40)!r} must be a whole number of threads, at least 1 "
                         "(or unset: numba then uses every core)")
    disabled = os.environ.get("NUMBA_DISABLE_JIT", "").strip()
    if disabled not in ("", "0"):
        # numba then hands back plain functions, which the aero models' kernels are not built for
        raise InputError(f"NUMBA_DISABLE_JIT = {one_line(disabled, 40)!r} switches off the compiler mjflap's flights "
                         "are built on; unset it (or set it to 0)")


class _Version(argparse.Action):
    """--version, with the version read from the installed metadata only when asked for."""

    def __call__(self, parser, namespace, values, option_string=None):
        import mjflap
        parser.exit(message=f"mjflap {mjflap.__version__}\n")


def _overview() -> str:
    from mjflap.cli.commands import COMMANDS, GROUPS
    width = max(len(c.name) for c in COMMANDS) + 2
    lines = ["commands (mjflap COMMAND --help for each):"]
    for g in GROUPS:
        lines.append(f"  {g}:")
        lines += [f"    {c.name:<{width}}{c.help}" for c in COMMANDS if c.group == g]
    lines += ["", "example: mjflap run --out runs/first   (then: mjflap replay --quick --out results/quick)"]
    return "\n".join(lines)


def build_parser(command: str | None = "*") -> argparse.ArgumentParser:
    """``mjflap``'s argument parser. ``command``: the command whose arguments are built ("*": every
    command's, as the docs print them; None: none, for ``mjflap --help``)."""
    from mjflap.cli.arguments import Parser
    from mjflap.cli.commands import COMMANDS
    parser = Parser(prog="mjflap", usage="mjflap [-h] [--version] COMMAND [ARGUMENTS]",
                    formatter_class=argparse.RawDescriptionHelpFormatter,
                    description="mjflap: a MuJoCo virtual robotic flapper that replays the experiments of "
                                "\"Optimal Hovering Kinematics of Flapping Wings for Micro Air Vehicles\".",
                    epilog=_overview())
    parser.add_argument("--version", action=_Version, nargs=0, help="print mjflap's version and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND",
                                help=argparse.SUPPRESS)
    for c in COMMANDS:
        p = sub.add_parser(c.name, prog=f"mjflap {c.name}", help=c.help, description=c.description,
                           epilog=f"example: {c.example}", formatter_class=argparse.RawDescriptionHelpFormatter)
        if command in ("*", c.name):
            c.add_arguments(p)
    return parser


def help_texts() -> dict[str, str]:
    """{command: its --help text} from the real parser, wrapped at WIDTH columns."""
    import os

    from mjflap.cli.help_text import WIDTH
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)
    try:
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return {name: p.format_help() for name, p in sub.choices.items()}
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def _own_flags(parser, name, flags) -> dict:
    """The entries of ``flags`` ({argument: flag}) whose flag command ``name`` of ``parser`` has (an option or
    a positional's metavar): a refusal never names a flag of another command."""
    import argparse
    sub = next((a for a in getattr(parser, "_actions", ()) if isinstance(a, argparse._SubParsersAction)), None)
    command = sub.choices.get(name) if sub is not None else None
    if command is None:
        return {}
    own = {o for a in command._actions for o in (a.option_strings or [a.metavar]) if isinstance(o, str)}
    return {k: v for k, v in flags.items() if v in own}


def main(argv=None) -> int:
    """The command line; returns the exit status (0, 1 for a failed run or write, 2 for bad input,
    130 and 143 for Ctrl-C and SIGTERM)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:        # before the command's own handlers (while the libraries load)
        print("mjflap: interrupted", file=sys.stderr)
        return 130


def _main(argv=None) -> int:
    import os
    # rerun's core logs its own errors (a failed write: three coloured lines); the command says what
    # failed in its one line. A user who sets RUST_LOG keeps rerun's lines.
    os.environ.setdefault("RUST_LOG", "off")
    try:
        _check_environment()
    except InputError as e:
        print(f"mjflap: error: {one_line(e)}", file=sys.stderr)
        return 2
    argv = list(sys.argv[1:] if argv is None else argv)
    from mjflap.cli.commands import COMMANDS
    runs = {c.name: c.run for c in COMMANDS}
    flags = {c.name: c.flags for c in COMMANDS}
    name = next((w for w in argv if not w.startswith("-")), None)
    if name in runs and any(w in ("-h", "--help") for w in argv):
        from mjflap.cli.help_text import stored_help
        text = stored_help(name)            # without loading the library the defaults come from
        if text is not None:
            print(text, end="")
            return 0
    import signal
    import threading
    main_thread = threading.current_thread() is threading.main_thread()
    previous_term = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    mujoco_warnings, previous = [], None
    parser = None
    try:
        parser = build_parser(name if name in runs else None)
        a = parser.parse_args(argv)
        import mujoco
        # MuJoCo prints its warnings itself; keep them for the one-line error instead. The rig
        # counts them through MjData.warning and raises SimulationError either way.
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(mujoco_warnings.append)
        runs[a.command](a)
    except InputError as e:
        # the library names its arguments; the command line names the flags that give them
        print(f"mjflap: error: {one_line(e.spelled(_own_flags(parser, name, flags.get(name, {}))))}",
              file=sys.stderr)
        return 2
    except SimulationError as e:
        said = f" (MuJoCo: {mujoco_warnings[0].strip()})" if mujoco_warnings else ""
        print(f"mjflap: simulation error: {one_line(str(e) + said)}", file=sys.stderr)
        return 1
    except UnavailableError as e:
        print(f"mjflap: {one_line(e)}", file=sys.stderr)
        return 1
    except MemoryError:
        print("mjflap: out of memory: the machine (or its memory limit) cannot hold this computation; "
              "ask for less (fewer beats, rows or points)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("mjflap: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("mjflap: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # the reader went away (`mjflap schema run | head`): what was asked for is done; Python must
        # not then fail flushing stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        if previous is not None:
            import mujoco
            mujoco.set_mju_user_warning(previous)
        if main_thread:
            signal.signal(signal.SIGTERM, previous_term)
    return 0
