"""Debug logging through fmpy: which categories reach the logger for each
combination of fmi2Instantiate's loggingOn and fmi2SetDebugLogging(loggingOn, categories).

FMI 2.0 §2.1.5: loggingOn = fmi2False switches debug logging off; fmi2True with nCategories = 0
enables every category; fmi2True with nCategories > 0 enables only the listed ones. Every call
replaces the previous setting. Errors (logStatusError) are reported whatever the setting.
"""

from __future__ import annotations

from ctypes import c_char_p

import pytest
from fmpy.fmi2 import fmi2Error, fmi2String, fmi2Warning

from fmu_harness import FMICallException

EVENTS, WARNING, ERROR, CALLS = "logEvents", "logStatusWarning", "logStatusError", "logCalls"
EVERY = {EVENTS, WARNING, ERROR, CALLS}
UNKNOWN_VR = 99999


def exercise(d) -> set[str]:
    """Calls that produce a message of every category if it is enabled (a call trace, mode
    changes, the negative-voltage warning, an error); returns the categories received."""
    d.clear_log()
    d.fmu.setupExperiment(startTime=0.0)  # logCalls
    d.fmu.enterInitializationMode()  # logEvents
    d.set({"v": -1.0})
    assert d.fmu.fmi2ExitInitializationMode(d.c) == fmi2Warning  # logStatusWarning, logEvents
    d.do_step(0.0, 1e-3)
    with pytest.raises(FMICallException) as raised:  # logStatusError
        d.fmu.getReal([UNKNOWN_VR])
    assert raised.value.status == fmi2Error
    got = {r.category for r in d.log}
    for r in d.log:  # each message under the category of its status
        assert (r.category == ERROR) == (r.status == fmi2Error), r
        assert (r.category == WARNING) == (r.status == fmi2Warning), r
    return got


# (loggingOn of fmi2SetDebugLogging, categories, the categories that must arrive)
COMBINATIONS = [
    (False, [], {ERROR}),
    (False, [WARNING], {ERROR}),
    (False, ["logAll"], {ERROR}),
    (False, [EVENTS, CALLS], {ERROR}),
    (True, [], EVERY),
    (True, [WARNING], {WARNING, ERROR}),
    (True, [EVENTS, CALLS], {EVENTS, CALLS, ERROR}),
    (True, [CALLS, CALLS], {CALLS, ERROR}),
    (True, [ERROR], {ERROR}),
    (True, ["logAll"], EVERY),
    (True, [WARNING, "logAll"], EVERY),
]


@pytest.mark.parametrize("at_instantiation", [True, False], ids=["instantiated-on", "instantiated-off"])
@pytest.mark.parametrize(
    "on, categories, expected",
    COMBINATIONS,
    ids=[f"{on}-{'+'.join(c) or 'none'}" for on, c, _ in COMBINATIONS],
)
def test_each_combination_gives_exactly_its_categories(damper, at_instantiation, on, categories, expected):
    """The result depends only on the last fmi2SetDebugLogging, not on fmi2Instantiate's
    loggingOn (a reported bug: after loggingOn = fmi2True a category list was ignored)."""
    d = damper("combination", logging_on=at_instantiation)
    d.fmu.setDebugLogging(on, categories)
    assert exercise(d) == expected


@pytest.mark.parametrize("on", [True, False])
def test_instantiate_logging_on_means_every_category(damper, on):
    d = damper("instantiated", logging_on=on)
    assert exercise(d) == (EVERY if on else {ERROR})


def test_settings_replace_each_other(damper):
    """A sequence of calls on one instance: each one's setting holds until the next."""
    d = damper("sequence", logging_on=True)
    d.fmu.setDebugLogging(True, [WARNING])
    assert exercise(d) == {WARNING, ERROR}
    d.fmu.reset()
    # off with a list: off entirely; the list is not remembered by a later "on, no names"
    d.fmu.setDebugLogging(False, [WARNING])
    assert exercise(d) == {ERROR}
    d.fmu.reset()
    d.fmu.setDebugLogging(True, [])
    assert exercise(d) == EVERY
    d.fmu.reset()
    d.fmu.setDebugLogging(True, [EVENTS])
    assert exercise(d) == {EVENTS, ERROR}


def set_debug_logging_raw(d, on: bool, names: list[bytes | None]):
    """fmi2SetDebugLogging with a ctypes array in which None is a NULL entry."""
    array = (fmi2String * len(names))(*[None if n is None else c_char_p(n) for n in names])
    d.fmu.fmi2SetDebugLogging(d.c, 1 if on else 0, len(names), array)


@pytest.mark.parametrize("on", [True, False])
@pytest.mark.parametrize(
    "names, culprit",
    [
        ([b"logEvents", b"noSuchCategory"], 'categories[1] = "noSuchCategory" is not a log category'),
        ([b"logcalls"], 'categories[0] = "logcalls" is not a log category'),
        ([b"logEvents", None], "categories[1] is NULL"),
    ],
    ids=["unknown", "wrong-case", "NULL"],
)
def test_a_bad_name_is_an_error_and_changes_nothing(damper, on, names, culprit):
    d = damper("bad-name", logging_on=False)
    d.fmu.setDebugLogging(True, [WARNING])
    d.clear_log()
    with pytest.raises(FMICallException) as raised:
        set_debug_logging_raw(d, on, names)
    assert raised.value.status == fmi2Error
    errors = d.errors()
    assert len(errors) == 1 and errors[0].category == ERROR, errors
    assert culprit in errors[0].message, errors[0].message
    assert "known: logEvents" in errors[0].message or "NULL" in culprit
    # the previous setting stands: warnings only (and errors)
    assert exercise(d) == {WARNING, ERROR}
