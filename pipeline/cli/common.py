"""What the Hydra entry points share: run directories, error reporting, config dump.

The contract (docs/runs.md):

* **Unique default directories.** ``${run_stamp:}`` in ``hydra.run.dir`` / ``hydra.sweep.dir``
  is the start time to the microsecond plus the process id
  (``2026-12-16_04-36-45.123456_4242``), fixed for the whole process.
* **Nothing mixed.** A run refuses a run directory that already holds files
  (``error: hydra.run.dir: ...``, exit 2) unless ``run.overwrite=true``; then the earlier
  run's files (those its ``run.json`` lists) are replaced, other files are left alone.
* **Complete or absent.** A task writes into a hidden staging directory
  ``<run dir>/.partial-<pid>-<token>/``; only after it has finished are its files moved
  into the run directory, and ``run.json`` (the list of files) is written last. A directory
  without ``run.json`` holds no complete run.
* **Only what the run created is removed.** :class:`RunDirs` (a Hydra callback) creates
  the run directory itself before Hydra would and remembers what it created; a rejected
  command removes exactly that, never a directory that was there before.
* **One line per failure.** A :class:`ConfigError` is ``error: <key> ...``; anything else is
  ``error: internal: <Type>: <message>`` with a hint (``PENDULUM_TRACEBACK=1`` prints the
  trace); exit 2. In a multirun a failing job is recorded instead, the other jobs run, and
  the failures are listed at the end (and in ``<sweep dir>/failures.yaml``), exit 2.
"""
from __future__ import annotations

import contextlib
import datetime
import json
import os
import re
import secrets
import shutil
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback  # hydra-core >= 1.3.2 is pinned
from omegaconf import DictConfig, OmegaConf

from pipeline.core import interrupt
from pipeline.core.arguments import parse_as_ours
from pipeline.core.io import write_atomic, write_failure, write_json
from pipeline.core.validation import ConfigError

MARKER = "run.json"                 # written last: the run's files are all there
STAGING = ".partial-"               # prefix of the hidden staging directory inside a run directory
FAILURES = ".failures"              # per-job failure records of a multirun (inside the sweep dir)
TRACE_ENV = ("PENDULUM_TRACEBACK", "HYDRA_FULL_ERROR")
#: the user's own HYDRA_FULL_ERROR while a command sets it for Hydra (:func:`_hydra_errors_raised`); in
#: the environment, so a multirun's job processes read the user's wish too
_USER_FULL_ERROR = "PENDULUM_USER_HYDRA_FULL_ERROR"
_SWEEP_ENV = "PENDULUM_SWEEP_STATE"  # the parent's view of the sweep dir, for launcher processes
TRACE_HINT = "set PENDULUM_TRACEBACK=1 for the full trace"


# -- unique default directory names ------------------------------------------------------

_STAMPS: dict[str, str] = {}


def run_stamp(fmt: str = "%Y-%m-%d_%H-%M-%S") -> str:
    """``<start time>.<microseconds>_<pid>``, the same for every call in one process."""
    if fmt not in _STAMPS:
        now = datetime.datetime.now()
        _STAMPS[fmt] = f"{now.strftime(fmt)}.{now.microsecond:06d}_{os.getpid()}"
    return _STAMPS[fmt]


if not OmegaConf.has_resolver("run_stamp"):
    # cached in the config (and copied into each sweep job's config by Hydra), so a
    # launcher's worker process sees the parent's value
    OmegaConf.register_new_resolver("run_stamp", lambda fmt="%Y-%m-%d_%H-%M-%S": run_stamp(fmt),
                                    use_cache=True)


# -- Hydra's view ------------------------------------------------------------------------

def output_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def task_overrides() -> list[str]:
    """The command line's overrides as typed: an override holding ``${...}`` is text here, not
    resolved (a failing one is the task's error, naming its key, not an internal one)."""
    from hydra.core.hydra_config import HydraConfig

    return _unresolved(HydraConfig.get().overrides.task)


def _unresolved(overrides) -> list[str]:
    return [str(o) for o in OmegaConf.to_container(overrides, resolve=False)]


def is_multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    try:
        return HydraConfig.get().mode == RunMode.MULTIRUN
    except ValueError:  # HydraConfig not set
        return False


def write_config(out: Path, cfg: DictConfig, overrides: list[str]) -> None:
    """The resolved config and the command-line overrides, as Hydra would keep them."""
    plain = OmegaConf.to_container(cfg, resolve=True)
    plain.pop("hydra", None)
    write_atomic(out / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(plain)))
    write_atomic(out / "overrides.yaml", OmegaConf.to_yaml(OmegaConf.create(list(overrides))))


