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
    # Files with workflow runs or whole office episodes first (stable otherwise): under
    # ``-n auto --dist loadfile`` the longest files then start first and the others fill the
    # remaining workers, which keeps the suite's wall time near its longest file.
    heavy = {
        i.path for i in items if i.get_closest_marker("pipeline") or i.get_closest_marker("slow")
    }
    items.sort(key=lambda i: i.path not in heavy)
