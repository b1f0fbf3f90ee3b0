"""Error types. Every user-facing failure is a :class:`PcoptError` whose message names
the source (file), the field and the reason; the CLI prints it without a traceback."""
from __future__ import annotations


class PcoptError(Exception):
    """Base of all errors pcopt reports to a user."""


class InputError(PcoptError, ValueError):
    """Bad input: names the source (a file or an object), the field and the reason."""

    def __init__(self, *, field: str, reason: str, source: str | None = None):
        self.field = field
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {reason}")

    def within(self, *, source: str | None = None, prefix: str = "") -> "InputError":
        """The same error re-addressed: ``source`` (file) set, ``prefix`` put before the field."""
        return InputError(field=f"{prefix}{self.field}", reason=self.reason,
                          source=source if source is not None else self.source)


class SimulationError(PcoptError, RuntimeError):
    """A simulation that could not produce valid results (diverged, unphysical state)."""

    def __init__(self, reason: str, *, time: float | None = None, position: float | None = None):
        self.reason = reason
        self.time = time
        self.position = position
        at = []
        if time is not None:
            at.append(f"t = {time:.4f} s")
        if position is not None:
            at.append(f"pantograph at x = {position:.2f} m")
        super().__init__(reason + (f" ({', '.join(at)})" if at else ""))


def require(condition: bool, *, field: str, reason: str) -> None:
    """Raise :class:`InputError` for ``field`` unless ``condition`` holds (never a bare assert)."""
    if not condition:
        raise InputError(field=field, reason=reason)