# -- error lines -------------------------------------------------------------------------

def internal_line(exc: BaseException) -> str:
    """``internal: <Type>: <first line of the message> (<hint>)`` for an unforeseen exception."""
    msg = str(exc).strip().splitlines()
    return f"internal: {type(exc).__name__}" + (f": {msg[0]}" if msg else "") + f" ({TRACE_HINT})"


def _want_trace() -> bool:
    asked = {k: os.environ.get(k, "") for k in TRACE_ENV}
    if _USER_FULL_ERROR in os.environ:  # HYDRA_FULL_ERROR is the command's own, not the user's
        asked["HYDRA_FULL_ERROR"] = os.environ[_USER_FULL_ERROR]
    return any(v not in ("", "0") for v in asked.values())


def failure_line(exc: BaseException) -> str:
    """The text after ``error: `` for any exception a task raised (trace first if asked for)."""
    if isinstance(exc, ConfigError):
        return str(exc)
    if _want_trace():
        traceback.print_exception(type(exc), exc, exc.__traceback__, file=sys.stderr)
    return internal_line(exc)



def refused(exc: Exception) -> int:
    """A command's one line for ``exc``, raised before it wrote anything, and exit status 2: a
    :class:`ConfigError` is bad input, anything else a bug said as one; the exception a signal
    turned into goes on to the command's own handler (:func:`pipeline.core.interrupt.command`)."""
    if not isinstance(exc, ConfigError) and interrupt.SIGNALLED:
        raise exc
    print(f"error: {failure_line(exc)}", file=sys.stderr)
    return 2

# -- which directories this process created ----------------------------------------------

_CREATED: dict[Path, Path | None] = {}  # run dir -> topmost directory this process created for it


def claim(out: Path) -> None:
    """Create ``out`` (and missing parents) unless it exists; remember what was created.

    Called before Hydra creates the directory, so :func:`release` later knows whether a
    directory is the run's own or was there before (then it is never removed).
    """
    out = Path(os.path.abspath(out))
    if out in _CREATED:
        return
    try:
        _claim(out)
    except OSError as exc:  # a name the file system refuses (too long), a parent it cannot read
        raise ConfigError(f"hydra.run.dir: cannot create {out}: {exc.strerror or exc}") from None


def _claim(out: Path) -> None:
    if out.exists() or out.is_symlink():
        if not out.is_dir():
            raise ConfigError(f"hydra.run.dir: {out} exists and is not a directory")
        _CREATED[out] = None
        return
    top = out
    while not top.parent.exists() and top.parent != top:
        top = top.parent
    try:
        out.mkdir(parents=True)
    except FileExistsError:  # another process made it in between: it is not ours
        _CREATED[out] = None
        return
    except OSError:  # the parents made before the last step failed go again
        for d in out.parents:
            if not d.is_relative_to(top) or not d.exists():
                continue
            try:
                d.rmdir()
            except OSError:
                break
        raise
    _CREATED[out] = top


def release(out: Path) -> None:
    """Remove ``out`` and the parents created for it, if this process created them and they are empty."""
    out = Path(os.path.abspath(out))
    top = _CREATED.pop(out, None)
    if top is None:
        return
    d = out
    while True:
        try:
            d.rmdir()  # only succeeds on an empty directory
        except OSError:
            return
        if d == top:
            return
        d = d.parent


def _visible(out: Path) -> list[str]:
    """The entries of a run directory, ignoring staging directories of this or earlier runs (and the
    hidden directory a commit killed half-way left the replaced run's files in)."""
    try:
        return sorted(p.name for p in out.iterdir() if not p.name.startswith((STAGING, OLD)))
    except FileNotFoundError:
        return []


def _overwrite_flag(cfg: DictConfig) -> bool:
    value = OmegaConf.select(cfg, "run.overwrite", default=False)
    if not isinstance(value, bool):
        raise ConfigError(f"run.overwrite must be true or false, got {value!r}")
    return value


# -- complete or absent ------------------------------------------------------------------

OLD = ".replaced-"  # prefix of the hidden directory the replaced run's files wait in until the new run is in


@contextlib.contextmanager
def _locked(out: Path):
    """An exclusive lock on the run directory for the length of a commit (``flock`` on the
    directory itself, no lock file): two runs into one directory commit one after the other, so
    the second sees the first's files. Where ``fcntl`` is missing (Windows), no lock."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover
        yield
        return
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _earlier_files(out: Path) -> list[str]:
    """The files the run directory's ``run.json`` lists (an earlier complete run), plain names only."""
    try:
        files = json.loads((out / MARKER).read_text()).get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    return [n for n in map(str, files) if n and Path(n).name == n and not n.startswith(".")]


