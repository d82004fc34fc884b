"""Single-input fuzzy system on the sliding variable S (paper section 4.2).

Singleton fuzzifier (eq. 4.1), Gaussian input sets, product inference and the
centre-average defuzzifier (eq. 4.3). With one input the product over inputs is the
membership itself, so the crisp output is

    y = sum_l theta_l mu_l(S) / sum_l mu_l(S) = theta^T phi(S)         (eq. 4.3, 4.15.1)

with the regressor phi_l(S) = mu_l(S) / sum_m mu_m(S) (the phi_l sum to 1) and theta_l the
output singleton centres. Sets are indexed in ascending order of S and named by
:data:`SET_LABELS` (NL N Z P PL), each paired with the output centre of the same name.
"""

from __future__ import annotations

import functools
import math
import operator


def ordered_sum(values) -> float:
    """Left-to-right sum, one rounding per addition, as the C twin adds: ``sum`` of floats
    is compensated since Python 3.12, which would change the last bits."""
    return functools.reduce(operator.add, values, 0.0)


SET_LABELS = ("NL", "N", "Z", "P", "PL")
"""Names of the five sets, ascending in S: negative large, negative, zero, positive, positive
large (the paper's names of the output centres; the input set of each pair has its name)."""

# Below this sum of memberships the ratios lose precision (subnormal floats).
_TINY = 1e-200


def gaussian_membership(x, center, width):
    """Gaussian membership ``exp(-((x - center) / width)**2 / 2)``.

    Parameters
    ----------
    x : float
        Input value.
    center : float
        Centre of the set (membership 1).
    width : float
        Standard deviation of the Gaussian (> 0), in the unit of ``x``.

    Returns
    -------
    float
        Membership degree in (0, 1].
    """
    z = (x - center) / width
    return math.exp(-0.5 * z * z)


class FuzzySystem:
    """Fuzzy system with Gaussian input sets on one input and singleton outputs.

    Parameters
    ----------
    centers : sequence of float
        Centres of the input sets, strictly ascending (NL N Z P PL for five sets).
    widths : sequence of float
        Standard deviations of the input sets (> 0), same length as ``centers``.

    Raises
    ------
    ValueError
        If a centre or width is not finite, a width is not positive, the centres are not
        strictly ascending or the lengths differ.
    """

    def __init__(self, centers, widths):
        centers = tuple(float(c) for c in centers)
        widths = tuple(float(w) for w in widths)
        if len(centers) == 0 or len(centers) != len(widths):
            raise ValueError(f"mf_center ({len(centers)} values) and mf_width "
                             f"({len(widths)} values) must have the same non-zero length")
        for i, (c, w) in enumerate(zip(centers, widths), start=1):
            if not math.isfinite(c):
                raise ValueError(f"mf_center_{i} = {c!r} is not finite")
            if not (math.isfinite(w) and w > 0.0):
                raise ValueError(f"mf_width_{i} = {w!r} must be finite and > 0")
        for i in range(1, len(centers)):
            if not centers[i] > centers[i - 1]:
                raise ValueError(f"mf_center_{i + 1} = {centers[i]!r} must be greater than "
                                 f"mf_center_{i} = {centers[i - 1]!r} (sets ascend in S)")
        self.centers = centers
        self.widths = widths
        self.size = len(centers)
        self._center_scale = tuple((c, 1.0 / w) for c, w in zip(centers, widths))

    def memberships(self, s):
        """Membership degree of ``s`` in every input set, as a tuple."""
        return tuple(gaussian_membership(s, c, w)
                     for c, w in zip(self.centers, self.widths))

    def regressor(self, s):
        """Normalised firing strengths phi(S) (eq. 4.15.1), summing to 1.

        Far outside every set, where the memberships underflow, it is computed relative
        to the strongest set, so it stays a valid regressor instead of 0/0.

        Parameters
        ----------
        s : float
            Sliding variable (finite).

        Returns
        -------
        list of float
        """
        # Called every sample: u * u, not u ** 2 (pow is three times slower).
        strengths = []
        for c, k in self._center_scale:
            u = (s - c) * k
            strengths.append(math.exp(-0.5 * u * u))
        total = ordered_sum(strengths)
        if total < _TINY:
            exponents = [0.5 * ((s - c) * k) ** 2 for c, k in self._center_scale]
            smallest = min(exponents)
            strengths = [math.exp(smallest - x) for x in exponents]
            total = ordered_sum(strengths)
        return [x / total for x in strengths]

    def output(self, theta, s):
        """Centre-average defuzzified output y = theta^T phi(S) (eq. 4.3).

        Parameters
        ----------
        theta : sequence of float
            Output singleton centres, one per input set.
        s : float
            Sliding variable.

        Returns
        -------
        float
        """
        return ordered_sum(map(operator.mul, theta, self.regressor(s)))
