import math

import pytest

from bioloid_gait.fnac.cool_down import CoolDown


def test_a_rest_starts_above_the_first_threshold_and_ends_below_the_second():
    c = CoolDown(above=60.0, to=50.0)
    assert not c.needs_rest() and c.rested() and c.hottest() is None  # nothing read yet
    c.observe("l_knee", 58.0)
    c.observe("r_knee", math.nan)  # not read: ignored
    assert not c.needs_rest()
    c.observe("r_knee", 61.0)
    assert c.needs_rest() and c.hottest() == ("r_knee", 61.0)
    c.observe("r_knee", 55.0)  # cooling: not rested while any servo is above 50
    assert not c.needs_rest() and not c.rested()
    c.observe("r_knee", 49.0)
    c.observe("l_knee", 50.0)
    assert c.rested()


def test_zero_never_rests_and_bad_thresholds_are_refused():
    c = CoolDown(above=0.0, to=0.0)
    c.observe("l_knee", 90.0)
    assert not c.needs_rest()
    for bad in (dict(above=50.0, to=60.0), dict(above=math.inf), dict(to=-1.0)):
        with pytest.raises(ValueError):
            CoolDown(**bad)