def _commit(stage: Path, out: Path, overwrite: bool, overrides: list[str], entry: str, key: str) -> list[str]:
    """Move the finished run from ``stage`` into ``out``, all or nothing.

    ``run.json`` is written into the staging directory first, so every byte of the new run is on
    disk before anything in ``out`` changes (a full disk fails here, with ``out`` untouched); what
    follows are renames within one directory. With ``overwrite`` the earlier run's files are
    renamed aside into a hidden ``.replaced-*`` directory, not deleted, and removed only after the
    new ``run.json`` is in place; a rename that fails puts everything back as it was."""
    names = sorted(p.name for p in stage.iterdir())
    write_json(stage / MARKER, {"complete": True, "files": names,
                                "command": ["python", "-m", entry, *sys.argv[1:]],
                                "overrides": list(overrides),
                                "finished": datetime.datetime.now().isoformat(timespec="microseconds"),
                                "pid": os.getpid()})
    with _locked(out):
        if not overwrite and _visible(out):
            raise ConfigError(f"{key}: {out} was filled by another run meanwhile; nothing written "
                              "(set run.overwrite=true to replace it)")
        aside = out / f"{OLD}{os.getpid()}-{secrets.token_hex(3)}"
        moved_aside: list[str] = []
        moved_in: list[str] = []
        try:
            # the old marker first: from here until the new one the directory is incomplete
            earlier = _earlier_files(out) if overwrite else []
            replaced_names = [MARKER] + sorted((set(earlier) | set(names)) - {MARKER})
            for name in replaced_names:
                old = out / name
                if old.is_file() or old.is_symlink():
                    if not moved_aside:
                        aside.mkdir()
                    os.replace(old, aside / name)
                    moved_aside.append(name)
            for name in names + [MARKER]:  # run.json last
                os.replace(stage / name, out / name)
                moved_in.append(name)
        except BaseException:
            for name in reversed(moved_in):
                with contextlib.suppress(OSError):
                    os.replace(out / name, stage / name)
            for name in reversed(moved_aside):
                with contextlib.suppress(OSError):
                    os.replace(aside / name, out / name)
            with contextlib.suppress(OSError):
                aside.rmdir()
            raise
        shutil.rmtree(aside, ignore_errors=True)  # the new run is complete: the old one may go
    return names


_DEST: dict[Path, Path] = {}
#: lines a task announces while it runs (its "ok -> <dir>"), printed once its files are committed
_PENDING: list[list[str]] = []


def shown(path: Path) -> Path:
    """The directory a task's files end up in: a staging directory stands for its run directory."""
    return _DEST.get(Path(path), Path(path))


def budget_note(summary: dict, key: str) -> str:
    """``"; <key>=600 s ran out: 12 of 490000 runs unfinished (solver_failed)"`` for a batch whose
    whole-command budget ended before every run was done, else ``""``: said on the result line."""
    budget = summary.get("budget") or {}
    if not budget.get("unfinished"):
        return ""
    return (f"; {key}={budget['max_wall_s']:g} s ran out: {budget['unfinished']} runs unfinished "
            "(solver_failed)")


def announce(line: str, **_: Any) -> None:
    """A task's result line (``... -> <run dir>``): printed when the run's files are committed,
    never for a run whose commit failed (then its error line is all). Outside a commit: at once."""
    if _PENDING:
        _PENDING[-1].append(line)
    else:
        print(line, flush=True)


def into_run_dir(task: Callable[[DictConfig, Path, list[str]], Any], cfg: DictConfig, out: Path,
                 overrides: list[str], overwrite: bool | None = None, key: str = "hydra.run.dir") -> Any:
    """Run ``task`` so that ``out`` ends up with its complete file set (and ``run.json``) or nothing new.

    ``out`` must exist. Refused (``ConfigError``, before ``task`` runs) if ``out`` holds files
    and ``overwrite`` (default: the config's ``run.overwrite``) is false, or if ``out`` is not
    writable; ``key`` is the setting the message names. A failed commit (a full disk) leaves
    ``out`` as it was: ``OSError`` as :func:`write_failure` words it, a ``ConfigError`` naming ``key``.
    """
    out = Path(out)
    if overwrite is None:
        overwrite = _overwrite_flag(cfg)
    existing = _visible(out)
    if existing and not overwrite:
        shown_names = ", ".join(existing[:3]) + (", ..." if len(existing) > 3 else "")
        raise ConfigError(f"{key}: {out} is not empty ({shown_names}); choose another "
                          f"{key} or set run.overwrite=true to replace the run in it")
    stage = out / f"{STAGING}{os.getpid()}-{secrets.token_hex(3)}"
    try:
        stage.mkdir()
        probe = stage / ".probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"{key}: cannot write to {out}: {exc.strerror or exc}") from None
    _DEST[stage] = out
    _PENDING.append([])
    try:
        result = task(cfg, stage, overrides)
        try:
            _commit(stage, out, overwrite, overrides, getattr(task, "__module__", "?"), key)
        except OSError as exc:
            raise ConfigError(f"{key}: {write_failure(out, exc)}; nothing written "
                              "(what was there is kept)") from None
    finally:
        lines = _PENDING.pop()
        _DEST.pop(stage, None)
        shutil.rmtree(stage, ignore_errors=True)
    for line in lines:  # only here: the run is committed
        print(line, flush=True)
    return result


