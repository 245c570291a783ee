"""The studentized range's upper tail at 25 digits with mpmath, for the
reference values in Stats.TheStudentizedRangeMatchesClosedFormsTablesAndAPreciseIntegral.
Not run by CI (mpmath is not a dependency); minutes per value.

    python3 tukey_reference.py Q,K,DF [Q,K,DF ...]
"""
import sys

import mpmath as mp

mp.mp.dps = 25


def range_upper(w, k):
    """P(W > w) for the range of k standard normals."""
    m = k - 1

    def f(z):
        a = mp.ncdf(z)
        b = mp.ncdf(z - w)
        c = a - b
        return k * mp.npdf(z) * b * sum(a**j * c ** (m - 1 - j) for j in range(m))

    return mp.quad(f, [-mp.inf, w / 2 - 6, w / 2 - 3, w / 2, w / 2 + 3, w / 2 + 6, mp.inf])


def tukey_upper(q, k, df):
    """P(Q > q) for the studentized range of k means with df error degrees of freedom."""
    df = mp.mpf(df)
    log_c = (df / 2) * mp.log(df / 2) + mp.log(2) - mp.loggamma(df / 2)

    def f(s):
        if s <= 0:
            return mp.mpf(0)
        return mp.exp(log_c + (df - 1) * mp.log(s) - df * s * s / 2) * range_upper(q * s, k)

    peak = mp.sqrt((df - 1) / (df + q * q / 2))
    sd = 1 / mp.sqrt(2 * (df + q * q / 2))
    cuts = [peak + t * sd for t in (-10, -5, -2, 0, 2, 5, 10)]
    return mp.quad(f, sorted({mp.mpf(0), *[c for c in cuts if c > 0]}) + [mp.inf])


for argument in sys.argv[1:]:
    q, k, df = argument.split(",")
    print(argument, mp.nstr(tukey_upper(mp.mpf(q), int(k), df), 17), flush=True)
