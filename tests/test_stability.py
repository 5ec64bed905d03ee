import numpy as np
import pytest

from hexdyn import InputError
from hexdyn.stability import convex_hull_2d, stability_margin, stability_over_time

SQUARE = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [0.0, 0.0]])


def test_hull_drops_interior_points_and_is_counter_clockwise():
    hull = convex_hull_2d(SQUARE)
    assert len(hull) == 4
    x, y = hull[:, 0], hull[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(4.0)  # positive: counter-clockwise


@pytest.mark.parametrize(
    ("point", "expected"),
    [((0.0, 0.0), 1.0), ((0.5, 0.2), 0.5), ((2.0, 0.0), -1.0), ((2.0, 2.0), -np.sqrt(2.0))],
)
def test_margin_is_the_signed_distance_to_the_boundary(point, expected):
    assert stability_margin(np.array(point), SQUARE) == pytest.approx(expected)


def test_margin_of_a_tripod_triangle_against_the_inradius():
    # equilateral triangle of side s: inradius s / (2 sqrt 3), centroid inside
    s = 0.3
    tri = np.array([[0.0, 0.0], [s, 0.0], [s / 2, s * np.sqrt(3) / 2]])
    centroid = tri.mean(axis=0)
    assert stability_margin(centroid, tri) == pytest.approx(s / (2 * np.sqrt(3)))


def test_two_feet_give_no_positive_margin():
    line = np.array([[0.0, -1.0], [0.0, 1.0]])
    assert stability_margin(np.array([0.0, 0.0]), line) == 0.0
    assert stability_margin(np.array([0.3, 0.0]), line) == pytest.approx(-0.3)


def test_over_time_reports_the_unstable_times():
    t = np.array([0.0, 1.0, 2.0])
    feet = np.broadcast_to(
        np.array([[1.0, 1.0, 0], [-1.0, 1.0, 0], [-1.0, -1.0, 0], [1.0, -1.0, 0]]), (3, 4, 3)
    )
    com = np.array([[0.0, 0.0, 0.1], [3.0, 0.0, 0.1], [0.0, 0.0, 0.1]])
    contact = np.array([[True] * 4, [True] * 4, [True, True, False, False]])
    report = stability_over_time(t, com, feet, contact)
    np.testing.assert_allclose(report.margin_m, [1.0, -2.0, -1.0])  # 2 feet: distance to y = 1
    np.testing.assert_array_equal(report.unstable_times_s, [1.0, 2.0])
    with pytest.raises(InputError, match=r"contact must have shape \(3, 4\)"):
        stability_over_time(t, com, feet, contact[:, :2])


@pytest.mark.parametrize("k", [1, 2, 3, 4, 6])
def test_margins_of_a_contact_group_equal_one_hull_per_sample(k):
    from hexdyn.stability import contact_groups, support_margins

    rng = np.random.default_rng(k)
    n = 120
    com = rng.uniform(-0.3, 0.3, (n, 3))
    feet = rng.uniform(-0.3, 0.3, (n, 6, 3))
    feet[:20, :, 0] = 0.05  # every foot on one line
    feet[20:40, :, :2] = feet[20:40, :1, :2]  # every foot at one point
    com[40:60, :2] = feet[40:60, 0, :2]  # the centre of mass on a foot
    contact = np.zeros((n, 6), dtype=bool)
    contact[:, :k] = True
    groups = contact_groups(contact)
    margins = support_margins(com, feet, contact, groups=groups)
    for i in range(n):
        expected = stability_margin(com[i, :2], feet[i, :k, :2])
        assert margins[i] == pytest.approx(expected, abs=1e-12)


def _random_support(n=6, seed=0):
    rng = np.random.default_rng(seed)
    com = rng.uniform(-0.1, 0.1, (n, 3))
    feet = rng.uniform(-0.3, 0.3, (n, 6, 3))
    return com, feet, np.ones((n, 6), dtype=bool)


def test_margins_of_a_non_finite_centre_of_mass_are_nan():
    from hexdyn.stability import support_margins

    com, feet, contact = _random_support()
    com[1, 0] = np.nan
    margins = support_margins(com, feet, contact)
    expected = stability_over_time(np.arange(6.0), com, feet, contact).margin_m
    assert np.isnan(expected[1])  # the one-hull-per-sample margin
    np.testing.assert_allclose(margins, expected, rtol=0, atol=1e-12)  # NaN where it is NaN


@pytest.mark.parametrize(
    "where", [("com", (2, 0), np.inf), ("feet", (3, 4, 1), np.nan), ("feet", (4, 0, 0), -np.inf)]
)
def test_margins_of_non_finite_support_are_nan(where):
    from hexdyn.stability import support_margins

    com, feet, contact = _random_support()
    name, index, value = where
    (com if name == "com" else feet)[index] = value
    margins = support_margins(com, feet, contact)
    bad = index[0]
    assert np.isnan(margins[bad])
    good = np.arange(6) != bad
    for i in np.flatnonzero(good):
        assert margins[i] == pytest.approx(stability_margin(com[i, :2], feet[i, :, :2]), abs=1e-12)


def test_margins_ignore_what_they_do_not_read():
    """Heights, swing feet and the feet of a sample with no support do not make NaN."""
    from hexdyn.stability import support_margins

    com, feet, contact = _random_support()
    com[0, 2] = np.nan  # a height
    feet[1, 2, 2] = np.nan
    contact[2, 5] = False
    feet[2, 5, 0] = np.nan  # a swing foot
    contact[3] = False
    com[3, 0] = np.nan  # no foot down: -inf, as one hull per sample gives
    margins = support_margins(com, feet, contact)
    expected = stability_over_time(np.arange(6.0), com, feet, contact).margin_m
    np.testing.assert_allclose(margins, expected, rtol=0, atol=1e-12)
    assert margins[3] == -np.inf


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("com_xy", r"com_world must have shape \(N, 3\), got \(6, 2\)"),
        ("few_legs", r"contact must have shape \(6, 4\).*\(6, 4, 3\), got \(6, 6\)"),
        ("few_samples", r"foot_positions_world must have shape .*\(6, n_legs, 3\).*\(5, 6, 3\)"),
        ("contact", r"contact must have shape \(6, 6\).*got \(6, 4\)"),
        ("groups", r"groups name samples 0 to 6 and legs 0 to 6.*6 samples and 6 legs"),
    ],
)
def test_margins_check_their_shapes(case, match):
    from hexdyn.stability import contact_groups, support_margins

    com, feet, contact = _random_support()
    groups = None
    if case == "com_xy":
        com = com[:, :2]
    elif case == "few_legs":
        feet = feet[:, :4]
    elif case == "few_samples":
        feet = feet[:5]
    elif case == "contact":
        contact = contact[:, :4]
    else:
        groups = contact_groups(np.ones((7, 7), dtype=bool))
    with pytest.raises(InputError, match=match):
        support_margins(com, feet, contact, groups=groups)