# -- the wrapper around every Hydra task -------------------------------------------------

def _terminate(signum, frame):  # SIGTERM: unwind like Ctrl-C, so staging and created dirs go
    interrupt.SIGNALLED.append(signum)
    raise SystemExit(128 + signum)


def _interrupted() -> None:
    interrupt.exit_interrupted("nothing written")


def guarded(task: Callable[[DictConfig, Path, list[str]], object]) -> Callable[[DictConfig], None]:
    """Run ``task`` into Hydra's run directory under the contract of this module.

    A single run that fails prints ``error: ...`` and exits 2, leaving only what was there
    before. In a multirun the job's failure is printed, recorded for the summary at the end
    (:class:`RunDirs`) and the wrapper returns, so Hydra goes on with the next job.
    """
    def wrapper(cfg: DictConfig) -> Any:
        out = output_dir()
        multirun = is_multirun()
        if multirun:
            _die_with_the_sweep()
        saved = {}
        if not multirun and threading.current_thread() is threading.main_thread():
            interrupt.SIGNALLED.clear()
            saved[signal.SIGTERM] = signal.signal(signal.SIGTERM, _terminate)
            if interrupt.ours_to_set():  # not when SIGINT is ignored
                saved[signal.SIGINT] = signal.signal(signal.SIGINT, interrupt.raise_interrupted)
        ok = False
        try:
            result = into_run_dir(task, cfg, out, task_overrides(),
                                  key="hydra.sweep.dir" if multirun else "hydra.run.dir")
            ok = True
            return result
        except Exception as exc:  # noqa: BLE001 - every failure becomes one line
            if interrupt.SIGNALLED:  # the signal, turned into another exception on its way
                if interrupt.SIGNALLED[-1] == signal.SIGINT:
                    if multirun:  # the multirun's own line and clean-up (main), as for the interrupt itself
                        raise interrupt.Interrupted() from None
                    _interrupted()
                sys.exit(128 + interrupt.SIGNALLED[-1])
            line = failure_line(exc)
        except KeyboardInterrupt:
            if multirun:
                raise
            _interrupted()
        finally:
            if not ok:
                _release_job_dir(out, multirun)
            for sig, handler in saved.items():
                signal.signal(sig, handler)
        if not multirun:
            print(f"error: {line}", file=sys.stderr)
            sys.exit(2)
        _record_failure(line)
        return None
    return wrapper


# -- multirun: failures recorded per job, listed at the end ------------------------------

def _hydra():
    from hydra.core.hydra_config import HydraConfig

    return HydraConfig.get()


def _die_with_the_sweep() -> None:
    """In a launcher's worker process (joblib's loky workers), end this process when the multirun's
    main process ends: killed with SIGTERM or ``kill -9``, it cannot stop its workers, which would
    go on running and writing jobs (:func:`pipeline.core.lifetime.die_with_parent`)."""
    from pipeline.core.lifetime import die_with_parent

    state = _sweep_state()
    main = state.get("pid")
    if not isinstance(main, int) or main == os.getpid():
        return
    if os.getppid() == main:
        die_with_parent(main)
    elif state.get("local_workers"):  # a joblib worker is the main process's child: that one is gone
        os._exit(1)


def _release_job_dir(out: Path, multirun: bool) -> None:
    if not multirun:
        release(out)
        return
    # a job's directory is made by Hydra in whichever process runs the job; it is the
    # job's own unless the parent saw it before the multirun started
    state = _sweep_state()
    if not state:
        return
    root, before = Path(state["root"]), set(state["existing"])
    d = Path(os.path.abspath(out))
    while d != root and root in d.parents and str(d) not in before:
        try:
            d.rmdir()
        except OSError:
            return
        d = d.parent


