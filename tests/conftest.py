from typing import Any

import pytest
from stable_baselines3.common.logger import KVWriter, Logger


class RecordingWriter(KVWriter):
    """Keeps every dump of the SB3 logger, to assert on what was logged."""

    def __init__(self) -> None:
        self.dumps: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        self.dumps.append({**key_values, "_step": step})

    def values(self, key: str) -> list[Any]:
        return [dump[key] for dump in self.dumps if key in dump]


@pytest.fixture
def recording_logger() -> tuple[Logger, RecordingWriter]:
    writer = RecordingWriter()
    return Logger(folder=None, output_formats=[writer]), writer
