"""The guard around a planner from outside darepro (a ``module:function`` or an entry point).

A built-in planner is darepro's own code: an exception from it is a bug and keeps its
traceback. A plugin's is the user's input: :func:`guarded` wraps its ``plan(ctx)`` so that

* an exception it raises becomes :class:`~darepro.errors.PlannerError`, "planner NAME raised
  EXC at step K: message", naming the plugin's own frames (``DAREPRO_TRACEBACK=1`` or
  ``darepro --traceback`` prints the whole traceback);
* leaving the interpreter (``sys.exit``) is reported as such, never as a result;
* a return value that is not a :class:`~darepro.sim.planners.Decision` or None, a goal that
  is not two integers or a path that is not an integer ``(K, 2)`` array is refused at once;
* a change to the robot's map is refused (the planner sees the episode's own map; its
  arrays are compared after every call);
* None while a frontier is reachable is refused, as ``darepro check-planner`` refuses it.

Everything else about a decision is checked by the episode for every planner
(:func:`~darepro.sim.planners.check_decision`).
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from darepro.errors import DareproError, PlannerError, clip, short_repr, traceback_wanted
from darepro.sim.planners.base import (
    Decision,
    PlannerContractError,
    PlanningContext,
    check_nothing_reachable,
)

PACKAGE_DIR = Path(__file__).resolve().parents[2]
"""``src/darepro``: frames below it are darepro's, not the plugin's."""

FRAMES_NAMED = 3
"""Innermost frames of the plugin named in the one-line message."""


def is_plugin(fn: Callable[..., Any]) -> bool:
    """Whether ``fn`` comes from outside the ``darepro`` package."""
    module = getattr(fn, "__module__", None) or ""
    return not (module == "darepro" or module.startswith("darepro."))


def guarded(
    name: str, plan: Callable[[PlanningContext], Decision | None], fn: Callable[..., Any]
) -> Callable[[PlanningContext], Decision | None]:
    """Return ``plan`` wrapped in the plugin guard (see the module docstring).

    ``fn`` is the plugin's own function (``plan`` may bind its parameters): its module's
    file, or its top package's folder, says which frames of a traceback are the plugin's.
    """
    roots = plugin_roots(fn)

    def call(ctx: PlanningContext) -> Decision | None:
        where = f"planner {name!r} at step {ctx.step}"
        before = _map_state(ctx)
        try:
            out = plan(ctx)
        except DareproError:
            raise  # a darepro helper the planner called refused something: already clear
        except SystemExit as exc:
            raise PlannerError(
                f"{where}: the planner exited the interpreter (sys.exit({short_repr(exc.code)}))"
                "; expected it to return a Decision or None"
            ) from None
        except (KeyboardInterrupt, GeneratorExit):
            raise
        except BaseException as exc:
            raise PlannerError(raised_message(name, exc, f"at step {ctx.step}", roots)) from exc
        changed = [k for k, v in before.items() if not _same(v, getattr(ctx.robot_map, k, None))]
        if changed:
            raise PlannerContractError(
                f"{where}: the planner modified the robot's map ({', '.join(changed)}); "
                "expected it to read the map only"
            )
        if out is None:
            check_nothing_reachable(ctx, where)
            return None
        return checked_types(out, where)

    call.__wrapped__ = plan  # type: ignore[attr-defined]
    return call


def _map_state(ctx: PlanningContext) -> dict[str, Any]:
    """Return copies of the robot map's public arrays and numbers, to compare afterwards."""
    out: dict[str, Any] = {}
    for key, value in vars(ctx.robot_map).items():
        if key.startswith("_"):
            continue
        if isinstance(value, np.ndarray):
            out[key] = value.copy()
        elif isinstance(value, int | float):
            out[key] = value
    return out


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b)
    return bool(a == b)


