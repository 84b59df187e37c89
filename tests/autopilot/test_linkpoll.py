"""Card: the autopilot waiting for the next step polls while steps come quickly and sleeps while they do not."""

from __future__ import annotations

import socket

import pytest

from harness.autopilot.linkpoll import MAX_SLEEPS, LinkPoll


@pytest.fixture
def link():
    a, b = socket.socketpair()
    yield a, b
    a.close()
    b.close()


def test_an_answer_already_on_the_link_is_found_by_the_poll(link):
    near, far = link
    far.send(b"x")
    assert LinkPoll().ready([near]) == [near]


def test_an_unanswered_poll_makes_the_next_waits_sleep_twice_as_often_after_each_miss(link):
    near, _far = link
    poll = LinkPoll(budget_s=0.0005)
    pattern = []
    for _ in range(12):
        polled_before = poll._sleeps_left == 0
        assert poll.ready([near]) == []
        pattern.append("poll" if polled_before else "sleep")
    # miss, 1 sleep, miss, 2 sleeps, miss, 4 sleeps, miss, ...
    assert pattern == ["poll", "sleep", "poll", "sleep", "sleep", "poll", "sleep", "sleep", "sleep", "sleep",
                       "poll", "sleep"]


def test_an_answered_poll_makes_polling_the_rule_again(link):
    near, far = link
    poll = LinkPoll(budget_s=0.0005)
    for _ in range(7):  # misses: 1, 2 and 4 sleeps
        poll.ready([near])
    assert poll._sleeps_after_miss == 8
    while poll._sleeps_left:
        poll.ready([near])
    far.send(b"x")
    assert poll.ready([near]) == [near]
    near.recv(1)
    assert poll.ready([near]) == []  # a miss after an answer sleeps once, not eight times
    assert poll._sleeps_left == 1


def test_the_backoff_is_bounded(link):
    near, _far = link
    poll = LinkPoll(budget_s=0.0001)
    for _ in range(20 * MAX_SLEEPS):
        poll.ready([near])
    assert poll._sleeps_after_miss == MAX_SLEEPS


def test_a_zero_budget_never_polls(link):
    near, far = link
    far.send(b"x")
    assert LinkPoll(budget_s=0.0).ready([near]) == []
