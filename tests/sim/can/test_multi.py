"""Four instances (devices 0..3) on one vcan, each following its own setpoint."""
import concurrent.futures

from simlib import run_sim, standard_script


def test_four_instances_follow_their_own_setpoints():
    refs = {0: 150.0, 1: 250.0, 2: 350.0, 3: 450.0}

    def one(dev):
        return run_sim("multi-%d" % dev, "float-50", standard_script(dev=dev, r=refs[dev]), 1.5, device=dev)

    with concurrent.futures.ThreadPoolExecutor(4) as ex:
        results = dict(zip(refs, ex.map(one, refs)))
    for dev, (rows, st) in results.items():
        late = [r for r in rows if r["t"] >= 1.0]
        assert all(r["r"] == refs[dev] for r in late), "device %d reference" % dev
        worst = max(abs(r["omega_true"] - refs[dev]) for r in late)
        assert worst < 0.01 * refs[dev], "device %d: worst error %.2f rad/s" % (dev, worst)
        # Others' setpoints never reached this firmware (kernel filters); their heartbeats did.
        assert st["rejected_frames"] == 0
