"""safesep: safe satellite release from a small carrier, after Wermuth, Gaias and D'Amico
(J. Spacecraft and Rockets 52(5), 2015). The public API is :mod:`safesep.api`.

``import safesep`` is light: the names of :mod:`safesep.api` are loaded on first use
(PEP 562), so that the command line's quick commands import only what they run.
"""


def _installed_version():
    """The one version: the package's metadata (pyproject.toml), as installed; read on first
    use of ``__version__``: its METADATA holds the whole README, which the commands that never
    show the version (``safesep design``) need not parse."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("safesep")
    except PackageNotFoundError:  # a source tree on the path that was never installed
        return "0+unknown"


def __getattr__(name):
    import importlib

    if name == "__version__":
        globals()[name] = value = _installed_version()
        return value
    if not name.startswith("__"):  # a submodule (``from . import status``) is imported as such
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    api = importlib.import_module(f"{__name__}.api")
    if name == "__all__" or name in api.__all__:
        return getattr(api, name)
    raise AttributeError(f"module 'safesep' has no attribute {name!r}")


def __dir__():
    from . import api

    return sorted(set(globals()) | set(api.__all__) | {"__version__"})
