"""Suite-wide hooks.  The engine-marker check and the intended-skip list: tests/suite_policy.py."""

from suite_policy import (
    pytest_runtest_logreport,
    pytest_runtest_protocol,
    pytest_sessionfinish,
    pytest_terminal_summary,
)

__all__ = ["pytest_runtest_logreport", "pytest_runtest_protocol", "pytest_sessionfinish", "pytest_terminal_summary"]
