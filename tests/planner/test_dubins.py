"""Dubins paths: hand-computable maneuvers first, then properties over random poses."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.dubins import length_matrix, pair_lengths, shortest_path
from planner.geometry import Pose

R = 85.0

coord = st.floats(-600, 600, allow_nan=False)
angle = st.floats(0, 2 * math.pi, allow_nan=False, exclude_max=True)
poses = st.builds(Pose, coord, coord, angle)


def test_straight_ahead_is_the_distance():
    path = shortest_path(Pose(0, 0, 0), Pose(250, 0, 0), R)
    assert path.word in ("LSL", "RSR", "LSR", "RSL")
    assert path.length == pytest.approx(250.0)


def test_u_turn_between_opposite_headings_2r_apart_is_pi_r():
    path = shortest_path(Pose(0, 0, 0), Pose(0, 2 * R, math.pi), R)
    assert path.word in ("LSL", "LRL") and path.lengths[1] == pytest.approx(0.0, abs=1e-9)
    assert path.length == pytest.approx(math.pi * R)


def test_lsl_by_formula():
    # left circles at (0, R) and (200 - R, 200): 45° arc, straight between centres, 45° arc
    path = shortest_path(Pose(0, 0, 0), Pose(200, 200, math.pi / 2), 50.0)
    centres = math.hypot(150, 150)
    assert path.word == "LSL"
    assert path.lengths == pytest.approx((50 * math.pi / 4, centres, 50 * math.pi / 4))


def test_reversing_in_place_is_a_ccc_of_seven_thirds_pi_r():
    # circles 2R apart, middle circle 2R from both: 60° + 300° + 60° of turn
    path = shortest_path(Pose(0, 0, 0), Pose(0, 0, math.pi), R)
    assert path.word in ("RLR", "LRL")
    assert path.length == pytest.approx(7 * math.pi / 3 * R)
    assert max(path.lengths) == pytest.approx(5 * math.pi / 3 * R)


def test_reversing_onto_a_close_parallel_line_takes_three_arcs():
    # a goal 20 m to the side and reversed is closer than 2R: no CSC word is shorter than a CCC loop
    q0, q1 = Pose(0, 0, math.pi / 2), Pose(20, 0, -math.pi / 2)
    path = shortest_path(q0, q1, R)
    assert path.word in ("RLR", "LRL")
    assert path.lengths[1] > math.pi * R
    end = path.end
    assert (end.x, end.y) == pytest.approx((20, 0), abs=1e-6)


@settings(max_examples=300, deadline=None)
@given(poses, poses)
def test_length_is_at_least_the_euclidean_distance(q0, q1):
    """To a micrometre: headings within 1e-9 rad count as equal (`_arc`), so an arc of up to R x 1e-9 per part
    may read as no turn; hypothesis found two poses 1.2e-7 m apart given length 0."""
    assert shortest_path(q0, q1, R).length >= math.hypot(q1.x - q0.x, q1.y - q0.y) - 1e-6


@settings(max_examples=300, deadline=None)
@given(poses, poses)
def test_sampled_path_ends_at_the_goal_pose(q0, q1):
    path = shortest_path(q0, q1, R)
    samples = path.sample(1.0)
    assert np.hypot(*np.diff(samples[:, :2], axis=0).T).max() <= 1.0 + 1e-9
    assert samples[-1, :2] == pytest.approx([q1.x, q1.y], abs=1e-6)
    assert math.remainder(samples[-1, 2] - q1.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert samples[0] == pytest.approx([q0.x, q0.y, q0.heading])


@settings(max_examples=300, deadline=None)
@given(poses, poses)
def test_vectorised_matrix_equals_the_geometric_construction(q0, q1):
    expected = shortest_path(q0, q1, R).length
    got = length_matrix(q0.as_array()[None], q1.as_array()[None], R)[0, 0]
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-5)


@settings(max_examples=300, deadline=None)
@given(poses, poses)
def test_flown_backwards_a_dubins_path_is_one_from_the_reversed_goal(q0, q1):
    """The symmetric (endpoint) GTSP formulation rests on this."""
    back = shortest_path(Pose(q1.x, q1.y, q1.heading + math.pi), Pose(q0.x, q0.y, q0.heading + math.pi), R)
    assert back.length == pytest.approx(shortest_path(q0, q1, R).length, rel=1e-9, abs=1e-6)


def test_matrix_and_pairwise_forms_agree_on_many_poses():
    rng = np.random.default_rng(7)
    a = np.column_stack([rng.uniform(-500, 500, (40, 2)), rng.uniform(0, 2 * math.pi, 40)])
    b = np.column_stack([rng.uniform(-500, 500, (30, 2)), rng.uniform(0, 2 * math.pi, 30)])
    m = length_matrix(a, b, R)
    i, j = np.meshgrid(np.arange(40), np.arange(30), indexing="ij")
    assert pair_lengths(a[i.ravel()], b[j.ravel()], R) == pytest.approx(m.ravel())
    scalar = [shortest_path(Pose(*a[k]), Pose(*b[m_]), R).length for k, m_ in ((0, 0), (5, 7), (39, 29))]
    assert [m[0, 0], m[5, 7], m[39, 29]] == pytest.approx(scalar)


def test_non_positive_radius_is_refused():
    with pytest.raises(ValueError, match="radius"):
        shortest_path(Pose(0, 0, 0), Pose(1, 1, 0), 0.0)
