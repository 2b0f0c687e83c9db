"""The control law of Theorem 1 written the obvious way in numpy (float64).

An independent second implementation of firmware/control/ctl.c from the same notes
(../shared/notes/control-law.md): the tests compare the firmware against it, and the bench
times it against the C core. Same interface as host_sim.sil.native.SilController (step, record,
columns, index, counters), same record columns, same actuator limits and anti-windup.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

FLAG_SWITCHING, FLAG_MAG, FLAG_SLEW, FLAG_FROZEN, FLAG_SAFE, FLAG_CLAMPED = 1, 2, 4, 8, 16, 32
FLAG_SAFE_JUMP = 64
REJECT_NONFINITE, REJECT_TIME, REJECT_NUMERIC = -20, -21, -22


def sat(v: float) -> float:
    """sat(v) = clamp(v, -1, 1)."""
    return min(max(v, -1.0), 1.0)


class _Net:
    def __init__(self, spec: dict[str, Any], order: int) -> None:
        self.centres = np.array(spec["centres"], dtype=float).reshape(-1, order)
        sigma = spec["sigma"]
        h = len(self.centres)
        self.widths = np.array([[s] * order if np.isscalar(s) else s for s in sigma],
                               dtype=float).reshape(h, order)
        size = h + 1
        self.theta = np.array(spec["theta0"], dtype=float)
        self.lower = np.array(spec["lower"], dtype=float)
        self.upper = np.array(spec["upper"], dtype=float)
        g = spec["gamma"]
        self.gamma = (np.full(size, float(g)) if isinstance(g, (int, float))
                      else np.array(g, dtype=float))
        self.delta = float(spec["delta"])

    def regressor(self, x: np.ndarray) -> np.ndarray:
        """xi(x), eqs. (3)-(5)."""
        z = (x[None, :] - self.centres) / self.widths
        return np.append(np.exp(-(z**2).sum(axis=1)), 1.0)

    def project_step(self, tau: np.ndarray, ts: float) -> int:
        """theta += Ts Proj(theta, tau) (11), then the Omega_delta clamp; returns clamp count."""
        th, a, b, d = self.theta, self.lower, self.upper, self.delta
        rate = tau.copy()
        up = (th > b) & (tau > 0)
        dn = (th < a) & (tau < 0)
        rate[up] = (1 + (b[up] - th[up]) / d) * tau[up]
        rate[dn] = (1 + (th[dn] - a[dn]) / d) * tau[dn]
        nxt = th + ts * rate
        clamped = int(np.sum((nxt > b + d) | (nxt < a - d)))
        self.theta = np.clip(nxt, a - d, b + d)
        return clamped


class NumpyController:
    """Theorem 1 controller in numpy; see the module docstring."""

    def __init__(self, params: dict[str, Any]) -> None:
        p = params
        self.order = n = int(p["order"])
        self.p = p
        self.ts = float(p["ts_s"])
        lam = float(p["lambda"])
        self.coeff = np.array([math.comb(n - 1, i) * lam**i for i in range(n)])
        self.f = _Net(p["f"], n)
        self.g = _Net(p["g"], n)
        self.sum_mf = float(np.sum(np.maximum(np.abs(self.f.lower), np.abs(self.f.upper))))
        self.sum_mg = float(np.sum(np.maximum(np.abs(self.g.lower), np.abs(self.g.upper))))
        act = p["actuator"]
        self.u_max = float(act["u_max"])
        self.u_min = float(act["u_min"]) if act.get("u_min") is not None else -self.u_max
        self.sign = float(act.get("input_sign", 1.0))  # the law's input is sign * u
        self.slew = float(act["slew_per_s"])
        self.antiwindup = act.get("antiwindup", "freeze")
        self.u_prev = float(p["u_safe"])
        self.safe_hold = int(act.get("safe_hold_periods", 0))
        self.safe_jump = bool(act.get("safe_jump", False))
        self.safe_periods = 0
        self.s_prev = self.model_prev = self.v_prev = 0.0
        self.sw_valid = False
        self.t_prev: int | None = None
        nf, ng = len(self.f.theta), len(self.g.theta)
        self.columns = (["t", "u", "u_law", "u_c", "u_sw", "S", "S_delta", "f_hat", "den",
                         "flags", "status"] + [f"theta_f_{i}" for i in range(nf)]
                        + [f"theta_g_{i}" for i in range(ng)] + ["clamps_f", "clamps_g",
                                                                  "rejected"])
        self.index = {c: i for i, c in enumerate(self.columns)}
        self.record = np.zeros(len(self.columns))
        self.count = {k: 0 for k in ("steps", "rejected_nonfinite", "rejected_time",
                                     "numeric_faults", "clamps_f", "clamps_g", "switching_steps",
                                     "mag_limited_steps", "slew_limited_steps", "frozen_steps")}

    def counters(self) -> dict[str, int]:
        """Event counters, named as the firmware's."""
        return dict(self.count)

    def _write(self, t_us: int, vals: dict[str, float]) -> None:
        r = self.record
        r[:] = 0.0
        r[0] = t_us * 1e-6
        for k, v in vals.items():
            r[self.index[k]] = v
        nf = len(self.f.theta)
        i0 = self.index["theta_f_0"]
        r[i0:i0 + nf] = self.f.theta
        r[i0 + nf:i0 + nf + len(self.g.theta)] = self.g.theta
        r[self.index["clamps_f"]] = self.count["clamps_f"]
        r[self.index["clamps_g"]] = self.count["clamps_g"]
        r[self.index["rejected"]] = (self.count["rejected_nonfinite"]
                                     + self.count["rejected_time"] + self.count["numeric_faults"])

    def _reject(self, t_us: int, why: int, counter: str) -> int:
        """The safe output: hold the last command, then to u_safe at the slew limit."""
        self.count[counter] += 1
        self.safe_periods += 1
        self.sw_valid = False
        u_safe = float(self.p["u_safe"])
        flags = FLAG_SAFE
        if self.safe_jump:
            flags |= FLAG_SAFE_JUMP if self.u_prev != u_safe else 0
            self.u_prev = u_safe
        elif self.safe_periods > self.safe_hold:
            step = float(np.float32(self.slew) * np.float32(self.ts))
            self.u_prev = min(max(u_safe, self.u_prev - step), self.u_prev + step)
        self._write(t_us, {"u": self.u_prev, "u_law": self.u_prev, "flags": flags,
                           "status": why})
        return why

    def _discrete_switching(self, s: float, u_c: float, model: float,
                            amplitude: float) -> tuple[float, bool]:
        """The discrete mode's term: last period's mismatch, the predicted S, and the action
        back to the aim S_LIM - (S_LIM - Phi) / 10, bounded by the amplitude of (19)."""
        p = self.p
        ts, phi, s_lim = self.ts, float(p["phi"]), float(p["s_lim"])
        g_hi = self.sum_mg
        delta = ((s - self.s_prev) / ts - (self.model_prev + g_hi * self.v_prev)
                 if self.sw_valid else 0.0)
        pred = s + ts * (model + delta)
        aim = s_lim - 0.1 * (s_lim - phi)
        if not (bool(p["switching"]) and abs(pred) > aim):
            return 0.0, False
        return -math.copysign(min((abs(pred) - aim) / (ts * g_hi), amplitude), pred), True

    def step(self, t_us: int, x: Sequence[float], yd: Sequence[float]) -> int:
        """One control period; same contract as the firmware's ctl_step()."""
        p, n = self.p, self.order
        xa = np.asarray(x, dtype=float)
        yda = np.asarray(yd, dtype=float)
        if not (np.all(np.isfinite(xa[:n])) and np.all(np.isfinite(yda[:n + 1]))):
            return self._reject(t_us, REJECT_NONFINITE, "rejected_nonfinite")
        if self.t_prev is not None and t_us <= self.t_prev:
            return self._reject(t_us, REJECT_TIME, "rejected_time")
        e = xa[:n] - yda[:n]
        s = float(np.dot(self.coeff, e[::-1]))                       # S
        kte = float(np.dot(self.coeff[1:], e[::-1][:-1])) if n > 1 else 0.0  # k^T e, (6)
        phi = float(p["phi"])
        s_delta = s - phi * sat(s / phi) if abs(s) > phi else 0.0    # (8)
        xi_f = self.f.regressor(xa[:n])
        xi_g = self.g.regressor(xa[:n])
        f_hat = float(self.f.theta @ xi_f)
        term = self.g.theta * xi_g
        c = np.where(term <= p["g_m"], (p["g_m"] - term) / self.g.theta, 0.0)  # (20)-(21)
        den = float(self.g.theta @ (xi_g + c))
        u_c = (-f_hat - p["k_s"] * s - kte + yda[n] - p["d"] * sat(s / phi)) / den  # (18)
        u_sw = -((p["d_f"] * self.sum_mf + p["d_g"] * self.sum_mg * abs(u_c)) / p["g_m"]) \
            * sat(s / phi)                                            # (19)
        model = -p["k_s"] * s - p["d"] * sat(s / phi)
        if p.get("switching_mode", "discrete") == "discrete":
            amplitude = (p["d_f"] * self.sum_mf + p["d_g"] * self.sum_mg * abs(u_c)) / p["g_m"]
            u_sw, active = self._discrete_switching(s, u_c, model, amplitude)
        else:
            active = bool(p["switching"]) and abs(s) > p["s_lim"]
        u_law = self.sign * (u_c + u_sw if active else u_c)          # (16), then u = sign v
        if not (math.isfinite(u_law) and math.isfinite(s)):
            return self._reject(t_us, REJECT_NUMERIC, "numeric_faults")
        u = min(max(u_law, self.u_min), self.u_max)
        mag = u != u_law
        step = self.slew * self.ts
        u_slewed = min(max(u, self.u_prev - step), self.u_prev + step)
        slew = u_slewed != u
        u = u_slewed
        flags = (FLAG_SWITCHING if active else 0) | (FLAG_MAG if mag else 0) | \
            (FLAG_SLEW if slew else 0)
        if self.antiwindup == "freeze":
            held = mag or slew
        elif self.antiwindup == "uc":  # u_c alone (as a command, sign u_c) beyond a limit
            u_c_cmd = self.sign * u_c
            held = not self.u_min <= u_c_cmd <= self.u_max or abs(
                min(max(u_c_cmd, self.u_min), self.u_max) - self.u_prev) > step
        else:
            held = False
        frozen = bool(p["adapt"]) and held
        if frozen:
            flags |= FLAG_FROZEN
            self.count["frozen_steps"] += 1
        if p["adapt"] and not frozen:                                 # (17)
            cf = self.f.project_step(self.f.gamma * s_delta * xi_f, self.ts)
            cg = self.g.project_step(self.g.gamma * s_delta * (xi_g + c) * u_c, self.ts)
            self.count["clamps_f"] += cf
            self.count["clamps_g"] += cg
            if cf + cg:
                flags |= FLAG_CLAMPED
        self.count["steps"] += 1
        self.count["switching_steps"] += int(active)
        self.count["mag_limited_steps"] += int(mag)
        self.count["slew_limited_steps"] += int(slew)
        self.s_prev, self.model_prev, self.v_prev, self.sw_valid = (s, model,
                                                                    self.sign * u - u_c, True)
        self.u_prev = u
        self.safe_periods = 0
        self.t_prev = t_us
        self._write(t_us, {"u": u, "u_law": u_law, "u_c": u_c, "u_sw": u_sw if active else 0.0,
                           "S": s, "S_delta": s_delta, "f_hat": f_hat, "den": den,
                           "flags": flags, "status": 0})
        return 0