def _record_failure(line: str) -> None:
    hc = _hydra()
    num, overrides = hc.job.num, _unresolved(hc.overrides.task)
    print(f"error: job #{num} ({' '.join(overrides)}): {line}", file=sys.stderr, flush=True)
    try:
        write_json(Path(hc.sweep.dir) / FAILURES / f"{num}.json",
                   {"job": num, "overrides": overrides, "error": line})
    except OSError:
        pass



_STATUS = {"code": 0}


def exit_status() -> int:
    """What the process should exit with after ``main()`` returned: 2 if a multirun job failed."""
    return _STATUS["code"]


def _resolved_dir(config: DictConfig, mode: str) -> str:
    """``hydra.<mode>.dir``; one that does not resolve (``hydra.run.dir='${nope}'``) is a ConfigError naming it."""
    from omegaconf.errors import OmegaConfBaseException

    try:
        return str(config.hydra[mode].dir)
    except OmegaConfBaseException as exc:
        raise ConfigError(f"hydra.{mode}.dir: does not resolve: {str(exc).splitlines()[0]}") from None


_ABSENT = object()
_PLAIN_INTERPOLATION = re.compile(r"\$\{([A-Za-z_][\w.]*)\}")  # ${roa.shard}; not ${hydra:...} or ${resolver:...}


def check_dir_settings(config: DictConfig, templates: tuple[str, ...] = ()) -> None:
    """Refuse, before Hydra makes a directory or writes a file, the Hydra settings that would leave
    files a run did not write, or put its directory elsewhere than the directory setting says:

    * ``hydra.output_subdir`` set: Hydra writes ``.hydra/`` into the run directory before the task
      is checked (and the run's own ``config.yaml`` / ``overrides.yaml`` are its record);
    * a ``hydra/job_logging`` whose handler writes a file (``hydra/job_logging=default``'s ``<job>.log``);
    * a config value interpolated into a directory setting (``templates``, e.g. ``hydra.run.dir``)
      that is not a plain name: ``roa.shard=../..`` or ``robustness.study=../../x`` would make
      folders outside ``outputs/``. A ``/`` in the setting itself is the user's choice and stays.
    """
    sub = OmegaConf.select(config, "hydra.output_subdir", default=None)
    if sub is not None:
        raise ConfigError(f"hydra.output_subdir={sub}: Hydra would write its copy of the config into the run "
                          "directory before the run is checked; the run keeps config.yaml and overrides.yaml "
                          "itself (docs/runs.md): leave hydra.output_subdir null")
    handlers = OmegaConf.select(config, "hydra.job_logging.handlers", default=None) or {}
    for name, handler in handlers.items():
        cls = str((handler or {}).get("class", ""))
        if "FileHandler" in cls:
            raise ConfigError(f"hydra/job_logging: its handler {name!r} ({cls}) writes a log file into the run "
                              "directory; use the default (hydra/job_logging=stdout) or hydra/job_logging=disabled")
    for setting in templates:
        _interpolated_names_checked(config, setting, _interpolated_keys(config, setting))


def _interpolated_keys(config: DictConfig, setting: str) -> list[str]:
    """The config keys (not ``hydra.*``) a directory setting interpolates plainly (``${roa.shard}``)."""
    text = OmegaConf.select(config, setting, default=None, throw_on_resolution_failure=False)
    parent, _, leaf = setting.rpartition(".")
    node = OmegaConf.select(config, parent, default=None)
    raw = OmegaConf.to_container(node, resolve=False).get(leaf) if isinstance(node, DictConfig) else text
    return [k for k in sorted(set(_PLAIN_INTERPOLATION.findall(str(raw or "")))) if not k.startswith("hydra.")]


def _interpolated_names_checked(config: DictConfig, setting: str, keys: list[str]) -> None:
    for key in keys:
        found = OmegaConf.select(config, key, default=_ABSENT, throw_on_resolution_failure=False)
        if found is _ABSENT:  # a key that does not exist: the directory's own "does not resolve" line
            continue
        value = str(found)
        if value in ("", ".", "..") or any(c in value for c in "/\\\0"):
            raise ConfigError(f"{key} must be a plain name (not empty, no '/', not '..'): {key}={value!r} "
                              f"names a folder of {setting}")


def sweep_jobs(overrides: list[str]) -> list[list[str]]:
    """The overrides of each job of a sweep over ``overrides``, as Hydra's basic sweeper splits them:
    the cartesian product of every sweep override (``a=1,2``, ``range()``, ``choice()``, ``glob()``),
    by Hydra's public override parser."""
    import itertools

    from hydra.core.override_parser.overrides_parser import OverridesParser

    choices = []
    for o in OverridesParser.create().parse_overrides(list(overrides)):
        if o.is_sweep_override():
            key = o.get_key_element()
            choices.append([f"{key}={v}" for v in o.sweep_string_iterator()])
        else:
            choices.append([o.input_line])
    return [list(job) for job in itertools.product(*choices)]


