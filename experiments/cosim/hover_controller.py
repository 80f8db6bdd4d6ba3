#!/usr/bin/env python3
"""A stand-in controller speaking the bridge protocol of `aphri control --stdio`.

    hover_controller.py APHRI MODEL.toml [SCENARIO.toml]

It answers every state line with one constant input: the one that holds the
first state it is sent at rest, u = G^-1 (c + g) from `APHRI inspect MODEL`.
Driving the MuJoCo plant with it (`mujoco_plant.py run --controller ...`) from
a state at rest must leave the plant where it is: a test of the client's
conventions, integrator and log that needs no controller (stdlib + numpy).
"""

import json
import subprocess
import sys

import numpy as np


def hold_input(aphri, model, state):
    """u with G u = c + g at `state` (the 9x9 G of the bundled model is square)."""
    out = subprocess.run([aphri, "inspect", model], input=json.dumps(state) + "\n",
                         capture_output=True, text=True, check=True)
    terms = json.loads(out.stdout)
    bias = np.array(terms["c"]) + np.array(terms["g"])
    return np.linalg.solve(np.array(terms["G"]), bias).tolist()


def main():
    aphri, model = sys.argv[1], sys.argv[2]
    u = None
    # Bytes, so that a line that is not UTF-8 is answered like any bad one:
    # every line gets exactly one answer, as from the bridge.
    for number, raw in enumerate(sys.stdin.buffer, start=1):
        try:
            msg = json.loads(raw.decode("utf-8"))
            state, t = msg["state"], msg["t"]
        except (ValueError, KeyError, TypeError) as e:
            print(json.dumps({"error": f"line {number}: malformed line: {e}", "line": number}),
                  flush=True)
            continue
        if u is None:
            u = hold_input(aphri, model, state)
        print(json.dumps({"t": t, "u": u, "status": "optimal"}), flush=True)


if __name__ == "__main__":
    main()
