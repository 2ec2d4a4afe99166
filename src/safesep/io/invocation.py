"""What a command sees: its mission, loaded one way for every command, and its options,
checked against the command before any computation (issue 20).

:func:`command_mission` is the one way into a mission: the mission file (or the built-in
one), the ``--dynamics`` and ``--rng`` choices, its carrier from an OPM, a TLE or an OMM
(``--carrier-opm``/``--carrier-tle``/``--carrier-omm`` or the mission's ``carrier_opm``, ``carrier_tle``,
``carrier_omm`` key, files relative to the mission file; :mod:`safesep.io.formats.carrier`), the option overrides
checked against the schema's bounds, ``--no-drag``, and the NRLMSIS density of ``[drag] model =
"nrlmsis"`` (:func:`safesep.io.formats.spaceweather.resolve_atmosphere`), and the release in a ground contact
(``[deployer] u1_deg = "contact"``, :mod:`safesep.dynamics.contactrelease`). ``design``, ``montecarlo``,
``sweep``, ``run``, ``validate``, ``export``, ``optimize``, ``trade`` and ``campaign`` (:func:`command_campaign`:
the same steps on a campaign's base mission) all start from it.

:func:`check_options` refuses an option that does not apply (with ``--estimator``, with
``--scheduler``) with a one-line :class:`safesep.errors.InputError`: never ignored.

Only the standard library and :mod:`safesep.errors` are imported at the top: ``design``
starts quickly (tests/test_cli_startup.py); the mission machinery is imported when used.

>>> import argparse
>>> check_options(argparse.Namespace(command="montecarlo", estimator="plain", samples_out="x.npy"))
Traceback (most recent call last):
...
safesep.errors.InputError: --samples-out = 'x.npy': must be left out with --estimator (the rare-event estimators write no per-sample file)
"""

from __future__ import annotations

from ..errors import InputError

__all__ = ["command_mission", "command_campaign", "resolve_mission", "check_options", "OVERRIDES", "OVERRIDE_COMMANDS",
           "NOT_WITH_ESTIMATOR", "NOT_WITH_SCHEDULER", "CARRIER_FILES", "check_figure_suffix"]

#: Command-line options that override a mission field: option -> (section, key). Their limits
#: are the schema's (pydantic bounds), checked before any computation.
OVERRIDES = {"samples": ("montecarlo", "samples"), "seed": ("montecarlo", "seed"), "p": ("montecarlo", "p_m_s"),
             "chunk_size": ("montecarlo", "chunk_size")}

#: Commands whose options of :data:`OVERRIDES` stand for the mission's fields (``validate``,
#: ``optimize`` and ``trade`` check their own --samples and --seed limits).
OVERRIDE_COMMANDS = ("montecarlo", "sweep", "run", "campaign")

#: Options of ``montecarlo`` that the rare-event estimators (``--estimator``, ``--event``) do not
#: use: option attribute -> why.
NOT_WITH_ESTIMATOR = {
    "samples_out": "the rare-event estimators write no per-sample file",
    "checkpoint": "the rare-event estimators keep no checkpoint",
    "scheduler": "the rare-event estimators run in this process",
    "workers": "the rare-event estimators run in this process",
    "executor": "the rare-event estimators run in this process",
    "chunk_size": "the rare-event estimators draw in blocks of their own",
}

#: Options that a Dask ``--scheduler`` makes meaningless (the cluster's workers run the chunks).
NOT_WITH_SCHEDULER = {"workers": "the cluster's workers run the chunks",
                      "executor": "the cluster's workers run the chunks"}


def _option(attr):
    return "--" + attr.replace("_", "-")


