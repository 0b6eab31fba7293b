"""The one exception type users see for bad input."""


class ScenarioError(ValueError):
    """An invalid scenario, thrust curve or sweep definition.

    The message always names the field, the offending value and what is allowed, so the CLI
    can print it as it is, without a traceback.
    """


def check(condition: bool, field: str, value, allowed: str) -> None:
    """Raise ScenarioError naming `field`, `value` and `allowed` unless `condition` holds."""
    if not condition:
        raise ScenarioError(f"{field} = {value!r} is invalid: must be {allowed}")


class UnavailableError(RuntimeError):
    """Something the user asked for is not available on this machine (a GPU backend, say).

    Like ScenarioError, the CLI prints its message as one line and exits with status 2."""
