#!/usr/bin/env python3
"""Where a slowly accelerating flow is heading: fits to the windows files' bulk velocity.

    python3 scripts/approach.py [--from 76.4] [--q0 29.4] [--ql0 52.4] [--predict T ...] windows-*.txt

Reads the windows lines of scripts/windows.py ("[A,B] ... Q_p=... Q_layer=... v_mean=..."),
keeps non-overlapping windows from --from on (the shorter first where two start together),
and fits the mean bulk velocity v(t) at the windows' midpoints two ways:
  - exponential approach  v = v_inf - A exp(-(t - t0)/T)  (T scanned, v_inf and A by least
    squares; the range of v_inf is where the residual sum of squares stays within one
    residual variance of the best: a 1-sigma profile);
  - constant deceleration v = c0 + c1 t + c2 t^2, which levels off at t* = -c1/(2 c2) if c2 < 0.
Q_p is the holdup times v (Q_p/v is the bulk's volume per length of chute, constant while no bulk
leaves), so each model's steady v gives a steady <Q_p>/<Q_p0>; the layer reading scales with the
mean Q_layer/Q_p of the windows used.
"""
import argparse
import math
import re
import sys

WINDOW = re.compile(r"^\[([-0-9.e+]+),([-0-9.e+]+)\]\s")


def field(line, name):
    m = re.search(r"\b" + name + r"=([-0-9.e+]+)", line)
    return float(m.group(1)) if m else None


def read_windows(paths):
    rows = []
    for path in paths:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                m = WINDOW.match(line)
                if not m:
                    continue
                v, q, ql = field(line, "v_mean"), field(line, "Q_p"), field(line, "Q_layer")
                if v is None or q is None:
                    sys.exit(f"approach: {path}:{n}: a window line without v_mean= or Q_p=")
                rows.append((float(m.group(1)), float(m.group(2)), v, q, ql))
    return rows


def non_overlapping(rows, t_from):
    kept = []
    for a, b, v, q, ql in sorted(rows, key=lambda r: (r[0], r[1] - r[0])):
        if a < t_from - 1e-9 or (kept and a < kept[-1][1] - 1e-9):
            continue
        kept.append((a, b, v, q, ql))
    return kept


def linear_fit(columns, y):
    """Least squares y ~ sum_k c_k columns[k]; returns (coefficients, residual sum of squares)."""
    k = len(columns)
    ata = [[sum(p * q for p, q in zip(columns[i], columns[j])) for j in range(k)] for i in range(k)]
    aty = [sum(p * q for p, q in zip(columns[i], y)) for i in range(k)]
    # Gauss-Jordan on the k x k normal equations (k <= 3, well scaled by the caller).
    m = [row[:] + [rhs] for row, rhs in zip(ata, aty)]
    for i in range(k):
        pivot = max(range(i, k), key=lambda r: abs(m[r][i]))
        m[i], m[pivot] = m[pivot], m[i]
        if abs(m[i][i]) < 1e-300:
            raise ValueError("singular fit")
        for r in range(k):
            if r != i:
                f = m[r][i] / m[i][i]
                m[r] = [x - f * y_ for x, y_ in zip(m[r], m[i])]
    c = [m[i][k] / m[i][i] for i in range(k)]
    ssr = sum((yy - sum(ck * col[j] for ck, col in zip(c, columns))) ** 2 for j, yy in enumerate(y))
    return c, ssr


T_MAX = 1e5  # tau: the exponential scan's last time constant


def exponential_fit(t, v):
    t0 = t[0]
    ones = [1.0] * len(t)
    fits = []
    for i in range(401):  # T from 1 to T_MAX, log spaced
        T = 10 ** (i / 80.0)
        (v_inf, minus_a), ssr = linear_fit([ones, [math.exp(-(x - t0) / T) for x in t]], v)
        fits.append((ssr, T, v_inf, -minus_a))
    best = min(fits)
    dof = len(t) - 3
    var = best[0] / dof if dof > 0 else float("nan")
    inside = [f for f in fits if f[0] <= best[0] + var]
    return best, min(f[2] for f in inside), max(f[2] for f in inside), math.sqrt(var)


