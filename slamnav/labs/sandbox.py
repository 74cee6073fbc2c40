"""A submission runs in its own process; the grader sees only the data it returns.

The grader (pytest, in the grading process) holds a :class:`Sandbox` as its ``sub`` fixture.
``sub.NAME(*args)`` sends the call to a worker process that imported the student's file; the
worker calls the student's function and sends back *data* -- numbers, strings, numpy arrays,
tensors as arrays, lists, tuples, dicts -- which the grading process reads with an unpickler that
builds nothing else. Expected values and every comparison stay in the grading process, so
nothing a submission does to numpy or torch (at import or at call time) can reach the checks.

How the grader's objects cross:

* arrays, tensors, networks (``torch.nn.Module``), optimizers and lists of them are sent by value;
  after the call their new contents are copied back into the grader's objects in place (an
  in-place update such as ``Q[s, a] += ...`` or an optimizer step shows, and so does a function
  that modifies an input it must leave alone);
* generators (``numpy.random.Generator``, ``torch.Generator``) and other objects (a scripted
  generator, a scripted environment) keep one identity in the worker: an object the grader passes
  twice is the same object there, its state comes back after every call, and a generator's state
  goes over before every call -- so ``same_draws`` compares the grader's own generator;
* callables (a lambda policy, a probe) are sent by value (cloudpickle) and run in the worker;
* an object the student's code returns that is not data (an instance of the student's class)
  stays in the worker: the grader gets a :class:`Remote` handle whose attributes and methods are
  fetched and called the same way.

``sub.run(fn, *args)`` runs ``fn(student_module, *args)`` in the worker: for checks that need
objects which cannot cross (a loss tensor and its autograd graph), the grader's ``fn`` computes
there and returns data (the gradients), which the grading process compares.

Limits: every test has ``$SLAMNAV_LAB_TEST_TIMEOUT`` seconds (default 30) of the worker's CPU time
(and ten times that of wall time, for a worker that blocks), a submission
``$SLAMNAV_LAB_TOTAL_TIMEOUT`` (default 600) in all; the worker's address space is
capped at ``$SLAMNAV_LAB_MEMORY_MB`` (default 4096) and what it prints at 1 MB. An endless loop,
an exit, a crash or an allocation past the cap fails the test that caused it with one line; the
worker is then restarted for the next test (objects the lost worker held are gone: a test that
still uses one fails with a line saying so).
"""

from __future__ import annotations

import io
import itertools
import os
import pickle
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

__all__ = ["Sandbox", "Remote", "SandboxFailure", "RemoteError", "LocalSubmission"]

TEST_TIMEOUT_S = float(os.environ.get("SLAMNAV_LAB_TEST_TIMEOUT", 30))
TOTAL_TIMEOUT_S = float(os.environ.get("SLAMNAV_LAB_TOTAL_TIMEOUT", 600))
MEMORY_MB = int(os.environ.get("SLAMNAV_LAB_MEMORY_MB", 4096))
START_TIMEOUT_S = 60.0                  # CPU seconds to start the worker and import the submission
WALL_FACTOR = 10.0                      # wall-time limit = WALL_FACTOR x the CPU-time limit
PRINT_LIMIT = 1_000_000                 # characters the submission may print
_MAX_MESSAGE = 512 * 2 ** 20             # bytes of one reply
_TENSOR, _REF, _FN = "__slamnav_tensor__", "__slamnav_ref__", "__slamnav_fn__"


class SandboxFailure(AssertionError):
    """A test failed because of what the submission did to its process (a timeout, an exit, a crash)."""


class RemoteError(Exception):
    """Base of the exceptions re-raised from the student's code (``where``: the line in the file)."""

    where = ""


# ---------------------------------------------------------------------------------------------
# Worker -> grader: data only
_SAFE_GLOBALS = {
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
    ("numpy.core.numeric", "_frombuffer"), ("numpy._core.numeric", "_frombuffer"),
    ("builtins", "set"), ("builtins", "frozenset"), ("builtins", "complex"), ("builtins", "slice"),
}


