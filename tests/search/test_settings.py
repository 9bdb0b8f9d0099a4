"""The settings objects refuse values the command line refuses, with the field named."""

from __future__ import annotations

import numpy as np
import pytest

from anglesim.search.settings import Parallelism


@pytest.mark.parametrize("fields, named", [
    ({"restarts": 0}, "restarts"),
    ({"restarts": -2}, "restarts"),
    ({"restarts": 1.5}, "restarts"),
    ({"restarts": True}, "restarts"),
    ({"restarts": None}, "restarts"),
    ({"workers": 0}, "workers"),
    ({"workers": -1}, "workers"),
    ({"workers": "2"}, "workers"),
])
def test_parallelism_refuses_fewer_than_one_search_or_process(fields, named):
    with pytest.raises(ValueError, match=rf"Parallelism: {named} must be a whole number of at least 1.*, not"):
        Parallelism(**fields)


def test_parallelism_keeps_what_it_is_given():
    assert Parallelism() == Parallelism(restarts=1, workers=None, scheduler=None)
    p = Parallelism(restarts=3, workers=np.int64(2), scheduler="tcp://host:8786")
    assert (p.restarts, p.workers, p.scheduler) == (3, 2, "tcp://host:8786")
