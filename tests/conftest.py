"""Hypothesis profiles: ``ci`` (loaded when the environment sets ``CI``) and ``dev``
(random, the default).  Choose one explicitly with ``pytest --hypothesis-profile=NAME``.

``ci`` is derandomized and keeps no example database, so every CI run sees the same
examples; ``print_blob`` prints the reproduction blob of a failure.  The number of
examples is set per test (``@settings(max_examples=examples(n))``, chosen so that each
test's classes and modes are all drawn: see the ``event`` statistics with
``--hypothesis-show-statistics``); ``examples`` multiplies it by
``QIGRAPH_EXAMPLES_SCALE`` for a long run.  The whole suite stays under 15 minutes on
two cores with the ``ci`` profile."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, database=None, deadline=None, max_examples=60, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow])
settings.register_profile(
    "dev", deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")
