"""The joints' gains: the thesis's rules where they apply (the same numbers as the rig's
rules), a named alternative where they do not; the coupled arm reduces to the joints."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.analysis import arm_linear
from hydroservo.arm import POPEYE
from hydroservo.design.arm_gains import joint_gains
from hydroservo.design.rules import gross_design
from hydroservo.model.arm_servos import size_arm
from hydroservo.params import NOMINAL


@pytest.mark.slow  # two root-locus designs of the rig, seconds
def test_where_the_rules_apply_they_are_the_rigs_rules():
    g, ref = joint_gains(NOMINAL), gross_design(NOMINAL)
    assert (g.TG, g.PG) == (ref.TG.value, ref.PG.value)
    assert g.TG_rule.endswith("(thesis)") and not g.TG_why_not_thesis


def test_overdamped_hydraulics_take_the_named_alternative():
    g = joint_gains(NOMINAL.with_overrides({"zH": 1.5}))
    assert g.TG_rule.startswith("alternative") and "zH = 1.5 >= 1" in g.TG_why_not_thesis


def test_uncoupled_arm_has_the_joints_own_poles():
    servos = [r.params for r in size_arm(POPEYE, NOMINAL)]
    M = np.diag([p.I for p in servos])
    A, _ = arm_linear.coupled_state_matrix(servos, M, np.zeros((6, 6)))
    together = np.sort_complex(np.linalg.eigvals(A))
    apart = np.sort_complex(np.concatenate([arm_linear.joint_poles(p) for p in servos]))
    np.testing.assert_allclose(together, apart, rtol=1e-9)


def test_gains_read_back_from_the_cache_are_the_rules_own(tmp_path, monkeypatch):
    # A joint's gains filed in the cache folder and read back in a later call: every field
    # the rules give, bit for bit (the texts included), and the set they design.
    p = NOMINAL.with_overrides({"zH": 1.5})  # the alternative's path: its reasons too
    monkeypatch.setenv("HYDROSERVO_MODEL_CACHE", "off")
    fresh = joint_gains(p)
    monkeypatch.setenv("HYDROSERVO_MODEL_CACHE", str(tmp_path))
    filed = joint_gains(p)
    assert len(list(tmp_path.glob("joint-gains-*.npz"))) == 1
    read = joint_gains(p)
    assert fresh == filed == read
    assert read.params == p.replace(TG=fresh.TG, PG=fresh.PG)
