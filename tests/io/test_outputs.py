"""What every output goes through: subject ids that are plain folder names, CSV text cells
a spreadsheet shows as text."""

from click.testing import CliRunner

from pllsway.cli import main


def test_hostile_subject_names_are_neutralised(tmp_path):
    import shutil

    spec = tmp_path / "spec.csv"
    header = ("subject,label,tau_d_s,f_q_hz,A_q_mm,phi_q_rad,tau_f_s,A_f,g1,g2,g3,noise_sd_mm,"
              "noise_peaks_hz,noise_peak_radius,noise_drift_pole,trials\n")
    row = ",F,0.2,0.6,0.5,0,0.5,6,2,0,0.3,0.8,0.4 0.9,0.99,0.9,0.45@1 0.55@1.2 0.7@1 0.8@1.4\n"
    spec.write_text(header + "../escape" + row)
    r = CliRunner().invoke(main, ["synth", str(spec), "--out", str(tmp_path / "c")])
    assert r.exit_code == 2 and "must be a plain name" in r.stderr
    assert not (tmp_path / "escape").exists()
    spec.write_text(header + '"=HYPERLINK(""x"")"' + row)
    r = CliRunner().invoke(main, ["synth", str(spec), "--out", str(tmp_path / "c")])
    assert r.exit_code == 2  # quotes and parentheses are not allowed in a folder name
    spec.write_text(header + "=SUM" + row)
    assert CliRunner().invoke(main, ["synth", str(spec), "--out",
                                     str(tmp_path / "c")]).exit_code == 0
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "c"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    first = (tmp_path / "o" / "table.csv").read_text().splitlines()[1]
    assert first.startswith("'=SUM,")  # a spreadsheet shows the text, does not run it
    shutil.rmtree(tmp_path / "c")


def test_text_from_inputs_cannot_split_a_csv_row_or_run_as_a_formula():
    """A CR inside a cell is quoted (Python's csv module leaves it bare with a "\\n"
    terminator, and a spreadsheet splits the row there); cells starting with a tab or a CR
    get the leading quote, as = + - @ do (OWASP's list)."""
    import csv
    import io

    from pllsway.io.outputs import csv_text

    text = csv_text([{"s": "a\rb", "t": "\tx", "u": "\rcmd", "v": 1.5}], ("s", "t", "u", "v"))
    assert text.count("\n") == 2 and '"a\rb"' in text
    rows = list(csv.reader(io.StringIO(text, newline="")))
    assert rows[1] == ["a\rb", "'\tx", "'\rcmd", "1.5"]


def test_signal_csv_text_is_each_cell_formatted_as_a_table_cell():
    """`array_csv_text` formats all cells at once when they are finite; the text must be
    what `csv_text` (a cell at a time, through str.format and the csv module) writes for
    the same rows, for extreme magnitudes, signed zero, subnormals, rounding ties and
    non-finite cells (which take the cell-at-a-time path and are written empty)."""
    import numpy as np

    from pllsway.io.outputs import array_csv_text, csv_text

    rng = np.random.default_rng(5)
    special = [0.0, -0.0, 5e-324, 1e-300, 1.7976931348623157e308, 1e16, 123456789.5, 0.1,
               1 / 3, -2.5e-7, 1e-5, 99999.99995, 999999999.5, 0.5, 2.5]
    for fmt in ("{:.9g}", "{:.10g}", "{:.3f}", "{:.6e}"):
        for trial in range(20):
            cols = {f"c{j}": np.concatenate([rng.standard_normal(7) * 10.0 ** (30 - 3 * trial),
                                             rng.permutation(special)]) for j in range(3)}
            if trial == 19:
                cols["c1"][[2, 4, 6]] = [np.nan, np.inf, -np.inf]
            rows = [dict(zip(cols, r)) for r in np.column_stack(list(cols.values())).tolist()]
            assert array_csv_text(cols, float_format=fmt) == csv_text(rows, list(cols),
                                                                      float_format=fmt)
