"""docs/python.md runs: every ```python block, in order, in one namespace, from the
repository's root. The Dask study runs at 20 individuals instead of 1000 (its `N = 1000`
line is the one thing changed), and its numbers must equal a serial loop's."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any, Dict, List

import pytest

from conftest import ROOT

DOC = ROOT / "docs" / "python.md"
SMALL = 20


def blocks() -> List[str]:
    text = DOC.read_text()
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


@pytest.fixture(scope="module")
def namespace() -> Dict[str, Any]:
    found = blocks()
    assert len(found) >= 12, f"only {len(found)} python blocks in {DOC}"
    ns: Dict[str, Any] = {"__name__": "__main__"}
    here = os.getcwd()
    os.chdir(ROOT)
    try:
        for k, code in enumerate(found):
            if "N = 1000" in code:
                code = code.replace("N = 1000", f"N = {SMALL}", 1)
            exec(compile(code, f"{DOC}:block{k + 1}", "exec"), ns)
    finally:
        os.chdir(here)
    return ns


def test_every_block_runs(namespace: Dict[str, Any]) -> None:
    assert "study" in namespace and len(namespace["study"]) == SMALL


def test_the_dask_study_equals_a_serial_loop(namespace: Dict[str, Any]) -> None:
    """20 individuals on a LocalCluster of 2 worker processes give the numbers of a
    serial loop in this process, bit for bit."""
    import limb

    people, study = namespace["people"], namespace["study"]
    effort = namespace["effort_at_110"]
    serial = [
        effort(limb.Model.individual(height=h, mass=m, sex=s, bsp="de-leva"), h)
        for s, h, m in people.itertuples(index=False)
    ]
    assert study["status"].tolist() == [r[0] for r in serial]
    assert [float(x).hex() for x in study["effort_n2m2s"]] == [float(r[1]).hex() for r in serial]
    # Most strides of the sample are optimal (the status is data, not an error).
    assert (study["status"] == "optimal").sum() >= SMALL // 2, study