class _DataUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) in _SAFE_GLOBALS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"the worker sent a {module}.{name}, which is not data")

    def persistent_load(self, pid):
        raise pickle.UnpicklingError("the worker sent a persistent id")


def _loads_data(blob: bytes):
    return _DataUnpickler(io.BytesIO(blob)).load()


def _is_torch(obj, name: str) -> bool:
    torch = sys.modules.get("torch")
    return torch is not None and isinstance(obj, getattr(torch, name) if "." not in name else
                                            getattr(getattr(torch, name.split(".")[0]), name.split(".")[1]))


# --- encoding in the worker -------------------------------------------------------------------
def _encode(x, worker=None, depth=0):
    """``x`` as data; an object that is not data becomes a reference (when ``worker`` keeps it)."""
    import numpy as np
    if depth > 50:
        raise TypeError("the result is nested more than 50 levels deep")
    t = type(x)
    if x is None or t in (bool, int, float, complex, str, bytes):
        return x
    if isinstance(x, (bool, int, float, complex, str, bytes)):          # a subclass: its plain value
        for base in (bool, int, float, complex, str, bytes):
            if isinstance(x, base):
                return base(x)
    if isinstance(x, np.generic) and x.dtype != object:
        return x.copy()
    if isinstance(x, np.ndarray):
        if x.dtype == object:
            return [_encode(v, worker, depth + 1) for v in x.tolist()]
        return np.array(x, copy=True, subok=False)
    if _is_torch(x, "Tensor"):
        import torch
        v = x.detach().cpu()
        if v.dtype in (torch.bfloat16,):
            v = v.float()
        return {_TENSOR: v.numpy().copy(), "requires_grad": bool(x.requires_grad)}
    if isinstance(x, tuple):
        return tuple(_encode(v, worker, depth + 1) for v in x)
    if isinstance(x, list):
        return [_encode(v, worker, depth + 1) for v in x]
    if isinstance(x, dict):
        return {_encode(k, None, depth + 1): _encode(v, worker, depth + 1) for k, v in x.items()}
    if isinstance(x, (set, frozenset)):
        return type(x)(_encode(v, None, depth + 1) for v in x) if t in (set, frozenset) else set(x)
    if worker is None:
        raise TypeError(f"a {t.__name__} is not data")
    return {_REF: worker.keep(x), "type": t.__name__}


def _state_of(x):
    """What the grader copies back into its object ``x`` after a call (``None``: nothing)."""
    import numpy as np
    if isinstance(x, np.ndarray) and x.dtype != object:
        return ("A", np.array(x, copy=True, subok=False))
    if _is_torch(x, "Tensor"):
        return ("T", x.detach().cpu().numpy().copy())
    if _is_torch(x, "nn.Module"):             # the state and the gradients a later step will read
        return ("M", ({k: v.detach().cpu().numpy().copy() for k, v in x.state_dict().items()},
                      {k: None if p.grad is None else p.grad.detach().cpu().numpy().copy()
                       for k, p in x.named_parameters()}))
    if _is_torch(x, "optim.Optimizer"):
        try:
            return ("O", _encode(x.state_dict()))
        except TypeError:
            return None
    if isinstance(x, (list, tuple)) and type(x) in (list, tuple) or _is_namedtuple(x):
        return ("L", [_state_of(v) for v in x])
    if type(x) is dict:
        return ("D", {k: _state_of(v) for k, v in x.items() if isinstance(k, (str, int))})
    return None


def _is_namedtuple(x) -> bool:
    return isinstance(x, tuple) and hasattr(type(x), "_fields")


def _attrs_of(obj):
    """The state of a kept object: each attribute as a copy-back state or as data."""
    out = {}
    for k, v in list(getattr(obj, "__dict__", {}).items()):
        st = _state_of(v)
        if st is not None and st[0] != "L":
            out[k] = st
            continue
        try:
            out[k] = ("V", _encode(v))
        except TypeError:
            if st is not None:
                out[k] = st
    return out