def check_options(args):
    """An :class:`InputError` for the first option given (not None, not False) where it does not
    apply: with ``--estimator``/``--event`` (:data:`NOT_WITH_ESTIMATOR`) or with ``--scheduler``
    (:data:`NOT_WITH_SCHEDULER`). Returns nothing."""
    given = {k: v for k, v in vars(args).items() if v is not None and v is not False}
    if "estimator" in given or "event" in given:
        with_what = "--estimator" if "estimator" in given else "--event"
        for attr, why in NOT_WITH_ESTIMATOR.items():
            if attr in given:
                raise InputError(_option(attr), given[attr], "-", f"left out with {with_what} ({why})")
    if "scheduler" in given:
        for attr, why in NOT_WITH_SCHEDULER.items():
            if attr in given:
                raise InputError(_option(attr), given[attr], "-", f"left out with --scheduler ({why})")


def _check_overrides(args, mission):
    """An :class:`InputError` naming the option when a value breaks its mission field's bounds."""
    from pydantic import ValidationError

    from ..mission.fieldtext import bounds_text
    from ..mission.schema import field_info, unit_of

    for attr, (section, key) in OVERRIDES.items():
        value = getattr(args, attr, None)
        if value is None:
            continue
        model = type(getattr(mission, section))
        try:
            model.model_validate({**getattr(mission, section).model_dump(), key: value})
        except ValidationError as exc:
            info = field_info((section, key))
            allowed = bounds_text(info) or exc.errors()[0]["msg"].lower()
            raise InputError(_option(attr), value, unit_of((section, key)),
                             f"{allowed} (as {section}.{key})") from None


def _with_choices(mission, args):
    """The mission with the --dynamics and --rng choices applied (if given)."""
    choice = getattr(args, "dynamics", None)
    mission = mission if choice is None else mission.replace(dynamics={"fast_model": choice})
    rng = getattr(args, "rng", None)
    return mission if rng is None else mission.replace(montecarlo={"rng": rng})


#: The carrier-file options (and mission keys): the carrier from an OPM, a TLE or an OMM.
CARRIER_FILES = ("carrier_opm", "carrier_tle", "carrier_omm")


def _carrier_resolved(mission, mission_path, options):
    """The mission with its carrier from an OPM, a TLE or an OMM (``options``: the command line's
    --carrier-opm, --carrier-tle, --carrier-omm, else the mission's carrier_opm, carrier_tle,
    carrier_omm keys relative to ``mission_path``), notes, and the SGP4 elements of a TLE or OMM
    (or None)."""
    if all(v is None for v in options.values()) and all(getattr(mission, k) is None for k in options):
        return mission, (), None  # no carrier source: the machinery stays unimported (a quick design)
    from .formats.carrier import resolve_carrier_elements

    return resolve_carrier_elements(mission, mission_path, **options)


def _release_resolved(mission):
    """The mission with ``u1_deg = "contact"`` resolved into the release in a ground contact, and notes."""
    if mission.deployer.u1_deg != "contact":
        return mission, ()  # no contact search: skyfield and the propagator stay unimported (a quick design)
    from ..dynamics.contactrelease import resolve_contact_release

    return resolve_contact_release(mission)


def _near_table_end(mission):
    """Whether the mission's epoch is within 120 days of the leap-second table's expiry (its E24 may
    then pass it), so that :func:`safesep.io.formats.carrier.check_release_epoch` checks the window."""
    import datetime as dt

    from ..physics.timescales import leap_seconds

    expires = leap_seconds().expires
    return expires is not None and dt.date.fromisoformat(mission.epoch[:10]) > expires - dt.timedelta(days=120)


def _orbit_resolved(mission, mission_path, carrier_files):
    """The carrier from its file, then the release in a ground contact (which needs the carrier),
    the release's epoch checked (within a TLE's days, E24 within the leap seconds); and notes."""
    options = {k: carrier_files.get(k) for k in CARRIER_FILES}
    mission, notes, elements = _carrier_resolved(mission, mission_path, options)
    mission, release_notes = _release_resolved(mission)
    if elements is not None or mission.deployer.release_revolution > 0 or _near_table_end(mission):
        from .formats.carrier import check_release_epoch

        check_release_epoch(mission, elements)
    return mission, tuple(notes) + tuple(release_notes)


