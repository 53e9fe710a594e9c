"""A profile's single serial bus as an in-process simulated bus on a clock the caller hands over: for runs on
simulated time (soak tests, fault benchmarks), where the servos, the groups and the loop must share one clock."""
from __future__ import annotations

from dataclasses import replace

from .errors import RobotError
from .profile import Profile


def simulated_bus(profile: Profile, *, clock, faults: str = "", name: str = "soak"):
    """(the profile on a fresh simulated bus at ``clock``, that bus). One serial bus of one model only."""
    import drivers.sim as sim

    if len(profile.buses) != 1:
        raise RobotError("simulated_bus takes a profile with one serial bus")
    (bname, spec), = profile.buses.items()
    models = {a.model for a in profile.actuators}
    if len(models) != 1:
        raise RobotError("simulated_bus takes one servo model a bus")
    ids = ",".join(str(a.id) for a in profile.actuators)
    url = f"sim://{spec.protocol}?model={models.pop()}&ids={ids}&name={name}-{profile.name}"
    sim.forget(url)
    bus = sim.register(url, sim.SimBus(spec.protocol, next(iter({a.model for a in profile.actuators})), ids,
                                       clock=clock, faults=faults or None))
    return replace(profile, buses={bname: replace(spec, port=url)}), bus