def _sweep_jobs(config: DictConfig) -> list[list[str]]:
    """The jobs of a multirun: :func:`sweep_jobs` of ``hydra.sweeper.params`` and the command line."""
    params = OmegaConf.select(config, "hydra.sweeper.params", default=None) or {}
    given = [f"{k}={v}" for k, v in params.items()]
    return sweep_jobs(given + [str(o) for o in OmegaConf.to_container(config.hydra.overrides.task, resolve=False)])


def _jobs_dirs_checked(config: DictConfig, config_name: str | None) -> None:
    """Each job's directory (``hydra.sweep.dir``/``subdir``) checked by :func:`check_dir_settings`
    before Hydra makes any: when those settings interpolate a config value (``${scenario.name}``), each
    job is composed (Hydra's Compose API, in the app's own search path) and its value checked, so
    that ``scenario.name=fine,../../escaped`` is refused before the first job runs. Without such an
    interpolation the jobs' directories are Hydra's numbers and nothing is composed here."""
    keys = {s: _interpolated_keys(config, s) for s in ("hydra.sweep.dir", "hydra.sweep.subdir")}
    if not any(keys.values()):
        return
    from hydra import compose

    for job in _sweep_jobs(config):
        try:
            composed = compose(config_name=config_name, overrides=job, return_hydra_config=True)
        except Exception as exc:
            if not _not_composed(exc):
                raise
            raise ConfigError(f"the job {' '.join(job)}: {hydra_error_line(exc, job)}") from None
        for setting, names in keys.items():  # the settings are the multirun's, the values the job's
            _interpolated_names_checked(composed, setting, names)


class RunDirs(Callback):
    """Hydra callback (``hydra.callbacks.run_dirs`` in conf/config.yaml).

    Before a run: creates the run directory (knowing then that it is the run's own) or
    reports in one line why it cannot. Before a multirun: the same for the sweep directory,
    and notes which directories were there before. After a multirun: lists the failed jobs.
    """

    def on_run_start(self, config: DictConfig, **kwargs) -> None:
        from hydra.core.hydra_config import HydraConfig

        try:
            HydraConfig.instance().set_config(config)  # for ${hydra:...} in the directory name
            check_dir_settings(config, ("hydra.run.dir",))
            claim(Path(str(_resolved_dir(config, "run"))))
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        except Exception as exc:  # noqa: BLE001
            print(f"error: hydra.run.dir: {internal_line(exc)}", file=sys.stderr)
            sys.exit(2)

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        from hydra.core.hydra_config import HydraConfig

        try:
            HydraConfig.instance().set_config(config)
            check_dir_settings(config, ("hydra.sweep.dir",))
            _jobs_dirs_checked(config, kwargs.get("config_name"))
            root = Path(os.path.abspath(str(_resolved_dir(config, "sweep"))))
            existing = []
            if root.is_dir():
                existing = [str(p) for p in root.rglob("*") if p.is_dir()]
                shutil.rmtree(root / FAILURES, ignore_errors=True)  # an earlier multirun's records
            else:
                claim(root)
            local = "joblib" in str(OmegaConf.select(config, "hydra.launcher._target_", default=""))
            os.environ[_SWEEP_ENV] = json.dumps({"root": str(root), "existing": existing, "pid": os.getpid(),
                                                 "local_workers": local,
                                                 "had_multirun_yaml": (root / "multirun.yaml").exists()})
        except ConfigError as exc:
            print(f"error: {str(exc).replace('hydra.run.dir', 'hydra.sweep.dir', 1)}", file=sys.stderr)
            sys.exit(2)
        except Exception as exc:  # noqa: BLE001
            print(f"error: hydra.sweep.dir: {internal_line(exc)}", file=sys.stderr)
            sys.exit(2)

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        root = Path(str(config.hydra.sweep.dir))
        records = []
        for path in (root / FAILURES).glob("*.json"):
            try:
                records.append(json.loads(path.read_text()))
            except (OSError, ValueError):
                continue
        records.sort(key=lambda r: int(r.get("job", 0)))
        shutil.rmtree(root / FAILURES, ignore_errors=True)
        summary = root / "failures.yaml"
        if not records:
            summary.unlink(missing_ok=True)
            return
        _STATUS["code"] = 2
        try:
            write_atomic(summary, OmegaConf.to_yaml(OmegaConf.create(records)))
            where = f" (also in {summary})"
        except OSError:
            where = ""
        print(f"error: {len(records)} job(s) of the multirun failed{where}:", file=sys.stderr)
        for r in records:
            print(f"  #{r['job']} {' '.join(r['overrides'])}: {r['error']}", file=sys.stderr)


