"""The notebook counts as slow (it trains to the bar): `pytest -m "not slow"` is the quick loop.

Under test the notebook writes its weights, plot, video and results entry into a temporary folder
(``CONTINUOUS_CONTROL_OUT``, which its kernel inherits), so that running the tests leaves the checkout as it was;
a user's run writes beside the notebook.
"""

from __future__ import annotations

import os
import tempfile

import pytest

os.environ["CONTINUOUS_CONTROL_OUT"] = tempfile.mkdtemp(prefix="continuous_control_nb_")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.slow)
