import pytest

from biped_sim_bridge.lockstep import LockStep, Offer, step_cycle

MS = 1_000_000


def _run(lock: LockStep, dt_ns: float, steps: int) -> list[int]:
    """The stop instants (ns, rounded as the bridge stamps them) over ``steps`` physics steps."""
    stops = []
    for s in range(1, steps + 1):
        t = round(s * dt_ns)
        if lock.is_stop(t):
            lock.arrive(t)
            stops.append(t)
            lock.leave()
    return stops


def test_stops_at_the_first_step_at_or_after_each_multiple():
    stops = _run(LockStep(20 * MS), 1e9 / 240, 48)  # 20 ms at 240 Hz: 4.8 steps per stop
    assert [round(t / (1e9 / 240)) for t in stops] == [5, 10, 15, 20, 24, 29, 34, 39, 44, 48]
    assert all(k * 20 * MS <= t < k * 20 * MS + 1e9 / 240 for k, t in enumerate(stops, 1))


def test_a_whole_number_of_steps_stops_exactly_on_the_multiples():
    assert _run(LockStep(20 * MS), 1e6, 100) == [20 * MS, 40 * MS, 60 * MS, 80 * MS, 100 * MS]


@pytest.mark.parametrize(("period", "rate", "cycle"), [(0.02, 240.0, 5), (0.02, 1000.0, 1), (0.01, 240.0, 5),
                                                       (1 / 48, 240.0, 1), (0.025, 240.0, 1), (0.015, 1000.0, 1)])
def test_step_cycle_is_where_the_pattern_of_steps_repeats(period, rate, cycle):
    assert step_cycle(period, rate) == cycle


@pytest.mark.parametrize(("period", "rate", "every", "cycle"), [(0.0125, 240.0, 2, 2), (0.0125, 240.0, 3, 1),
                                                                (0.0125, 240.0, 4, 4), (0.02, 240.0, 2, 5),
                                                                (0.02, 240.0, 8, 5), (0.02, 240.0, 7, 35),
                                                                (0.025, 240.0, 2, 1)])
def test_step_cycle_also_waits_for_the_publications_to_start_again(period, rate, every, cycle):
    # 12.5 ms at 240 Hz is 3 steps a stop; a state published every 2nd step repeats its phase every 2 stops
    # (6 steps): a trial started at the stop of step 3 would see its states one step earlier than one at step 6
    assert step_cycle(period, rate, every) == cycle
    steps = round(cycle * period * rate)
    assert steps % every == 0 and abs(cycle * period * rate - steps) < 1e-9


def test_aligned_stops_are_every_cycle_th_multiple():
    lock = LockStep(20 * MS, cycle=5)
    aligned = []
    for s in range(1, 121):
        t = round(s * 1e9 / 240)
        if lock.is_stop(t):
            lock.arrive(t)
            aligned.append(lock.aligned)
            lock.leave()
    assert aligned == [k % 5 == 0 for k in range(1, 26)]  # at 0.1, 0.2, ... s


def test_a_stop_takes_its_own_instant_or_an_unstamped_command_and_drops_the_rest():
    lock = LockStep(20 * MS)
    assert lock.offer("early", 20 * MS) == Offer.STALE  # no stop yet: an instant that is not the present stop
    assert lock.offer("unstamped", 0) == Offer.QUEUED
    lock.arrive(20 * MS)
    assert lock.ready and lock.commands == ["unstamped"]  # the queued one became this stop's
    assert lock.offer("late", 0 * MS + 1) == Offer.STALE
    assert lock.offer("mine", 20 * MS) == Offer.TAKEN
    assert lock.leave() == ["unstamped", "mine"] and not lock.at_stop
    lock.arrive(40 * MS)
    assert not lock.ready
    assert lock.offer("for the last stop", 20 * MS) == Offer.STALE and not lock.ready


def test_consume_ends_the_stop_without_its_command():
    lock = LockStep(20 * MS)
    lock.arrive(20 * MS)
    lock.offer("cmd", 20 * MS)
    lock.consume()
    assert not lock.at_stop and not lock.ready
    assert lock.is_stop(40 * MS) and not lock.is_stop(39 * MS)  # the next stop is the next multiple


def test_bad_settings_are_refused():
    with pytest.raises(ValueError):
        LockStep(0)
    with pytest.raises(ValueError):
        LockStep(20 * MS, cycle=0)
