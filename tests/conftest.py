"""Shared fixtures (the reference scenes, as packaged in flypath/data/scenarios) and the
hypothesis profiles.

Hypothesis profiles
    Every property test states its full example count in its ``@settings`` (hypothesis's 100
    where it states none). Two profiles choose how much of it runs:

    * ``ci`` (the default): a tenth of each test's count, at least :data:`CI_MIN_EXAMPLES` (or
      the whole count where it is smaller), so that the suite stays within five minutes on two
      cores;
    * ``nightly``: every test's full count, the long runs.

    Choose one with ``HYPOTHESIS_PROFILE=nightly python -m pytest`` or
    ``python -m pytest --hypothesis-profile=nightly``. Neither profile has a deadline (the
    kernels compile on their first call); both print the blob that reproduces a failure.
"""

from __future__ import annotations

import math
import os

import pytest
from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")
# the command line's children use the compiled kernels, as the suite does: a cold cache (a fresh
# clone in CI) would otherwise send small jobs to the plain kernels and start a background
# warm-up beside the tests (tests/test_warm.py tests that, with this unset)
os.environ.setdefault("FLYPATH_JIT", "on")

from flypath.world import bundled_scenario, bundled_scenario_names  # noqa: E402

CI_FRACTION = 0.1
CI_MIN_EXAMPLES = 20

settings.register_profile("ci", deadline=None, print_blob=True)
settings.register_profile("nightly", deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))  # --hypothesis-profile wins


def ci_examples(written: int) -> int:
    """The examples a test whose ``@settings`` says ``written`` runs under the ``ci`` profile."""
    return min(written, max(CI_MIN_EXAMPLES, math.ceil(written * CI_FRACTION)))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The tests marked ``slow`` first, the others in their order after them; under the ``ci``
    profile, cut each property test to :func:`ci_examples` of its count.

    The slow tests first: pytest-xdist's workers then start them at once and end the run on
    short tests (the cold-cache warm-up test, started last on one worker in a run in collection
    order, kept that worker busy 18 s after the other had finished). ``@settings(max_examples=N)``
    on a test takes precedence over any profile, so the cut is made here, on the settings
    hypothesis keeps on the test function (read when it runs)."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)  # stable
    if settings.get_current_profile_name() != "ci":
        return
    seen: set[int] = set()
    for item in items:
        fn = getattr(getattr(item, "obj", None), "__func__", getattr(item, "obj", None))
        if not getattr(fn, "is_hypothesis_test", False) or id(fn) in seen:
            continue
        seen.add(id(fn))
        own = fn._hypothesis_internal_use_settings  # type: ignore[union-attr]
        fn._hypothesis_internal_use_settings = settings(  # type: ignore[union-attr]
            own, max_examples=ci_examples(own.max_examples))


@pytest.fixture(scope="session")
def medium():
    return bundled_scenario("medium")


@pytest.fixture(scope="session", params=[n for n in bundled_scenario_names()])
def scene(request):
    return bundled_scenario(request.param)


@pytest.fixture
def exit_status():
    """``flypath.cli.main`` as a function of ``argv`` giving the exit status, whether the
    command returns it or argparse exits with it (bad usage, ``--version``)."""
    from flypath.cli import main

    def run(argv):
        try:
            return main(argv)
        except SystemExit as exc:
            return exc.code

    return run
