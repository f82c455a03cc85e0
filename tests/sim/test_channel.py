"""The realistic radio model (sim/channel.py, the default scenario's `radio:`): its statistics
match the published measurements it was built from (docs/simulation.md)."""
from __future__ import annotations

import dataclasses
import math
import random

import numpy as np
import pytest

from uwbloc.scenario import load_scenario
from uwbloc.sim.arena import Arena
from uwbloc.sim.channel import Channel, NodeErrors, power_bias_m


@pytest.fixture(scope="module")
def realistic():  # type: ignore[no-untyped-def]
    return load_scenario(None)


class _Node:
    def __init__(self, address: int, yaw: float | None = None) -> None:
        self.address = address
        self.yaw = (lambda t: yaw) if yaw is not None else None


def test_uncalibrated_ranges_read_short_as_bitcraze_measured(realistic) -> None:  # type: ignore[no-untyped-def]
    """Bitcraze's static test: raw ranges 0.22-0.40 m short at 2.2-2.9 m (6 anchors). Over many
    rooms, a link's static error there (delays, patterns, received level; no NLOS) stays in
    0.10-0.45 m short (10-90 %: the patterns of two nodes add to the delays), centred near
    0.3, and the anchors' delay shares spread >= 7 cm std."""
    model = realistic.arena.radio
    model = dataclasses.replace(model, nlos=dataclasses.replace(model.nlos, share=0.0, body_share=0.0,
                                                                anchor_share=0.0))
    errors, spreads = [], []
    for seed in range(1, 41):
        ch = Channel(model, random.Random(seed))
        tag = NodeErrors.draw(model, seed, 0x8000, True)
        ch.add_node(0x8000, tag, True)
        shares = []
        for a in range(1, 7):
            ch.add_node(a, NodeErrors.draw(model, seed, a, False, facing_deg=60.0 * a), False)
            shares.append(ch.nodes[a].bias_m)
            d = 2.2 + 0.7 * (a / 6)
            el = math.radians(-20 if a < 5 else 40)
            pb = (d * math.cos(el), 0.0, d * math.sin(el))
            e, blocked = ch.excess(_Node(0x8000, 0.0), (0.0, 0.0, 0.0), _Node(a), pb, 0.0)
            assert not blocked
            errors.append(e)
        spreads.append(np.std(shares))
    errors = np.asarray(errors)
    lo, mid, hi = np.percentile(errors, [10, 50, 90])
    assert -0.45 < lo and hi < -0.10 and -0.33 < mid < -0.24, (lo, mid, hi)
    assert np.mean(spreads) >= 0.07  # the std of a room's six draws of U(-0.22, 0.08) (8.7 cm for all)


def test_each_antenna_pattern_peaks_within_its_amplitude(realistic) -> None:  # type: ignore[no-untyped-def]
    """crazyflie-firmware issue 680: +-15 cm with antenna orientation. Every node's even pattern peaks between half
    and all of amplitude_m, plus a phase-centre offset of at most phase_centre_m."""
    o = realistic.arena.radio.orientation
    rng = np.random.default_rng(0)
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for seed in range(1, 30):
        n = NodeErrors.draw(realistic.arena.radio, seed, 3, False)
        f = np.array([n.pattern_m(*v, 0.0) for v in u])
        assert f.max() - f.min() <= 2 * (o.amplitude_m + o.phase_centre_m) + 1e-9
        assert np.abs(f).max() >= 0.5 * o.amplitude_m - o.phase_centre_m - 0.01
        assert abs(f.mean()) < 0.02  # zero over the sphere: the constant is the antenna delay


def test_the_deck_pattern_turns_with_its_yaw() -> None:
    model = load_scenario(None).arena.radio
    n = NodeErrors.draw(model, 5, 0x8000, True)
    east = n.pattern_m(1.0, 0.0, 0.0, 0.0)
    assert n.pattern_m(0.0, 1.0, 0.0, 90.0) == pytest.approx(east)  # north seen after turning left by 90
    assert n.pattern_m(1.0, 0.0, 0.0, 90.0) != pytest.approx(east)


def test_a_node_is_the_same_device_in_every_arena(realistic) -> None:  # type: ignore[no-untyped-def]
    a = NodeErrors.draw(realistic.arena.radio, 7, 4, False)
    b = NodeErrors.draw(realistic.arena.radio, 7, 4, False)
    c = NodeErrors.draw(realistic.arena.radio, 8, 4, False)
    assert a == b and a != c


def test_nlos_episodes_last_half_a_second_to_five_and_hold_their_share(realistic) -> None:  # type: ignore[no-untyped-def]
    model = realistic.arena.radio
    nlos = dataclasses.replace(model.nlos, share=0.2, body_share=0.0, extra_m=(0.1, 1.0))
    model = dataclasses.replace(model, nlos=nlos)
    ch = Channel(model, random.Random(3))
    ch.add_node(0x8000, NodeErrors.draw(model, 3, 0x8000, True), True)
    ch.add_node(1, NodeErrors.draw(model, 3, 1, False), False)
    blocked = []
    for k in range(int(2000 / 0.014)):  # 2000 s, one look per ranging cycle
        ch._cache.clear()
        blocked.append(ch.excess(_Node(0x8000, 0.0), (3.0, 3.0, 1.0), _Node(1), (0.0, 0.0, 0.2), k * 0.014)[1])
    episodes = ch.episodes(0x8000, 1)
    lengths = np.array([e[1] - e[0] for e in episodes])
    extras = np.array([e[2] for e in episodes])
    assert lengths.min() >= 0.5 - 1e-9 and lengths.max() <= 5.0 + 1e-9 and len(episodes) > 100
    assert np.mean(blocked) == pytest.approx(0.2, abs=0.04)
    assert extras.min() >= 0.1 and extras.max() <= 1.0


