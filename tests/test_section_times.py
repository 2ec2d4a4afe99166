"""The time of each section of a command (issue 31, :class:`safesep.engine.progress.SectionTimes`):
every moment in exactly one section, a part timed on its own returns to the section it interrupted,
and nothing is timed without a current timer. Only sums and order are checked, never a duration."""

import pytest

from safesep.engine.progress import SectionTimes, Steps, current_times, section


def test_each_moment_is_in_one_section_and_a_part_returns_to_the_step_it_interrupted():
    with SectionTimes() as times:
        assert current_times() is times
        steps = Steps(3, enabled=False, times=times)
        steps("a")
        with section("part"):
            with section("inner"):
                pass
        steps("b")
        steps("a")  # started twice: adds up
        steps.close()
    assert current_times() is None
    got = times.to_dict()
    assert list(got["sections"]) == ["a", "part", "inner", "b"]
    assert times._sections["a"][2] == 3  # two steps and the return from the part
    assert got["wall_s"] == pytest.approx(sum(v["wall_s"] for v in got["sections"].values()))
    assert got["cpu_s"] == pytest.approx(sum(v["cpu_s"] for v in got["sections"].values()))
    assert times._current is None


def test_without_a_current_timer_a_section_times_nothing():
    times = SectionTimes()
    with section("nowhere"):
        pass
    assert times.to_dict() == {"sections": {}, "wall_s": 0.0, "cpu_s": 0.0}


def test_a_section_that_still_runs_counts_up_to_now():
    times = SectionTimes()
    times.start("running")
    first = times.to_dict()["sections"]["running"]["wall_s"]
    assert times.to_dict()["sections"]["running"]["wall_s"] >= first >= 0.0
