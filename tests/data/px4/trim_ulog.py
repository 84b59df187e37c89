"""Make the ULog test fixture from a PX4 SITL flight of the harness: only the topics
`harness.log.ulog` reads, each thinned to at most MAX_RATE_HZ (mission_result kept whole).

    python tests/data/px4/trim_ulog.py FLIGHT.ulg tests/data/px4/scenario1-px4.ulg
"""

import sys

import numpy as np
from pyulog import ULog

from harness.log.ulog import OPTIONAL_TOPICS, REQUIRED_TOPICS

MAX_RATE_HZ = 5.0


def trim(src: str, dst: str) -> None:
    ulog = ULog(src, list(REQUIRED_TOPICS + OPTIONAL_TOPICS))
    ulog._logged_messages = []  # PX4's console lines: not needed to score
    for d in ulog.data_list:
        if d.name == "mission_result":
            continue
        t = d.data["timestamp"].astype(float) / 1e6
        keep = np.r_[True, np.diff(np.floor(t * MAX_RATE_HZ)) > 0]
        d.data = {k: v[keep] for k, v in d.data.items()}
    ulog.write_ulog(dst)


if __name__ == "__main__":
    trim(sys.argv[1], sys.argv[2])