def test_links_below_the_rotor_plane_are_blocked_more(realistic) -> None:  # type: ignore[no-untyped-def]
    model = realistic.arena.radio
    share = {}
    for name, anchor in (("low", (0.0, 0.0, 0.2)), ("high", (2.0, 3.0, 2.9))):
        ch = Channel(model, random.Random(11))
        ch.add_node(0x8000, NodeErrors.draw(model, 11, 0x8000, True), True)
        ch.add_node(1, NodeErrors.draw(model, 11, 1, False), False)
        looks = []
        for k in range(int(1500 / 0.014)):
            ch._cache.clear()
            looks.append(ch.excess(_Node(0x8000, 0.0), (3.0, 3.0, 1.0), _Node(1), anchor, k * 0.014)[1])
        share[name] = np.mean(looks)
    n = model.nlos
    assert share["high"] == pytest.approx(n.share, abs=0.025)
    assert share["low"] == pytest.approx(n.share + n.body_share, abs=0.05)


def test_range_noise_grows_with_distance_with_heavier_tails_than_a_gaussian(realistic) -> None:  # type: ignore[no-untyped-def]
    radio = dataclasses.replace(realistic.arena.radio, loss_prob=0.0,
                                nlos=dataclasses.replace(realistic.arena.radio.nlos, share=0.0, body_share=0.0))
    cfg = dataclasses.replace(realistic.arena, radio=radio)
    arena = Arena(cfg)
    arena.run_until(20.0)
    cf = arena.crazyflie
    pos = dict(zip(cfg.anchors.ids, cfg.anchors.positions))
    err: dict[int, list[float]] = {a: [] for a in pos}
    for r in cf.rangings:
        if r.distance_mm:
            true_m = float(np.linalg.norm(cf.trajectory.position(r.t) - pos[r.anchor_id]))
            err[r.anchor_id].append(r.distance_mm / 1000 - true_m)
    # remove each anchor's slowly varying bias (patterns, received level) with a running median
    resid, dist = [], []
    for a, e in err.items():
        e = np.asarray(e)
        k = 15
        med = np.array([np.median(e[max(0, i - k):i + k]) for i in range(len(e))])
        resid.append(e - med)
        dist.append(np.full(len(e), np.linalg.norm(np.asarray(cfg.trajectory.center) - pos[a])))
    r, d = np.concatenate(resid), np.concatenate(dist)
    near, far = r[d < np.median(d)], r[d >= np.median(d)]
    assert far.std() > 1.15 * near.std()
    kurtosis = np.mean(r ** 4) / np.mean(r ** 2) ** 2
    assert kurtosis > 3.5  # a Gaussian's is 3
    assert power_bias_m(1.0, -58.8) < power_bias_m(8.0, -58.8)  # APS011: strong signals read short


def test_every_crazyflie_of_a_classroom_is_its_own_radio() -> None:
    """The shipped classroom is the realistic room: each deck its own antenna delay and pattern,
    registered as a Crazyflie (body shadowing), with its own NLOS process to every anchor."""
    sc = load_scenario("classroom")
    assert sc.setup.anchors == "calibrate" and sc.arena.radio.nlos.share > 0
    arena = Arena(sc.arena)
    channel = arena.medium.channel
    assert channel is not None and len(arena.crazyflies) == 4
    decks = [channel.nodes[cf.node.address] for cf in arena.crazyflies]
    assert {cf.node.address for cf in arena.crazyflies} == channel.tag_addresses
    assert len({(d.bias_m, d.pattern) for d in decks}) == 4  # four devices
    arena.run_until(8.0)
    for cf in arena.crazyflies:  # every Crazyflie's links to every anchor run their own chain
        for node in arena.anchors.values():
            key = tuple(sorted((cf.node.address, node.address)))
            assert key in channel._links, (cf.name, node.address)


def test_the_hardware_seed_fixes_every_device_drawn() -> None:
    """Flights under other seeds with the same hardware_seed fly the same hardware: clocks,
    antenna delays and the channel's per-node errors (patterns, delay shares, mounting)."""
    base = load_scenario("classroom").arena

    def devices(seed: int, hardware_seed: int | None) -> list[object]:
        arena = Arena(dataclasses.replace(base, seed=seed, hardware_seed=hardware_seed))
        channel = arena.medium.channel
        assert channel is not None
        nodes = [*arena.anchors.values(), *(cf.node for cf in arena.crazyflies)]
        return [(n.clock.offset_ticks, n.clock.drift_ppm, n.tx_delay_s, n.rx_delay_s, channel.nodes[n.address])
                for n in nodes]

    assert devices(1, 7) == devices(2, 7)
    assert devices(1, 7) != devices(1, 8)
    assert devices(1, None) != devices(2, None)  # without it, each seed is other hardware