@pytest.mark.parametrize(
    ("legs", "rows", "match"),
    [
        ([0, 1, 2], [-1, 0], r"groups name samples -1 to 0 and legs 0 to 2"),
        ([0, -2, 3], [1, 2], r"groups name samples 1 to 2 and legs -2 to 3"),
        ([0, 1, 2], [5, 6], r"groups name samples 5 to 6 and legs 0 to 2"),
        ([4, 6], [0], r"groups name samples 0 to 0 and legs 4 to 6"),
    ],
)
def test_margins_reject_groups_outside_the_samples_and_legs(legs, rows, match):
    from hexdyn.stability import support_margins

    com, feet, contact = _random_support()
    for groups in ([(np.array(legs), np.array(rows))], [(legs, rows)]):
        with pytest.raises(InputError, match=match + r".*6 samples and 6 legs of contact"):
            support_margins(com, feet, contact, groups=groups)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_one_margin_of_non_finite_input_is_nan_and_agrees_with_the_batched_margins(bad):
    from hexdyn.stability import support_margins

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert np.isnan(stability_margin(np.array([bad, 0.5]), square))
    feet = square.copy()
    feet[2, 0] = bad
    assert np.isnan(stability_margin(np.array([0.5, 0.5]), feet))
    assert stability_margin(np.array([bad, 0.5]), np.zeros((0, 2))) == -np.inf
    com = np.array([[bad, 0.5, 0.3], [0.5, 0.5, 0.3]])
    feet_world = np.zeros((2, 4, 3))
    feet_world[:, :, :2] = square
    feet_world[1, 2, 0] = bad
    batched = support_margins(com, feet_world, np.ones((2, 4), dtype=bool))
    assert np.isnan(batched).all()


def test_support_sets_hold_every_sample_once_with_its_legs():
    from hexdyn.stability import contact_groups, support_sets

    rng = np.random.default_rng(3)
    contact = rng.random((200, 6)) < 0.5
    sets = support_sets(contact_groups(contact), 200, 6)
    rows = np.sort(np.concatenate([rows for rows, _ in sets]))
    np.testing.assert_array_equal(rows, np.arange(200))
    assert [legs.shape[1] for _, legs in sets] == sorted({int(k) for k in contact.sum(axis=1)})
    for rows, legs in sets:
        for row, row_legs in zip(rows, legs, strict=True):
            np.testing.assert_array_equal(row_legs, np.flatnonzero(contact[row]))


def test_polygons_built_once_give_the_margins_of_every_point():
    from hexdyn.stability import support_margins, support_polygons

    rng = np.random.default_rng(4)
    n = 300
    feet = rng.uniform(-0.3, 0.3, (n, 6, 3))
    contact = rng.random((n, 6)) < 0.6
    feet[:10, 0, 1] = np.nan
    polygons = support_polygons(feet, contact)
    for _ in range(2):
        point = rng.uniform(-0.3, 0.3, (n, 3))
        point[10:15, 0] = np.inf
        shared = support_margins(point, feet, contact, polygons=polygons)
        np.testing.assert_array_equal(shared, support_margins(point, feet, contact))
        for i in range(0, n, 7):
            expected = stability_margin(point[i, :2], feet[i, contact[i], :2])
            if np.isnan(expected):
                assert np.isnan(shared[i])
            else:
                assert shared[i] == pytest.approx(expected, abs=1e-12)
    with pytest.raises(InputError, match="polygons are of 300 samples, com_world of 299"):
        support_margins(point[:299], feet[:299], contact[:299], polygons=polygons)
