import matplotlib
import pytest

matplotlib.use("Agg")

#: Intervals of the coarse meshes the tests solve named problems on, one count per sport:
#: enough for the properties the tests check (monotone distances, one optimum reached two
#: ways, bounds that hold), not for the reference numbers in results/.
COARSE_INTERVALS = {"jumper": 20, "skier": 10}


@pytest.fixture(scope="session")
def coarse():
    """``coarse(model)``: the ``--set`` overrides that put a named problem of ``model``
    ("jumper" or "skier") on the tests' coarse mesh."""
    def overrides(model: str) -> list[str]:
        return [f"transcription.intervals={COARSE_INTERVALS[model]}"]
    return overrides