def _drag_resolved(mission, mission_path, no_drag):
    """``--no-drag``, then the NRLMSIS density of ``[drag] model = "nrlmsis"`` (once per mission)."""
    if no_drag:
        mission = mission.replace(drag={"enabled": False})
    if mission.drag.model != "nrlmsis":
        return mission, ()
    from .formats.spaceweather import resolve_atmosphere  # here: skyfield and pymsis only for NRLMSIS

    return resolve_atmosphere(mission, mission_path)


def resolve_mission(mission, mission_path=None, *, no_drag=False, **carrier_files):
    """``(mission, notes)``: the steps every command's mission goes through after its file: the
    carrier from an OPM, a TLE or an OMM (``carrier_opm``, ``carrier_tle``, ``carrier_omm``: files
    given for the command, else the mission's keys relative to ``mission_path``), the release in a
    ground contact and its epoch's check, ``no_drag``, the NRLMSIS density. :func:`command_mission`
    and the library's campaign loader (:func:`safesep.campaign.plan.load_campaign`) both take it."""
    mission, notes = _orbit_resolved(mission, mission_path, carrier_files)
    mission, more = _drag_resolved(mission, mission_path, no_drag)
    return mission, notes + tuple(more)


def _command_resolved(mission, args):
    path = getattr(args, "mission", None)
    mission, notes = _orbit_resolved(mission, path, {k: getattr(args, k, None) for k in CARRIER_FILES})
    if getattr(args, "command", None) in OVERRIDE_COMMANDS:  # elsewhere --samples, --seed have their own limits
        _check_overrides(args, mission)
    mission, more = _drag_resolved(mission, path, getattr(args, "no_drag", False))
    return mission, notes + tuple(more)


def _cli_source(args):
    """The command line's carrier source, which gives the orbit the file may leave out (README: a
    mission with no orbit and --carrier-tle)."""
    return next((k for k in CARRIER_FILES if getattr(args, k, None) is not None), None)


def command_mission(args):
    """``(mission, notes)``: the mission every command sees (see the module's text); ``notes``
    say which OPM, TLE or OMM gave the carrier (:func:`safesep.cli.main` prints them, ``safesep: note: ...``,
    once the command has succeeded: nothing but the error line precedes an error)."""
    from ..mission.files import load_mission

    check_options(args)
    mission = _with_choices(load_mission(getattr(args, "mission", None), _cli_source(args)), args)
    return _command_resolved(mission, args)


def command_campaign(args):
    """``(mission, (sats, burns, settings), notes)``: a campaign's base mission the way every
    command's is made (:func:`command_mission`'s steps: the carrier's file, the release in a ground
    contact, the option overrides, the NRLMSIS density) and its ``[[deployed]]``,
    ``[[carrier_burn]]`` and ``[campaign]`` parts (:func:`safesep.mission.files.load_campaign_file`)."""
    from ..mission.files import load_campaign_file

    check_options(args)
    mission, sats, burns, settings = load_campaign_file(getattr(args, "mission", None), _cli_source(args))
    mission, notes = _command_resolved(_with_choices(mission, args), args)
    return mission, (sats, burns, settings), notes


def check_figure_suffix(option, path):
    """An :class:`InputError` naming ``option`` unless ``path`` ends in a format matplotlib writes.

    >>> check_figure_suffix("--figure", "out/fig.txt")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    safesep.errors.InputError: --figure = 'out/fig.txt': must be a file name ending in a figure format (...)
    """
    from pathlib import PurePath

    from matplotlib.backend_bases import FigureCanvasBase  # here: matplotlib only when a figure is asked for

    formats = sorted(FigureCanvasBase.get_supported_filetypes())
    if PurePath(str(path)).suffix.lower().lstrip(".") not in formats:
        raise InputError(option, str(path), "-", "a file name ending in a figure format ("
                         + ", ".join("." + f for f in formats) + ")")