def quadratic_fit(t, v):
    tm = sum(t) / len(t)
    s = [x - tm for x in t]
    (c0, c1, c2), ssr = linear_fit([[1.0] * len(t), s, [x * x for x in s]], v)
    return c0, c1, c2, tm, ssr


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--from", dest="t_from", type=float, default=76.4, help="first window's start (tau)")
    parser.add_argument("--q0", type=float, default=29.4, help="dry Q_p reference (d_p^3/tau)")
    parser.add_argument("--ql0", type=float, default=52.4, help="dry Q_layer reference (d_p^3/tau)")
    parser.add_argument("--predict", type=float, nargs="*", default=[], metavar="T",
                        help="print both models' v at these times (tau), to be checked by later windows")
    parser.add_argument("windows", nargs="+", help="windows files (scripts/windows.py output)")
    args = parser.parse_args()
    rows = non_overlapping(read_windows(args.windows), args.t_from)
    if len(rows) < 5:
        sys.exit(f"approach: {len(rows)} non-overlapping windows from {args.t_from} tau; need at least 5")
    t = [(a + b) / 2 for a, b, *_ in rows]
    v = [r[2] for r in rows]
    holdup = sum(r[3] / r[2] for r in rows) / len(rows)
    layered = [r[4] / r[3] for r in rows if r[4] is not None]
    layer = sum(layered) / len(layered) if layered else float("nan")
    print(f"{len(rows)} windows, {rows[0][0]:g}-{rows[-1][1]:g} tau; last v = {v[-1]:.3f} d_p/tau, "
          f"Q_p/v = {holdup:.3f} d_p^2, Q_layer/Q_p = {layer:.3f}")

    def ratios(v_at):
        q = holdup * v_at
        return f"<Q_p> = {q:.1f} = {q / args.q0:.2f}x (layer reading {q * layer / args.ql0:.2f}x)"

    (ssr, T, v_inf, amp), lo, hi, rms = exponential_fit(t, v)
    # A best time constant at the scan's end, or shorter than the windows' spacing, fits noise.
    resolved = min(b - a for a, b in zip(t, t[1:])) <= T < T_MAX
    if not resolved:
        print(f"exponential: no approach to resolve (the best time constant, {T:.3g} tau, is at the scan's end "
              f"or within one window: the windows are level within rms residual {rms:.3f}); "
              f"mean v = {sum(v) / len(v):.3f}: {ratios(sum(v) / len(v))}")
    else:
        print(f"exponential: v_inf = {v_inf:.3f} (1-sigma {lo:.3f}-{hi:.3f}), T = {T:.0f} tau, A = {amp:.3f}, "
              f"rms residual {rms:.3f}; steady {ratios(v_inf)}; 95 % of the way at t = {t[0] + T * math.log(20):.0f} tau")
    c0, c1, c2, tm, qssr = quadratic_fit(t, v)
    qrms = math.sqrt(qssr / (len(t) - 3)) if len(t) > 3 else float("nan")
    slope_end = c1 + 2 * c2 * (t[-1] - tm)
    line = (f"constant deceleration: a = {slope_end:.4f} d_p/tau^2 at {t[-1]:.0f} tau, "
            f"da/dt = {2 * c2:.2e}, rms residual {qrms:.3f}")
    if c2 < 0:
        t_star = tm - c1 / (2 * c2)
        v_star = c0 - c1 * c1 / (4 * c2)
        line += f"; levels off at t* = {t_star:.0f} tau, v = {v_star:.3f}: {ratios(v_star)}"
    else:
        line += "; the acceleration is not falling: no level"
    print(line)
    for at in args.predict:
        v_exp = v_inf - amp * math.exp(-(at - t[0]) / T) if resolved else float("nan")
        v_quad = c0 + c1 * (at - tm) + c2 * (at - tm) ** 2
        print(f"at t = {at:g} tau: exponential v = {v_exp:.3f}, constant deceleration v = {v_quad:.3f} "
              f"(difference {abs(v_exp - v_quad) / rms:.1f} rms residuals)")


if __name__ == "__main__":
    main()
