"""The writes kept beside a notebook that refused them: where they go, taken in once however often they are
read, a later measurement never overwritten, and a kept file that is not one refused in one sentence."""
import json
import tempfile

import pytest

from snailctl.errors import NotebookError
from snailctl.experiment import notebook, pending
from tests.host.experiment.test_notebook import new_experiment, trial_record


@pytest.fixture
def book_path(tmp_path):
    path = tmp_path / "nb.sqlite"
    with notebook.Notebook(path) as book:
        new_experiment(book)
        book.add_trial(1, trial_record(0))
    return path


def test_a_kept_trial_is_taken_in_once_even_if_its_file_is_read_twice(book_path):
    ops = [{"op": "trial", "experiment_id": 1, "row": trial_record(1)},
           {"op": "state", "experiment_id": 1, "state": "interrupted", "finished_at": None}]
    kept, why_not = pending.keep(book_path, ops)
    assert kept == book_path.with_name("nb.sqlite.pending.jsonl") and why_not is None
    copy = kept.read_text()
    with notebook.Notebook(book_path) as book:
        assert [(p, len(o)) for p, o in book.taken] == [(kept, 2)] and not kept.exists()
        assert [t.idx for t in book.trials(1)] == [0, 1] and book.experiment(1)["state"] == "interrupted"
    kept.write_text(copy)                        # as if the file had outlived the transaction that took it in
    with notebook.Notebook(book_path) as book:
        assert [t.idx for t in book.trials(1)] == [0, 1] and not kept.exists() and book.taken == []


def test_a_kept_prompt_measurement_never_overwrites_a_later_one(book_path):
    with notebook.Notebook(book_path) as book:
        book.set_measured(1, 5.0, "manual")
    pending.keep(book_path, [{"op": "measured", "trial_id": 1, "measured_mm": 9.0, "source": "prompt"}])
    with notebook.Notebook(book_path) as book:
        assert (book.trial(1).measured_mm, book.trial(1).measured_source) == (5.0, "manual")


def test_writes_go_to_the_temporary_folder_when_the_notebooks_cannot_take_them(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    missing = tmp_path / "gone" / "nb.sqlite"          # its folder is not there: the file beside it cannot be written
    kept, _ = pending.keep(missing, [{"op": "state", "experiment_id": 1, "state": "done", "finished_at": "t"}])
    assert kept.parent == tmp_path / "tmp" and kept.name.startswith("snailctl-") and kept in pending.found(missing)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "nowhere"))
    kept, why_not = pending.keep(missing, [{"op": "state", "experiment_id": 1, "state": "done", "finished_at": "t"}])
    assert kept is None and why_not.count("No such file or directory") == 2


@pytest.mark.parametrize("line, says", [
    ("{not json\n", "line 1 is not JSON (Expecting property name enclosed in double quotes"),
    ('{"op": "trial", "experiment_id": 1, "row": {"idx": NaN}}\n',
     "line 1 is not JSON (NaN is not a number JSON allows"),
    ('{"op": "erase", "experiment_id": 1}\n', "line 1 is not a kept write"),
])
def test_a_kept_file_that_is_not_one_is_refused_in_one_sentence(book_path, line, says):
    kept = book_path.with_name("nb.sqlite.pending.jsonl")
    kept.write_text(line)
    with pytest.raises(NotebookError) as e:
        notebook.Notebook(book_path)
    assert str(e.value).startswith(f"cannot read the writes kept for the notebook {book_path} in {kept} ({says}")
    assert str(e.value).endswith(f": move {kept} away to go on without it.") and kept.exists()


@pytest.mark.parametrize("row, says", [
    ({"idx": 1, "period_s; DROP TABLE trials; --": 1}, "the column 'period_s; DROP TABLE trials; --' is not a trial's"),
    (dict(trial_record(1), period_s="ten"), "the kept trial's period_s is 'ten', not a number"),
    (dict(trial_record(1), cycles=None), "the kept trial's cycles is empty (null)"),
])
def test_a_kept_trial_the_notebook_cannot_take_is_refused_and_kept(book_path, row, says):
    kept, _ = pending.keep(book_path, [{"op": "trial", "experiment_id": 1, "row": row}])
    with pytest.raises(NotebookError) as e:
        notebook.Notebook(book_path)
    assert str(e.value) == (f"the trial kept in {kept} is not one the notebook {book_path} takes ({says}): "
                            f"move {kept} away to go on without it.")
    kept.unlink()
    with notebook.Notebook(book_path) as book:
        assert [t.idx for t in book.trials(1)] == [0]


def test_a_kept_trial_of_an_experiment_the_notebook_lacks_is_refused(book_path):
    kept, _ = pending.keep(book_path, [{"op": "trial", "experiment_id": 7, "row": trial_record(0)}])
    with pytest.raises(NotebookError, match=r"has no experiment 7 for the trial kept in .*: move .* away"):
        notebook.Notebook(book_path)
    assert json.loads(kept.read_text())["experiment_id"] == 7