# --- applying states in the grader --------------------------------------------------------------
def _decode(x, sandbox=None):
    if isinstance(x, list):
        return [_decode(v, sandbox) for v in x]
    if isinstance(x, tuple):
        return tuple(_decode(v, sandbox) for v in x)
    if isinstance(x, dict):
        if _TENSOR in x and len(x) == 2:
            import torch
            t = torch.from_numpy(x[_TENSOR])
            if x.get("requires_grad") and t.is_floating_point():
                t.requires_grad_(True)
            return t
        if _REF in x and len(x) == 2 and sandbox is not None:
            return Remote(sandbox, x[_REF], str(x["type"]))
        return {k: _decode(v, sandbox) for k, v in x.items()}
    return x


def _apply_state(obj, st) -> None:
    if st is None:
        return
    kind, val = st
    try:
        if kind == "A" and hasattr(obj, "shape") and type(obj).__module__ == "numpy":
            if obj.shape == val.shape and obj.flags.writeable:
                obj[...] = val
        elif kind == "T" and _is_torch(obj, "Tensor"):
            import torch
            new = torch.from_numpy(val)
            if tuple(obj.shape) == tuple(new.shape):
                with torch.no_grad():
                    obj.copy_(new)
        elif kind == "M" and _is_torch(obj, "nn.Module"):
            import torch
            state, grads = val
            obj.load_state_dict({k: torch.from_numpy(v) for k, v in state.items()})
            for k, p in obj.named_parameters():
                if k in grads:
                    p.grad = None if grads[k] is None else torch.from_numpy(grads[k]).to(p.dtype)
        elif kind == "O" and _is_torch(obj, "optim.Optimizer"):
            obj.load_state_dict(_decode(val))
        elif kind == "L" and isinstance(obj, (list, tuple)) and len(obj) == len(val):
            for o, s in zip(obj, val):
                _apply_state(o, s)
        elif kind == "D" and isinstance(obj, dict):
            for k, s in val.items():
                if k in obj:
                    _apply_state(obj[k], s)
    except Exception:                       # a state that does not fit: the grader's object stays as it was
        pass


def _apply_attrs(obj, attrs: dict) -> None:
    for k, (kind, val) in attrs.items():
        try:
            if kind == "V":
                setattr(obj, k, _decode(val))
            elif hasattr(obj, k):
                _apply_state(getattr(obj, k), (kind, val))
        except Exception:
            pass


# ---------------------------------------------------------------------------------------------
# Grader -> worker: cloudpickle, with identities for generators and objects
def _kind_of(obj):
    """How ``obj`` crosses: "gen" (generator), "obj" (an object kept in the worker), None (by value)."""
    import numpy as np
    if isinstance(obj, np.random.Generator) or _is_torch(obj, "Generator"):
        return "gen"
    if _is_torch(obj, "Tensor") or _is_torch(obj, "nn.Module") or _is_torch(obj, "optim.Optimizer"):
        return None
    t = type(obj)
    mod = getattr(t, "__module__", "") or ""
    if (mod.split(".")[0] in ("builtins", "numpy", "torch", "collections", "typing", "functools", "abc")
            or isinstance(obj, (type, tuple, list, dict, set, frozenset)) or callable(obj) and not hasattr(obj, "__dict__")
            or t.__name__ in ("function", "method", "module", "builtin_function_or_method")):
        return None
    import types
    if isinstance(obj, (types.FunctionType, types.MethodType, types.ModuleType, types.BuiltinFunctionType)):
        return None
    if not hasattr(obj, "__dict__"):
        return None
    return "obj"


def _gen_state(gen):
    import numpy as np
    if isinstance(gen, np.random.Generator):
        return ("np", gen.bit_generator.state)
    return ("torch", gen.get_state().numpy().copy())


def _set_gen_state(gen, st):
    if st[0] == "np":
        gen.bit_generator.state = st[1]
    else:
        import torch
        gen.set_state(torch.from_numpy(st[1]))


def _new_gen(st):
    import numpy as np
    if st[0] == "np":
        g = np.random.Generator(getattr(np.random, st[1]["bit_generator"])())
    else:
        import torch
        g = torch.Generator()
    _set_gen_state(g, st)
    return g


