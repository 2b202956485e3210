"""Stance ordering cost and quality on random stance sets (prints figures).

Usage: python benchmarks/order_speed.py [N ...]   (default 100 300 1000 3000)
"""

import math
import sys
import time

import numpy as np

from planner.order import nearest_neighbour_order, order_stances, tour_length

RHO = 0.8  # [m]

if __name__ == "__main__":
    sizes = [int(a) for a in sys.argv[1:]] or [100, 300, 1000, 3000]
    for n in sizes:
        rng = np.random.default_rng(n)
        side = 4.0 * math.sqrt(n)  # about one stance per 16 m^2
        poses = rng.uniform([0, 0, -math.pi], [side, side, math.pi], size=(n, 3))
        start = np.array([-2.0, -2.0, 0.0])
        t = time.perf_counter()
        nn = nearest_neighbour_order(start, poses, RHO)
        t_nn = time.perf_counter() - t
        t = time.perf_counter()
        order = order_stances(start, poses, RHO, return_to_start=True, seed=0)
        t_opt = time.perf_counter() - t
        l_nn = tour_length(start, poses, nn, RHO, True)
        l_opt = tour_length(start, poses, order, RHO, True)
        print(
            f"N={n:5d}: nearest neighbour {l_nn:9.1f} m ({t_nn:.2f} s); order_stances {l_opt:9.1f} m "
            f"({t_opt:.2f} s), {100 * (1 - l_opt / l_nn):.1f} % shorter"
        )
