"""Helpers shared by the world tests are plain modules beside them; pytest rewrites their asserts.

(Only test files and conftest files get pytest's detailed assert messages by default.)
"""

import pytest

pytest.register_assert_rewrite("log_samples", "sensor_stats", "world_docs", "world_shapes")
