"""Card: the autopilot waiting for the next step polls while steps come quickly and sleeps while they do not.

A wait that sleeps does not look at the link (the caller then sleeps in select), so a step already waiting there
is not returned by it: that is how these cards tell a sleeping wait from a polling one."""

from __future__ import annotations

import socket

import pytest

from harness.autopilot.linkpoll import MAX_SLEEPS, LinkPoll

BUDGET_S = 0.0005


@pytest.fixture
def link():
    near, far = socket.socketpair()
    yield near, far
    near.close()
    far.close()


def waits_until_polled(poll: LinkPoll, near: socket.socket, far: socket.socket) -> int:
    """Puts a step on the link and counts the waits that sleep before one polls and finds it; takes the step."""
    far.send(b"x")
    sleeps = 0
    while poll.ready(near) != [near] and sleeps <= 4 * MAX_SLEEPS:
        sleeps += 1
    near.recv(1)
    return sleeps


def test_a_step_already_on_the_link_is_found_by_the_poll(link):
    near, far = link
    far.send(b"x")
    assert LinkPoll().ready(near) == [near]


def test_each_unanswered_poll_doubles_the_waits_that_sleep_after_it(link):
    near, far = link
    poll = LinkPoll(BUDGET_S)
    assert poll.ready(near) == []  # miss: the next wait sleeps
    assert poll.ready(near) == []  # (sleeps)
    assert poll.ready(near) == []  # miss: two sleep
    assert poll.ready(near) == [] and poll.ready(near) == []
    assert poll.ready(near) == []  # miss: four sleep
    assert waits_until_polled(poll, near, far) == 4


def test_an_answered_poll_halves_the_sleeps_after_the_next_miss(link):
    near, far = link
    poll = LinkPoll(BUDGET_S)
    for _ in range(6):  # misses with 1, 2 and 4 sleeps after them: 8 after the next miss
        poll.ready(near)
    assert waits_until_polled(poll, near, far) == 4  # the answer halves 8 to 4
    assert poll.ready(near) == []  # a miss
    assert waits_until_polled(poll, near, far) == 4


def test_a_ground_station_datagram_ends_a_poll_but_does_not_count_as_the_simulators_answer(link):
    near, far = link
    gcs_near, gcs_far = socket.socketpair()
    with gcs_near, gcs_far:
        poll = LinkPoll(BUDGET_S)
        assert poll.ready(near, [gcs_near]) == []  # miss: 1 sleep, 2 after the next miss
        assert poll.ready(near, [gcs_near]) == []  # (sleeps)
        gcs_far.send(b"g")
        assert poll.ready(near, [gcs_near]) == [gcs_near]
        gcs_near.recv(1)
        assert poll.ready(near, [gcs_near]) == []  # a miss: still two sleep, the datagram halved nothing
        assert waits_until_polled(poll, near, far) == 2


def test_the_sleeps_after_a_miss_are_bounded(link):
    near, far = link
    poll = LinkPoll(0.0001)
    for _ in range(20 * MAX_SLEEPS):  # unbounded, the sleeps still to come here would be several thousand
        poll.ready(near)
    assert waits_until_polled(poll, near, far) <= MAX_SLEEPS


def test_a_zero_budget_never_polls(link):
    near, far = link
    far.send(b"x")
    assert LinkPoll(budget_s=0.0).ready(near) == []