def hydra_command(config_name: str, task: Callable[[DictConfig, Path, list[str]], object]) -> Callable[[], int]:
    """The ``main`` of a Hydra command: ``task`` under :func:`guarded`, on ``sys.argv`` and the
    root config ``conf/<config_name>.yaml``; it returns 0, or 2 if a multirun job failed (they
    are listed at the end)."""
    import hydra

    from pipeline.setup.config import CONF_DIR, check_config_dir, check_root_keys
    from pipeline.setup.scenario import check_overrides_read

    def checked(cfg: DictConfig, out: Path, overrides: list[str]) -> object:
        check_root_keys(cfg, config_name)  # a stray +key=value at the root: refused, not ignored
        # plant.params.M=2 on the printed (4.1): refused; also when a scenario file of the search path sets it
        sources = _hydra().runtime.config_sources
        for s in sources:  # --config-dir, hydra.searchpath: a file named like one of conf/'s is shadowed by it
            if s.schema == "file":
                check_config_dir(s.path)  # conf/ itself passes
        check_overrides_read(cfg, overrides, config_name, [s.path for s in sources if s.schema == "file"])
        return task(cfg, out, overrides)

    checked.__module__ = task.__module__  # run.json's command names the command, not this module

    def app(cfg: DictConfig) -> None:
        guarded(checked)(cfg)

    app.__module__ = task.__module__  # Hydra names the job after the command's module
    app = hydra.main(config_path=str(CONF_DIR), config_name=config_name, version_base="1.3")(app)

    def main() -> int:
        _STATUS["code"] = 0  # a main() called again in one process starts clean
        missing = _missing_config_dir(sys.argv[1:])
        if missing is not None:  # Hydra's own answer is three lines and exit 1
            print(f"error: --config-dir: {missing!r} is not a folder (a folder of your own config groups, "
                  f"e.g. scenario/: docs/own-pendulum.md)", file=sys.stderr)
            return 2
        # a single run's interrupt is guarded's; this line is for a multirun's and for one before the task
        multirun = any(a in ("-m", "--multirun") or a.lstrip("+").startswith("hydra.mode=MULTIRUN")
                       for a in sys.argv[1:])
        with interrupt.one_line("the jobs that finished are kept, the one interrupted removed" if multirun
                                else "nothing written"), \
                _hydra_errors_raised():
            _hydra_options_checked(sys.argv[1:])
            try:
                app()
            except KeyboardInterrupt:
                if multirun:
                    _interrupted_sweep()
                raise
            except Exception as exc:  # noqa: BLE001 - what Hydra itself raised (its launcher, sweeper, flags)
                if interrupt.SIGNALLED:
                    raise
                if multirun and _not_composed(exc):  # a job's config (Hydra composes each as it comes)
                    _abandon_sweep()
                elif multirun:
                    _interrupted_sweep()  # nothing it made is left unless a job finished
                print(f"error: {hydra_error_line(exc, sys.argv[1:])}", file=sys.stderr)
                return 2
        return exit_status()

    return main


def _missing_config_dir(argv: list[str]) -> str | None:
    """The value of ``--config-dir``/``-cd`` (Hydra's: a folder added to the config search path)
    when it is not a folder, else None."""
    for i, a in enumerate(argv):
        for flag in ("--config-dir", "-cd"):
            if a == flag and i + 1 < len(argv):
                value = argv[i + 1]
            elif a.startswith(flag + "="):
                value = a[len(flag) + 1:]
            else:
                continue
            if not Path(value).expanduser().is_dir():
                return value
    return None
def _hydra_options_checked(argv: list[str]) -> None:
    """Hydra's own options (``--cfg nope``, a parser the command does not build) checked first by one
    of ours holding them (:func:`pipeline.core.arguments.parse_as_ours`): a usage error is one line,
    exit 2. Hydra's parser comes from ``get_args_parser``, which Hydra's ``main`` calls too (an
    internal, called and not replaced: docs/architecture.md); where it is missing, Hydra parses alone."""
    try:
        from hydra._internal.utils import get_args_parser
    except ImportError:
        return
    parse_as_ours(get_args_parser(), argv)


@contextlib.contextmanager
def _hydra_errors_raised():
    """Within the block, what Hydra's own machinery raises (a launcher refusing ``n_jobs=0``, a
    sweeper refusing ``interval(1,2)``, ``--shell-completion`` without a verb) reaches the command,
    which prints one line (:func:`hydra_error_line`), instead of Hydra's traceback and exit 1: Hydra's
    documented ``HYDRA_FULL_ERROR=1`` (re-raise, do not report), set for the block only."""
    before = os.environ.get("HYDRA_FULL_ERROR")
    os.environ[_USER_FULL_ERROR] = before or ""  # what asks for a trace (_want_trace) is still the user's
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        yield
    finally:
        os.environ.pop(_USER_FULL_ERROR, None)
        if before is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = before


