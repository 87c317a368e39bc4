"""naodyn.dynamics.contact.polygon_margin against distances worked out by hand on the unit square."""

from __future__ import annotations

import numpy as np

from naodyn.dynamics import contact

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_margin_inside_beside_an_edge_and_beyond_a_corner():
    """Inside: the distance to the nearest edge; outside beside an edge: minus the distance to that edge; outside
    beyond a corner: minus the distance to the corner (3-4-5: 0.5), not to an edge's line (0.3 or 0.4). Sums of a
    few products of numbers below 2: a few ulp, 1e-12 is far above."""
    points = np.array([[0.25, 0.5], [0.5, -0.2], [1.3, 1.4], [-0.3, -0.4], [np.nan, 0.0]])
    margin = contact.polygon_margin(points, SQUARE)
    np.testing.assert_allclose(margin[:4], [0.25, -0.2, -0.5, -0.5], atol=1e-12)
    assert np.isnan(margin[4])
