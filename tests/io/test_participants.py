"""The participants table and who a subject folder is (`pllsway.io.participants`)."""

import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.participants import participants_file, read_participants, subject_identity


def test_cells_are_numbers_text_or_missing_and_bids_names_are_read(tmp_path):
    p = tmp_path / "participants.tsv"
    p.write_text("participant_id\tgroup\tage\tmssq\tnote\ns1\t1\t22\tn/a\tleft-handed\n")
    rows = read_participants(p)
    # a group named 1 stays text; n/a is missing; a number is a number
    assert rows == {"s1": {"group": "1", "age": 22.0, "mssq": None, "note": "left-handed"}}


@pytest.mark.parametrize("text, said", [
    ("who,group\ns1,a\n", "needs a participant column"),
    ("participant,group\ns1,a\ns1,b\n", "line 3: participant 's1' is listed twice"),
    ("participant,group\n,a\n", "line 2: no participant"),
])
def test_a_bad_table_is_refused_naming_file_field_and_line(tmp_path, text, said):
    p = tmp_path / "participants.csv"
    p.write_text(text)
    with pytest.raises(PllswayInputError, match=said) as exc:
        read_participants(p)
    assert "participants.csv" in str(exc.value)


def test_two_tables_are_refused_and_identity_comes_from_toml_then_the_table(tmp_path):
    (tmp_path / "participants.csv").write_text("participant\ns1\n")
    (tmp_path / "participants.tsv").write_text("participant\ns1\n")
    with pytest.raises(PllswayInputError, match="keep one"):
        participants_file(tmp_path)
    table = {"s1": {"group": "young", "age": 30.0}}
    ident, cov = subject_identity("s1-eo", {"participant": "s1", "condition": "eo"}, table)
    assert ident == {"participant": "s1", "condition": "eo", "group": "young"}
    assert cov == {"age": 30.0}
    ident, _ = subject_identity("S9", {}, table)  # the folder name is the participant
    assert ident == {"participant": "S9", "condition": None, "group": None}
    with pytest.raises(PllswayInputError, match="disagrees"):
        subject_identity("s1-eo", {"participant": "s1", "group": "old"}, table)
    with pytest.raises(PllswayInputError, match="must be text"):
        subject_identity("s1-eo", {"participant": ["s1"]}, table)
