"""core/jit.py in process: the stand-ins, the loading of numba, the compile notice and the
cache's location (the subprocess tests of tests/test_jit_cache.py check the same with a
real compile; these run in a second, also under ``NUMBA_DISABLE_JIT=1``).

The loading tests work on an isolated state of the module (no numba loaded, no stand-ins,
no formulas; the purge of the cache and numba's event registry recorded, not touched), so
that they change nothing for the rest of the test process.
"""

from __future__ import annotations

import io
import sys
import types

import pytest

from carving.core import jit


def _add(a: float, b: float) -> float:
    return a + b


def _twice(x: float) -> float:
    return 2.0 * x


@pytest.fixture
def fresh(monkeypatch: pytest.MonkeyPatch) -> dict[str, list[object]]:
    """jit.py as in a new process with the JIT on, before numba is loaded; what loading
    does to the cache and to numba's event registry is recorded in the dict returned."""
    import numba.core.event

    seen: dict[str, list[object]] = {"purged": [], "registered": []}
    monkeypatch.setattr(jit, "_JIT_ENABLED", True)
    monkeypatch.setattr(jit, "_numba", None)
    monkeypatch.setattr(jit, "_DEFERRED", [])
    monkeypatch.setattr(jit, "_FORMULAS", [])

    def purge(location: str) -> None:
        # what exists when the cache is purged: every stand-in still uncompiled
        seen["purged"].append((location, [d._compiled for d in jit._DEFERRED]))

    monkeypatch.setattr(jit, "_purge_stale_cache", purge)
    # The notice's listener is recorded, not registered (numba's own listeners are).
    notice = object()
    register = numba.core.event.register

    def record(kind: str, listener: object) -> None:
        if listener is notice:
            seen["registered"].append(kind)
        else:
            register(kind, listener)

    monkeypatch.setattr(jit, "_compile_notice_listener", lambda: notice)
    monkeypatch.setattr(numba.core.event, "register", record)
    return seen


def _probe_module(monkeypatch: pytest.MonkeyPatch, name: str) -> types.ModuleType:
    module = types.ModuleType(name)
    monkeypatch.setitem(sys.modules, name, module)
    return module


def test_without_the_jit_the_decorators_return_the_function_itself(monkeypatch):
    """NUMBA_DISABLE_JIT=1: nothing is compiled, the core runs as its own Python source."""
    monkeypatch.setattr(jit, "_JIT_ENABLED", False)
    for decorate in (jit.jit, jit.internal, jit.jit_parallel):
        assert decorate(_add) is _add


def test_stand_ins_load_numba_on_first_call_and_are_replaced_in_the_package(monkeypatch, fresh):
    """A compiled function is a stand-in until its first call; that call imports numba,
    purges a stale cache before anything is compiled, registers the compile notice and every
    formula, and puts the compiled functions in place of the stand-ins in the package's
    modules (not in other modules)."""
    import numba

    mod = _probe_module(monkeypatch, "carving._jit_probe")
    other = _probe_module(monkeypatch, "elsewhere._jit_probe")
    mod.add = jit.jit(_add)
    mod.helper = jit.internal(_twice)
    mod.many = jit.jit_parallel(_add)
    stand_in = mod.add
    other.add = stand_in
    assert jit.formula(_twice) is _twice  # a formula stays plain Python for Python callers
    assert isinstance(stand_in, jit.Deferred)
    assert stand_in.__name__ == "_add" and stand_in.__doc__ == _add.__doc__
    assert "compiled on first use" in repr(stand_in) and "_add" in repr(stand_in)
    assert mod.helper._options["no_cpython_wrapper"] and mod.many._options["parallel"]
    # Probing a dunder (as numpy or inspect do) loads nothing.
    assert not hasattr(stand_in, "__array_interface__")
    assert jit._numba is None and fresh["purged"] == []

    assert stand_in(2.0, 3.0) == 5.0

    assert jit._numba is numba
    assert fresh["purged"] == [(jit.CACHE_LOCATION, [None, None, None])]
    assert fresh["registered"] == ["numba:compile"]
    assert jit._DEFERRED == [] and jit._FORMULAS == []
    for name in ("add", "helper", "many"):
        assert not isinstance(getattr(mod, name), jit.Deferred), name
    assert other.add is stand_in  # outside the package: left alone
    assert stand_in.compiled() is mod.add
    if numba.config.DISABLE_JIT:
        assert mod.add is _add  # numba's njit returns the function itself
    else:
        assert stand_in.py_func is _add  # attributes are forwarded to numba's dispatcher
    # Loading happens once; later definitions are compiled at once, formulas registered.
    assert jit.load_numba() is numba and len(fresh["purged"]) == 1
    late = jit.jit(_twice)
    assert not isinstance(late, jit.Deferred) and late(4.0) == 8.0
    assert jit.formula(_twice) is _twice and jit._FORMULAS == []


