"""Shared test settings: hypothesis profiles (CI runs the "ci" profile)."""

import os

from hypothesis import HealthCheck, settings

# CI: the same examples every run (derandomized, no example database), so that a red
# build is reproducible and not the luck of a draw; a failure prints its blob.
settings.register_profile("ci", max_examples=40, deadline=None, derandomize=True,
                          database=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