def _not_composed(exc: BaseException) -> bool:
    """Whether what Hydra raised says a config did not compose (:func:`hydra_error_line`'s cases)."""
    import yaml
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    return isinstance(exc, (HydraException, OmegaConfBaseException, yaml.YAMLError)) or type(exc) is ValueError


def hydra_error_line(exc: BaseException, argv: list[str]) -> str:
    """An error Hydra's launcher, sweeper or flag parsing raised, as the text of one line naming the
    setting: the ``hydra.launcher.*`` / ``--flag`` / override it is about where the message lets
    one tell, else :func:`internal_line`'s form with the message."""
    import yaml

    if isinstance(exc, ConfigError):
        return str(exc)
    if isinstance(exc, yaml.YAMLError):
        from pipeline.setup.config import yaml_error_line

        return yaml_error_line(exc)
    msg = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    if "n_jobs" in msg:
        given = [a for a in argv if a.startswith("hydra.launcher.n_jobs=")]
        return f"{given[-1] if given else 'hydra.launcher.n_jobs'}: {msg} (give a number of processes >= 1, or -1: all cores)"
    if "sweep type" in msg:
        sweeps = [a for a in argv if "(" in a.partition("=")[2]]
        return (f"override {', '.join(sweeps) or '?'}: {msg}; the basic sweeper takes comma lists and "
                "range(start,stop,step) only")
    if "subcommand" in msg and any(a.startswith("--shell-completion") or a == "-sc" for a in argv):
        return f"--shell-completion: {msg} (e.g. --shell-completion install=bash)"
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(exc, (HydraException, OmegaConfBaseException)):  # the config did not compose
        return composition_line(exc)
    if type(exc) is ValueError:  # Hydra's check of a group's value (`sim=5`), which names no override
        from pipeline.setup.config import group_value_line

        return group_value_line([a for a in argv if "=" in a and not a.startswith("-")], composition_line(exc))
    return internal_line(exc)


def composition_line(exc: BaseException) -> str:
    """Hydra's composition error (an unknown ``scenario=``, a bad override) as one line.

    Hydra prints these over several lines (the options one per line, its search path, a hint
    about ``HYDRA_FULL_ERROR``); the command's contract is one line naming the key, exit 2.
    """
    from pipeline.setup.scenario import package_line

    text = str(exc).split("Config search path:")[0]
    if package_line(text):
        return package_line(text)
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    # the lines after "Available options in '<group>':" are the options, one per line
    cut = next((i + 1 for i, ln in enumerate(lines) if ln.startswith("Available options")), len(lines))
    head, options = lines[:cut], lines[cut:]
    line = " ".join(h if h.endswith((".", ":")) else h + "." for h in head).replace(":.", ":")
    override = getattr(exc, "override", None)  # a parse error names the override, not the key
    if override and override not in line:
        line = f"override {override!r}: {line}"
    return f"{line} {', '.join(options)}" if options else line


def _sweep_state() -> dict:
    """What :meth:`RunDirs.on_multirun_start` noted of the sweep directory ({} if nothing or unreadable)."""
    try:
        state = json.loads(os.environ.get(_SWEEP_ENV, "{}"))
    except ValueError:
        return {}
    return state if isinstance(state, dict) else {}


def _abandon_sweep() -> None:
    """A sweep whose jobs do not compose leaves nothing: the ``multirun.yaml`` Hydra wrote before
    composing the jobs goes unless one was there before, and the sweep directory if this process
    made it."""
    state = _sweep_state()
    root = Path(state.get("root", ""))
    if not root.name:
        return
    if not state.get("had_multirun_yaml", True):
        (root / "multirun.yaml").unlink(missing_ok=True)
    release(root)  # only if this process made it, and it is empty


def _interrupted_sweep() -> None:
    """A multirun interrupted before any job finished leaves what one that does not compose leaves
    (:func:`_abandon_sweep`): nothing it made. With a finished job the sweep stays, ``multirun.yaml``
    with it (the jobs' record, read by ``collect``)."""
    root = Path(_sweep_state().get("root", ""))
    if not root.name or not root.is_dir():
        return
    if {p.name for p in root.iterdir()} <= {"multirun.yaml", FAILURES}:
        shutil.rmtree(root / FAILURES, ignore_errors=True)
        _abandon_sweep()