class Remote:
    """A handle on an object that lives in the worker (an instance of the student's class)."""

    def __init__(self, sandbox, key, type_name):
        object.__setattr__(self, "_sandbox", sandbox)
        object.__setattr__(self, "_key", key)
        object.__setattr__(self, "_type", type_name)
        object.__setattr__(self, "_generation", sandbox._generation)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return self._sandbox._request(("getattr", self._key, name), owner=self)

    def __setattr__(self, name, value):
        self._sandbox._request(("setattr", self._key, name, value), owner=self)

    def __call__(self, *args, **kwargs):
        return self._sandbox._request(("call", self._key, None, args, kwargs), owner=self)

    def __repr__(self):
        return f"<{self._type} in the submission's process>"


class _Method:
    def __init__(self, sandbox, key, name, owner):
        self._sandbox, self._key, self._name, self._owner = sandbox, key, name, owner

    def __call__(self, *args, **kwargs):
        return self._sandbox._request(("call", self._key, self._name, args, kwargs), owner=self._owner)


class _Function:
    """``sub.NAME``: calling it calls the student's ``NAME`` in the worker."""

    def __init__(self, sandbox, name):
        self._sandbox, self.__name__ = sandbox, name

    def __call__(self, *args, **kwargs):
        return self._sandbox._request(("call", None, self.__name__, args, kwargs))

    def __repr__(self):
        return f"<student function {self.__name__}>"


def _forget_the_parents_fork_server() -> None:
    """After a fork: the fork server a parent started is not this process's child (waiting on it
    fails), so a forked grading process (``--class``, the audit) starts its own."""
    from multiprocessing import forkserver
    fs = getattr(forkserver, "_forkserver", None)
    if fs is None or getattr(fs, "_forkserver_pid", None) is None:
        return
    try:
        os.close(fs._forkserver_alive_fd)
    except (OSError, TypeError):
        pass
    fs._forkserver_alive_fd = fs._forkserver_address = fs._forkserver_pid = None
    fs._inherited_fds = None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_the_parents_fork_server)


@contextmanager
def _without_main():
    """Start a worker without re-importing the caller's ``__main__`` in it (the worker's code is
    all in this module; a script or notebook without a main guard would otherwise run again)."""
    from multiprocessing import spawn
    original = spawn.get_preparation_data

    def prep(name):
        data = original(name)
        data.pop("init_main_from_path", None)
        data.pop("init_main_from_name", None)
        return data

    spawn.get_preparation_data = prep
    try:
        yield
    finally:
        spawn.get_preparation_data = original


