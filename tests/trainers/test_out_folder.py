"""--out folders: someone else's folder is never written, a qweb run is only replaced when asked, one writer at a time.

The command-line cases run ``qweb`` in this process with no Chromium to be found, so each
refusal is known to come before any browser (one would fail naming ``QWEB_CHROMIUM``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from trainers.run.checkpoint import Checkpoint, save_checkpoint
from trainers.run.out_folder import LOCK_NAME, MARKER_NAME, OutFolderError, claim_out_folder


@pytest.fixture
def qweb(monkeypatch, capsys):
    """Run ``qweb ARGS`` in this process: (exit status, stderr)."""
    from trainers.cli.main import main

    monkeypatch.setenv("QWEB_CHROMIUM", "/no/such/chromium")  # a browser launch would fail naming it

    def run(*args: str) -> tuple[int, str]:
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
        return code, capsys.readouterr().err

    return run


def someones_folder(tmp_path):
    folder = tmp_path / "mine"
    (folder / "sub").mkdir(parents=True)
    files = {"metrics.jsonl": "my own metrics\n", "summary.json": "{}", "index.html": "<p>my page</p>",
             "best.pt": "not torch", "notes.txt": "keep", "sub/data.csv": "1,2"}
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder, files


def snapshot(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


TRAIN = ("train", "--task", "click-test", "--steps", "10")


@pytest.mark.parametrize("command", [
    (*TRAIN, "--out"), (*TRAIN, "--resume", "--out"), ("train-inet", "--task", "click-test", "--out"),
    ("record", "--task", "click-test", "--policy", "oracle", "--out"), ("demo", "--out"),
], ids=["train", "train-resume", "train-inet", "record", "demo"])
def test_a_folder_that_is_no_qweb_run_is_refused_untouched(tmp_path, qweb, command):
    folder, _ = someones_folder(tmp_path)
    before = snapshot(folder)
    code, err = qweb(*command, str(folder))
    assert code == 2 and err.count("\n") == 1 and err.startswith("qweb: error:"), err
    assert str(folder) in err and "QWEB_CHROMIUM" not in err
    assert snapshot(folder) == before and sorted(p.name for p in folder.iterdir()) == sorted(
        ["metrics.jsonl", "summary.json", "index.html", "best.pt", "notes.txt", "sub"])  # no marker, no lock


@pytest.mark.parametrize("command", [TRAIN, ("train-inet", "--task", "click-test"),
                                     ("record", "--task", "click-test", "--policy", "oracle")],
                         ids=["train", "train-inet", "record"])
def test_overwrite_never_replaces_a_file_qweb_did_not_write(tmp_path, qweb, command):
    folder, _ = someones_folder(tmp_path)
    before = snapshot(folder)
    code, err = qweb(*command, "--out", str(folder), "--overwrite")
    assert code == 2 and err.count("\n") == 1 and "never replaces a file qweb did not write" in err, err
    assert snapshot(folder) == before


def test_overwrite_adds_qwebs_files_beside_foreign_ones_that_take_none_of_its_names(tmp_path):
    folder = tmp_path / "shared"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep")
    with pytest.raises(OutFolderError, match="is no qweb folder"):
        with claim_out_folder(folder, "train"):
            pass
    with claim_out_folder(folder, "train", overwrite=True) as out:
        (out / "metrics.jsonl").write_text("{}\n")
    assert (folder / "notes.txt").read_text() == "keep"
    assert json.loads((folder / MARKER_NAME).read_text())["kind"] == "train"


def make_run(folder, kind="train", checkpoint=True):
    """A qweb run folder as a run leaves it (its marker, output, and a foreign file someone added)."""
    with claim_out_folder(folder, kind) as out:
        (out / "metrics.jsonl").write_text('{"global_step": 1}\n')
        (out / "summary.json").write_text("{}")
        (out / "tb").mkdir()
        (out / "tb" / "events.out.tfevents.1.host.1.0").write_bytes(b"ev")
        if checkpoint:
            save_checkpoint(out / "checkpoint.pt", Checkpoint(task="t", model={}, target={}, optimizer={}, vocab={},
                                                              configs={}, counters={"global_step": 1}))
    (folder / "my-notes.txt").write_text("mine")  # added by the user afterwards


@pytest.mark.parametrize("checkpoint", [True, False], ids=["checkpointed", "stopped-before-a-checkpoint"])
def test_a_qweb_run_is_refused_unless_resume_or_overwrite(tmp_path, qweb, checkpoint):
    folder = tmp_path / "run"
    make_run(folder, checkpoint=checkpoint)
    before = snapshot(folder)
    code, err = qweb(*TRAIN, "--out", str(folder))
    assert code == 2 and err.count("\n") == 1 and "--overwrite" in err, err
    assert ("already holds a run; pass --resume" in err) == checkpoint
    assert snapshot(folder) == before


def test_overwrite_deletes_only_the_files_qweb_wrote(tmp_path):
    folder = tmp_path / "run"
    make_run(folder)
    with claim_out_folder(folder, "train", overwrite=True) as out:
        assert sorted(p.name for p in out.iterdir()) == sorted([MARKER_NAME, LOCK_NAME, "my-notes.txt"])
    assert (folder / "my-notes.txt").read_text() == "mine"
    with claim_out_folder(folder, "train"):  # an emptied qweb folder is a fresh one
        pass


def test_a_run_of_another_kind_is_refused(tmp_path):
    make_run(tmp_path / "run")
    for kind in ("record", "train-inet"):
        with pytest.raises(OutFolderError, match="holds a qweb train run, not a qweb"):
            with claim_out_folder(tmp_path / "run", kind, overwrite=True):
                pass
    assert (tmp_path / "run" / "checkpoint.pt").exists()


def test_a_run_from_before_markers_resumes_and_is_marked(tmp_path):
    folder = tmp_path / "old"
    folder.mkdir()
    save_checkpoint(folder / "checkpoint.pt", Checkpoint(task="t", model={}, target={}, optimizer={}, vocab={},
                                                         configs={}, counters={"global_step": 1}))
    (folder / "notes.txt").write_text("x")
    with pytest.raises(OutFolderError, match="already holds a run"):
        with claim_out_folder(folder, "train"):
            pass
    with claim_out_folder(folder, "train", resume=True):
        pass
    assert json.loads((folder / MARKER_NAME).read_text())["kind"] == "train"
    (folder / MARKER_NAME).unlink()
    (folder / "checkpoint.pt").write_bytes(b"someone's checkpoint.pt")  # not qweb's: no run to resume
    with pytest.raises(ValueError, match="corrupt"):
        with claim_out_folder(folder, "train", resume=True):
            pass


ROOT = Path(__file__).resolve().parents[2]
HOLDER = textwrap.dedent("""
    import sys
    from trainers.run.out_folder import claim_out_folder
    with claim_out_folder(sys.argv[1], "train"):
        print("held", flush=True)
        sys.stdin.read()  # until the test closes our stdin
