"""code.json: which code trained a run, one record per start or resume."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from startcurriculum.experiments.provenance import code_record, source_commit
from startcurriculum.experiments.rundir import RunDirectory

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")


def record(start: int, commit: str) -> dict:
    return {"started_at_iteration": start, "commit": commit}


def test_a_resume_replaces_the_records_it_supersedes(tmp_path):
    run = RunDirectory(tmp_path)
    run.record_code(record(0, "a"))
    run.record_code(record(100, "b"))
    run.record_code(record(200, "c"))  # this invocation is killed before its next checkpoint
    run.record_code(record(200, "d"))  # so the resume from 200 replaces it
    run.record_code(record(100, "e"))  # a resume from an older checkpoint drops 100 and 200
    assert json.loads(run.code_path.read_text()) == [record(0, "a"), record(100, "e")]


def test_an_unreadable_code_file_is_replaced(tmp_path):
    run = RunDirectory(tmp_path)
    run.code_path.write_text("{not json")
    run.record_code(record(50, "x"))
    assert json.loads(run.code_path.read_text()) == [record(50, "x")]


def test_clear_removes_the_code_file(tmp_path):
    run = RunDirectory(tmp_path)
    run.record_code(record(0, "a"))
    run.clear()
    assert not run.code_path.exists()


def test_code_record_names_versions_and_start(tmp_path):
    rec = code_record(35)
    assert rec["started_at_iteration"] == 35
    assert rec["startcurriculum"] and rec["torch"] and rec["numpy"] and rec["python"]
    assert rec["commit"] is None or len(rec["commit"]) == 40
    assert rec["dirty"] in (None, True, False)


def test_outside_a_git_checkout_the_commit_is_unknown(tmp_path):
    assert source_commit(tmp_path) == (None, None)


@needs_git
def test_commit_and_uncommitted_changes_of_the_source(tmp_path):
    def git(*args: str) -> str:
        identity = {f"GIT_{who}_{what}": "t" for who in ("AUTHOR", "COMMITTER")
                    for what in ("NAME", "EMAIL")}  # fmt: skip
        env = {**os.environ, **identity, "HOME": str(tmp_path)}
        result = subprocess.run(
            ["git", "-C", str(tmp_path), *args], env=env, capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr
        return result.stdout.strip()

    package = tmp_path / "pkg"
    package.mkdir()
    (package / "a.py").write_text("x = 1\n")
    (tmp_path / "other.txt").write_text("outside the package\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-q", "-m", "one")
    head = git("rev-parse", "HEAD")
    assert source_commit(package) == (head, False)
    (tmp_path / "other.txt").write_text("changed, but not under the package\n")
    assert source_commit(package) == (head, False)
    (package / "a.py").write_text("x = 2\n")
    assert source_commit(package) == (head, True)


def test_train_records_its_start_and_not_a_resume_of_a_finished_run(tmp_path):
    layout = tmp_path / "tiny.txt"
    layout.write_text("......\n.##...\n....#G\n")
    args = [sys.executable, "-m", "startcurriculum.cli", "train", "--layout", str(layout),
            "--iterations", "10", "--batch-size", "200", "--out", str(tmp_path / "run"),
            "--no-progress"]  # fmt: skip
    for extra in ([], ["--resume"]):
        result = subprocess.run([*args, *extra], capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr
    records = json.loads((tmp_path / "run" / "code.json").read_text())
    assert [r["started_at_iteration"] for r in records] == [0]
    assert records[0]["commit"] == source_commit()[0]


def test_the_fingerprint_follows_every_source_file(tmp_path):
    from startcurriculum._sources import fingerprint as package_fingerprint

    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    (tmp_path / "notes.txt").write_text("not source\n")
    first = package_fingerprint(tmp_path)
    (tmp_path / "notes.txt").write_text("still not source\n")
    assert package_fingerprint(tmp_path) == first
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    changed = package_fingerprint(tmp_path)
    assert changed != first
    (tmp_path / "sub" / "b.py").rename(tmp_path / "b.py")  # same content, another path
    assert package_fingerprint(tmp_path) not in (first, changed)
    moved = package_fingerprint(tmp_path)
    (tmp_path / ".#b.py").write_text("an editor's lock file\n")
    assert package_fingerprint(tmp_path) == moved


def test_sources_changed_after_import_mark_the_record_dirty(monkeypatch):
    from startcurriculum import _sources
    from startcurriculum.experiments import provenance

    # as if the files had changed on disk since this process imported the package
    monkeypatch.setattr(_sources, "AT_IMPORT", "an older tree")
    rec = provenance.code_record(10)
    assert rec["changed_since_import"] is True and rec["dirty"] is True
