"""``read_results``: a sweep's runs.csv and summary.csv as pandas DataFrames.

The files are read as text first (every cell as the program wrote it) and
each column is then given its type: ``reached`` is bool; ``seed``,
``start_index``, ``iterations``, ``n`` and ``n_success`` are int64;
the counts among the setting columns (``_hapf.COUNT_COLUMNS``, from the
method registry: ``grid``, ``samples``, ``milestones``, ...) are nullable
Int64 (empty for methods without them); ``job``, ``config``, ``workspace``,
``method``, ``status`` and ``objective`` are categories (``method`` in the
registry's order, ``status`` as ok, failed, timeout, ``objective`` as
quadratic, length); ``reason`` stays text; every other column is float64, with an
empty cell as NaN and ``inf`` as infinity. Columns this version does not
know are kept: as float64 when every cell is a number, else as text.
"""

import os
from typing import Tuple, Union

from hapf import _hapf

BOOLS = {"reached"}
INTS = {"seed", "start_index", "iterations", "n", "n_success"}
NULLABLE_INTS = set(_hapf.COUNT_COLUMNS)
CATEGORIES = {"job", "config", "workspace", "method", "status", "objective"}
TEXT = {"reason"}
STATUSES = ["ok", "failed", "timeout"]
# `[cost] objective` (DESIGN.md section 16): what every row's `cost` is.
OBJECTIVES = ["quadratic", "length"]


def _typed(frame, known):
    import pandas as pd

    out = {}
    for col in frame.columns:
        if col.startswith("_"):
            continue  # runs.csv's `_end` marker
        s = frame[col]
        if col in BOOLS:
            bad = ~s.isin(["0", "1"])
            if bad.any():
                raise ValueError(f"column {col}: `{s[bad].iloc[0]}` is not 0 or 1")
            out[col] = s == "1"
        elif col in INTS:
            out[col] = pd.to_numeric(s, errors="raise").astype("int64")
        elif col in NULLABLE_INTS:
            out[col] = pd.to_numeric(s.mask(s == ""), errors="raise").astype("Int64")
        elif col in CATEGORIES:
            if col == "method":
                cats = list(_hapf.METHODS) + sorted(set(s) - set(_hapf.METHODS))
            elif col == "status":
                cats = STATUSES + sorted(set(s) - set(STATUSES))
            elif col == "objective":
                cats = OBJECTIVES + sorted(set(s) - set(OBJECTIVES))
            else:
                cats = sorted(set(s))
            out[col] = pd.Categorical(s, categories=cats)
        elif col in TEXT or (col not in known and not _numeric(s)):
            out[col] = s
        else:
            out[col] = pd.to_numeric(s.mask(s == ""), errors="raise").astype("float64")
    return pd.DataFrame(out, index=frame.index)


def _numeric(s) -> bool:
    import pandas as pd

    return bool(pd.to_numeric(s.mask(s == ""), errors="coerce").notna().sum() == (s != "").sum())


def read_results(dir: Union[str, "os.PathLike[str]"]) -> Tuple["pandas.DataFrame", "pandas.DataFrame"]:  # noqa: F821
    """Reads a results folder: returns ``(runs, summary)``.

    ``runs`` has one row per runs.csv line (job, start, method, seed) and
    ``summary`` one per summary.csv line (configuration, start, method),
    with the dtypes of this module's doc. runs.csv is first checked as the
    report reads it: a malformed line raises ValueError naming the file and
    the line; a missing file raises OSError. Needs pandas.
    """
    import pandas as pd

    dir = os.fspath(dir)
    _hapf._check_results(dir)
    read = lambda name: pd.read_csv(os.path.join(dir, name), dtype=str, keep_default_na=False)  # noqa: E731
    runs = _typed(read("runs.csv"), set(_hapf.RUN_COLUMNS))
    summary_path = os.path.join(dir, "summary.csv")
    if not os.path.exists(summary_path):
        raise FileNotFoundError(2, "No such file or directory", summary_path)
    summary = _typed(read("summary.csv"), set(_hapf.SUMMARY_COLUMNS))
    return runs, summary
