"""The results directory of a study::

    DIR/cases/KEY.csv          one row per finished case (ok or error), written the moment the case ends
    DIR/histories/KEY.csv.gz   its time history, when asked
    DIR/results.csv            the tidy table of all finished cases of the study, in study order
    DIR/*.svg                  the study's plots

Every file is written to a temporary name and renamed, so a study killed at any moment leaves
only whole files; a re-run reads ``cases/`` and skips the keys found there. Numbers are written
with Python's shortest round-trip repr and parsed back exactly (:func:`read_csv`): a row
read from disk holds the very bits the case computed.

Why CSV and not Parquet: a study has tens to thousands of rows of ~50 columns, which CSV reads in
milliseconds; Parquet would bring pyarrow (~150 MB installed) into every worker's environment for
no gain at this size, and CSV is read by anything.
"""

import os

import pandas as pd

from .master import COLUMNS


def _atomic_write(path, write):
    tmp = f"{path}.tmp-{os.getpid()}"
    write(tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


_EXACT = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def read_csv(path):
    """A CSV written here, with every float bit-exact (pandas 3 parses floats exactly by default,
    older versions with ``float_precision="round_trip"``)."""
    return pd.read_csv(path, keep_default_na=False, na_values=["", "nan", "NaN"], **_EXACT)


class Store:
    """The results directory ``out`` (created if missing)."""

    def __init__(self, out):
        self.out = os.fspath(out)
        self.cases_dir = os.path.join(self.out, "cases")
        self.hist_dir = os.path.join(self.out, "histories")
        os.makedirs(self.cases_dir, exist_ok=True)
        self._rows = None

    def case_path(self, key):
        return os.path.join(self.cases_dir, f"{key}.csv")

    def history_path(self, key):
        return os.path.join(self.hist_dir, f"{key}.csv.gz")

    def _read_row(self, key):
        df = read_csv(self.case_path(key))
        return df.iloc[0].to_dict() if len(df) == 1 else None

    def finished(self):
        """``{key: row dict}`` of every case row on disk, as read back from disk (files being
        written are ignored); read once, then kept up to date by :meth:`write_case`."""
        if self._rows is None:
            self._rows = {}
            for name in sorted(os.listdir(self.cases_dir)):
                if name.endswith(".csv"):
                    row = self._read_row(name[:-4])
                    if row is not None:
                        self._rows[name[:-4]] = row
        return self._rows

    def write_case(self, key, row, history=None):
        """Write a finished case (and its history first, so a row on disk implies its history)."""
        if history is not None:
            os.makedirs(self.hist_dir, exist_ok=True)
            df = pd.DataFrame({k: history[k] for k in COLUMNS})
            _atomic_write(self.history_path(key), lambda p: df.to_csv(p, index=False, compression="gzip"))
        df = pd.DataFrame([{"key": key, **row}])
        _atomic_write(self.case_path(key), lambda p: df.to_csv(p, index=False))
        self.finished()[key] = self._read_row(key)

    def forget_errors(self, keys):
        """Delete the rows of the given keys (errors to be run again)."""
        for k in keys:
            os.remove(self.case_path(k))
            self.finished().pop(k, None)

    def table(self, keys):
        """The finished rows of ``keys`` (study order) as one DataFrame; a column ``case`` gives
        the position in the study."""
        done = self.finished()
        rows = [{"case": i, **done[k]} for i, k in enumerate(keys) if k in done]
        return pd.DataFrame(rows)

    def write_table(self, df):
        path = os.path.join(self.out, "results.csv")
        _atomic_write(path, lambda p: df.to_csv(p, index=False))
        return path
