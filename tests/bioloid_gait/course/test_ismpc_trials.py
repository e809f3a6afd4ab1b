import pytest

from bioloid_gait.course.ismpc_trials import IsmpcWalk, Push, WalkLog


@pytest.fixture(scope="module")
def walks():
    made = []

    def make(**kw):
        made.append(IsmpcWalk(**kw))
        return made[-1]
    yield make
    for w in made:
        w.close()


def test_the_cores_walk_forward_on_a_command_and_the_same_seed_walks_the_same(walks):
    log = WalkLog()
    a = walks(seed=3, adapt=False).run(command=(0.114, 0.0, 0.0), until=4.0, log=log)
    assert not a["fallen"] and a["base"][0] > 0.15
    assert log.com[-1][0] > 0.2  # the plan's CoM went on ahead: 4 cm per step from 1.1 s
    b = walks(seed=3, adapt=False).run(command=(0.114, 0.0, 0.0), until=4.0)
    assert a["base"] == b["base"] and a["yaw"] == b["yaw"]
    solve = a["solve_ms"]
    assert len(solve) >= 300 and max(solve) < 50.0


def test_a_walk_reused_after_a_fall_starts_again_from_its_own_start(walks):
    w = walks(seed=0, adapt=False)
    fell = w.run(command=(0.114, 0.0, 0.0), push=Push((0.0, 30.0, 0.0), 2.0, 0.1), until=5.0)
    assert fell["fallen"] and fell["time"] < 5.0  # 3 N s sideways
    again = w.run(command=(0.0, 0.0, 0.0), until=1.5)  # standing: the clock of the walk starts at 0 again
    assert not again["fallen"] and abs(again["time"] - 1.5) < 0.02 and abs(again["base"][0]) < 0.03


def test_walks_on_one_instance_compare_whatever_ran_before(walks):
    # a bisection over push sizes runs dozens of walks on one world: each must start as the seed's first
    w = walks(seed=2, adapt=True)
    push = Push((0.0, 3.0, 0.0), 2.0, 0.1)
    first = w.run(command=(0.114, 0.0, 0.0), push=push, until=3.0)
    w.run(command=(0.114, 0.0, 0.0), push=Push((5.0, 0.0, 0.0), 1.5, 0.1), until=2.5)
    again = w.run(command=(0.114, 0.0, 0.0), push=push, until=3.0)
    assert first["base"] == again["base"] and first["yaw"] == again["yaw"]
    assert first["adaptations"] == again["adaptations"]
