import pytest

from bioloid_gait.course.ismpc_trials import load_parameters
from bioloid_gait.tools.ismpc_posture import walking_posture_com


def test_the_parameter_file_carries_the_urdfs_com_at_the_walking_posture():
    params = load_parameters()
    got = walking_posture_com(params["ismpc_walker"]["hip_height"])
    planner, walker = params["ismpc_planner"], params["ismpc_walker"]
    assert planner["h_com"] == pytest.approx(got["h_com"], abs=2e-3)
    for axis in "xyz":
        assert planner[f"com_offset_{axis}"] == pytest.approx(got[f"com_offset_{axis}"], abs=2e-3)
    assert walker["com_offset_x"] == planner["com_offset_x"] and walker["com_offset_y"] == planner["com_offset_y"]
    # a lower stance lowers the CoM by the same amount, to within the legs' share of the mass
    lower = walking_posture_com(params["ismpc_walker"]["hip_height"] - 0.01)
    assert 0.004 < got["h_com"] - lower["h_com"] < 0.011


def test_a_posture_outside_the_table_is_refused():
    with pytest.raises(ValueError):
        walking_posture_com(0.5)
