import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness.fmu import FmuRunner, default_fmu  # noqa: E402


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    return default_fmu("DrillString")


@pytest.fixture(scope="session")
def runner(fmu_path: Path) -> FmuRunner:
    r = FmuRunner(fmu_path)
    yield r
    r.close()
