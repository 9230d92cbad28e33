"""The plugin example's own conformance suite, as a plugin author would write it.

One pytest test per conformance check, through
:func:`estimators.checks.parametrize_with_checks`, with the default
thresholds every third-party class gets.
"""

from pantobench_example import LeastSquaresInertia

from pantobench.estimators.checks import parametrize_with_checks


@parametrize_with_checks([LeastSquaresInertia])
def test_conformance(check):
    check()
