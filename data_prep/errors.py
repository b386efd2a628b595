"""The one exception type the data stage raises for bad input."""

from __future__ import annotations

from pathlib import Path

from deepcurrents.errors import DeepCurrentsError


class DataPrepError(DeepCurrentsError):
    """Bad input for the data stage. The message names the file (or item) and the problem.

    Raised before anything is written, so a failing run never touches a prepared category.
    """

    def __init__(self, where: str | Path, problem: str):
        self.where = str(where)
        self.problem = problem
        super().__init__(f"{self.where}: {problem}")
