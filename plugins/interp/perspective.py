"""Perspective-correct attribute interpolation, the readable reference
(Angel & Shreiner 7.5.4; Heckbert & Moreton 1991).

A clip-space-linear attribute a is not linear in screen space, but a/w and
1/w are.  With screen barycentrics b_k and inv_w_k = 1/w_k of the three
vertices, the weights are ``lambda_k = b_k inv_w_k / sum_j b_j inv_w_j`` and
``a = sum_k lambda_k a_k``.  O(P K).  P = 0 gives empty arrays.

>>> import numpy as np
>>> Reference().interpolate(np.array([[0.5, 0.5, 0.0]]), np.array([[1.0, 0.25, 1.0]]),
...                         np.array([[[0.0], [1.0], [0.0]]])).tolist()
[[0.2]]
"""

import numpy as np

from workbench.stages.interp import perspective_weights


class Reference:
    def weights(self, b, inv_w):
        return perspective_weights(b, inv_w)

    def interpolate(self, b, inv_w, attrs):
        lam = self.weights(b, inv_w)
        return np.einsum("pk,pkc->pc", lam, attrs)
