"""A diverged prediction (every DSM term −∞) is marked in the DSM figure, in the log format
that leaves non-finite terms out of the message."""

import numpy as np

from ergsim.log import RunLog, read_log
from ergsim.plot import FIGURES
from ergsim.plot.data import RunData


def test_left_out_terms_are_marked_as_diverged(tmp_path):
    path = tmp_path / "diverged.mcap"
    log = RunLog(path, "diverged", "name: diverged\n", None, {"ergsim": "test"}, constraint_names=["torque", "wall"])
    zeros = np.zeros(7)
    for k in range(20):
        t = k * 0.01
        terms = {} if k in (7, 8) else {"torque": 50.0 - k, "wall": 10.0}
        delta = 0.0 if k in (7, 8) else 10.0
        log.erg_state(t, zeros, zeros, delta, terms, zeros, zeros, {"total": 1.0}, 1.0, 1)
        log.joint_state(t, zeros, zeros, zeros, zeros)
    log.close("completed")
    data = RunData(read_log(path), "diverged", "C0")
    values, minus_inf = data.term("torque")
    assert list(np.flatnonzero(minus_inf)) == [7, 8]
    assert values[0] == 50.0 and np.isnan(values[7])
    figure = FIGURES["dsm"]([read_log(path)])
    markers = [
        line
        for axes in figure.axes
        for line in axes.get_lines()
        if line.get_marker() not in (None, "None", "") and len(line.get_xdata()) == 2
    ]
    assert markers, "the two diverged ticks should be marked"