def checked_types(out: Any, where: str) -> Decision:
    """Return ``out`` if it is a well-typed :class:`Decision` (a list goal made a tuple)."""
    if not isinstance(out, Decision):
        raise PlannerContractError(
            f"{where}: returned {short_repr(out)} ({type(out).__name__}); expected a Decision "
            "(ctx.decision_to(...)) or None"
        )
    goal = out.goal
    ok = isinstance(goal, tuple | list | np.ndarray) and len(goal) == 2
    if ok:
        ok = all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in goal)
    if not ok:
        raise PlannerContractError(
            f"{where}: goal {short_repr(goal)}; expected a cell (row, col) of two integers"
        )
    path = out.path
    arr = path if isinstance(path, np.ndarray) else None
    integer = arr is not None and np.issubdtype(arr.dtype, np.integer)
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or not integer:
        got = (
            f"an array of shape {arr.shape} and dtype {arr.dtype}"
            if arr is not None
            else f"{short_repr(path)} ({type(path).__name__})"
        )
        raise PlannerContractError(
            f"{where}: path is {got}; expected an integer array of shape (K, 2), cells from the "
            "robot to the goal"
        )
    if not isinstance(goal, tuple) or not all(type(v) is int for v in goal):
        import dataclasses

        out = dataclasses.replace(out, goal=(int(goal[0]), int(goal[1])))
    return out


def plugin_roots(fn: Callable[..., Any]) -> tuple[Path, ...]:
    """Return the file of ``fn``'s module, and its top package's folder if it has one."""
    import importlib
    import inspect

    module_name = getattr(fn, "__module__", None) or ""
    roots = []
    try:
        source = inspect.getsourcefile(fn)
    except TypeError:
        source = None
    if source:
        roots.append(Path(source).resolve())
    top = module_name.split(".")[0]
    if "." in module_name:
        try:
            package = importlib.import_module(top)
            roots += [Path(p).resolve() for p in getattr(package, "__path__", [])]
        except Exception:  # the module imported before; its package may still fail oddly
            pass
    return tuple(roots)


def module_roots(module_name: str) -> tuple[Path, ...]:
    """Return the file (or package folder) of a module that may have failed to import."""
    import importlib.util

    try:
        spec = importlib.util.find_spec(module_name.split(".")[0])
    except (ImportError, ValueError):
        return ()
    if spec is None:
        return ()
    roots = [Path(p).resolve() for p in spec.submodule_search_locations or []]
    if spec.origin and not roots:
        roots.append(Path(spec.origin).resolve())
    return tuple(roots)


def raised_message(name: str, exc: BaseException, when: str, roots: tuple[Path, ...] = ()) -> str:
    """Say that planner ``name`` raised ``exc``, naming the plugin's innermost frames."""
    frames = plugin_frames(exc.__traceback__, roots)
    where = ""
    if frames:
        shown = [f"{Path(f.filename).name}:{f.lineno} in {f.name}" for f in frames[-FRAMES_NAMED:]]
        more = len(frames) - len(shown)
        where = " (at " + ", called from ".join(reversed(shown))
        where += f", and {more} more frame(s)" if more else ""
        where += ")"
    hint = "" if traceback_wanted() else "; DAREPRO_TRACEBACK=1 shows the whole traceback"
    said = f": {clip(str(exc), 200)}" if str(exc) else " (with no message)"
    return f"planner {name!r} raised {type(exc).__name__} {when}{said}{where}{hint}"


def plugin_frames(
    tb: TracebackType | None, roots: tuple[Path, ...] = ()
) -> list[traceback.FrameSummary]:
    """Return the frames of a traceback that are the plugin's.

    Those in its files (``roots``); without roots, those outside darepro and the installed
    libraries.
    """
    out = []
    for frame in traceback.extract_tb(tb):
        path = Path(frame.filename)
        if frame.filename.startswith("<"):
            continue
        try:
            real = path.resolve()
        except OSError:
            continue
        if roots:
            mine = any(real == r or real.is_relative_to(r) for r in roots)
        else:
            mine = not real.is_relative_to(PACKAGE_DIR) and "site-packages" not in path.parts
        if mine:
            out.append(frame)
    return out
