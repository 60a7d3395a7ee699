/* Boolean helpers tolerant of empty operands, and Gauss-Legendre quadrature. */
#include "an_internal.h"

#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- shape helpers */

mg_status an_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    bool ea = a->n == 0, eb = b->n == 0;
    switch (op) {
    case MG_BOOL_UNION:
    case MG_BOOL_XOR:
        if (ea)
            return mg_shape_copy(out, b, err);
        if (eb)
            return mg_shape_copy(out, a, err);
        break;
    case MG_BOOL_INTERSECTION:
        if (ea || eb)
            return MG_OK;
        break;
    case MG_BOOL_DIFFERENCE:
        if (ea)
            return MG_OK;
        if (eb)
            return mg_shape_copy(out, a, err);
        break;
    }
    /* disjoint boxes shortcut */
    mg_bbox2 ba = mg_shape_bbox(a), bb = mg_shape_bbox(b);
    bool disjoint = ba.maxx < bb.minx || bb.maxx < ba.minx || ba.maxy < bb.miny || bb.maxy < ba.miny;
    if (disjoint) {
        if (op == MG_BOOL_INTERSECTION)
            return MG_OK;
        if (op == MG_BOOL_DIFFERENCE)
            return mg_shape_copy(out, a, err);
    }
    return mg_shape_boolean(a, b, op, out, err);
}

mg_status an_bool_acc(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err)
{
    mg_shape r;
    mg_status st = an_bool(acc, b, op, &r, err);
    if (st) {
        mg_shape_free(&r);
        return st;
    }
    mg_shape_free(acc);
    *acc = r;
    return MG_OK;
}

/* ---------------------------------------------------------------- Gauss-Legendre */

void an_gauss(int n, double *x, double *w)
{
    for (int i = 0; i < n; i++) {
        double z = cos(MG_PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2.0 * k - 1) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            if (n == 1) {
                p1 = z;
                p0 = 1;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-16)
                break;
        }
        x[i] = z;
        w[i] = 2 / ((1 - z * z) * dp * dp);
    }
}
