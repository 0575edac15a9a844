import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def pytest_collection_modifyitems(config, items):
    """Deselect the long fuzz runs (marker ``fuzz``) unless ``-m`` asks for them."""
    if "fuzz" in (config.getoption("markexpr") or ""):
        return
    keep = [i for i in items if i.get_closest_marker("fuzz") is None]
    dropped = [i for i in items if i.get_closest_marker("fuzz") is not None]
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        items[:] = keep
