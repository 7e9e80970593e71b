"""One failed check, as ``qpbench check`` prints it and the pytest plugin reports it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Finding:
    """One failed check: who, on what, which field, the value and the limit it broke."""

    solver: str
    problem: str
    field: str
    value: str
    limit: str

    def __str__(self) -> str:
        return f"FAIL {self.solver} on {self.problem}: {self.field} = {self.value} (limit {self.limit})"

    def as_dict(self) -> dict[str, str]:
        """The fields by name (JSON, JUnit)."""
        return {"solver": self.solver, "problem": self.problem, "field": self.field, "value": self.value,
                "limit": self.limit}  # fmt: skip
