/* Grids of parallel rows over a box: see rows.h. */
#include "rows.h"

#include <math.h>

void an_rows_init(an_rows *r, mg_vec3 lo, mg_vec3 hi, int ax, double cell)
{
    r->ax = ax;
    r->u = (ax + 1) % 3;
    r->v = (ax + 2) % 3;
    double eu = mg_v3_get(hi, r->u) - mg_v3_get(lo, r->u), ev = mg_v3_get(hi, r->v) - mg_v3_get(lo, r->v);
    r->nu = (long)ceil(eu / cell);
    r->nv = (long)ceil(ev / cell);
    if (r->nu < 1)
        r->nu = 1;
    if (r->nv < 1)
        r->nv = 1;
    r->hu = eu / (double)r->nu;
    r->hv = ev / (double)r->nv;
    r->len = mg_v3_get(hi, ax) - mg_v3_get(lo, ax);
    r->lo = lo;
    r->d = (mg_vec3){0, 0, 0};
    mg_v3_set(&r->d, ax, 1);
}

mg_vec3 an_rows_start(const an_rows *r, double fu, double fv)
{
    mg_vec3 p0 = r->lo;
    mg_v3_set(&p0, r->u, mg_v3_get(r->lo, r->u) + fu * r->hu);
    mg_v3_set(&p0, r->v, mg_v3_get(r->lo, r->v) + fv * r->hv);
    return p0;
}

double an_ivals_overlap(const mg_ivals *a, const mg_ivals *b)
{
    double L = 0;
    size_t i = 0, k = 0;
    while (i < a->n && k < b->n) {
        double lo = fmax(a->t[2 * i], b->t[2 * k]), hi = fmin(a->t[2 * i + 1], b->t[2 * k + 1]);
        if (hi > lo)
            L += hi - lo;
        if (a->t[2 * i + 1] < b->t[2 * k + 1])
            i++;
        else
            k++;
    }
    return L;
}
