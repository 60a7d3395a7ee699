/* Helpers shared by the geom2 tests (header only: static inline). */
#ifndef MG_GEOMTEST_H
#define MG_GEOMTEST_H

#include "migumi/geom2.h"

#include <math.h>
#include <stdio.h>

/* Is the angle on the arc starting at a0 with the signed sweep? (the tests' own
 * arithmetic, independent of the kernel's cross-product tests) */
static inline bool mg_test_on_sweep(double ang, double a0, double sweep)
{
    double d = ang - a0;
    if (sweep < 0)
        d = -d;
    d = fmod(d, 2.0 * MG_PI);
    if (d < 0)
        d += 2.0 * MG_PI;
    return d <= fabs(sweep);
}

/* A shape as `migumi geom` JSON on one line (a reproducer for a failing property). */
static inline void mg_test_print_shape(FILE *f, const mg_shape *s)
{
    fprintf(f, "{\"units\":\"mm\",\"loops\":[");
    for (size_t li = 0; s && li < s->n; li++) {
        fprintf(f, "%s[", li ? "," : "");
        for (size_t i = 0; i < s->loops[li].n; i++) {
            const mg_vertex *v = &s->loops[li].v[i];
            fprintf(f, "%s[%.17g,%.17g,%.17g]", i ? "," : "", v->x, v->y, v->bulge);
        }
        fprintf(f, "]");
    }
    fprintf(f, "]}\n");
}

#endif
