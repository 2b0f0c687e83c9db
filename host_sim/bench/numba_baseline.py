"""The paper campaign as a user would write it with numba: the bench's yardstick (issue 23).

One jitted function runs every run of the campaign, run-major, in `prange` over the runs:
the law of Theorem 1 for the paper's configuration (order 2, the f network of
paper_params.json and g a bias, the continuous switching of `switching_mode = "paper"`,
freeze anti-windup, the smooth projection (11) and its clamp) in float32, the msd plant (33)
with RK4 in float64, the scenario's disturbance, uniform process and measurement noise from
numba's own generator, and the campaign's metrics (peak |S| and RMS e after the transient).
It is written from the notes, not from the firmware, and is not the project's: its noise is
another stream, so its runs agree with the campaign's in distribution, and without noise
to float32 rounding (`agreement` measures it).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np


def _kernel() -> Any:
    import numba

    @numba.njit(parallel=True, cache=True)
    def campaign(net: np.ndarray, law: np.ndarray, plant: np.ndarray, x0: np.ndarray,
                 scales: np.ndarray, dist: np.ndarray, amp: np.ndarray, seeds: np.ndarray,
                 steps: int,
                 transient: int, substeps: int) -> tuple[np.ndarray, np.ndarray]:
        runs = plant.shape[0]
        h_f = net.shape[0] - 1
        peak = np.zeros(runs)
        rms = np.zeros(runs)
        f32 = np.float32
        lam, k_s, phi, s_lim = f32(law[0]), f32(law[1]), f32(law[2]), f32(law[3])
        g_m, d, d_f, d_g = f32(law[4]), f32(law[5]), f32(law[6]), f32(law[7])
        u_max, slew, ts = f32(law[8]), f32(law[9]), law[10]
        sum_mf, sum_mg, omega, phase = f32(law[11]), f32(law[12]), law[13], law[14]
        noise, w1, w2 = dist[0], dist[1], dist[2]
        for r in numba.prange(runs):
            np.random.seed(seeds[r])
            th_f = net[:, 4].astype(np.float32).copy()
            th_g = f32(law[15])
            m, b, k0, k1, kk = plant[r, 0], plant[r, 1], plant[r, 2], plant[r, 3], plant[r, 4]
            bias, sine_a, sine_w = dist[3], dist[4], dist[5]
            scale = scales[r]
            x1, x2 = x0[r, 0], x0[r, 1]
            u_prev = f32(0.0)
            pk = 0.0
            se = 0.0
            xi = np.zeros(h_f + 1, dtype=np.float32)
            step = slew * f32(ts)
            for k in range(steps):
                t = k * ts
                a = amp[r]
                yd0 = f32(a * math.sin(omega * t + phase))
                yd1 = f32(a * omega * math.cos(omega * t + phase))
                yd2 = f32(-a * omega * omega * math.sin(omega * t + phase))
                m1 = f32(x1 + np.random.uniform(-w1, w1))
                m2 = f32(x2 + np.random.uniform(-w2, w2))
                e1, e2 = m1 - yd0, m2 - yd1
                s = e2 + lam * e1
                kte = lam * e2
                sat = min(max(s / phi, f32(-1.0)), f32(1.0))
                s_delta = s - phi * sat if abs(s) > phi else f32(0.0)
                f_hat = f32(0.0)
                for i in range(h_f):
                    z1 = (m1 - f32(net[i, 0])) / f32(net[i, 2])
                    z2 = (m2 - f32(net[i, 1])) / f32(net[i, 3])
                    xi[i] = f32(math.exp(-(z1 * z1 + z2 * z2)))
                    f_hat += th_f[i] * xi[i]
                xi[h_f] = f32(1.0)
                f_hat += th_f[h_f]
                c = (g_m - th_g) / th_g if th_g <= g_m else f32(0.0)
                den = th_g * (f32(1.0) + c)
                u_c = (-f_hat - k_s * s - kte + yd2 - d * sat) / den
                u_sw = -((d_f * sum_mf + d_g * sum_mg * abs(u_c)) / g_m) * sat
                u_law = u_c + u_sw if abs(s) > s_lim else u_c
                u = min(max(u_law, -u_max), u_max)
                held = u != u_law
                u_sl = min(max(u, u_prev - step), u_prev + step)
                held = held or u_sl != u
                u = u_sl
                if not held:  # (17) with the projection (11), then the clamp
                    for i in range(h_f + 1):
                        tau = f32(net[i, 7]) * s_delta * xi[i]
                        lo, hi, dl = f32(net[i, 5]), f32(net[i, 6]), f32(net[i, 8])
                        th = th_f[i]
                        if th > hi and tau > 0:
                            tau = (f32(1.0) + (hi - th) / dl) * tau
                        elif th < lo and tau < 0:
                            tau = (f32(1.0) + (th - lo) / dl) * tau
                        th_f[i] = min(max(th + f32(ts) * tau, lo - dl), hi + dl)
                    tau = f32(law[16]) * s_delta * (f32(1.0) + c) * u_c
                    lo, hi, dl = f32(law[17]), f32(law[18]), f32(law[19])
                    if th_g > hi and tau > 0:
                        tau = (f32(1.0) + (hi - th_g) / dl) * tau
                    elif th_g < lo and tau < 0:
                        tau = (f32(1.0) + (th_g - lo) / dl) * tau
                    th_g = min(max(th_g + f32(ts) * tau, lo - dl), hi + dl)
                u_prev = u
                if k >= transient:
                    pk = max(pk, abs(float(s)))
                    e = x1 - float(yd0)
                    se += e * e
                # the plant: RK4 over the period with u held, d(t) inside the stages
                uu = float(u)
                nk = np.random.uniform(-noise, noise) if noise > 0 else 0.0
                hh = ts / substeps
                for j in range(substeps):
                    ti = t + j * hh
                    dd0 = scale * (bias + sine_a * math.sin(sine_w * ti)) + nk
                    dd1 = scale * (bias + sine_a * math.sin(sine_w * (ti + 0.5 * hh))) + nk
                    dd2 = scale * (bias + sine_a * math.sin(sine_w * (ti + hh))) + nk
                    a1 = (-(b * x2 * abs(x2) + k0 * x1 + k1 * x1 ** 3) / m + kk / m * uu + dd0)
                    p1, p2 = x1 + 0.5 * hh * x2, x2 + 0.5 * hh * a1
                    a2 = (-(b * p2 * abs(p2) + k0 * p1 + k1 * p1 ** 3) / m + kk / m * uu + dd1)
                    q1, q2 = x1 + 0.5 * hh * p2, x2 + 0.5 * hh * a2
                    a3 = (-(b * q2 * abs(q2) + k0 * q1 + k1 * q1 ** 3) / m + kk / m * uu + dd1)
                    r1, r2 = x1 + hh * q2, x2 + hh * a3
                    a4 = (-(b * r2 * abs(r2) + k0 * r1 + k1 * r1 ** 3) / m + kk / m * uu + dd2)
                    x1 = x1 + hh / 6.0 * (x2 + 2.0 * p2 + 2.0 * q2 + r2)
                    x2 = x2 + hh / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            peak[r] = pk
            rms[r] = math.sqrt(se / max(steps - transient, 1))
        return peak, rms

    return campaign


def inputs(params: dict[str, Any], sc: Any, draws: list[dict[str, Any]], noise: bool = True
           ) -> tuple[np.ndarray, ...]:
    """The kernel's arrays for the campaign's draws (host_sim.campaign.draws.sample) of the
    paper's plant and controller file: what a user's script would read from the same files."""
    f, g = params["f"], params["g"]
    h = len(f["centres"])
    net = np.zeros((h + 1, 9))
    for i in range(h + 1):
        if i < h:
            net[i, 0:2] = f["centres"][i]
            sig = f["sigma"][i]
            net[i, 2:4] = np.broadcast_to(np.asarray(sig, dtype=float), (2,))
        gam = f["gamma"] if np.isscalar(f["gamma"]) else f["gamma"][i]
        net[i, 4:9] = [f["theta0"][i], f["lower"][i], f["upper"][i], gam, f["delta"]]
    if g["centres"]:
        raise ValueError("the numba baseline is written for the paper's g: a bias only")
    sum_mf = float(np.sum(np.maximum(np.abs(f["lower"]), np.abs(f["upper"]))))
    sum_mg = float(np.sum(np.maximum(np.abs(g["lower"]), np.abs(g["upper"]))))
    act, ref = params["actuator"], params["reference"]
    gam_g = g["gamma"] if np.isscalar(g["gamma"]) else g["gamma"][0]
    law = np.array([params["lambda"], params["k_s"], params["phi"], params["s_lim"],
                    params["g_m"], params["d"], params["d_f"], params["d_g"], act["u_max"],
                    act["slew_per_s"], params["ts_s"], sum_mf, sum_mg, ref["omega_rad_s"][0],
                    ref["phase_rad"][0], g["theta0"][0], gam_g, g["lower"][0], g["upper"][0],
                    g["delta"]], dtype=float)
    names = ("m", "b", "k0", "k1", "k")
    base = sc.plant["parameters"]
    plant = np.array([[d["values"].get(k, base[k]) for k in names] for d in draws])
    x0 = np.array([d["x0"] for d in draws], dtype=float)
    scales = np.array([d["scale"] for d in draws], dtype=float)
    amp = np.array([ref["amplitude"][0] * d["reference_scale"] for d in draws], dtype=float)
    seeds = np.array([d["noise_seed"] or 0 for d in draws], dtype=np.int64)
    dd = sc.disturbance
    w = dd.get("measurement_noise", [0.0, 0.0]) if noise else [0.0, 0.0]
    dist = np.array([dd.get("noise", 0.0) if noise else 0.0, w[0], w[1], dd.get("bias", 0.0),
                     dd.get("sine_amplitude", [0.0])[0], dd.get("sine_omega_rad_s", [0.0])[0]])
    return net, law, plant, x0, scales, dist, amp, seeds


def run(params: dict[str, Any], sc: Any, draws: list[dict[str, Any]], duration_s: float,
        threads: int, noise: bool = True) -> tuple[np.ndarray, np.ndarray, float]:
    """Peak |S| and RMS e of every draw, and the wall seconds of the jitted loop alone
    (compiled before the clock starts, on `threads` threads)."""
    import time

    import numba
    kernel = _kernel()
    arrays = inputs(params, sc, draws, noise)
    ts = float(params["ts_s"])
    steps, transient = int(round(duration_s / ts)), int(round(float(sc.transient_s) / ts))
    numba.set_num_threads(max(1, min(threads, int(numba.config.NUMBA_NUM_THREADS))))  # type: ignore[attr-defined]
    first = [a[:1] if i in (2, 3, 4, 6, 7) else a for i, a in enumerate(arrays)]  # one run
    kernel(*first, 10, transient, sc.substeps)  # compiled before the clock starts
    t0 = time.perf_counter()
    peak, rms = kernel(*arrays, steps, transient, sc.substeps)
    return peak, rms, time.perf_counter() - t0
