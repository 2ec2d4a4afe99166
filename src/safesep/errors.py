"""Errors raised by safesep.

Batched numerics never raise: they return NaN and a status code (:mod:`safesep.status`).
User input is checked up front and raises one of these, with a one-line message that names
the field, its unit and the allowed range.

>>> str(InputError("carrier.altitude_m", -5.0, "m", "> 0"))
'carrier.altitude_m = -5 m: must be > 0'
"""

__all__ = ["SafesepError", "InputError", "InfeasibleDesignError", "OutputError", "fmt_value", "read_user_file",
           "read_user_bytes", "user_text", "MAX_INPUT_BYTES"]


class SafesepError(Exception):
    """Base class of every error safesep raises on purpose. It pickles (an error raised in a
    worker process is raised again in its caller) as it is: its class, message and attributes,
    whatever its subclass's arguments.

    >>> import pickle
    >>> e = pickle.loads(pickle.dumps(InputError("samples", -1, "-", ">= 1")))
    >>> type(e).__name__, str(e), e.field
    ('InputError', 'samples = -1: must be >= 1', 'samples')
    """

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


def _rebuilt(cls, args, attributes):
    """The error of :meth:`SafesepError.__reduce__`, made without its class's ``__init__``."""
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(attributes)
    return err


class InputError(SafesepError, ValueError):
    """A user input outside its allowed range.

    ``field`` is the dotted name of the input, ``unit`` its unit (``"-"`` if none) and
    ``allowed`` a short description of the allowed values.
    """

    def __init__(self, field, value, unit, allowed):
        self.field = field
        self.value = value
        self.unit = unit
        self.allowed = allowed
        unit_txt = "" if unit in ("", "-", None) else f" {unit}"
        super().__init__(f"{field} = {_fmt(value)}{unit_txt}: must be {allowed}")


class InfeasibleDesignError(SafesepError):
    """The mission's constraints admit no separation design.

    ``constraint`` names the failing constraint (Table 1 identifier or equation) and
    ``shortfall`` says by how much it fails, in ``unit``.
    """

    def __init__(self, constraint, message, shortfall=None, unit=""):
        self.constraint = constraint
        self.shortfall = shortfall
        self.unit = unit
        super().__init__(f"infeasible design, {constraint}: {message}")


class OutputError(SafesepError):
    """An output that cannot be written (a folder in the way, a full disk); the message is one
    line naming the option and the path, and says what was kept."""


def fmt_value(value):
    """A user's value as messages show it: whole numbers in full, other numbers with 6
    significant digits and no negative zero, anything else as its repr.

    >>> fmt_value(2**63), fmt_value(-0.0), fmt_value(0.1 + 0.2), fmt_value("x")
    ('9223372036854775808', '0', '0.3', "'x'")
    """
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        return repr(value)
    return f"{v + 0.0:.6g}"


_fmt = fmt_value


#: Largest input file read [bytes], by kind (checked before the file is read or parsed): a
#: mission file is a few kB, an OPM a few kB (its COMMENT lines included).
MAX_INPUT_BYTES = {"mission": 1_000_000, "OPM": 1_000_000, "OMM": 1_000_000, "TLE": 10_000, "CDM": 1_000_000}


#: The bytes of each pipe or device file read once, by (device, inode): such a file (a shell's
#: ``<(cat f.omm)``) gives its content only once, and a second read of it must see the same bytes.
_READ_ONCE = {}


def read_user_bytes(path, what, error):
    """The bytes of the user's file ``path`` (``what``: "mission", "OPM", ...), or ``error`` (an
    exception class) with a one-line message naming the file. A file larger than its kind's limit
    (:data:`MAX_INPUT_BYTES`) is refused before it is read. A pipe or device file is read once: a
    second call gives the bytes of the first (its content cannot be read again).

    >>> read_user_bytes("/nonexistent.toml", "mission", ValueError)
    Traceback (most recent call last):
    ...
    ValueError: /nonexistent.toml: no such mission file
    """
    import os
    import stat
    from pathlib import Path

    limit = MAX_INPUT_BYTES.get(what)
    try:
        with Path(path).open("rb") as f:  # at most limit + 1 bytes are read, whatever the file is
            st = os.fstat(f.fileno())
            key = None if stat.S_ISREG(st.st_mode) else (st.st_dev, st.st_ino)
            if key in _READ_ONCE:
                return _READ_ONCE[key]
            data = f.read() if limit is None else f.read(limit + 1)
        if limit is not None and len(data) > limit:
            raise error(f"{path}: the {what} file is larger than the limit of {limit} bytes")
        if key is not None:
            _READ_ONCE[key] = data
        return data
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except (IsADirectoryError, PermissionError) as exc:
        raise error(f"{path}: cannot read the {what} file ({type(exc).__name__})") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file ({exc.strerror or type(exc).__name__})") from None


def user_text(data, path, what, error):
    """The UTF-8 text of a user's file's bytes ``data`` (newlines as ``read_text`` makes them), or
    ``error`` naming the file."""
    try:
        return data.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError:
        raise error(f"{path}: cannot read the {what} file (UnicodeDecodeError)") from None


def read_user_file(path, what, error):
    """The UTF-8 text of the user's file ``path`` (:func:`read_user_bytes`, :func:`user_text`).

    >>> read_user_file("/nonexistent.toml", "mission", ValueError)
    Traceback (most recent call last):
    ...
    ValueError: /nonexistent.toml: no such mission file
    """
    return user_text(read_user_bytes(path, what, error), path, what, error)
