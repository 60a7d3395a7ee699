/* Evaluated joints for the analysis: stock and cut prisms, exact line/part intervals,
 * point membership, 1D interval algebra. */
#include "an_internal.h"

#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

long iv_count_centres(const mg_ivals *s, double lo, double h, long n)
{
    /* Centres within 1e-6 cells of an end point are left out: boundary points are
     * ambiguous, and the same face computed from two shapes (a profile and its opening,
     * or two mating parts) must not be decided two ways when the lattice hits it. */
    const double eps = 1e-6;
    long c = 0;
    for (size_t i = 0; i < s->n; i++) {
        double a = (s->t[2 * i] - lo) / h - 0.5 + eps, b = (s->t[2 * i + 1] - lo) / h - 0.5 - eps;
        if (!(b >= a))
            continue;
        if (b < 0 || a > (double)(n - 1))
            continue;
        long k0 = a <= 0 ? 0 : (long)ceil(a);
        long k1 = b >= (double)(n - 1) ? n - 1 : (long)floor(b);
        if (k1 >= k0)
            c += k1 - k0 + 1;
    }
    return c;
}

int an_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

/* ---------------------------------------------------------------- prisms */

/* Does the 2D line p + t d miss the box? */

/* ---------------------------------------------------------------- build */

