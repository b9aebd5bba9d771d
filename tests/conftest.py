"""Suite-wide hooks.  The engine-marker check and the intended-skip list: tests/suite_policy.py."""

from suite_policy import (
    pytest_runtest_protocol,  # noqa: F401  (pytest hooks)
)
