"""The one exception type for bad user input.

The CLI turns it into one line on stderr and exit code 2; the Python API raises it as an
ordinary ``ValueError`` subclass so callers can catch it.
"""


MESSAGE_CHARS = 500
"""Most characters of a one-line message the CLI prints (a message that quotes a huge value is cut)."""


def one_line(text, limit: int = MESSAGE_CHARS) -> str:
    """``text`` as one printable line of at most ``limit`` characters: every control character (a
    newline, a terminal escape) written as its escape, and the rest cut with a note of the length."""
    s = "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in str(text))
    if len(s) <= limit:
        return s
    # The middle goes: a message names what is wrong first and says what to do last.
    cut = f" ... ({len(s)} characters) ... "
    keep = max(0, limit - len(cut))
    return s[:keep - keep // 3] + cut + s[len(s) - keep // 3:]


_NAMED = "\x1f"
"""What marks an argument's name in a message (``named``): a control character, which ``repr``, and so every
value a message shows (``shown``), writes as its escape."""


def named(name: str) -> str:
    """``name``, an argument of the Python API, marked for an InputError's message: ``str(error)`` writes it
    as it is (``set_point``), a command line as the flag it is given by (``--set-point``,
    ``InputError.spelled``)."""
    return f"{_NAMED}{name}{_NAMED}"


_VALUE = "\x1e"
"""What parts a suggested setting's argument from its value inside a ``named`` mark (``setting``)."""


def setting(name: str, value: str) -> str:
    """A setting a message suggests, ``name`` given ``value`` (one of its choices), marked for an InputError's
    message: ``str(error)`` writes it as Python does (``coupling = 'iterated'``), a command line as its flag
    and value (``--coupling iterated``, ``InputError.spelled``)."""
    return f"{_NAMED}{name}{_VALUE}{value}{_NAMED}"


def _spell(part: str, flags) -> str:
    name, marked, value = part.partition(_VALUE)
    flag = flags.get(name)
    if not marked:
        return flag or name
    return f"{flag} {value}" if flag else f"{name} = {value!r}"


class InputError(ValueError):
    """A value outside its allowed range, a malformed file, or a missing model file.

    Its message names the Python API's arguments (``str(error)``, ``args``); those it marks with ``named`` a
    command line writes as its own flags (``spelled``). The marks stay out of ``args``."""

    def __init__(self, *args):
        self._marked = str(args[0]) if args else ""
        super().__init__(*((_spelled(self._marked, {}), *args[1:]) if args else ()))

    def __reduce__(self):
        # a worker's error keeps its marks across pickling
        return type(self), ((self._marked, *self.args[1:]) if self.args else ())

    def spelled(self, flags) -> str:
        """The message with each argument ``named`` in it written as ``flags`` ({argument: flag}) writes it,
        and as it is where ``flags`` has none; each ``setting`` likewise, as ``--flag value`` or
        ``name = 'value'``."""
        return _spelled(self._marked, flags)


def _spelled(marked: str, flags) -> str:
    parts = marked.split(_NAMED)
    parts[1::2] = [_spell(p, flags) for p in parts[1::2]]
    return "".join(parts)


class SimulationError(RuntimeError):
    """The simulation diverged (non-finite state or a MuJoCo warning)."""


def shown(value, limit: int = 40) -> str:
    """``repr(value)`` for a message, cut to ``limit`` characters (a value may be a huge list)."""
    r = repr(value) if not isinstance(value, (list, tuple, dict)) or len(value) < 100 else \
        f"<a {type(value).__name__} of {len(value)} items>"
    return r if len(r) <= limit else r[:limit] + "..."


def require_finite(name, value):
    """Return ``float(value)``; raise InputError if it is not a finite number."""
    if isinstance(value, (str, bool, bytes)) or value is None:
        raise InputError(f"{named(name)} = {shown(value)} is not a number")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{named(name)} = {shown(value)} is not a number") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise InputError(f"{named(name)} = {shown(value)} must be a finite number")
    return v


def require_range(name, value, lo, hi, unit="", lo_open=False, hi_open=False):
    """Return ``float(value)`` after checking ``lo <(=) value <(=) hi``; else InputError."""
    v = require_finite(name, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        u = f" {unit}" if unit else ""
        raise InputError(f"{named(name)} = {shown(value)}{u} is outside the allowed range "
                         f"{left}{lo:g}, {hi:g}{right}{u}")
    return v


def require_int(name, value, lo, hi, what=""):
    """Return ``value`` after checking it is an integer (not a bool) in ``[lo, hi]``; else
    InputError naming it and the range (``what``: e.g. ``per beat``, after "an integer")."""
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not lo <= value <= hi:
        said = f"an integer, {what}" if what else "an integer"
        raise InputError(f"{named(name)} = {shown(value)} is outside the allowed range [{lo}, {hi}] ({said})")
    return int(value)


class UnavailableError(RuntimeError):
    """Something the command needs is not available here (e.g. a display for the viewer)."""


class OutputError(UnavailableError, OSError):
    """An output could not be written: the disk is full, the folder is busy with another mjflap
    process, a recording did not read back complete. The CLI prints one line and exits with 1;
    the results already written (e.g. ``--out`` before ``--rerun``) are kept. An OSError too, so
    callers that caught the underlying OSError still do."""


def require_bool(name: str, value) -> bool:
    """Return ``value`` after checking it is True or False; else InputError (a string such as "yes" is
    not a switch)."""
    if not isinstance(value, bool):
        raise InputError(f"{named(name)} = {shown(value)} must be True or False")
    return value
