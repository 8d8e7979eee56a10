"""pytest plugin: every lmifb design file under a path is a test that passes iff it is certified.

Equation numbers refer to the paper cited in README.md. Registered through the ``pytest11`` entry point
(``lmifb.pytest_plugin``), so ``pip install lmifb`` makes it available::

    pytest --lmifb designs/ --junitxml=lmifb.xml

collects every ``*.json`` file under ``designs/`` whose JSON value has ``"schema": "lmifb/design/v1"`` as
one test item (in every subfolder, also those pytest's ``norecursedirs`` names, such as ``build``). The
item runs what ``lmifb-verify`` runs (design or audit, the design file's simulations, ``proofs_check``;
no files are written) and

* passes when the verdict is ``certified``;
* fails when it is ``not-certified`` (the failing checks are listed with their margins and
  tolerances), when the LMIs are proved infeasible, or when the file is refused (its error message);
* fails when the verdict is ``inconclusive`` (a solver failure, an unresolvable margin), unless
  ``--lmifb-allow-inconclusive`` is given: then it is skipped with the reason.

Like the command line, this is a front end: it uses :mod:`lmifb.cli`, never the reverse.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

__all__ = ["LmifbDesignFailed", "LmifbDesignFile", "LmifbDesignItem"]


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("lmifb", "lmifb design files as tests (passes iff certified)")
    group.addoption("--lmifb", action="append", default=[], metavar="PATH",
                    help="collect every lmifb design file (*.json with \"schema\": \"lmifb/design/v1\") "
                         "under PATH as a test; may be repeated")
    group.addoption("--lmifb-allow-inconclusive", action="store_true", default=False,
                    help="skip (instead of fail) designs whose verdict is inconclusive")
    group.addoption("--lmifb-no-simulate", action="store_true", default=False,
                    help="do not run the design files' simulations")
    group.addoption("--lmifb-timeout", type=float, default=None, metavar="S",
                    help="time limit of each design (inconclusive after S seconds)")


def pytest_configure(config: pytest.Config) -> None:
    """With ``--lmifb PATH`` and no test paths of its own, pytest collects only the designs (not the
    project's ``testpaths``); paths given on the command line are collected as well."""
    roots = [Path(p).resolve() for p in config.getoption("lmifb")]
    config.stash[_ROOTS] = roots
    if not roots:
        return
    from_testpaths = getattr(config, "args_source", None) is not pytest.Config.ArgsSource.ARGS
    given = [] if from_testpaths else list(config.args)
    config.args[:] = given + [str(r) for r in roots if not any(_under(r, Path(g).resolve()) for g in given)]


_ROOTS = pytest.StashKey[list[Path]]()


def _under(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


@pytest.hookimpl(tryfirst=True)
def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Enter every folder under an ``--lmifb`` root, also those pytest's ``norecursedirs`` names
    (``build``, ``dist``, ``.*``, ...): a design in ``designs/build/`` is a design like any other, and a
    gate that skipped it would pass while ``lmifb-verify`` refuses it. What ``--ignore`` /
    ``--ignore-glob`` name, ``__pycache__`` and virtual environments are left to pytest's own rule."""
    import fnmatch

    roots = config.stash.get(_ROOTS, [])
    if not roots or collection_path.name == "__pycache__" or not collection_path.is_dir():
        return None
    path = collection_path.resolve()
    if not any(_under(path, r) for r in roots):
        return None
    ignored = [Path(x).resolve() for x in config.getoption("ignore") or []]
    globs = [str(Path(x).resolve()) for x in config.getoption("ignore_glob") or []]
    if any(_under(path, i) for i in ignored) or any(fnmatch.fnmatch(str(path), g) for g in globs):
        return None
    if (path / "pyvenv.cfg").is_file() or (path / "conda-meta" / "history").is_file():
        return None
    return False


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    roots = parent.config.stash.get(_ROOTS, [])
    if file_path.suffix != ".json" or not any(_under(file_path.resolve(), r) for r in roots):
        return None
    from lmifb.cli import is_design_file

    if not is_design_file(file_path):
        return None
    collector: pytest.Collector = LmifbDesignFile.from_parent(parent, path=file_path)
    return collector


class LmifbDesignFile(pytest.File):
    """A design file: one test item, named after the file."""

    def collect(self) -> Iterator[pytest.Item]:
        yield LmifbDesignItem.from_parent(self, name=self.path.stem)


class LmifbDesignFailed(Exception):
    """The design is not certified (or was refused); the message is the report."""


class LmifbDesignItem(pytest.Item):
    """``lmifb-verify`` on one design file, as a test."""

    def runtest(self) -> None:
        from lmifb.cli import check_design, outcome_of
        from lmifb.errors import LmifbError

        config = self.config
        try:
            doc = check_design(self.path, simulate=not config.getoption("lmifb_no_simulate"),
                               timeout=config.getoption("lmifb_timeout"))
        except LmifbError as exc:
            from lmifb.design_file import read_json_file

            try:   # the design file itself, so that an infeasibility is proved for it (or not)
                raw = read_json_file(self.path)
            except LmifbError:
                raw = None
            self._refused(outcome_of(exc, raw).value, str(exc))
            return
        cert = doc["certificate"]
        if cert["verdict"] == "certified":
            return
        report = _report(doc)
        if cert["verdict"] == "inconclusive":
            self._inconclusive(report)
        raise LmifbDesignFailed(report)

    def _refused(self, outcome: str, message: str) -> None:
        """An lmifb error on the way: refused input, proved infeasibility, or an open question."""
        if outcome == "inconclusive":
            self._inconclusive(f"{self.path}: INCONCLUSIVE: {message}")
        word = "refused (bad input)" if outcome == "bad-input" else outcome.upper()
        raise LmifbDesignFailed(f"{word}: " + message.replace("\n", "\n  "))

    def _inconclusive(self, report: str) -> None:
        if self.config.getoption("lmifb_allow_inconclusive"):
            pytest.skip(report.replace("\n", " "))
        raise LmifbDesignFailed(report + "\n(an inconclusive verdict fails; --lmifb-allow-inconclusive "
                                         "skips it instead)")

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> Any:
        if isinstance(excinfo.value, LmifbDesignFailed):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, None, f"lmifb design {self.path.name}"


def _report(doc: dict[str, Any]) -> str:
    """The verdict and every check that did not pass, with its margin and tolerance."""
    cert = doc["certificate"]
    lines = [f"{doc.get('name')}: {cert['verdict'].upper()}"]
    for check in cert["checks"]:
        if check["status"] != "pass":
            lines.append(f"  {check['status'].upper():<12} {check['id']}: margin {_number(check['margin'])} "
                         f"(tolerance {_number(check['tolerance'])}) -- {check['title']}")
    return "\n".join(lines)


def _number(value: Any) -> str:
    return f"{value:.3g}" if isinstance(value, (int, float)) else str(value)