class Sandbox:
    """The submission at ``path`` (lab folder ``lab_dir``), imported and called in a worker process."""

    def __init__(self, path, lab_dir, pickle_by_value=()):
        self.path, self.lab_dir = Path(path).resolve(), Path(lab_dir).resolve()
        self._reset_pending = False
        import cloudpickle
        for mod in pickle_by_value:             # the test module's helpers (lambdas, a scripted env) go by value
            try:
                cloudpickle.register_pickle_by_value(mod)
            except (ValueError, TypeError):
                pass
        self._proc = self._conn = None
        self._generation = 0
        self._import_error = None
        self._linked: dict[int, tuple[tuple, object]] = {}   # id(obj) -> (its key in the worker, obj)
        self._keys = itertools.count()
        self._test_used = 0.0
        self._total_used = 0.0
        self._test_label = ""

    # --- the pytest side ---
    def begin_test(self, label: str = "") -> None:
        """A new test: its own time limit, and the objects of earlier tests are dropped."""
        self._test_used, self._test_label = 0.0, label
        if self._linked or self._proc is not None:
            self._linked = {}
            self._reset_pending = True

    def close(self) -> None:
        self._kill()

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return _Function(self, name)

    def run(self, fn, *args, **kwargs):
        """``fn(student_module, *args, **kwargs)``, run in the worker; its result comes back as data."""
        return self._request(("run", fn, args, kwargs))

    # --- the worker ---
    def _start(self) -> None:
        import multiprocessing as mp
        ctx = mp.get_context("forkserver")       # one server per grading process; each worker is a fork of it
        ctx.set_forkserver_preload(["numpy", "cloudpickle", "slamnav.labs.sandbox", "slamnav.labs.submission"]
                                   + (["torch"] if self._needs_torch() else []))
        parent, child = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(target=_serve, args=(child, str(self.path), str(self.lab_dir), MEMORY_MB),
                                 daemon=True, name="slamnav-lab-worker")
        with _without_main():
            self._proc.start()
        child.close()
        self._conn = parent
        self._generation += 1
        self._linked = {}
        self._reset_pending = False
        reply = self._wait(min(START_TIMEOUT_S, max(1.0, TOTAL_TIMEOUT_S - self._total_used)), starting=True)
        if reply[0] == "import_error":
            self._import_error = reply[1]
            self._kill()
            raise SandboxFailure(reply[1])

    def _needs_torch(self) -> bool:
        """Whether the workers will use torch (then the fork server imports it once, not each worker)."""
        if "torch" in sys.modules:
            return True
        for p in (self.path, self.lab_dir / "provided.py", self.lab_dir / "test_grader.py", self.lab_dir / "test_visible.py"):
            try:
                if "torch" in p.read_text():
                    return True
            except OSError:
                pass
        return False

    def _kill(self) -> None:
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.kill()
            self._proc.join(5)
            self._proc = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def _death(self, starting: bool) -> str:
        self._proc.join(5)
        code = self._proc.exitcode
        what = f"importing {self.path.name}" if starting else "your code"
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            return f"{what} crashed the process that runs it ({name}{': out of memory?' if name == 'SIGKILL' else ''})"
        return f"{what} ended the process that runs it (exit status {code})"

    def _cpu(self) -> float | None:
        """CPU seconds the worker has used so far (None where /proc cannot tell)."""
        try:
            with open(f"/proc/{self._proc.pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError, IndexError, AttributeError):
            return None

    def _wait(self, limit: float, starting: bool = False):
        """The worker's reply, waiting while it has used less than ``limit`` seconds of CPU time (a
        loaded machine slows the wall clock, not the CPU count) and less than WALL_FACTOR times that
        of wall time (a worker that blocks without computing)."""
        t0, cpu0 = time.perf_counter(), self._cpu()
        used, ready = 0.0, False
        while True:
            try:
                ready = self._conn.poll(0.2)
            except (EOFError, OSError):
                ready = True
            wall = time.perf_counter() - t0
            cpu = self._cpu()
            used = (cpu - cpu0) if cpu is not None and cpu0 is not None else wall
            if ready or used >= limit or wall >= WALL_FACTOR * limit:
                break
        self._test_used += used
        self._total_used += used
        if not ready:
            self._kill()
            if starting:
                msg = f"importing {self.path.name} took longer than {limit:.0f} s (an endless loop at import?)"
                self._import_error = msg
            elif self._total_used >= TOTAL_TIMEOUT_S:
                msg = f"the submission used up its {TOTAL_TIMEOUT_S:.0f} s of grading time (an endless loop?)"
            else:
                msg = f"your code took longer than {limit:.0f} s in this test (an endless loop?)"
            raise SandboxFailure(msg)
        try:
            blob = self._conn.recv_bytes(_MAX_MESSAGE)
        except (EOFError, OSError):
            msg = self._death(starting)
            self._kill()
            if starting:
                self._import_error = msg
            raise SandboxFailure(msg) from None
        try:
            return _loads_data(blob)
        except Exception as e:
            self._kill()
            raise SandboxFailure(f"your code's result could not be read as data ({e})") from None

    # --- pickling the grader's side ---
    def _dumps(self, payload) -> bytes:
        """The request: generator states, then one pickle stream holding the payload and the list
        of objects it sent for the first time (one memo, so cycles and shared objects survive)."""
        buf = io.BytesIO()
        p = _grader_pickler()(buf, self)
        added = []
        try:
            p.dump(payload)
            p.dump([(key, obj) for key, obj in p.fresh.values()])
        except Exception as e:
            for key, obj in p.new_gens:
                self._linked.pop(id(obj), None)
            if isinstance(e, SandboxFailure):
                raise
            raise TypeError(f"the grader could not send its arguments to the submission's process: {e}") from None
        for i, (key, obj) in p.fresh.items():
            self._linked[i] = (key, obj)
            added.append(key)
        gens = {key: _gen_state(obj) for key, obj in self._linked.values() if key[0] == "g"}
        reset, self._reset_pending = self._reset_pending, False
        return pickle.dumps((reset, gens, buf.getvalue()), protocol=pickle.HIGHEST_PROTOCOL)

    def _request(self, payload, owner=None):
        if owner is not None and owner._generation != self._generation:
            raise SandboxFailure(_LOST)
        if self._import_error:
            raise SandboxFailure(self._import_error)
        if self._total_used >= TOTAL_TIMEOUT_S:
            raise SandboxFailure(f"the submission used up its {TOTAL_TIMEOUT_S:.0f} s of grading time (an endless loop?)")
        if self._proc is None:
            self._start()
        kind, args = payload[0], None
        if kind == "call":
            args = (payload[3], payload[4])
        elif kind == "run":
            args = (payload[2], payload[3])
        blob = self._dumps(payload)
        limit = max(0.1, min(TEST_TIMEOUT_S - self._test_used, TOTAL_TIMEOUT_S - self._total_used))
        try:
            self._conn.send_bytes(blob)
            reply = self._wait(limit)
        except SandboxFailure:
            raise
        except BaseException:                # interrupted while the worker computes: its reply would be out of step
            self._kill()
            raise
        status, result, arg_states, kept = reply
        by_key = {key: obj for key, obj in self._linked.values()}
        for key, st in kept.items():
            obj = by_key.get(tuple(key))
            if obj is None:
                continue
            if st[0] == "gen":
                _set_gen_state(obj, st[1])
            else:
                _apply_attrs(obj, st[1])
        if args is not None and arg_states is not None:
            _apply_state(list(args[0]), ("L", arg_states[0]))
            for k, s in arg_states[1].items():
                if k in args[1]:
                    _apply_state(args[1][k], s)
        if status == "ok":
            value = _decode(result, self)
            if isinstance(value, dict) and value.get(_FN) is not None and len(value) == 1:
                return _Method(self, value[_FN][0], value[_FN][1], owner)
            return value
        raise _rebuild(result)


_PICKLER = None


def _grader_pickler():
    """cloudpickle's pickler, giving generators, kept objects and the worker's own objects an identity."""
    global _PICKLER
    if _PICKLER is not None:
        return _PICKLER
    import cloudpickle

    class _GraderPickler(cloudpickle.Pickler):
        def __init__(self, file, sandbox):
            super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
            self.sandbox, self.fresh, self.new_gens = sandbox, {}, []

        def persistent_id(self, obj):
            box = self.sandbox
            if isinstance(obj, _Function):
                return ("fn", None, obj.__name__)
            if isinstance(obj, _Method):
                return ("fn", obj._key, obj._name)
            if isinstance(obj, Remote):
                if obj._generation != box._generation:
                    raise SandboxFailure(_LOST)
                return ("ref", obj._key)
            if id(obj) in self.fresh:
                return None
            kind = _kind_of(obj)
            if kind is None:
                return None
            entry = box._linked.get(id(obj))
            if entry is not None and entry[1] is obj:
                return ("link", entry[0])
            key = ("g" if kind == "gen" else "o", next(box._keys))
            if kind == "gen":
                box._linked[id(obj)] = (key, obj)
                self.new_gens.append((key, obj))
                return ("link", key)
            self.fresh[id(obj)] = (key, obj)
            return None

        def reducer_override(self, obj):
            torch = sys.modules.get("torch")
            if torch is not None and isinstance(obj, torch.Tensor) and obj.is_leaf and obj.grad is not None:
                return (_with_grad, (obj.detach(), bool(obj.requires_grad), obj.grad.detach(),
                                     isinstance(obj, torch.nn.Parameter)))
            return super().reducer_override(obj)

    _PICKLER = _GraderPickler
    return _PICKLER


def _with_grad(data, requires_grad, grad, parameter):
    """A tensor rebuilt with its ``.grad`` (plain pickling drops it; a missing ``zero_grad`` must show)."""
    import torch
    t = torch.nn.Parameter(data, requires_grad=requires_grad) if parameter else data.clone().requires_grad_(requires_grad)
    t.grad = grad
    return t


_LOST = ("an object your code made earlier was lost when the process running your code was restarted "
         "after a failure")
_EXC_CACHE: dict[str, type] = {}


def _rebuild(info: dict) -> BaseException:
    """The exception the student's code raised, as one the grader can catch by its builtin type."""
    import builtins
    name, msg, where = str(info.get("type")), str(info.get("message"))[:2000], str(info.get("where") or "")
    if info.get("kind") == "exit":
        return SandboxFailure(f"your code called exit ({msg}){where}: a graded function must return")
    if info.get("kind") == "draw":
        from slamnav.labs.checks import DrawContractError
        return DrawContractError(msg)
    base = getattr(builtins, name, None) if info.get("builtin") else None
    if isinstance(base, type) and issubclass(base, Exception) and base is not BaseException:
        cls = _EXC_CACHE.get(name)
        if cls is None:
            try:
                cls = type(name, (base, RemoteError), {"__module__": "builtins"})
            except TypeError:
                cls = type(name, (RemoteError,), {})
            _EXC_CACHE[name] = cls
        try:
            e = cls(msg)
        except Exception:
            e = type(name, (RemoteError,), {})(msg)
    else:
        e = type(name, (RemoteError,), {})(msg)
    e.where = where
    return e


# ---------------------------------------------------------------------------------------------
# The worker process
class _Output(io.TextIOBase):
    """``sys.stdout`` of the worker: discards, and stops a submission that prints too much."""

    def __init__(self):
        self.n = 0

    def writable(self):
        return True

    def write(self, s):
        self.n += len(s)
        if self.n > PRINT_LIMIT:
            raise _PrintLimit(f"your code printed more than {PRINT_LIMIT // 1_000_000} MB of output")
        return len(s)


class _PrintLimit(Exception):
    pass


class _Worker:
    def __init__(self, module, path):
        self.module, self.path = module, path
        self.objs: dict = {}
        self.linked: dict = {}
        self._count = itertools.count()

    def keep(self, obj) -> tuple:
        for k, v in self.objs.items():
            if v is obj:
                return k
        key = ("w", next(self._count))
        self.objs[key] = obj
        return key

    def handle(self, blob):
        worker = self

        class _U(pickle.Unpickler):
            def persistent_load(self, pid):
                if pid[0] == "link":
                    return worker.linked[tuple(pid[1])]
                if pid[0] == "ref":
                    return worker.objs[tuple(pid[1])]
                if pid[0] == "fn":
                    owner = worker.objs[tuple(pid[1])] if pid[1] is not None else worker.module
                    return getattr(owner, pid[2])
                raise pickle.UnpicklingError(f"unknown id {pid!r}")

        reset, gens, body = pickle.loads(blob)
        if reset:
            self.linked.clear()
            self.objs.clear()
        for key, st in gens.items():
            g = self.linked.get(tuple(key))
            if g is None:
                self.linked[tuple(key)] = _new_gen(st)
            else:
                _set_gen_state(g, st)
        u = _U(io.BytesIO(body))
        payload = u.load()
        for key, obj in u.load():
            self.linked[tuple(key)] = obj
        args = None
        try:
            kind = payload[0]
            if kind == "call":
                _, key, name, a, kw = payload
                args = (a, kw)
                owner = self.module if key is None else self.objs[tuple(key)]
                fn = owner if name is None else getattr(owner, name)
                result = ("ok", _encode(fn(*a, **kw), self))
            elif kind == "run":
                _, fn, a, kw = payload
                args = (a, kw)
                result = ("ok", _encode(fn(self.module, *a, **kw), self))
            elif kind == "getattr":
                obj = self.objs[tuple(payload[1])]
                val = getattr(obj, payload[2])
                if callable(val) and not isinstance(val, type) and hasattr(val, "__self__"):
                    result = ("ok", {_FN: (payload[1], payload[2])})
                else:
                    result = ("ok", _encode(val, self))
            elif kind == "setattr":
                setattr(self.objs[tuple(payload[1])], payload[2], payload[3])
                result = ("ok", None)
            else:
                raise ValueError(f"unknown request {kind!r}")
        except BaseException as e:               # noqa: BLE001 -- every failure is reported as data
            result = ("raise", self._describe(e))
        arg_states = None
        if args is not None:
            try:
                arg_states = ([_state_of(v) for v in args[0]], {k: _state_of(v) for k, v in args[1].items()})
            except Exception:
                arg_states = None
        kept = {}
        for key, obj in self.linked.items():
            try:
                kept[key] = ("gen", _gen_state(obj)) if key[0] == "g" else ("obj", _attrs_of(obj))
            except Exception:
                pass
        return (result[0], result[1], arg_states, kept)

    def _describe(self, e: BaseException) -> dict:
        import builtins
        where = ""
        for frame in reversed(traceback.extract_tb(e.__traceback__)):
            if Path(frame.filename).resolve() == self.path:
                where = f" (at {self.path.name} line {frame.lineno})"
                break
        if isinstance(e, SystemExit):
            return {"kind": "exit", "type": "SystemExit", "message": f"status {e.code}", "where": where}
        if isinstance(e, _PrintLimit):
            return {"kind": "error", "type": "RuntimeError", "builtin": True, "message": str(e), "where": ""}
        if type(e).__name__ == "DrawContractError" and type(e).__module__ == "slamnav.labs.checks":
            return {"kind": "draw", "type": "DrawContractError", "message": str(e), "where": where}
        t = type(e)
        builtin = t.__module__ == "builtins" and getattr(builtins, t.__name__, None) is t
        if not builtin:                          # a library's exception: report its nearest builtin base
            for base in t.__mro__[1:]:
                if base.__module__ == "builtins" and issubclass(base, Exception) and base is not Exception:
                    msg = _safe_str(e) if t.__name__.lstrip("_").endswith(base.__name__) else f"{t.__name__}: {_safe_str(e)}"
                    return {"kind": "error", "type": base.__name__, "builtin": True, "message": msg, "where": where}
        return {"kind": "error", "type": t.__name__, "builtin": builtin, "message": _safe_str(e), "where": where}


def _safe_str(e) -> str:
    try:
        return str(e)[:2000]
    except Exception:
        return "(its message could not be printed)"


def _serve(conn, path: str, lab_dir: str, memory_mb: int) -> None:
    """The worker's main loop: import the submission, then answer requests until the pipe closes."""
    import resource
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    sys.stdout = sys.stderr = _Output()
    os.environ["OMP_NUM_THREADS"] = "1"
    if memory_mb > 0:
        limit = memory_mb * 2 ** 20
        try:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        except (ValueError, OSError):
            pass
    try:
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    except (ValueError, OSError):
        pass
    from slamnav.labs.submission import SubmissionError, load_submission
    try:
        module = load_submission(path, lab_dir)
    except SubmissionError as e:
        conn.send_bytes(pickle.dumps(("import_error", str(e))))
        return
    except BaseException as e:                   # noqa: BLE001 -- exit() or a print flood at import time
        conn.send_bytes(pickle.dumps(("import_error", f"importing {Path(path).name} raised {type(e).__name__}: "
                                                      f"{_safe_str(e)}")))
        return
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
    worker = _Worker(module, Path(path).resolve())
    conn.send_bytes(pickle.dumps(("ready",)))
    while True:
        try:
            blob = conn.recv_bytes()
        except (EOFError, OSError):
            return
        try:
            reply = worker.handle(blob)
            out = pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
        except BaseException as e:               # noqa: BLE001
            out = pickle.dumps(("raise", {"kind": "error", "type": "RuntimeError", "builtin": True,
                                          "message": f"the grader could not run this call: {type(e).__name__}: "
                                                     f"{_safe_str(e)}", "where": ""}, None, {}),
                               protocol=pickle.HIGHEST_PROTOCOL)
        conn.send_bytes(out)


class LocalSubmission:
    """The same interface as :class:`Sandbox` on a module imported in this process (for a student
    running the visible tests: prints and the debugger work)."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        return getattr(self._module, name)

    def run(self, fn, *args, **kwargs):
        return fn(self._module, *args, **kwargs)

    def begin_test(self, label: str = "") -> None:
        pass

    def close(self) -> None:
        pass