def test_a_stand_in_answers_for_its_compiled_function_when_asked_for_an_attribute(
    monkeypatch, fresh
):
    """Reading an attribute of a stand-in (other than a dunder or its own) loads numba
    too, as numba's dispatchers are read (``py_func``, ``signatures``) by the package."""
    mod = _probe_module(monkeypatch, "carving._jit_probe_attr")
    mod.add = jit.jit(_add)
    stand_in = mod.add
    assert isinstance(stand_in, jit.Deferred)
    with pytest.raises(AttributeError):
        _ = stand_in.no_such_attribute_anywhere
    assert jit._numba is not None and not isinstance(mod.add, jit.Deferred)


class _Event(types.SimpleNamespace):
    pass


def _compile_event(module: str) -> _Event:
    func = types.FunctionType(_add.__code__, {})
    func.__module__ = module
    return _Event(data={"dispatcher": types.SimpleNamespace(py_func=func)})


def test_the_compile_notice_is_written_once_and_only_for_the_package(monkeypatch, capsys):
    monkeypatch.delenv("CARVING_COMPILE_NOTICE", raising=False)
    listener = jit._compile_notice_listener()
    listener.on_start(_compile_event("numpy.linalg"))  # another package compiles: silent
    listener.on_start(_Event(data={}))  # an event without a dispatcher: silent
    assert capsys.readouterr().err == ""
    listener.on_start(_compile_event("carving.core.turn"))
    listener.on_end(_compile_event("carving.core.turn"))
    listener.on_start(_compile_event("carving.core.sampling"))
    assert capsys.readouterr().err == jit.compile_notice() + "\n"
    # Silenced: nothing written, and it stays silent.
    monkeypatch.setenv("CARVING_COMPILE_NOTICE", "0")
    quiet = jit._compile_notice_listener()
    quiet.on_start(_compile_event("carving.core.turn"))
    monkeypatch.setenv("CARVING_COMPILE_NOTICE", "1")
    quiet.on_start(_compile_event("carving.core.turn"))
    assert capsys.readouterr().err == ""


def test_the_compile_notice_survives_a_closed_standard_error(monkeypatch):
    monkeypatch.delenv("CARVING_COMPILE_NOTICE", raising=False)
    closed = io.StringIO()
    closed.close()
    monkeypatch.setattr(sys, "stderr", closed)
    jit._compile_notice_listener().on_start(_compile_event("carving.core.turn"))  # no raise


def test_the_compile_notice_says_whether_later_runs_load_the_cache(monkeypatch):
    monkeypatch.setattr(jit, "CACHE_LOCATION", "none")
    assert "every run compiles (set NUMBA_CACHE_DIR)" in jit.compile_notice()
    for location in ("package", "user", "env"):
        monkeypatch.setattr(jit, "CACHE_LOCATION", location)
        assert "later runs load them from the cache" in jit.compile_notice()


def test_cache_location_from_the_environment(monkeypatch, tmp_path):
    """$NUMBA_CACHE_DIR wins when writable (and is then where the purge looks), else no
    cache; NUMBA_DISABLE_JIT=1 without it caches nothing."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    assert jit._cache_location() == "env"
    assert (tmp_path / "cache").is_dir()
    (d,) = jit._cache_dirs("env")
    assert d.parent == tmp_path / "cache" and d.name == jit._locator_subpath()
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker / "cache"))  # under a regular file
    assert not jit._writable(blocker / "cache")
    assert jit._cache_location() == "none"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")
    assert jit._cache_location() == "none"
    assert jit._cache_dirs("none") == []
    assert jit._cache_dirs("package") == [jit._CORE_DIR / "__pycache__"]


def test_a_cache_that_cannot_be_managed_is_left_alone(monkeypatch, tmp_path):
    """The purge of a stale cache skips a directory it cannot write (no error)."""
    blocker = tmp_path / "a-file"
    blocker.write_text("keep")
    monkeypatch.setattr(jit, "_cache_dirs", lambda location: [blocker / "sub"])
    jit._purge_stale_cache("package")
    assert blocker.read_text() == "keep"


def test_numba_import_leaves_no_placeholder_for_coverage(monkeypatch):
    """numba's probe for ``coverage`` is skipped by a placeholder that is removed after."""
    import numba

    monkeypatch.delenv("NUMBA_JIT_COVERAGE", raising=False)
    saved = sys.modules.pop("coverage", None)
    try:
        assert jit._import_numba_without_coverage_probe() is numba
        assert "coverage" not in sys.modules
    finally:
        if saved is not None:
            sys.modules["coverage"] = saved
