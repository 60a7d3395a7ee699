/* Forward-mode dual numbers with a fixed number of tangent slots, for the optimiser's
 * exact local derivatives. A loss contribution depends on at most MG_DN scalar
 * variables (the sample's own segment(s) and the witness segment of the distance it is
 * measured against); each slot is mapped to a global variable index by the caller. */
#ifndef MG_OPT_DUAL_H
#define MG_OPT_DUAL_H

#include <math.h>

#define MG_DN 13

typedef struct dn {
    double v;
    double d[MG_DN];
} dn;

static inline dn dn_c(double v)
{
    dn r;
    r.v = v;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = 0.0;
    return r;
}

static inline dn dn_var(double v, int slot)
{
    dn r = dn_c(v);
    r.d[slot] = 1.0;
    return r;
}

static inline dn dn_add(dn a, dn b)
{
    a.v += b.v;
    for (int k = 0; k < MG_DN; k++)
        a.d[k] += b.d[k];
    return a;
}

static inline dn dn_sub(dn a, dn b)
{
    a.v -= b.v;
    for (int k = 0; k < MG_DN; k++)
        a.d[k] -= b.d[k];
    return a;
}

static inline dn dn_scale(dn a, double s)
{
    a.v *= s;
    for (int k = 0; k < MG_DN; k++)
        a.d[k] *= s;
    return a;
}

static inline dn dn_addc(dn a, double c)
{
    a.v += c;
    return a;
}

static inline dn dn_mul(dn a, dn b)
{
    dn r;
    r.v = a.v * b.v;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    return r;
}

/* value f(a) with derivative df = f'(a) */
static inline dn dn_chain(dn a, double f, double df)
{
    dn r;
    r.v = f;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = df * a.d[k];
    return r;
}

static inline dn dn_div(dn a, dn b)
{
    dn r;
    r.v = a.v / b.v;
    double ib = 1.0 / b.v;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = (a.d[k] - r.v * b.d[k]) * ib;
    return r;
}

static inline dn dn_sqrt(dn a)
{
    double s = sqrt(a.v);
    return dn_chain(a, s, s > 0.0 ? 0.5 / s : 0.0);
}

static inline dn dn_sin(dn a) { return dn_chain(a, sin(a.v), cos(a.v)); }
static inline dn dn_cos(dn a) { return dn_chain(a, cos(a.v), -sin(a.v)); }
static inline dn dn_atan(dn a) { return dn_chain(a, atan(a.v), 1.0 / (1.0 + a.v * a.v)); }

static inline dn dn_atan2(dn y, dn x)
{
    dn r;
    r.v = atan2(y.v, x.v);
    double q = x.v * x.v + y.v * y.v;
    double iq = q > 0.0 ? 1.0 / q : 0.0;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = (x.v * y.d[k] - y.v * x.d[k]) * iq;
    return r;
}

static inline dn dn_hypot(dn a, dn b)
{
    dn r;
    r.v = hypot(a.v, b.v);
    double ih = r.v > 0.0 ? 1.0 / r.v : 0.0;
    for (int k = 0; k < MG_DN; k++)
        r.d[k] = (a.v * a.d[k] + b.v * b.d[k]) * ih;
    return r;
}

/* S(x) = sin(x)/x and S'(x), cancellation-free near 0. */
static inline double opt_sinc(double x)
{
    if (fabs(x) < 1e-4) {
        double x2 = x * x;
        return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
    }
    return sin(x) / x;
}

static inline double opt_dsinc(double x)
{
    if (fabs(x) >= 1.0)
        return (x * cos(x) - sin(x)) / (x * x);
    double x2 = x * x, term = x, sum = 0.0, fact = 6.0, sign = -1.0;
    for (int k = 1; k <= 12; k++) {
        sum += sign * (2.0 * k) * term / fact;
        term *= x2;
        fact *= (2.0 * k + 2.0) * (2.0 * k + 3.0);
        sign = -sign;
    }
    return sum;
}

static inline dn dn_sinc(dn a) { return dn_chain(a, opt_sinc(a.v), opt_dsinc(a.v)); }

#endif
