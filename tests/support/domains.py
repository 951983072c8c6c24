"""One ROS domain per graph run across the whole test session, so no run hears a previous run's
participants (Fast DDS keeps a dead process's endpoints in discovery until their lease expires:
a replay once counted a finished test's sensors as its readers and played into the void).

The counter lives in the environment, so it is one counter however often this module is imported
(``tests.support.domains`` and ``domains``). Domains 1–89: 90–98 are test_flow's, 91 the in-process default.
"""

import os

_KEY = "_SCOURWATCH_TEST_NEXT_DOMAIN"


def fresh_domain() -> str:
    n = int(os.environ.get(_KEY, str(os.getpid() % 89))) + 1
    os.environ[_KEY] = str(n)
    return str(1 + n % 89)
