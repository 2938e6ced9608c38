"""The route's projection, and the last projection it remembers."""
import numpy as np

from neurosim.route import Route


def test_project_by_hand_and_the_remembered_projection():
    route = Route([[0, 0], [100, 0], [100, 100], [0, 100]], closed=True)
    xy = np.array([[50.0, -3.0], [104.0, 30.0]])
    # (50, -3): 3 from the first segment at s = 50; (104, 30): 4 from the second at s = 100 + 30
    dist, s = route.project(xy)
    np.testing.assert_allclose(dist, [3.0, 4.0])
    np.testing.assert_allclose(s, [50.0, 130.0])
    again = route.project(xy.copy())                       # the same points: the remembered results
    assert np.array_equal(again[0], dist) and np.array_equal(again[1], s)
    again[0][:] = -1.0                                     # copies: the caller may write into them
    assert np.array_equal(route.project(xy)[0], [3.0, 4.0])
    xy[0, 0] = 20.0                                        # other points (in the same array): computed
    np.testing.assert_allclose(route.project(xy)[1], [20.0, 130.0])
    np.testing.assert_allclose(route.project(xy[:1])[1], [20.0])          # another shape
