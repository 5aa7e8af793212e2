"""Quasi-LPV designs shared between tests: each set of inputs is designed once.

Several test files check the same designs (the pinned gains, the slow poles at rest and
the readings table all check the default reading's and the literal reading's designs), and
the two xdist workers would each make them; a design takes 5-60 s. :func:`quasi_lpv_design`
makes a design once and keeps it on disk, keyed by the SHA-256 of everything it is a
function of:

* the design's arguments (phase, parameters, variant, infimum) and the arm's parameters;
* the source files of the package modules the design imports (the static closure of
  :func:`replicate.sources.module_sources`, as the workflow's ``code`` inputs: editing any
  of them designs again);
* the Python and numerical libraries' versions and the BLAS settings of the process
  (``OPENBLAS_CORETYPE``, the thread counts), so that CI's second pass under another
  OpenBLAS kernel designs again instead of reading this one's result.

The cache is ``.cache/test-designs/`` of the repository (kept between sessions, like the
README test's virtual environment), or a folder of the session's temporary directory when
``REPLICATE_TEST_CACHE=session`` (every session designs again, once). A file lock makes
the two workers wait for each other instead of designing the same thing twice. The stored
object is the :class:`~replicate.controllers.quasi_lpv.QuasiLPVDesign` without its model
(a closure), which is rebuilt from the design's own spec on loading.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import hashlib
import json
import os
import pickle
import platform
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / ".cache" / "test-designs"
MODULES = ("replicate.controllers.quasi_lpv", "replicate.arm.model")
ENV = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
LIBRARIES = ("numpy", "scipy", "cvxpy", "clarabel", "scs")


def cache_dir() -> Path:
    if os.environ.get("REPLICATE_TEST_CACHE") == "session":
        # the xdist workers' base temporary folders share this parent (one per session)
        base = Path(os.environ.get("REPLICATE_SESSION_TMP", tempfile.gettempdir()))
        return base / "test-designs"
    return CACHE


@contextlib.contextmanager
def _locked(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _environment() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    def v(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"python": sys.version, "machine": platform.machine(),
            "libraries": {n: v(n) for n in LIBRARIES},
            "env": {k: os.environ.get(k) for k in ENV}}


def _sources_digest(modules=MODULES) -> str:
    """SHA-256 of the source closure of ``modules`` (paths and contents)."""
    from replicate.sources import PACKAGE_ROOT, module_sources

    h = hashlib.sha256()
    for path in sorted(module_sources(*modules)):
        h.update(b"\0".join([b"", str(path.relative_to(PACKAGE_ROOT)).encode(),
                             path.read_bytes()]))
    return h.hexdigest()


def _stored(path: Path, compute, to_store=lambda value: value):
    """``(value, loaded)``: the value pickled at ``path``, or ``compute()`` pickled there
    (as ``to_store(value)``, written atomically) under the file lock, so that the two
    workers compute it once."""
    with _locked(path):
        if path.is_file():
            with open(path, "rb") as fh:
                return pickle.load(fh), True
        value = compute()
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(to_store(value), fh)
        os.replace(tmp, path)
        return value, False


def design_key(phase: str, params: dict, arm_params, **kwargs) -> str:
    """SHA-256 of a design's inputs (module docstring)."""
    what = {"phase": phase, "params": params, "kwargs": kwargs,
            "arm": dataclasses.asdict(arm_params) if dataclasses.is_dataclass(arm_params)
            else repr(arm_params),
            "sources": _sources_digest(), "environment": _environment()}
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=repr).encode()).hexdigest()


def quasi_lpv_design(phase: str, params: dict, arm_params=None, *, with_infimum=False,
                     variant: str | None = None):
    """``replicate.controllers.quasi_lpv.design(phase, params, arm_params, ...)``, made once
    per set of inputs (module docstring)."""
    from replicate.arm.model import nominal_parameters
    from replicate.controllers import quasi_lpv

    arm_params = nominal_parameters() if arm_params is None else arm_params
    kwargs = {"with_infimum": with_infimum}
    if variant is not None:
        kwargs["variant"] = variant
    path = cache_dir() / f"quasi_lpv-{phase}-{design_key(phase, params, arm_params, **kwargs)}"
    d, loaded = _stored(path.with_suffix(".pickle"),
                        lambda: quasi_lpv.design(phase, params, arm_params, **kwargs),
                        lambda d: dataclasses.replace(d, model=None))
    if not loaded:
        return d
    return dataclasses.replace(d, model=quasi_lpv.build_model(d.spec, arm_params)[0])


def quasi_lpv_synthesis(phase: str, params: dict, arm_params=None, *,
                        variant: str | None = None):
    """``replicate.controllers.quasi_lpv.synthesize(phase, params, arm_params, ...)`` on the
    design of :func:`quasi_lpv_design` (with its infimum, as ``synthesize`` designs): the
    design is made once per set of inputs, the result wrapped around it each time."""
    from replicate.controllers import quasi_lpv

    d = quasi_lpv_design(phase, params, arm_params, with_infimum=True, variant=variant)
    return quasi_lpv.synthesis_result(phase, d)


def cached_call(fn, *args, modules: tuple[str, ...], **kwargs):
    """``fn(*args, **kwargs)``, computed once per set of inputs like the designs above: the
    key is the pickled arguments, the source closure of ``modules`` (where ``fn`` and what
    it calls live), the libraries and the BLAS settings. ``fn`` must return a picklable
    value."""
    h = hashlib.sha256(pickle.dumps((fn.__module__, fn.__qualname__, args, kwargs)))
    h.update(_sources_digest(modules).encode())
    h.update(json.dumps(_environment(), sort_keys=True).encode())
    path = cache_dir() / f"call-{fn.__qualname__}-{h.hexdigest()}.pickle"
    return _stored(path, lambda: fn(*args, **kwargs))[0]
