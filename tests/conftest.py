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


def assert_start_refused(runner: FmuRunner, start: dict, variable: str, limit: str) -> None:
    """Starting ``runner`` with ``start`` fails with an FMU error that names the variable and
    the limit it breaks."""
    from harness.fmu import FmuError

    with pytest.raises(FmuError) as exc:
        runner.run(start, stop_time=0.1)
    text = " ".join(exc.value.messages)
    assert variable in text and limit in text, text
