"""Spacetime constraints: animkit's interior-point SQP against CasADi + IPOPT, one process.

Both solve the same nonlinear programs: the Luxo jump's collocation transcription
(``animkit.spacetime.casadi_peer`` builds the CasADi graph from animkit's own constraint
matrices and scales; only the dynamics are re-expressed, by Lagrange's equations), to the
same tolerances (KKT residual 1e-6 as IPOPT scales it, constraint violation 1e-8).
IPOPT uses its default linear solver (MUMPS) and CasADi's exact Hessian; its graph
builds are timed apart.

Two comparisons:

- the jump from the standing guess, by the path :func:`animkit.spacetime.solve` takes:
  the plain collocation (the flight's conservation laws off) from the standing guess,
  then the problem with the laws from that answer (barrier parameter 1e-4); IPOPT runs
  the same two stages, its second from its own first answer;
- one NLP from one start: the problem with the laws from animkit's plain answer, both
  solvers given only x (no multipliers) and the same first barrier parameter (1e-4):
  the like-for-like figure, where both must reach the same minimum (objectives printed).

Per solver: iterations, wall and process CPU time (fastest of ``--repeat``), the effort
integral and the final constraint violation, judged by animkit's functions for both.

    python benchmarks/spacetime.py [--samples 50] [--distance 0.6] [--repeat 3]
"""

from __future__ import annotations

import argparse
import copy
import importlib.metadata
import time
from collections.abc import Callable
from typing import Any

import numpy as np

import animkit.spacetime as st
from animkit.spacetime.casadi_peer import IpoptResult, IpoptSolver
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


def _fastest(run: Callable[[], Any], repeat: int) -> tuple[Any, float, float]:
    """The last result of ``repeat`` runs and the fastest wall and CPU seconds."""
    best_wall = best_cpu = np.inf
    out = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = run()
        best_wall = min(best_wall, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return out, best_wall, best_cpu


def _line(
    name: str, it: int, wall: float, cpu: float, effort: float, viol: float, note: str
) -> str:
    return f"{name:<30}{it:>6}{wall:>9.2f}{cpu:>8.2f}{effort:>13.7f}{viol:>10.1e}  {note}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--distance", type=float, default=0.6)
    ap.add_argument("--repeat", type=int, default=3, help="runs per solver; the fastest counts")
    args = ap.parse_args()
    prob = luxo_jump(args.distance, samples=args.samples)
    plain = copy.copy(prob)
    plain.flight_laws = False
    st.solve(luxo_jump(args.distance, samples=5), max_iterations=2)  # compile and warm
    load0 = _load()
    tr_plain, tr = st.Transcription(plain), st.Transcription(prob)

    # 1. the standing guess, by solve's path
    res, ak_wall, ak_cpu = _fastest(lambda: st.solve(prob), args.repeat)
    first = st.solve(plain)  # animkit's plain answer (the first stage of solve)
    b0 = time.perf_counter()
    ip_plain = IpoptSolver(tr_plain)
    ip_laws = IpoptSolver(tr, mu_init=1e-4)
    build = time.perf_counter() - b0

    def ipopt_path() -> tuple[IpoptResult, IpoptResult]:
        a = ip_plain.solve(st.initial_guess(plain, tr_plain))
        return a, ip_laws.solve(tr.scale(*tr_plain.unscale(a.x)))

    (ia, ib), ip_wall, ip_cpu = _fastest(ipopt_path, args.repeat)

    # 2. one NLP, one start: the laws from animkit's plain answer
    x0 = tr.scale(*tr_plain.unscale(first.x))
    same, s_wall, s_cpu = _fastest(lambda: st.solve(prob, initial=x0), args.repeat)
    ips, i_wall, i_cpu = _fastest(lambda: ip_laws.solve(x0), args.repeat)
    f_ak, f_ip = tr.functions(same.x)[0], tr.functions(ips.x)[0]
    f_ak_path, f_ip_path = tr.functions(res.x)[0], tr.functions(ib.x)[0]

    print(f"Luxo jump, {args.samples} samples, distance {args.distance} m, free timing")
    print(f"n = {tr.n} variables, {tr.m_eq} equalities, {tr.m_in} inequalities (with the laws)")
    print(f"casadi {importlib.metadata.version('casadi')}; load average {load0} -> {_load()}")
    print(f"fastest of {args.repeat} runs each; IPOPT graphs built in {build:.1f} s (not counted)")
    print(f"{'solver':<30}{'iter':>6}{'wall s':>9}{'cpu s':>8}{'effort':>13}{'violation':>10}")
    print("1. from the standing guess: plain collocation, then the flight laws")
    print(
        _line(
            "animkit",
            res.iterations,
            ak_wall,
            ak_cpu,
            res.objective,
            res.violation,
            f"converged={res.converged}",
        )
    )
    print(
        _line(
            "CasADi + IPOPT",
            ia.iterations + ib.iterations,
            ip_wall,
            ip_cpu,
            _effort(tr, ib.x),
            ib.violation,
            f"{ia.iterations} + {ib.iterations} iterations, {ia.status} / {ib.status}; "
            f"plain effort {_effort(tr_plain, ia.x):.6f} vs animkit {first.objective:.6f}",
        )
    )
    rel = abs(f_ak_path - f_ip_path) / abs(f_ak_path)
    print(
        f"   objectives {f_ak_path:.10g} vs {f_ip_path:.10g} (relative {rel:.1e}); "
        f"IPOPT / animkit CPU {ip_cpu / ak_cpu:.2f}x, wall {ip_wall / ak_wall:.2f}x"
    )
    print("2. one NLP from one start: the flight laws from animkit's plain answer, mu0 1e-4")
    print(
        _line(
            "animkit",
            same.iterations,
            s_wall,
            s_cpu,
            same.objective,
            same.violation,
            f"converged={same.converged}",
        )
    )
    print(
        _line(
            "CasADi + IPOPT",
            ips.iterations,
            i_wall,
            i_cpu,
            _effort(tr, ips.x),
            ips.violation,
            ips.status,
        )
    )
    rel = abs(f_ak - f_ip) / abs(f_ak)
    print(
        f"   objectives {f_ak:.10g} vs {f_ip:.10g} (relative {rel:.1e}); "
        f"IPOPT / animkit CPU {i_cpu / s_cpu:.2f}x, wall {i_wall / s_wall:.2f}x"
    )
    ak_it, ip_it = s_cpu / max(same.iterations, 1), i_cpu / max(ips.iterations, 1)
    print(
        f"CPU per iteration: animkit {1e3 * ak_it:.1f} ms, IPOPT {1e3 * ip_it:.1f} ms "
        f"({ip_it / ak_it:.2f}x)"
    )


if __name__ == "__main__":
    main()
