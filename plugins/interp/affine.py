"""Affine (screen-linear) attribute interpolation, the readable reference:
``a = sum_k b_k a_k`` with the screen barycentrics themselves.  Correct for
orthographic projections (all w equal), visibly wrong under perspective
(textures swim, highlights slide): the textbook's cautionary case (Angel &
Shreiner 7.5.4), kept as a named variant so the error can be measured.
O(P K).

>>> import numpy as np
>>> Reference().interpolate(np.array([[0.5, 0.5, 0.0]]), np.array([[1.0, 0.25, 1.0]]),
...                         np.array([[[0.0], [1.0], [0.0]]])).tolist()
[[0.5]]
"""

import numpy as np


class Reference:
    def weights(self, b, inv_w):
        return b.copy()

    def interpolate(self, b, inv_w, attrs):
        return np.einsum("pk,pkc->pc", b, attrs)