""")


def test_a_second_writer_is_refused_naming_the_pid_that_holds_the_folder(tmp_path, qweb):
    folder = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert holder.stdout.readline() == "held\n"
        code, err = qweb(*TRAIN, "--out", str(folder))
        assert code == 2 and err.count("\n") == 1, err
        assert f"in use by qweb process {holder.pid}" in err and "QWEB_CHROMIUM" not in err
        code, err = qweb(*TRAIN, "--out", str(folder), "--overwrite")  # nor may it be replaced meanwhile
        assert code == 2 and f"process {holder.pid}" in err
        with pytest.raises(OutFolderError, match=str(holder.pid)):
            with claim_out_folder(folder, "train", resume=False):
                pass
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
        holder.stdout.close()
    with claim_out_folder(folder, "train"):  # released when the holder ended
        assert (folder / LOCK_NAME).read_text().split() == [str(os.getpid())]


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / LOCK_NAME).write_text(f"{dead.pid}\n")  # its process died without a word
    with claim_out_folder(folder, "train"):
        assert (folder / LOCK_NAME).read_text().split() == [str(os.getpid())]


def test_resume_and_overwrite_exclude_each_other(tmp_path, qweb):
    code, err = qweb(*TRAIN, "--out", str(tmp_path / "run"), "--resume", "--overwrite")
    assert code == 2 and "pass one of them" in err and not (tmp_path / "run").exists()


def test_a_planted_link_under_the_lock_name_is_not_followed(tmp_path):
    folder, target = tmp_path / "run", tmp_path / "precious.txt"
    folder.mkdir()
    target.write_text("precious")
    (folder / LOCK_NAME).symlink_to(target)
    with pytest.raises(OutFolderError, match="cannot take the lock"):
        with claim_out_folder(folder, "train"):
            pass
    assert target.read_text() == "precious"
