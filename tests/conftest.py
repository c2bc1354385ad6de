"""Hypothesis profiles: ``ci`` (derandomized, loaded when the environment sets ``CI``)
and ``dev`` (random, the default).  Choose one explicitly with
``pytest --hypothesis-profile=NAME``."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, deadline=None, max_examples=60, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow])
settings.register_profile(
    "dev", deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")
