"""Spacetime constraints: animkit's interior-point SQP against CasADi + IPOPT, one process.

Both solve one and the same nonlinear program: the Luxo jump's collocation transcription
(``animkit.spacetime.casadi_peer`` builds the CasADi graph from animkit's own constraint
matrices and scales; only the dynamics are re-expressed, by Lagrange's equations), from
the same standing guess, to the same tolerances (KKT residual 1e-6 as IPOPT scales it,
constraint violation 1e-8). Per solver: iterations, wall time, the effort integral and the
final constraint violation, judged by animkit's functions for both. IPOPT uses its default
linear solver (MUMPS) and CasADi's exact Hessian; its graph build is timed apart.

With ``--flight-laws`` both impose the flight's conservation laws instead of the root's
equations of motion in flight (``Problem(flight_laws=True)``; IPOPT's graph mirrors them).

    python benchmarks/spacetime.py [--samples 50] [--distance 0.6] [--flight-laws]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import time

import numpy as np

import animkit.spacetime as st
from animkit.spacetime.casadi_peer import solve_ipopt
from animkit.spacetime.luxo import luxo_jump


def _effort(tr: st.Transcription, x: np.ndarray) -> float:
    Z, T = tr.unscale(x)
    Y, _ = tr.rows(Z)
    h = T[tr.row_phase] / np.array(tr.nint)[tr.row_phase]
    act = Y[:, : tr.P] * tr.model.actuated
    return float((h * tr.row_weight * (act * act).sum(-1)).sum())


def _load() -> str:
    try:
        return " ".join(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "n/a"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--distance", type=float, default=0.6)
    ap.add_argument("--repeat", type=int, default=3, help="runs per solver; the fastest counts")
    ap.add_argument("--flight-laws", action="store_true", help="conservation laws in flight")
    args = ap.parse_args()
    prob = luxo_jump(args.distance, samples=args.samples)
    prob.flight_laws = args.flight_laws
    st.solve(luxo_jump(args.distance, samples=5), max_iterations=2)  # compile and warm
    load0 = _load()
    ak_runs = []
    for _ in range(args.repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        res = st.solve(prob)
        ak_runs.append((time.perf_counter() - t0, time.process_time() - c0))
    ak_time, ak_cpu = min(ak_runs)
    tr = res.transcription
    x0 = st.initial_guess(prob, tr)
    ip_runs = []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        ip = solve_ipopt(tr, x0)
        ip_runs.append((ip.seconds, time.perf_counter() - t0, ip.cpu_seconds))
    ip_time, ip_total, ip_cpu = min(ip_runs)
    laws = ", flight conservation laws" if args.flight_laws else ""
    print(f"Luxo jump, {args.samples} samples, distance {args.distance} m, free timing{laws}")
    print(f"n = {tr.n} variables, {tr.m_eq} equalities, {tr.m_in} inequalities")
    print(f"casadi {importlib.metadata.version('casadi')}; load average {load0} -> {_load()}")
    print(f"fastest of {args.repeat} runs each (wall s; process CPU s beside)")
    head = (
        f"{'solver':<26}{'iterations':>11}{'time s':>9}{'cpu s':>8}{'effort':>12}{'violation':>11}"
    )
    print(head)
    print(
        f"{'animkit interior-point SQP':<26}{res.iterations:>11}{ak_time:>9.2f}{ak_cpu:>8.2f}"
        f"{res.objective:>12.6f}{res.violation:>11.1e}  converged={res.converged}"
    )
    print(
        f"{'CasADi + IPOPT':<26}{ip.iterations:>11}{ip_time:>9.2f}{ip_cpu:>8.2f}"
        f"{_effort(tr, ip.x):>12.6f}{ip.violation:>11.1e}  {ip.status}"
        f" (+ {ip_total - ip_time:.2f} s building the graph)"
    )
    print(f"ratio IPOPT / animkit time: {ip_time / ak_time:.2f} wall, {ip_cpu / ak_cpu:.2f} CPU")
    ak_it, ip_it = ak_cpu / max(res.iterations, 1), ip_cpu / max(ip.iterations, 1)
    print(
        f"CPU per iteration: animkit {1e3 * ak_it:.1f} ms, IPOPT {1e3 * ip_it:.1f} ms "
        f"({ip_it / ak_it:.2f}x)"
    )


if __name__ == "__main__":
    main()
