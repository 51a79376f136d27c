"""Admission at the drop-off (:mod:`avp_sumo.infrastructure.admission`) and the valet cycle's default
(``ParkingConfig.enabled`` unset: the scenario's ``avp.parking`` decides). No SUMO."""

from __future__ import annotations

import pytest

from avp_sumo.config import AvpConfig, load_config
from avp_sumo.errors import ConfigError
from avp_sumo.infrastructure.admission import AdmissionConfig, AdmissionQueue
from avp_sumo.planning.parking_config import ParkingConfig


def test_queue_admits_first_come_first_served_up_to_the_cap():
    q = AdmissionQueue(AdmissionConfig(max_active=2))
    assert not q.must_wait(1) and q.must_wait(2)
    q.arrive("a", 10.0)
    assert q.must_wait(0)  # someone waits already: no overtaking at the drop-off
    q.arrive("b", 12.0)
    q.arrive("c", 13.0)
    assert q.admit(2) == []
    assert q.admit(1) == [("a", 10.0)]
    assert q.admit(0) == [("b", 12.0), ("c", 13.0)] and not q.waiting
    q.arrive("d", 20.0)
    q.drop("d")
    assert q.admit(0) == []


def test_no_admission_control_with_max_active_zero():
    q = AdmissionQueue(AdmissionConfig(max_active=0))
    assert not q.must_wait(10**6)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_admission_config_range(bad):
    with pytest.raises(ConfigError):
        AdmissionConfig(max_active=bad)


def test_in_bay_is_the_default_unless_the_scenario_or_the_config_says_otherwise(tmp_path):
    d = AvpConfig()
    assert d.parking.enabled is None and d.admission.max_active > 0
    assert d.parking.in_bay("") and d.parking.in_bay("bay") and not d.parking.in_bay("proximity")
    # set explicitly, the configuration wins over the scenario
    assert ParkingConfig(enabled=True).in_bay("proximity")
    assert not ParkingConfig(enabled=False).in_bay("bay")
    with pytest.raises(ConfigError, match="enabled"):
        ParkingConfig(enabled="yes")  # type: ignore[arg-type]
    f = tmp_path / "p.toml"
    f.write_text("[parking]\nenabled = false\n[admission]\nmax_active = 0\n")
    c = load_config(f)
    assert c.parking.enabled is False and c.admission.max_active == 0
    f.write_text("[parking]\nenabled = 1\n")
    with pytest.raises(ConfigError, match="enabled"):
        load_config(f)
