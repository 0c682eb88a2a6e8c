"""The project's exceptions.

Bad input always raises a subclass of :class:`InputError` (itself a
``ValueError``) whose message names the offending argument and the problem;
nothing in the workbench answers bad input with a crash, a hang or garbage.
"""


class WorkbenchError(Exception):
    """Base class of every error the workbench raises on purpose."""


class InputError(WorkbenchError, ValueError):
    """An argument is malformed: wrong dtype or shape, non-finite, out of range.

    ``argument`` names the offending input (``"segments"``, ``"window"``,
    ``"seed"`` ...) so callers and tests can check which input was refused.
    """

    def __init__(self, argument: str, problem: str):
        self.argument = argument
        self.problem = problem
        super().__init__(f"{argument}: {problem}")


class SceneError(InputError):
    """A scene file is malformed; ``argument`` is the dotted key (``items[3].colour``)."""


class UnknownVariantError(WorkbenchError, KeyError):
    """A variant or stage id that the registry does not know."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class VariantUnavailableError(WorkbenchError, RuntimeError):
    """A variant was asked to run but its requirements are missing."""
